//! Errors of program construction and solving.

use thiserror::Error;

/// An error in building or solving an SOS program.
#[derive(Clone, Debug, PartialEq, Eq, Error)]
pub enum SosError {
    /// A polynomial or exponent vector has the wrong number of variables.
    #[error("expected {expected} polynomial variables, found {found}")]
    WrongNvars {
        /// Number of variables of the program.
        expected: usize,
        /// Number found.
        found: usize,
    },
    /// A decision variable that does not belong to this program.
    #[error("unknown decision variable #{0}")]
    UnknownVar(usize),
    /// The same monomial twice in a basis or coefficient list.
    #[error("monomial {0} given twice")]
    DuplicateMonomial(String),
    /// A coefficient that has no finite f64 value.
    #[error("coefficient too large for the floating-point solver: {0}")]
    NonFinite(String),
    /// A Gram matrix above the caller's size limit; nothing was solved.
    #[error("the Gram matrix of {name} would have side {side}, above the limit of {limit}")]
    TooLarge {
        /// Which SOS variable or constraint.
        name: String,
        /// Its basis size.
        side: usize,
        /// The limit.
        limit: usize,
    },
    /// Clarabel failed (it panicked or rejected the data) on an SDP of this size.
    #[error("the SDP solver failed on {size}: {what}")]
    SolverFailed {
        /// The SDP handed to Clarabel.
        size: crate::solution::SdpSize,
        /// What Clarabel said.
        what: String,
    },
    /// Clarabel rejected the problem data or the settings.
    #[error("solver set-up failed: {0}")]
    Solver(String),
    /// A handle, matrix or variable list the operation cannot use.
    #[error("invalid argument: {0}")]
    Invalid(String),
    /// The solution does not belong to this program.
    #[error("solution does not match the program: {0}")]
    Mismatch(String),
}
