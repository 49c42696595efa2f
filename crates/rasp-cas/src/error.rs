//! Errors of the CAS and of the analysis.

use rasp_dsl::Span;

use crate::cas::UndefinedReason;

/// Everything that can go wrong in the CAS or the analysis of a model.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CasError {
    /// A state equation is not affine in the inputs.
    #[error("der({state}) is not affine in the {among}: its second derivative in {} and {} is not identically zero", inputs.0, inputs.1)]
    NotAffine {
        /// "inputs", or "inputs and disturbances" when the model has some.
        among: &'static str,
        /// The state whose equation is at fault.
        state: String,
        /// The two inputs (possibly the same one twice).
        inputs: (String, String),
        /// The right-hand side of the equation.
        span: Option<Span>,
    },
    /// `det A(x)` is identically zero.
    #[error(
        "relative degree not defined: the decoupling matrix A(x) = {} is singular everywhere (det A = {det} identically)",
        format_matrix(matrix)
    )]
    RelativeDegreeNotDefined {
        /// The decoupling matrix, entries as text.
        matrix: Vec<Vec<String>>,
        /// The determinant as text.
        det: String,
        /// The outputs, whose choice makes `A(x)` singular.
        span: Option<Span>,
    },
    /// No input appears in the first `n` time derivatives of an output.
    #[error(
        "relative degree of output {output} not reached: no input appears in its first {n} time derivatives"
    )]
    RelativeDegreeNotReached {
        /// The output.
        output: String,
        /// The number of states.
        n: usize,
        /// The output's expression.
        span: Option<Span>,
    },
    /// A set function is not a polynomial in the outputs.
    #[error("{name} is not a polynomial in the outputs")]
    NotPolynomial {
        /// `psi`, `phi`, a guide or a domain fact.
        name: String,
        /// Where it was written.
        span: Option<Span>,
    },
    /// An expression is undefined (division by zero, log of a non-positive constant).
    #[error("{}", undefined_message(what, reason))]
    Undefined {
        /// Which expression.
        what: String,
        /// Why, when the CAS knows.
        reason: Option<UndefinedReason>,
        /// Where it came from.
        span: Option<Span>,
    },
    /// The zero test could not decide.
    #[error("could not decide whether {what} is identically zero: {reason}")]
    Undetermined {
        /// Which expression.
        what: String,
        /// Why.
        reason: String,
        /// The source of the expression (an equation or the outputs).
        span: Option<Span>,
    },
    /// Matrix shapes do not fit.
    #[error("matrix shape mismatch: {0}")]
    Shape(String),
    /// A matrix to invert or a system to solve is singular.
    #[error("singular matrix: {0}")]
    Singular(String),
    /// A problem too large for the chosen method.
    #[error("too large: {0}")]
    TooLarge(String),
}

impl CasError {
    /// The source span to point at, when there is one.
    pub fn span(&self) -> Option<Span> {
        match self {
            CasError::NotAffine { span, .. }
            | CasError::RelativeDegreeNotReached { span, .. }
            | CasError::NotPolynomial { span, .. }
            | CasError::RelativeDegreeNotDefined { span, .. }
            | CasError::Undetermined { span, .. }
            | CasError::Undefined { span, .. } => *span,
            _ => None,
        }
    }
}

fn undefined_message(what: &str, reason: &Option<UndefinedReason>) -> String {
    match reason {
        Some(r) => format!("{what} is undefined: it contains {r}"),
        None => {
            format!("{what} is undefined (a division by zero or a function outside its domain)")
        }
    }
}

/// `[[a, b], [c, d]]`.
pub fn format_matrix(m: &[Vec<String>]) -> String {
    let rows: Vec<String> = m.iter().map(|r| format!("[{}]", r.join(", "))).collect();
    format!("[{}]", rows.join(", "))
}
