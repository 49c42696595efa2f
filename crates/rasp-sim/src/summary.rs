//! Aggregate statistics of a Monte Carlo run.

use std::fmt;

use serde::{Deserialize, Serialize};

use crate::trajectory::{Outcome, Trajectory};

/// Counts and extremes over all simulated trajectories.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Trajectories asked for.
    pub requested: usize,
    /// Trajectories simulated (fewer than requested when sampling ran out of attempts).
    pub samples: usize,
    /// Trajectories that entered the target.
    pub reached: usize,
    /// Trajectories that left the safe set.
    pub left_safe_set: usize,
    /// Trajectories stopped by a singular decoupling matrix.
    pub singular: usize,
    /// Trajectories still outside the target at the horizon.
    pub timed_out: usize,
    /// Trajectories whose input or state became NaN or infinite.
    pub non_finite: usize,
    /// Trajectories that used up the step limit.
    pub step_limit: usize,
    /// Trajectories whose step size fell below the minimum.
    pub stalled: usize,
    /// Trajectories on which `dPsi/dt - lambda Psi` went below the tolerance.
    pub certificate_violations: usize,
    /// Least `dPsi/dt - lambda Psi` seen inside `C` outside the target.
    pub min_psi_margin: Option<f64>,
    /// Largest `|u_j|` seen.
    pub max_abs_u: f64,
    /// Least and largest value of each state over every trajectory (empty
    /// without trajectories): the range of states no chain controls.
    pub state_ranges: Vec<(f64, f64)>,
    /// Accepted share of the sampled candidate states.
    pub acceptance_rate: f64,
    /// Candidate states drawn.
    pub attempts: usize,
    /// Seed of the sampler.
    pub seed: u64,
    /// Simulated horizon.
    pub horizon: f64,
    /// Mean time to the target over the trajectories that reached it.
    pub mean_time_to_target: Option<f64>,
    /// Longest time to the target over the trajectories that reached it.
    pub max_time_to_target: Option<f64>,
}

impl Summary {
    /// Aggregates the records, in order, so that the sums are reproducible.
    pub fn from_trajectories(
        trajectories: &[Trajectory],
        requested: usize,
        attempts: usize,
        seed: u64,
        horizon: f64,
    ) -> Summary {
        let count = |o: Outcome| trajectories.iter().filter(|t| t.outcome == o).count();
        let reach_times: Vec<f64> = trajectories
            .iter()
            .filter(|t| t.outcome == Outcome::Reached)
            .map(|t| t.t_end)
            .collect();
        let min_psi_margin = trajectories
            .iter()
            .filter_map(|t| t.min_psi_margin)
            .reduce(f64::min);
        let samples = trajectories.len();
        Summary {
            requested,
            samples,
            reached: count(Outcome::Reached),
            left_safe_set: count(Outcome::LeftSafeSet),
            singular: count(Outcome::Singular),
            timed_out: count(Outcome::TimedOut),
            non_finite: count(Outcome::NonFinite),
            step_limit: count(Outcome::StepLimit),
            stalled: count(Outcome::Stalled),
            certificate_violations: trajectories
                .iter()
                .filter(|t| t.certificate_violation.is_some())
                .count(),
            min_psi_margin,
            max_abs_u: trajectories.iter().map(|t| t.max_abs_u).fold(0.0, f64::max),
            state_ranges: trajectories
                .iter()
                .map(|t| t.state_range.clone())
                .reduce(|a, b| {
                    a.iter()
                        .zip(&b)
                        .map(|(p, q)| (p.0.min(q.0), p.1.max(q.1)))
                        .collect()
                })
                .unwrap_or_default(),
            acceptance_rate: if attempts == 0 {
                0.0
            } else {
                samples as f64 / attempts as f64
            },
            attempts,
            seed,
            horizon,
            mean_time_to_target: (!reach_times.is_empty())
                .then(|| reach_times.iter().sum::<f64>() / reach_times.len() as f64),
            max_time_to_target: reach_times.iter().copied().reduce(f64::max),
        }
    }

    /// Whether every trajectory reached the target with the certificate intact.
    pub fn all_reached(&self) -> bool {
        self.samples > 0 && self.reached == self.samples && self.certificate_violations == 0
    }
}

fn pct(n: usize, of: usize) -> String {
    if of == 0 {
        "-".into()
    } else {
        format!("{:.1}%", 100.0 * n as f64 / of as f64)
    }
}

fn opt(v: Option<f64>, unit: &str) -> String {
    v.map_or_else(|| "-".to_string(), |v| format!("{v:.4}{unit}"))
}

impl fmt::Display for Summary {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let n = self.samples;
        writeln!(
            f,
            "{} trajectories (seed {}, horizon {}, acceptance rate {:.1}% of {} candidates{})",
            n,
            self.seed,
            self.horizon,
            100.0 * self.acceptance_rate,
            self.attempts,
            if n < self.requested {
                format!(", {} requested", self.requested)
            } else {
                String::new()
            }
        )?;
        let rows = [
            ("reached the target", self.reached),
            ("left the safe set", self.left_safe_set),
            ("singular decoupling matrix", self.singular),
            ("timed out", self.timed_out),
            ("non-finite input or state", self.non_finite),
            ("step limit", self.step_limit),
            ("step size underflow", self.stalled),
        ];
        for (label, value) in rows {
            if value > 0 || matches!(label, "reached the target" | "left the safe set") {
                writeln!(f, "  {label:<28}{value:>8}  {:>7}", pct(value, n))?;
            }
        }
        writeln!(
            f,
            "  {:<28}{:>8}  {:>7}",
            "certificate violations",
            self.certificate_violations,
            pct(self.certificate_violations, n)
        )?;
        writeln!(
            f,
            "  time to target: mean {}, max {}",
            opt(self.mean_time_to_target, ""),
            opt(self.max_time_to_target, "")
        )?;
        write!(
            f,
            "  min dPsi/dt - lambda Psi: {}   max |u|: {:.4}",
            self.min_psi_margin
                .map_or_else(|| "-".to_string(), |v| format!("{v:.3e}")),
            self.max_abs_u
        )
    }
}
