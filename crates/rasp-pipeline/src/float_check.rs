//! "Certified" includes "works in floating point": the lowered law (exactly
//! what the generated code computes) and `Psi` are evaluated at seeded
//! states of the simulation box, and any non-finite value there revokes the
//! certificate.

use crate::closed_loop::Loop;
use rasp_codegen::Status;
use rasp_sim::{ClosedLoop, SimConfig, admissible, candidate};
use serde::Serialize;

/// Box states drawn at most.
const MAX_CANDIDATES: usize = 20_000;
/// States of the certified set evaluated at most.
const MAX_ADMISSIBLE: usize = 1_000;
/// Seed of the draw, apart from the simulation's so the two add evidence.
const SEED: u64 = 0x5EED_F10A7;

/// Counts of one floating-point check.
#[derive(Clone, Debug, Default, Serialize)]
pub struct FloatCheck {
    /// Box states drawn.
    pub candidates: usize,
    /// Drawn states where `Psi(x)` was NaN or infinite.
    pub psi_non_finite: usize,
    /// Drawn states in the certified set outside the target.
    pub certified_states: usize,
    /// Of those, states where the control law returned a non-finite status.
    pub control_non_finite: usize,
    /// Of those, states where the decoupling matrix was singular in floating point.
    pub control_singular: usize,
    /// Largest `|u_i|` seen at the certified states.
    pub max_abs_u: f64,
    /// The first state with a non-finite value.
    pub first_bad_state: Option<Vec<f64>>,
}

impl FloatCheck {
    /// Why the law does not work in floating point, if it does not.
    pub fn problem(&self) -> Option<String> {
        let at = || {
            self.first_bad_state
                .as_ref()
                .map(|x| {
                    let parts: Vec<String> = x.iter().map(|v| format!("{v:.6e}")).collect();
                    format!(" (first at x = [{}])", parts.join(", "))
                })
                .unwrap_or_default()
        };
        if self.psi_non_finite > 0 {
            return Some(format!(
                "the certificate Psi(x) is not finite in floating point at {} of {} sampled states{}",
                self.psi_non_finite,
                self.candidates,
                at()
            ));
        }
        (self.control_non_finite > 0).then(|| {
            format!(
                "the controller's input is not finite in floating point at {} of {} sampled states of the certified set{}",
                self.control_non_finite,
                self.certified_states,
                at()
            )
        })
    }
}

/// Evaluates `Psi` at seeded states of the simulation box and the control
/// law at those that lie in the certified set.
pub fn check(closed: &Loop, cfg: &SimConfig) -> FloatCheck {
    let law = closed.law();
    let mut c = FloatCheck::default();
    let mut u = vec![0.0; closed.nu()];
    for i in 0..MAX_CANDIDATES {
        if c.certified_states == MAX_ADMISSIBLE {
            break;
        }
        let x = candidate(&cfg.bounds, SEED, i as u64);
        c.candidates += 1;
        let mut bad = false;
        if !law.certificate(&x).is_finite() {
            c.psi_non_finite += 1;
            bad = true;
        } else if admissible(closed, &x) {
            c.certified_states += 1;
            match law.control(&x, &mut u) {
                Status::Ok | Status::Outside => {
                    c.max_abs_u = u.iter().fold(c.max_abs_u, |m, v| m.max(v.abs()));
                }
                Status::Singular => c.control_singular += 1,
                Status::NonFinite => {
                    c.control_non_finite += 1;
                    bad = true;
                }
            }
        }
        if bad && c.first_bad_state.is_none() {
            c.first_bad_state = Some(x);
        }
    }
    c
}
