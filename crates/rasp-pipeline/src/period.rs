//! The largest sampling period at which simulated trajectories from the
//! certified set stay safe and reach the target, with the input held over
//! each period (zero-order hold). Simulated evidence for a sampled-data
//! implementation, not a proof: the certificate assumes continuous control.

use rasp_sim::{SimConfig, Summary, simulate_from};
use serde_json::{Value, json};

use crate::closed_loop::Loop;

/// Most trajectories per period tried.
const TRAJECTORIES: usize = 64;

/// The first period tried; the search doubles it while it passes.
const FIRST: f64 = 0.01;

/// How much slower than the slowest continuous trajectory a sampled one may be.
const SLOWDOWN: f64 = 4.0;

/// Most halvings of the first period when it fails.
const HALVINGS: usize = 4;

/// Bisection steps between the last period that passed and the first that
/// failed.
const BISECTIONS: usize = 5;

/// Whether every trajectory stayed safe and reached the target.
fn passes(s: &Summary) -> bool {
    s.samples > 0 && s.all_reached() && s.left_safe_set == 0
}

/// Searches the period: doubling from `FIRST` up to a tenth of the
/// horizon (halving it when it fails), then bisection; the trajectories
/// start at `initial`, states of the certified level set.
pub fn search(closed: &Loop, cfg: &SimConfig, nominal: &Summary, initial: &[Vec<f64>]) -> Value {
    let n = cfg.samples.clamp(1, TRAJECTORIES);
    // A held input that makes a trajectory take four times the longest
    // continuous one has failed: the cap keeps chattering runs cheap.
    let horizon = nominal
        .max_time_to_target
        .map_or(cfg.horizon, |t| (SLOWDOWN * t).min(cfg.horizon));
    let t0 = std::time::Instant::now();
    let mut tried = Vec::new();
    let mut run = |h: f64| -> bool {
        let c = SimConfig {
            samples: n,
            horizon,
            period: Some(h),
            stored_paths: 0,
            progress: false,
            ..cfg.clone()
        };
        let states: Vec<Vec<f64>> = initial.iter().take(n).cloned().collect();
        let attempts = states.len();
        let result = simulate_from(closed, &c, rasp_sim::Samples { states, attempts });
        let ok = result.as_ref().is_ok_and(|r| passes(&r.summary));
        tried.push(json!({ "period": h, "passed": ok }));
        ok
    };
    let cap = cfg.horizon / 10.0;
    let (mut lo, mut hi) = (0.0, FIRST);
    while hi <= cap && run(hi) {
        lo = hi;
        hi *= 2.0;
    }
    // Fast or stiff loops fail already at the first period: halve it.
    let mut halvings = 0;
    while lo == 0.0 && halvings < HALVINGS {
        halvings += 1;
        if run(hi / 2.0) {
            lo = hi / 2.0;
        } else {
            hi /= 2.0;
        }
    }
    let capped = hi > cap;
    if lo > 0.0 && !capped {
        for _ in 0..BISECTIONS {
            let mid = 0.5 * (lo + hi);
            if run(mid) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
    }
    json!({
        "max_period_simulated": (lo > 0.0).then_some(lo),
        "first_failing_period": (!capped).then_some(hi),
        "trajectories": n,
        "horizon": horizon,
        "initial_states": "the certified level set S_c",
        "tried": tried,
        "seconds": t0.elapsed().as_secs_f64(),
        "note": "simulated evidence, not a proof: u held over each period (zero-order hold); every trajectory must stay safe and reach the target within four times the longest continuous time to target",
    })
}
