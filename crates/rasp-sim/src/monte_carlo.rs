//! Many trajectories from sampled initial states, in parallel.

use std::io::IsTerminal;

use indicatif::{ProgressBar, ProgressStyle};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

use crate::closed_loop::ClosedLoop;
use crate::config::SimConfig;
use crate::error::SimError;
use crate::sampling::{Samples, sample_initial_states};
use crate::summary::Summary;
use crate::trajectory::{Trajectory, simulate_one};

/// The outcome of a Monte Carlo run: the summary and one record per trajectory.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SimResult {
    /// Aggregate counts and extremes.
    pub summary: Summary,
    /// Per-trajectory records in sample order; paths only for the first `stored_paths`.
    pub trajectories: Vec<Trajectory>,
}

fn progress_bar(cfg: &SimConfig, len: usize) -> ProgressBar {
    if !(cfg.progress && std::io::stderr().is_terminal()) {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(len as u64);
    if let Ok(style) = ProgressStyle::with_template(
        "simulating {bar:40.cyan/blue} {pos}/{len} trajectories ({per_sec}, eta {eta})",
    ) {
        bar.set_style(style);
    }
    bar
}

fn run(
    loop_: &dyn ClosedLoop,
    cfg: &SimConfig,
    samples: Option<Samples>,
) -> Result<SimResult, SimError> {
    let samples = samples.unwrap_or_else(|| {
        sample_initial_states(loop_, &cfg.bounds, cfg.samples, cfg.seed, cfg.max_attempts)
    });
    let bar = progress_bar(cfg, samples.states.len());
    let trajectories: Vec<Trajectory> = samples
        .states
        .par_iter()
        .enumerate()
        .map(|(i, x0)| {
            let record = simulate_one(loop_, x0, cfg, i, i < cfg.stored_paths);
            bar.inc(1);
            record
        })
        .collect::<Result<_, _>>()?;
    bar.finish_and_clear();
    let summary = Summary::from_trajectories(
        &trajectories,
        cfg.samples,
        samples.attempts,
        cfg.seed,
        cfg.horizon,
    );
    Ok(SimResult {
        summary,
        trajectories,
    })
}

/// Samples `cfg.samples` initial states in `C_Psi` outside the target and
/// simulates the closed loop from each, on `cfg.threads` threads.
pub fn simulate(loop_: &dyn ClosedLoop, cfg: &SimConfig) -> Result<SimResult, SimError> {
    cfg.validate(loop_.nx())?;
    on_threads(cfg, || run(loop_, cfg, None))
}

/// Simulates the closed loop from initial states drawn earlier (by
/// [`sample_initial_states`] with `cfg`'s settings), so that the trajectories
/// can be timed apart from the sampling.
pub fn simulate_from(
    loop_: &dyn ClosedLoop,
    cfg: &SimConfig,
    samples: Samples,
) -> Result<SimResult, SimError> {
    cfg.validate(loop_.nx())?;
    if let Some(bad) = samples.states.iter().find(|x| x.len() != loop_.nx()) {
        return Err(SimError::InvalidConfig(format!(
            "an initial state has {} entries but the loop has {} states",
            bad.len(),
            loop_.nx()
        )));
    }
    on_threads(cfg, || run(loop_, cfg, Some(samples)))
}

fn on_threads(
    cfg: &SimConfig,
    job: impl FnOnce() -> Result<SimResult, SimError> + Send,
) -> Result<SimResult, SimError> {
    match cfg.threads {
        None => job(),
        Some(n) => rayon::ThreadPoolBuilder::new()
            .num_threads(n)
            .build()
            .map_err(|e| SimError::ThreadPool(e.to_string()))?
            .install(job),
    }
}
