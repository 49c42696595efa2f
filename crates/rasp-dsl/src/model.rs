//! The validated model: what every later stage of rasp consumes.
//!
//! Everything here is exact: parameters are substituted as `BigRational`
//! constants, matrices are already lowered to scalar `let` slots, and every
//! expression refers to states, inputs, outputs and earlier slots by index.
//! Sharing is preserved through slots (a slot used twice is one node later
//! in the CAS DAG), so nothing here is ever expanded into a large tree.

use num_rational::BigRational;

/// A byte range into the model's source text, for diagnostics in later stages.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, Default)]
pub struct Span {
    /// First byte.
    pub start: usize,
    /// One past the last byte.
    pub end: usize,
}

/// A declared name (state, input or output) with where it was declared.
#[derive(Clone, Debug, PartialEq)]
pub struct Symbol {
    /// The name as written.
    pub name: String,
    /// Where the name was declared.
    pub span: Span,
}

/// A parameter: a name bound to an exact rational value.
#[derive(Clone, Debug, PartialEq)]
pub struct Param {
    /// The name as written.
    pub name: String,
    /// The exact value (`9.81` is `981/100`).
    pub value: BigRational,
    /// Where the parameter was declared.
    pub span: Span,
}

/// Elementary functions of the language.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Func {
    /// Sine.
    Sin,
    /// Cosine.
    Cos,
    /// Tangent.
    Tan,
    /// Natural exponential.
    Exp,
    /// Natural logarithm.
    Log,
    /// Square root.
    Sqrt,
}

/// A scalar expression over states, inputs, outputs and earlier slots.
#[derive(Clone, Debug, PartialEq)]
pub enum Expr {
    /// An exact rational constant (parameters are substituted as these).
    Const(BigRational),
    /// The constant pi.
    Pi,
    /// State number `i` in declaration order.
    State(usize),
    /// Input number `i` in declaration order.
    Input(usize),
    /// Disturbance number `i` in declaration order (only in dynamics).
    Disturbance(usize),
    /// Output number `i` in declaration order (only in sets and domain facts).
    Output(usize),
    /// Scalar let-slot number `i` (always an earlier slot than the one using it).
    Let(usize),
    /// Negation.
    Neg(Box<Expr>),
    /// Sum.
    Add(Box<Expr>, Box<Expr>),
    /// Difference.
    Sub(Box<Expr>, Box<Expr>),
    /// Product.
    Mul(Box<Expr>, Box<Expr>),
    /// Quotient.
    Div(Box<Expr>, Box<Expr>),
    /// Integer power (the exponent may be negative).
    Pow(Box<Expr>, i64),
    /// An elementary function applied to an argument.
    Func(Func, Box<Expr>),
}

/// A scalar let-slot: one scalar of a (possibly matrix-valued) `let` binding.
#[derive(Clone, Debug, PartialEq)]
pub struct Let {
    /// Display name: `c` for a scalar, `M[1,2]` for an entry of a matrix
    /// (1-based), `det(M)` style names for helper slots the lowering adds.
    pub name: String,
    /// The value, referring only to states, inputs and earlier slots.
    pub expr: Expr,
    /// The `let` it came from.
    pub span: Span,
}

/// A named function of the outputs: the safe set, the target or a guide.
#[derive(Clone, Debug, PartialEq)]
pub struct OutputFn {
    /// The name as written (`psi`, `phi`, `psi_g`).
    pub name: String,
    /// A polynomial in `Expr::Output` with rational coefficients.
    pub expr: Expr,
    /// Where it was written.
    pub span: Span,
}

/// Gains given as one value for all chains and levels, or per chain and level.
#[derive(Clone, Debug, PartialEq)]
pub enum Gains {
    /// The same value everywhere.
    Uniform(BigRational),
    /// One list per chain (output order), levels in order.
    PerChain(Vec<Vec<BigRational>>),
}

/// How the simulation samples and plots.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Simulation {
    /// Box of initial states: `(lo, hi)` for every state, in state order;
    /// `None` when the model gives none.
    pub initial_box: Option<Vec<(BigRational, BigRational)>>,
    /// Box in the output space for plots and coverage: `(lo, hi)` per output.
    pub output_box: Option<Vec<(BigRational, BigRational)>>,
    /// Time horizon of each simulated trajectory.
    pub horizon: Option<BigRational>,
    /// Number of sampled trajectories.
    pub samples: Option<u32>,
}

/// Settings of the automatic guide search (see the guide-search issue).
#[derive(Clone, Debug, PartialEq, Default)]
pub struct GuideSearch {
    /// Degree of the guide polynomial.
    pub degree: Option<u32>,
    /// Maximum number of alternation rounds.
    pub iterations: Option<u32>,
}

/// The synthesis block; every field is optional and later stages default it.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct Synthesis {
    /// Exponential rate `lambda > 0`.
    pub lambda: Option<BigRational>,
    /// Backstepping weights `mu > 0`.
    pub mu: Option<Gains>,
    /// Backstepping gains `kappa <= lambda/2`.
    pub kappa: Option<Gains>,
    /// Degree of the polynomial controller `k1`.
    pub k1_degree: Option<u32>,
    /// Factor `s > 0` on the certified `k1`: `s k1` is certified at the rate
    /// `s lambda` by the same certificate, and backstepping uses it.
    pub k1_scale: Option<BigRational>,
    /// Degree of the SOS multipliers.
    pub multiplier_degree: Option<u32>,
    /// Guide search settings, when the block asks for one.
    pub search: Option<GuideSearch>,
    /// Simulation settings.
    pub simulation: Simulation,
}

/// Where the parts of a model that later stages diagnose were written.
#[derive(Clone, Debug, PartialEq, Default)]
pub struct SourceSpans {
    /// `dynamics[i]`: the right-hand side of the equation of state `i`.
    pub dynamics: Vec<Span>,
    /// `outputs[i]`: the expression of output `i`.
    pub outputs: Vec<Span>,
}

/// A parsed and validated model.
#[derive(Clone, Debug, PartialEq)]
pub struct Model {
    /// Model name (from `model NAME`, else the file stem).
    pub name: String,
    /// States in declaration order.
    pub states: Vec<Symbol>,
    /// Inputs in declaration order.
    pub inputs: Vec<Symbol>,
    /// `input_limits[j]`: the exact limits `(lo, hi)`, `lo < hi`, of input `j`
    /// when written as `input u in [lo, hi]`.
    pub input_limits: Vec<Option<(BigRational, BigRational)>>,
    /// Disturbances in declaration order: inputs the controller does not
    /// choose, entering the dynamics affinely.
    pub disturbances: Vec<Symbol>,
    /// `disturbance_bounds[k]`: the exact `D > 0` of `w in [-D, D]`, when
    /// a bound is written to be certified.
    pub disturbance_bounds: Vec<Option<BigRational>>,
    /// Parameters in declaration order (already substituted in expressions).
    pub params: Vec<Param>,
    /// Scalar let-slots in dependency order.
    pub lets: Vec<Let>,
    /// `dynamics[i]` is the right-hand side of `der(states[i])`.
    pub dynamics: Vec<Expr>,
    /// Outputs: name (as a `Symbol`) and expression in states.
    pub outputs: Vec<(Symbol, Expr)>,
    /// Safe set `psi(y) > 0`.
    pub safe: OutputFn,
    /// Target set `phi(y) < 0`.
    pub target: OutputFn,
    /// Optional guide `psi_g(y)`, whose positive set must lie in the safe set.
    pub guide: Option<OutputFn>,
    /// Domain facts `expr(y) >= 0` that hold for every state.
    pub domain: Vec<OutputFn>,
    /// The synthesis block.
    pub synthesis: Synthesis,
    /// Source spans of the dynamics and outputs, for diagnostics of later stages.
    pub spans: SourceSpans,
}
