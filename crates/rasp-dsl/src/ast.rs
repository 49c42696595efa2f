//! The syntax tree: what the text says, with spans, before any name is resolved.
//!
//! Chains of operators are flat lists (a sum is a list of signed terms, a
//! power chain a list of exponents), so only brackets make the tree deeper;
//! bracket depth is capped before parsing, which keeps every recursive pass
//! over this tree shallow.

use crate::model::Span;

/// A name with its span.
#[derive(Clone, Debug, PartialEq)]
pub struct Name {
    /// The name as written.
    pub text: String,
    /// Where it is written.
    pub span: Span,
}

/// `*` or `/` in a product.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MulOp {
    /// Multiplication.
    Mul,
    /// Division.
    Div,
}

/// A postfix operator.
#[derive(Clone, Debug, PartialEq)]
pub enum Postfix {
    /// `A'`.
    Transpose(Span),
    /// `v[i]` or `M[i, j]` (1-based); the span covers the brackets.
    Index(Vec<Ast>, Span),
}

/// One exponent of a power chain: `-` signs written before it and its value.
#[derive(Clone, Debug, PartialEq)]
pub struct Exponent {
    /// Whether an odd number of unary minus signs precedes the exponent.
    pub negated: bool,
    /// The exponent itself.
    pub value: Ast,
}

/// An expression node.
#[derive(Clone, Debug, PartialEq)]
pub enum AstKind {
    /// A decimal literal as written (converted exactly during lowering).
    Number(String),
    /// A reference to a name.
    Name(String),
    /// A function call `f(a, b)`.
    Call(Name, Vec<Ast>),
    /// A bracket list `[a, b]` (vector, or matrix when its items are lists).
    List(Vec<Ast>),
    /// A sum: the first term and `(is_minus, term)` for each further term.
    Sum(Box<Ast>, Vec<(bool, Ast)>),
    /// A product: the first factor and `(op, factor)` for each further one.
    Product(Box<Ast>, Vec<(MulOp, Ast)>),
    /// Unary minus (an odd number of them; pairs cancel while reading).
    Neg(Box<Ast>),
    /// A right-associative power chain `base ^ e1 ^ e2 ...`.
    Power(Box<Ast>, Vec<Exponent>),
    /// Postfix operators applied left to right.
    Postfix(Box<Ast>, Vec<Postfix>),
}

/// An expression with its span.
#[derive(Clone, Debug, PartialEq)]
pub struct Ast {
    /// What the expression is.
    pub kind: AstKind,
    /// Where it is written.
    pub span: Span,
}

/// `name = expr`.
#[derive(Clone, Debug, PartialEq)]
pub struct Binding {
    /// The bound name.
    pub name: Name,
    /// The value.
    pub value: Ast,
    /// The whole binding.
    pub span: Span,
}

/// `name in [lo, hi]` in a box or plot line.
#[derive(Clone, Debug, PartialEq)]
pub struct Range {
    /// The state or output.
    pub name: Name,
    /// Lower bound.
    pub lo: Ast,
    /// Upper bound.
    pub hi: Ast,
    /// The whole range.
    pub span: Span,
}

/// `u in [lo, hi]` in an input declaration: the input and its optional limits.
#[derive(Clone, Debug, PartialEq)]
pub struct InputItem {
    /// The input.
    pub name: Name,
    /// `(lo, hi, span of [lo, hi])`, when limits are written.
    pub limits: Option<(Ast, Ast, Span)>,
}

/// `>=` or `<=` in a domain fact.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Comparison {
    /// `lhs >= rhs`.
    AtLeast,
    /// `lhs <= rhs`.
    AtMost,
}

/// An item of the synthesis block or of its sub-blocks.
#[derive(Clone, Debug, PartialEq)]
pub enum SynthItem {
    /// `key = value`.
    Setting(Binding),
    /// `search { ... }`.
    Search(Vec<SynthItem>, Span),
    /// `simulate { ... }`.
    Simulate(Vec<SynthItem>, Span),
    /// `box x1 in [lo, hi], ...`.
    Box(Vec<Range>, Span),
    /// `plot y1 in [lo, hi], ...`.
    Plot(Vec<Range>, Span),
}

/// The left side of `der(...) = ...`.
#[derive(Clone, Debug, PartialEq)]
pub enum DerTarget {
    /// `der(x)`.
    One(Name),
    /// `der([x, y])`.
    Many(Vec<Name>, Span),
}

/// Which of the output functions a binding declares.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum SetKind {
    /// `safe psi = ...`.
    Safe,
    /// `target phi = ...`.
    Target,
    /// `guide psi_g = ...`.
    Guide,
}

/// A top-level statement.
#[derive(Clone, Debug, PartialEq)]
pub enum Statement {
    /// `model NAME`.
    Model(Name),
    /// `state a, b`.
    State(Vec<Name>),
    /// `input a, b in [lo, hi]`.
    Input(Vec<InputItem>),
    /// `disturbance w in [-D, D]`.
    Disturbance(Vec<InputItem>),
    /// `param a = 1, b = 2`.
    Param(Vec<Binding>),
    /// `let a = ..., b = ...`.
    Let(Vec<Binding>),
    /// `der(x) = expr`; the span covers the statement.
    Der(DerTarget, Ast, Span),
    /// `output y1 = ..., y2 = ...`.
    Output(Vec<Binding>),
    /// `safe`, `target` or `guide`.
    Set(SetKind, Binding),
    /// `domain name = lhs >= rhs`.
    Domain(Name, Ast, Comparison, Ast, Span),
    /// `synthesis { ... }`.
    Synthesis(Vec<SynthItem>, Span),
}
