//! What can stop the pipeline, as opposed to a run that completes without
//! certifying (that is a verdict in the [`Run`](crate::Run), not an error).

use rasp_dsl::Diagnostics;
use rasp_synth::SynthError;

/// Why a stage of the pipeline could not produce its value.
#[derive(Debug, thiserror::Error)]
pub enum PipelineError {
    /// The model text is not a valid model; the diagnostics carry spans.
    #[error("the model is not valid ({} errors)", .0.len())]
    Invalid(Diagnostics),
    /// The synthesis could not run (the CAS rejected the model, settings
    /// that do not fit it, a solver failure, or a bug).
    #[error(transparent)]
    Synthesis(#[from] SynthError),
    /// The closed-loop simulation or its plots could not be made.
    #[error("{0}")]
    Simulation(String),
    /// The law could not be written as code in the precision asked for.
    #[error("{0}")]
    Codegen(String),
    /// The model has no `simulate { box ... }` to draw initial states from.
    #[error("the model has no `simulate {{ box ... }}` to sample initial states from")]
    NoSimulationBox,
    /// There is no box to drive the disturbances in.
    #[error("{0}")]
    Disturbance(String),
}
