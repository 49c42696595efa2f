//! rasp-bound: what a certificate guarantees on a level set of `Psi`.
//!
//! For `c > 0` the set `S_c = {Psi >= c}` is forward invariant until the
//! target is reached, and every trajectory from it reaches the target within
//! `ln(M / c) / lambda` (`M` bounds `psi`). This crate proves, with
//! outward-rounded interval arithmetic and branch and bound over a box that
//! provably holds `S_c` minus the target, upper bounds of every input and a
//! lower bound of `|det A(x)|` there, and chooses the level at which
//! declared input limits hold. Floating point here is interval arithmetic
//! with directed widening; the sampled extremes beside each bound are plain
//! doubles and prove nothing.

mod ascent;
mod branch;
pub mod domain;
mod error;
pub mod interval;
mod level;
mod penalty;
mod polar;
mod problem;
mod region;
mod sample;
mod solve;
mod tape;
mod tolerance;

pub use branch::{Bounds, Open, SearchOptions, Verdict};
pub use error::BoundError;
pub use interval::Interval;
pub use level::{
    DECISION_BUDGET, LIMITS_DECISION_BUDGET, Level, Miss, Refuted, decision_boxes, round_up,
};
pub use problem::{LawData, Problem, StateKind};
pub use region::{Region, coercive_radius};
pub use tolerance::Tolerance;
