//! Errors of lowering and emission.

/// Why a control law cannot be lowered or emitted.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
pub enum CodegenError {
    /// An expression uses a symbol that is not one of the program's inputs.
    #[error("the expression uses the symbol `{0}`, which is not a state of the controller")]
    UnboundSymbol(String),
    /// An expression is the CAS's `Undefined` (a division by zero, say).
    #[error("the expression is undefined (a division by zero or a function outside its domain)")]
    Undefined,
    /// An exact constant that has no finite (or no nonzero) `f64` value.
    #[error(
        "the constant {value} in {part} does not fit a {format} (it rounds to {rounds_to}), so the generated code cannot compute the certified law"
    )]
    ConstantOutOfRange {
        /// `double` or `float`.
        format: &'static str,
        /// Which piece of the law holds it.
        part: String,
        /// The constant, short.
        value: String,
        /// `infinity` or `0`.
        rounds_to: &'static str,
    },
    /// An id that is not in the arena.
    #[error("expression id {0} is not in the CAS arena")]
    UnknownNode(u32),
    /// Some piece of the law has the wrong size.
    #[error("{what} has {got} entries, but {want} are needed")]
    Shape {
        /// Which piece.
        what: String,
        /// Entries given.
        got: usize,
        /// Entries needed.
        want: usize,
    },
    /// A polynomial has the wrong number of variables.
    #[error("{what} is a polynomial in {got} variables, but there are {want} chain coordinates")]
    PolyVariables {
        /// Which polynomial.
        what: String,
        /// Its variables.
        got: usize,
        /// Chain coordinates.
        want: usize,
    },
    /// A relative degree of zero.
    #[error("chain {0} has relative degree 0")]
    ZeroDegree(usize),
    /// A law without states or inputs.
    #[error("the controller needs at least one {0}")]
    Empty(&'static str),
    /// The pivot tolerance is not a finite number in `[0, 1)`.
    #[error("the pivot tolerance must be finite and in [0, 1), got {0}")]
    PivotTolerance(f64),
    /// The absolute determinant threshold is not a finite number `>= 0`.
    #[error("the determinant threshold must be finite and at least 0, got {0}")]
    DetTolerance(f64),
    /// A program was evaluated with the wrong number of inputs or outputs.
    #[error("the program has {want} {what}, but {got} were given")]
    Arity {
        /// `inputs` or `outputs`.
        what: &'static str,
        /// Values given.
        got: usize,
        /// Values expected.
        want: usize,
    },
}
