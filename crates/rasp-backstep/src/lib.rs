//! Step two of rasp: backstepping in eta coordinates (method spec, section 4).
//!
//! Everything here is an exact polynomial in the chain coordinates
//! `eta^i_l` (chain `i`, level `l`), so the certificate identity
//!
//! ```text
//! D Psi - lambda Psi = (grad psi . k1 - lambda psi)
//!                      + sum_i sum_l (lambda/2 - kappa^i_l) |e^i_l|^2 / mu^i_l
//! ```
//!
//! can be, and is, checked as an identity of polynomials on every run.

mod chains;
mod design;
mod recursion;

pub use chains::Chains;
pub use design::{Design, DesignError};
pub use recursion::{BackstepError, Backstepping, DerivativeScope, backstep, backstep_with};
