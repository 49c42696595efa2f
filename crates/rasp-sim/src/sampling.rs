//! Seeded rejection sampling of initial states inside `C_Psi` and outside the target.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use crate::closed_loop::ClosedLoop;

/// Initial states drawn by [`sample_initial_states`].
#[derive(Clone, Debug, PartialEq)]
pub struct Samples {
    /// The accepted states, in the order of their candidate index.
    pub states: Vec<Vec<f64>>,
    /// Candidates drawn up to and including the last accepted one (all drawn if short).
    pub attempts: usize,
}

impl Samples {
    /// Accepted share of the candidates drawn.
    pub fn acceptance_rate(&self) -> f64 {
        if self.attempts == 0 {
            0.0
        } else {
            self.states.len() as f64 / self.attempts as f64
        }
    }
}

/// Candidate `index` of the run with `seed`: each candidate has its own
/// ChaCha stream, so the draw does not depend on how work is split.
pub fn candidate(bounds: &[(f64, f64)], seed: u64, index: u64) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(index);
    bounds
        .iter()
        .map(|&(lo, hi)| if lo < hi { rng.gen_range(lo..hi) } else { lo })
        .collect()
}

/// Whether `x` is a valid initial state: `Psi(x) > 0` and `phi(y(x)) >= 0`.
pub fn admissible(loop_: &dyn ClosedLoop, x: &[f64]) -> bool {
    let mut y = vec![0.0; loop_.ny()];
    loop_.outputs(x, &mut y);
    loop_.certificate(x) > 0.0 && loop_.phi(&y) >= 0.0
}

/// Draws up to `count` admissible states uniformly from `bounds`, trying at
/// most `max_attempts` candidates; runs on the current rayon pool.
pub fn sample_initial_states(
    loop_: &dyn ClosedLoop,
    bounds: &[(f64, f64)],
    count: usize,
    seed: u64,
    max_attempts: usize,
) -> Samples {
    let mut states = Vec::with_capacity(count);
    let mut drawn = 0usize;
    let mut last_accepted = 0usize;
    while states.len() < count && drawn < max_attempts {
        // Batches grow with the shortfall so a low acceptance rate costs few rounds.
        let need = count - states.len();
        let batch = (need.saturating_mul(4)).max(256).min(max_attempts - drawn);
        let found: Vec<Option<Vec<f64>>> = (drawn..drawn + batch)
            .into_par_iter()
            .map(|i| {
                let x = candidate(bounds, seed, i as u64);
                admissible(loop_, &x).then_some(x)
            })
            .collect();
        for (offset, x) in found.into_iter().enumerate() {
            if states.len() == count {
                break;
            }
            if let Some(x) = x {
                states.push(x);
                last_accepted = drawn + offset + 1;
            }
        }
        drawn += batch;
    }
    let attempts = if states.len() == count {
        last_accepted
    } else {
        drawn
    };
    Samples { states, attempts }
}
