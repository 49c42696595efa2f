//! rasp-cas: the exact computer-algebra core of rasp.
//!
//! Expressions live in a hash-consed DAG ([`Cas`]): a typed node enum over
//! `u32` ids with a memo table, canonical sums and products, and passes
//! (derivative, substitution, evaluation, printing) memoised per node. Zero
//! tests are exact in probability (random evaluation modulo a large prime,
//! `sin`/`cos` through the rational parametrisation of the circle), never
//! floating point, and never expand the DAG. On top of it, [`analyse`] computes
//! what `rasp check` reports: affine extraction, vector relative degree, chain
//! coordinates, the decoupling matrix and its determinant.

mod atoms;
mod cas;
mod deriv;
mod eval;
mod field;
mod node;
mod subst;
mod zero;

pub use cas::{Cas, MAX_EXPONENT, UndefinedReason};
pub use field::P61;
pub use node::{Fun, Id, Node};
pub use zero::{ZeroConfig, ZeroVerdict};
mod convert;
mod error;
mod matrix;
mod print;
mod simplify;
mod size;

pub use error::{CasError, format_matrix};
pub use matrix::{MAX_DET_SIZE, Matrix};
pub use simplify::{SIMPLIFY_BUDGET, SIMPLIFY_WORK, Simplified};
mod analysis;
mod lower;
mod nonsingular;
mod partial;
mod poles;
mod sampling;
mod target;
mod warning;

pub use analysis::{
    Analysis, CasWarning, ControlSystem, Shown, SystemAnalysis, TEXT_LIMIT, analyse, analyse_system,
};
pub use lower::{Lowered, Site};
pub use partial::{
    PartialOp, Requirement, Source, model_operations, operations_with, partial_operations,
};
mod diagnostics;
mod summary;

pub use diagnostics::{error_diagnostics, warning_diagnostics};

pub use summary::{CheckSummary, DefinedWhere};
pub mod nlink;
