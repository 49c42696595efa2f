//! Lowered values: scalars (a `model::Expr` plus what it depends on) and
//! small matrices of them, with the arithmetic that builds them.
//!
//! Each scalar remembers where it first touches a state, an input, an output
//! or something that is not a polynomial, so a context (dynamics, outputs,
//! sets) can later say exactly which subexpression it refuses.

use num_rational::BigRational;
use num_traits::{One, Signed, Zero};

use crate::model::{Expr, Func, Let, Span};
use crate::number::{self, NumberError};

/// Deepest expression tree lowering may build (after inlining output lets).
pub const MAX_EXPR_DEPTH: u32 = 512;
/// Largest expression tree lowering may build, in nodes.
pub const MAX_EXPR_NODES: u32 = 250_000;

/// Where a scalar first depends on something, for error messages.
#[derive(Clone, Debug, PartialEq)]
pub struct Origin {
    /// The span in the expression being checked.
    pub span: Span,
    /// What it is: "the state `x1`", "the function `sin`".
    pub what: String,
    /// The `let` through which it came, when it came through one.
    pub via: Option<String>,
}

impl Origin {
    /// An origin at a span.
    pub fn new(span: Span, what: impl Into<String>) -> Self {
        Self {
            span,
            what: what.into(),
            via: None,
        }
    }

    /// "the state `x1`" or "`c1`, which uses the state `x1`".
    pub fn describe(&self) -> String {
        match &self.via {
            Some(name) => format!("`{name}`, which uses {}", self.what),
            None => self.what.clone(),
        }
    }
}

/// What a scalar depends on, and how big its tree is.
#[derive(Clone, Debug, PartialEq)]
pub struct Info {
    /// First use of a state.
    pub state: Option<Origin>,
    /// First use of an input.
    pub input: Option<Origin>,
    /// First use of an output.
    pub output: Option<Origin>,
    /// First construct that is not a polynomial with rational coefficients.
    pub nonpoly: Option<Origin>,
    /// Tree depth.
    pub depth: u32,
    /// Tree size in nodes.
    pub nodes: u32,
}

impl Default for Info {
    fn default() -> Self {
        Self {
            state: None,
            input: None,
            output: None,
            nonpoly: None,
            depth: 1,
            nodes: 1,
        }
    }
}

impl Info {
    fn join(a: Info, b: Info) -> Info {
        Info {
            state: a.state.or(b.state),
            input: a.input.or(b.input),
            output: a.output.or(b.output),
            nonpoly: a.nonpoly.or(b.nonpoly),
            depth: a.depth.max(b.depth) + 1,
            nodes: a.nodes.saturating_add(b.nodes).saturating_add(1),
        }
    }

    fn wrap(mut self) -> Info {
        self.depth += 1;
        self.nodes = self.nodes.saturating_add(1);
        self
    }

    /// The same dependencies seen through a `let` named `name` used at `span`.
    pub fn through(&self, name: &str, span: Span) -> Info {
        let redirect = |o: &Option<Origin>| {
            o.as_ref().map(|o| Origin {
                span,
                what: o.what.clone(),
                via: Some(o.via.clone().unwrap_or_else(|| name.to_string())),
            })
        };
        Info {
            state: redirect(&self.state),
            input: redirect(&self.input),
            output: redirect(&self.output),
            nonpoly: redirect(&self.nonpoly),
            depth: self.depth,
            nodes: self.nodes,
        }
    }
}

/// Why an operation on scalars failed.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum FoldError {
    /// Constant arithmetic failed.
    #[error(transparent)]
    Number(#[from] NumberError),
    /// The expression tree grew past the limits.
    #[error(
        "expression too large (more than {MAX_EXPR_NODES} nodes or depth {MAX_EXPR_DEPTH} after substituting lets)"
    )]
    TooLarge,
}

/// A scalar expression with its dependencies.
#[derive(Clone, Debug, PartialEq)]
pub struct Scalar {
    /// The lowered expression.
    pub expr: Expr,
    /// What it depends on.
    pub info: Info,
}

fn checked(s: Scalar) -> Result<Scalar, FoldError> {
    if s.info.depth > MAX_EXPR_DEPTH || s.info.nodes > MAX_EXPR_NODES {
        Err(FoldError::TooLarge)
    } else {
        Ok(s)
    }
}

impl Scalar {
    /// An exact constant.
    pub fn constant(q: BigRational) -> Self {
        Self {
            expr: Expr::Const(q),
            info: Info::default(),
        }
    }

    /// A leaf with the given dependencies.
    pub fn leaf(expr: Expr, info: Info) -> Self {
        Self { expr, info }
    }

    /// The constant value, when the scalar is one.
    pub fn as_const(&self) -> Option<&BigRational> {
        match &self.expr {
            Expr::Const(q) => Some(q),
            _ => None,
        }
    }

    fn is_const_value(&self, v: i64) -> bool {
        self.as_const()
            .is_some_and(|q| *q == BigRational::from_integer(v.into()))
    }

    /// Whether the expression is a leaf that costs nothing to repeat.
    pub fn is_atom(&self) -> bool {
        matches!(
            self.expr,
            Expr::Const(_)
                | Expr::Pi
                | Expr::State(_)
                | Expr::Input(_)
                | Expr::Disturbance(_)
                | Expr::Output(_)
                | Expr::Let(_)
        )
    }

    /// `x` when this scalar is `-x`, `(-c)*x` (as `c*x`) or a negative
    /// constant, so sums can write `a - x` instead of `a + -x`.
    fn negated(&self) -> Option<Scalar> {
        let expr = match &self.expr {
            Expr::Const(q) if q.is_negative() => Expr::Const(-q.clone()),
            Expr::Neg(x) => (**x).clone(),
            Expr::Mul(c, x) => match &**c {
                Expr::Const(q) if q.is_negative() => {
                    let c = -q.clone();
                    if c.is_one() {
                        (**x).clone()
                    } else {
                        Expr::Mul(Box::new(Expr::Const(c)), x.clone())
                    }
                }
                _ => return None,
            },
            _ => return None,
        };
        Some(Scalar {
            expr,
            info: self.info.clone(),
        })
    }

    /// `-a`.
    pub fn neg(self) -> Result<Scalar, FoldError> {
        match self.expr {
            Expr::Const(q) => Ok(Scalar::constant(-q)),
            Expr::Neg(inner) => Ok(Scalar {
                expr: *inner,
                info: Info {
                    depth: self.info.depth.saturating_sub(1).max(1),
                    ..self.info
                },
            }),
            Expr::Mul(c, x) if matches!(*c, Expr::Const(_)) => {
                let c = Scalar::constant(match *c {
                    Expr::Const(q) => -q,
                    _ => BigRational::zero(),
                });
                let x = Scalar {
                    expr: *x,
                    info: self.info,
                };
                c.mul(x)
            }
            expr => checked(Scalar {
                expr: Expr::Neg(Box::new(expr)),
                info: self.info.wrap(),
            }),
        }
    }

    /// `a + b`.
    pub fn add(self, b: Scalar) -> Result<Scalar, FoldError> {
        if let (Some(x), Some(y)) = (self.as_const(), b.as_const()) {
            return Ok(Scalar::constant(number::add(x, y)?));
        }
        if self.is_const_value(0) {
            return Ok(b);
        }
        if b.is_const_value(0) {
            return Ok(self);
        }
        if let Some(minus) = b.negated() {
            return self.sub(minus);
        }
        checked(Scalar {
            info: Info::join(self.info, b.info),
            expr: Expr::Add(Box::new(self.expr), Box::new(b.expr)),
        })
    }

    /// `a - b`.
    pub fn sub(self, b: Scalar) -> Result<Scalar, FoldError> {
        if let (Some(x), Some(y)) = (self.as_const(), b.as_const()) {
            return Ok(Scalar::constant(number::sub(x, y)?));
        }
        if b.is_const_value(0) {
            return Ok(self);
        }
        if self.is_const_value(0) {
            return b.neg();
        }
        if let Some(plus) = b.negated() {
            return self.add(plus);
        }
        checked(Scalar {
            info: Info::join(self.info, b.info),
            expr: Expr::Sub(Box::new(self.expr), Box::new(b.expr)),
        })
    }

    /// `a * b`.
    pub fn mul(self, b: Scalar) -> Result<Scalar, FoldError> {
        if let (Some(x), Some(y)) = (self.as_const(), b.as_const()) {
            return Ok(Scalar::constant(number::mul(x, y)?));
        }
        if self.is_const_value(0) || b.is_const_value(0) {
            return Ok(Scalar::constant(BigRational::zero()));
        }
        if self.is_const_value(1) {
            return Ok(b);
        }
        if b.is_const_value(1) {
            return Ok(self);
        }
        if self.is_const_value(-1) {
            return b.neg();
        }
        if b.is_const_value(-1) {
            return self.neg();
        }
        // Constants go first: `(1/2)*x` reads better than `x*(1/2)`.
        let (a, b) = if b.as_const().is_some() {
            (b, self)
        } else {
            (self, b)
        };
        // a * (-b) = -(a b): a sign outside reads better and folds further.
        if a.as_const().is_none() {
            if let Expr::Neg(_) = &b.expr {
                return a.mul(b.neg()?)?.neg();
            }
            if let Expr::Neg(_) = &a.expr {
                return a.neg()?.mul(b)?.neg();
            }
        }
        // c * (d * x) = (c d) * x, and c * (-x) = (-c) * x.
        if let Some(c) = a.as_const() {
            let inner = match &b.expr {
                Expr::Mul(d, x) => match &**d {
                    Expr::Const(d) => Some((number::mul(c, d)?, (**x).clone())),
                    _ => None,
                },
                Expr::Neg(x) => Some((-c.clone(), (**x).clone())),
                _ => None,
            };
            if let Some((product, x)) = inner {
                let x = Scalar {
                    expr: x,
                    info: b.info,
                };
                return Scalar::constant(product).mul(x);
            }
        }
        checked(Scalar {
            info: Info::join(a.info, b.info),
            expr: Expr::Mul(Box::new(a.expr), Box::new(b.expr)),
        })
    }

    /// `a / b`; division by a constant becomes multiplication by its inverse.
    pub fn div(self, b: Scalar, span: Span) -> Result<Scalar, FoldError> {
        if let Some(y) = b.as_const() {
            if y.is_zero() {
                return Err(NumberError::DivisionByZero.into());
            }
            if let Some(x) = self.as_const() {
                return Ok(Scalar::constant(number::div(x, y)?));
            }
            let inverse = number::div(&BigRational::one(), y)?;
            return Scalar::constant(inverse).mul(self);
        }
        if self.is_const_value(0) {
            return Ok(self);
        }
        let mut info = Info::join(self.info, b.info);
        info.nonpoly = info
            .nonpoly
            .or_else(|| Some(Origin::new(span, "a division by a non-constant expression")));
        checked(Scalar {
            info,
            expr: Expr::Div(Box::new(self.expr), Box::new(b.expr)),
        })
    }

    /// `a ^ n` (the caller has capped `|n|`).
    pub fn pow(self, n: i64, span: Span) -> Result<Scalar, FoldError> {
        if let Some(x) = self.as_const() {
            return Ok(Scalar::constant(number::pow(x, n)?));
        }
        match n {
            0 => return Ok(Scalar::constant(BigRational::one())),
            1 => return Ok(self),
            _ => {}
        }
        let mut info = self.info.wrap();
        if n < 0 {
            info.nonpoly = info
                .nonpoly
                .or_else(|| Some(Origin::new(span, "a negative power")));
        }
        checked(Scalar {
            info,
            expr: Expr::Pow(Box::new(self.expr), n),
        })
    }

    /// `f(a)`.
    pub fn func(self, f: Func, name: &str, span: Span) -> Result<Scalar, FoldError> {
        let mut info = self.info.wrap();
        info.nonpoly = info
            .nonpoly
            .or_else(|| Some(Origin::new(span, format!("the function `{name}`"))));
        checked(Scalar {
            info,
            expr: Expr::Func(f, Box::new(self.expr)),
        })
    }
}

/// Sums up to this many terms keep their written order (left to right).
const LEFT_FOLD_TERMS: usize = 16;

/// Sum of signed scalars: left to right as written when short, as a
/// balanced tree when long (a polynomial read back from a file may have
/// thousands of terms, and a left-nested tree that deep would strain every
/// recursive pass over it).
pub fn sum(mut terms: Vec<(bool, Scalar)>) -> Result<Scalar, FoldError> {
    if terms.is_empty() {
        return Ok(Scalar::constant(BigRational::zero()));
    }
    if terms.len() <= LEFT_FOLD_TERMS {
        let mut iter = terms.into_iter();
        let mut acc = match iter.next() {
            Some((true, s)) => s.neg()?,
            Some((false, s)) => s,
            None => return Ok(Scalar::constant(BigRational::zero())),
        };
        for (minus, s) in iter {
            acc = if minus { acc.sub(s)? } else { acc.add(s)? };
        }
        return Ok(acc);
    }
    while terms.len() > 1 {
        let mut next = Vec::with_capacity(terms.len().div_ceil(2));
        let mut iter = terms.into_iter();
        while let Some((minus_a, a)) = iter.next() {
            match iter.next() {
                None => next.push((minus_a, a)),
                Some((minus_b, b)) => next.push(match (minus_a, minus_b) {
                    (false, false) => (false, a.add(b)?),
                    (false, true) => (false, a.sub(b)?),
                    (true, false) => (false, b.sub(a)?),
                    (true, true) => (true, a.add(b)?),
                }),
            }
        }
        terms = next;
    }
    match terms.pop() {
        Some((true, s)) => s.neg(),
        Some((false, s)) => Ok(s),
        None => Ok(Scalar::constant(BigRational::zero())),
    }
}

/// A lowered value: a scalar or a small matrix (vectors are one column).
// Values live only while one expression is lowered; boxing the scalar case
// would cost an allocation per node for no saving.
#[allow(clippy::large_enum_variant)]
#[derive(Clone, Debug, PartialEq)]
pub enum Value {
    /// A scalar.
    Scalar(Scalar),
    /// A `rows x cols` matrix, entries row by row.
    Matrix {
        /// Number of rows.
        rows: usize,
        /// Number of columns.
        cols: usize,
        /// Entries, row-major.
        entries: Vec<Scalar>,
    },
}

impl Value {
    /// "a scalar", "a 2x1 vector", "a 1x3 row vector", "a 2x2 matrix".
    pub fn shape(&self) -> String {
        match self {
            Value::Scalar(_) => "a scalar".to_string(),
            Value::Matrix { rows, cols: 1, .. } => format!("a {rows}x1 vector"),
            Value::Matrix { rows: 1, cols, .. } => format!("a 1x{cols} row vector"),
            Value::Matrix { rows, cols, .. } => format!("a {rows}x{cols} matrix"),
        }
    }

    /// Every scalar inside.
    pub fn scalars(&self) -> Vec<&Scalar> {
        match self {
            Value::Scalar(s) => vec![s],
            Value::Matrix { entries, .. } => entries.iter().collect(),
        }
    }
}

/// The scalar let-slots built so far, and whether new ones may be added.
#[derive(Debug, Default)]
pub struct Slots {
    /// The slots, in dependency order.
    pub lets: Vec<Let>,
    /// What each slot depends on.
    pub infos: Vec<Info>,
    /// False while lowering constants and output functions, which never
    /// create slots (they are folded or inlined instead).
    pub enabled: bool,
}

impl Slots {
    /// Moves a scalar into a new slot when it is worth sharing: not a leaf
    /// and free of outputs (expressions in outputs are inlined, never slotted).
    pub fn share(&mut self, s: Scalar, name: impl FnOnce() -> String, span: Span) -> Scalar {
        if !self.enabled || s.is_atom() || s.info.output.is_some() {
            return s;
        }
        self.push(s, name(), span)
    }

    /// Adds a slot unconditionally and returns a reference to it.
    pub fn push(&mut self, s: Scalar, name: String, span: Span) -> Scalar {
        let index = self.lets.len();
        let info = Info {
            depth: 1,
            nodes: 1,
            ..s.info.clone()
        };
        self.lets.push(Let {
            name,
            expr: s.expr,
            span,
        });
        self.infos.push(s.info);
        Scalar::leaf(Expr::Let(index), info)
    }
}
