//! The settings of a run, in one place: every field has a documented
//! default ([`Options::default`]), which is what `rasp synth` does without
//! flags; the model's own settings (its `synthesis` block, `simulate`
//! block and limits) are read by the stages themselves, and a field here
//! that is `None` defers to them.

use rasp_codegen::Precision;
use rasp_synth::SynthConfig;

/// What [`synth`](crate::synth) does after reading the model.
#[derive(Clone, Debug)]
pub struct Options {
    /// How to synthesise (default: [`SynthConfig::default`], the
    /// certifiable margin form with the measured backstepping gains).
    pub synthesis: SynthConfig,
    /// Trajectories of the closed-loop check (default `None`: the model's
    /// `samples`, else [`SYNTH_SAMPLES`](crate::SYNTH_SAMPLES)).
    pub samples: Option<usize>,
    /// Run the closed-loop simulation and draw its plots (default `true`;
    /// needs the model's `simulate { box }`).
    pub simulate: bool,
    /// Prove a deployable level set even without input limits or
    /// disturbances (default `false`; with them it is always done).
    pub deploy: bool,
    /// States of the certified level set at which the generated law is
    /// checked against the proven input bounds (default
    /// [`SAMPLED_STATES`](crate::deployment::SAMPLED_STATES)).
    pub deploy_samples: usize,
    /// Boxes each decision of the level search may evaluate (default
    /// `None`: 200,000 with input limits, 30,000 without).
    pub decision_boxes: Option<usize>,
    /// Floating-point type of the generated C and Rust (default double).
    pub precision: Precision,
    /// Let the simulator draw its progress bar on stderr (default `false`:
    /// the library prints nothing itself).
    pub sim_progress: bool,
}

impl Default for Options {
    fn default() -> Options {
        Options {
            synthesis: SynthConfig::default(),
            samples: None,
            simulate: true,
            deploy: false,
            deploy_samples: crate::deployment::SAMPLED_STATES,
            decision_boxes: None,
            precision: Precision::Double,
            sim_progress: false,
        }
    }
}
