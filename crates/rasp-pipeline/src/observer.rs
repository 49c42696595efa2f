//! Progress of a run, reported to an [`Observer`] instead of printed.

use std::fmt;

/// The stages of a run after the model is read, in the order they run.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Stage {
    /// Analysis, obstruction check, guide, step one and backstepping.
    Synthesis,
    /// Lowering the law to the generated code's arithmetic and checking it
    /// in floating point at sampled states.
    FloatCheck,
    /// The level of `Psi`, the proven input bounds and clearance, the
    /// disturbance tolerance.
    Deployment,
    /// The closed-loop Monte Carlo simulation (and its plots).
    Simulation,
    /// The search for the largest sampling period that still works.
    SampledData,
    /// The generated sources and the reports, as file contents.
    Artifacts,
}

impl Stage {
    /// Every stage, in order.
    pub const ALL: [Stage; 6] = [
        Stage::Synthesis,
        Stage::FloatCheck,
        Stage::Deployment,
        Stage::Simulation,
        Stage::SampledData,
        Stage::Artifacts,
    ];
}

impl fmt::Display for Stage {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(match self {
            Stage::Synthesis => "synthesis",
            Stage::FloatCheck => "floating-point check",
            Stage::Deployment => "deployment",
            Stage::Simulation => "simulation",
            Stage::SampledData => "sampled-data check",
            Stage::Artifacts => "artifacts",
        })
    }
}

/// Told when each stage starts and ends. Every method does nothing by
/// default, so an observer implements only what it needs; a stage that
/// the run skips (no simulation box, no deployment asked for) is not
/// reported.
pub trait Observer {
    /// `stage` starts.
    fn started(&mut self, stage: Stage) {
        let _ = stage;
    }
    /// `stage` ended after `seconds`.
    fn finished(&mut self, stage: Stage, seconds: f64) {
        let _ = (stage, seconds);
    }
}

/// The observer that ignores everything.
#[derive(Clone, Copy, Debug, Default)]
pub struct Silent;

impl Observer for Silent {}

/// Runs `f` as `stage`, telling `observer` around it.
pub(crate) fn stage<T>(observer: &mut dyn Observer, stage: Stage, f: impl FnOnce() -> T) -> T {
    observer.started(stage);
    let t = std::time::Instant::now();
    let out = f();
    observer.finished(stage, t.elapsed().as_secs_f64());
    out
}
