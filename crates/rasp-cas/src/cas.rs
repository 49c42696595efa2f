//! The hash-consed arena and the canonicalising constructors.

use std::collections::{BTreeMap, HashMap};

use num_bigint::BigInt;
use num_traits::{One, Pow, Signed, Zero};
use rasp_poly::Q;

use crate::node::{Fun, Id, Node};

/// Exponents beyond this size are refused (the result is `Undefined`) so that
/// constant folding cannot run away.
pub const MAX_EXPONENT: i64 = 1 << 20;

/// An arena of canonical expression nodes with a memo table.
#[derive(Clone, Debug)]
pub struct Cas {
    nodes: Vec<Node>,
    memo: HashMap<Node, Id>,
    names: Vec<String>,
    by_name: HashMap<String, Id>,
    pub(crate) deriv_memo: HashMap<(Id, Id), Id>,
    /// Why the first undefined value since the last [`Cas::take_undefined_reason`] was made.
    undefined_reason: Option<UndefinedReason>,
}

/// Why a constructor returned the undefined value.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum UndefinedReason {
    /// A division by an expression that is exactly zero (also `tan` at an odd multiple of pi/2).
    DivisionByZero,
    /// `log` of a constant that is not positive.
    LogNotPositive,
    /// `sqrt` of a negative constant.
    SqrtNegative,
    /// An exponent, after multiplying out nested powers, beyond [`MAX_EXPONENT`].
    ExponentTooLarge,
}

impl std::fmt::Display for UndefinedReason {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            UndefinedReason::DivisionByZero => write!(f, "a division by zero"),
            UndefinedReason::LogNotPositive => {
                write!(f, "the logarithm of a number that is not positive")
            }
            UndefinedReason::SqrtNegative => write!(f, "the square root of a negative number"),
            UndefinedReason::ExponentTooLarge => write!(
                f,
                "an exponent beyond the limit of {MAX_EXPONENT} (2^20) in absolute value, once nested powers are multiplied out"
            ),
        }
    }
}

impl Default for Cas {
    fn default() -> Self {
        Cas::new()
    }
}

impl Cas {
    /// An empty arena (holding only the constants 0 and 1).
    pub fn new() -> Cas {
        let mut cas = Cas {
            nodes: Vec::new(),
            memo: HashMap::new(),
            names: Vec::new(),
            by_name: HashMap::new(),
            deriv_memo: HashMap::new(),
            undefined_reason: None,
        };
        cas.intern(Node::Const(Q::zero()));
        cas.intern(Node::Const(Q::one()));
        cas
    }

    /// Number of nodes in the arena.
    pub fn len(&self) -> usize {
        self.nodes.len()
    }

    /// Whether the arena holds only the preallocated constants.
    pub fn is_empty(&self) -> bool {
        self.nodes.len() <= 2
    }

    /// The node behind an id.
    pub fn node(&self, id: Id) -> &Node {
        &self.nodes[id.index()]
    }

    fn intern(&mut self, node: Node) -> Id {
        if let Some(&id) = self.memo.get(&node) {
            return id;
        }
        let id = Id(self.nodes.len() as u32);
        self.nodes.push(node.clone());
        self.memo.insert(node, id);
        id
    }

    /// The constant zero.
    pub fn zero(&self) -> Id {
        Id(0)
    }

    /// The constant one.
    pub fn one(&self) -> Id {
        Id(1)
    }

    /// An exact rational constant.
    pub fn constant(&mut self, q: Q) -> Id {
        self.intern(Node::Const(q))
    }

    /// An integer constant.
    pub fn int(&mut self, k: i64) -> Id {
        self.constant(Q::from_integer(BigInt::from(k)))
    }

    /// The undefined value (absorbing).
    pub fn undefined(&mut self) -> Id {
        self.intern(Node::Undefined)
    }

    /// The undefined value, noting why it was made (the first reason since
    /// the last [`Cas::take_undefined_reason`] is kept).
    fn undefined_because(&mut self, reason: UndefinedReason) -> Id {
        self.undefined_reason.get_or_insert(reason);
        self.undefined()
    }

    /// Why an undefined value was made since the last call, if one was.
    pub fn take_undefined_reason(&mut self) -> Option<UndefinedReason> {
        self.undefined_reason.take()
    }

    /// The constant pi.
    pub fn pi(&mut self) -> Id {
        self.intern(Node::Pi)
    }

    /// The symbol with this name (created on first use).
    pub fn symbol(&mut self, name: &str) -> Id {
        if let Some(&id) = self.by_name.get(name) {
            return id;
        }
        let k = self.names.len() as u32;
        self.names.push(name.to_string());
        let id = self.intern(Node::Sym(k));
        self.by_name.insert(name.to_string(), id);
        id
    }

    /// The name of a symbol node, `None` for other nodes.
    pub fn symbol_name(&self, id: Id) -> Option<&str> {
        match self.node(id) {
            Node::Sym(k) => Some(&self.names[*k as usize]),
            _ => None,
        }
    }

    /// The constant value of a node, if it is a constant.
    pub fn as_const(&self, id: Id) -> Option<&Q> {
        match self.node(id) {
            Node::Const(q) => Some(q),
            _ => None,
        }
    }

    /// Whether the node is the constant zero (structurally; see the zero test
    /// for the semantic question).
    pub fn is_zero_const(&self, id: Id) -> bool {
        id == Id(0)
    }

    fn is_undefined(&self, id: Id) -> bool {
        matches!(self.node(id), Node::Undefined)
    }

    // ---------------------------------------------------------------- sums

    /// `a + b`.
    pub fn add(&mut self, a: Id, b: Id) -> Id {
        self.linear(Q::zero(), [(Q::one(), a), (Q::one(), b)])
    }

    /// `a - b`.
    pub fn sub(&mut self, a: Id, b: Id) -> Id {
        self.linear(Q::zero(), [(Q::one(), a), (-Q::one(), b)])
    }

    /// `-a`.
    pub fn neg(&mut self, a: Id) -> Id {
        self.scale(&-Q::one(), a)
    }

    /// The sum of all `ids`.
    pub fn sum(&mut self, ids: &[Id]) -> Id {
        self.linear(Q::zero(), ids.iter().map(|&i| (Q::one(), i)))
    }

    /// `c * a`.
    pub fn scale(&mut self, c: &Q, a: Id) -> Id {
        if c.is_one() {
            return a;
        }
        self.linear(Q::zero(), [(c.clone(), a)])
    }

    /// `constant + sum c_i * t_i`, canonicalised (flattened, like terms collected).
    pub fn linear(&mut self, constant: Q, terms: impl IntoIterator<Item = (Q, Id)>) -> Id {
        let mut constant = constant;
        let mut acc: BTreeMap<Id, Q> = BTreeMap::new();
        for (c, t) in terms {
            if c.is_zero() {
                continue;
            }
            match self.node(t).clone() {
                Node::Undefined => return self.undefined(),
                Node::Const(k) => constant += c * k,
                Node::Sum { constant: k, terms } => {
                    constant += &c * k;
                    for (c2, t2) in terms.iter() {
                        *acc.entry(*t2).or_insert_with(Q::zero) += &c * c2;
                    }
                }
                Node::Prod { coeff, factors } if !coeff.is_one() => {
                    let rest = self.product_raw(Q::one(), factors.to_vec());
                    *acc.entry(rest).or_insert_with(Q::zero) += c * coeff;
                }
                _ => *acc.entry(t).or_insert_with(Q::zero) += c,
            }
        }
        let terms: Vec<(Q, Id)> = acc
            .into_iter()
            .filter(|(_, c)| !c.is_zero())
            .map(|(t, c)| (c, t))
            .collect();
        if terms.is_empty() {
            return self.constant(constant);
        }
        if constant.is_zero() && terms.len() == 1 {
            let (c, t) = terms.into_iter().next().unwrap_or((Q::zero(), Id(0)));
            return self.scaled_term(c, t);
        }
        self.intern(Node::Sum {
            constant,
            terms: terms.into_boxed_slice(),
        })
    }

    /// `c * t` for a coefficient-free, non-sum term `t`.
    fn scaled_term(&mut self, c: Q, t: Id) -> Id {
        if c.is_one() {
            return t;
        }
        let factors = match self.node(t) {
            Node::Prod { factors, .. } => factors.to_vec(),
            _ => vec![(t, 1)],
        };
        self.intern(Node::Prod {
            coeff: c,
            factors: factors.into_boxed_slice(),
        })
    }

    // ------------------------------------------------------------ products

    /// `a * b`.
    pub fn mul(&mut self, a: Id, b: Id) -> Id {
        self.product_raw(Q::one(), vec![(a, 1), (b, 1)])
    }

    /// `a / b`.
    pub fn div(&mut self, a: Id, b: Id) -> Id {
        self.product_raw(Q::one(), vec![(a, 1), (b, -1)])
    }

    /// The product of all `ids`.
    pub fn product(&mut self, ids: &[Id]) -> Id {
        self.product_raw(Q::one(), ids.iter().map(|&i| (i, 1)).collect())
    }

    /// `a^k` for an integer `k` (`a^0 = 1`).
    pub fn pow(&mut self, a: Id, k: i64) -> Id {
        self.product_raw(Q::one(), vec![(a, k)])
    }

    /// `1 / a`.
    pub fn recip(&mut self, a: Id) -> Id {
        self.pow(a, -1)
    }

    /// `coeff * prod base^exp`, canonicalised (flattened, powers collected,
    /// constants folded, `sqrt(a)^2 = a`).
    pub fn product_raw(&mut self, coeff: Q, factors: Vec<(Id, i64)>) -> Id {
        let mut coeff = coeff;
        let mut acc: BTreeMap<Id, i64> = BTreeMap::new();
        let mut pending = factors;
        while !pending.is_empty() {
            for (b, e) in std::mem::take(&mut pending) {
                if e == 0 {
                    continue;
                }
                match self.node(b).clone() {
                    Node::Undefined => return self.undefined(),
                    Node::Const(k) => match const_pow(&k, e) {
                        Some(v) => coeff *= v,
                        None => return self.undefined_because(pow_failure(&k)),
                    },
                    Node::Prod { coeff: c2, factors } => {
                        match const_pow(&c2, e) {
                            Some(v) => coeff *= v,
                            None => return self.undefined_because(pow_failure(&c2)),
                        }
                        for (b2, e2) in factors.iter() {
                            match e2.checked_mul(e) {
                                Some(x) if x.abs() <= MAX_EXPONENT => pending.push((*b2, x)),
                                _ => {
                                    return self
                                        .undefined_because(UndefinedReason::ExponentTooLarge);
                                }
                            }
                        }
                    }
                    Node::Sum { constant, terms } if !terms[0].0.is_one() => {
                        // Sum bases are kept with a leading coefficient of one,
                        // so `(2x + 2) y` and `2 (x + 1) y` are one node.
                        let k = terms[0].0.clone();
                        let scaled: Vec<(Q, Id)> =
                            terms.iter().map(|(c, t)| (c / &k, *t)).collect();
                        let base = self.linear(constant / &k, scaled);
                        match const_pow(&k, e) {
                            Some(v) => coeff *= v,
                            None => return self.undefined_because(pow_failure(&k)),
                        }
                        pending.push((base, e));
                    }
                    _ => {
                        let slot = acc.entry(b).or_insert(0);
                        *slot = match slot.checked_add(e) {
                            Some(x) if x.abs() <= MAX_EXPONENT => x,
                            _ => return self.undefined_because(UndefinedReason::ExponentTooLarge),
                        };
                    }
                }
            }
            // sqrt(a)^(2q + r) = a^q * sqrt(a)^r, where sqrt is defined.
            let roots: Vec<(Id, Id, i64)> = acc
                .iter()
                .filter_map(|(&b, &e)| match self.node(b) {
                    Node::Func(Fun::Sqrt, a) if e.abs() >= 2 => Some((b, *a, e)),
                    _ => None,
                })
                .collect();
            for (b, a, e) in roots {
                let q = e.div_euclid(2);
                acc.insert(b, e.rem_euclid(2));
                pending.push((a, q));
            }
        }
        if coeff.is_zero() {
            return self.zero();
        }
        let factors: Vec<(Id, i64)> = acc.into_iter().filter(|&(_, e)| e != 0).collect();
        if factors.is_empty() {
            return self.constant(coeff);
        }
        if factors.len() == 1 && factors[0].1 == 1 {
            let b = factors[0].0;
            if coeff.is_one() {
                return b;
            }
            if let Node::Sum { constant, terms } = self.node(b).clone() {
                let scaled = terms.iter().map(|(c, t)| (c * &coeff, *t));
                return self.linear(constant * &coeff, scaled.collect::<Vec<_>>());
            }
        }
        self.intern(Node::Prod {
            coeff,
            factors: factors.into_boxed_slice(),
        })
    }

    // ----------------------------------------------------------- functions

    /// `sin(a)`, with `sin(-a) = -sin(a)` and exact values at multiples of pi/2.
    pub fn sin(&mut self, a: Id) -> Id {
        if self.is_undefined(a) {
            return a;
        }
        if let Some(v) = self.half_pi_multiple(a) {
            return self.int([0, 1, 0, -1][v]);
        }
        if self.looks_negated(a) {
            let m = self.neg(a);
            let s = self.intern(Node::Func(Fun::Sin, m));
            return self.neg(s);
        }
        self.intern(Node::Func(Fun::Sin, a))
    }

    /// `cos(a)`, with `cos(-a) = cos(a)` and exact values at multiples of pi/2.
    pub fn cos(&mut self, a: Id) -> Id {
        if self.is_undefined(a) {
            return a;
        }
        if let Some(v) = self.half_pi_multiple(a) {
            return self.int([1, 0, -1, 0][v]);
        }
        if self.looks_negated(a) {
            let m = self.neg(a);
            return self.intern(Node::Func(Fun::Cos, m));
        }
        self.intern(Node::Func(Fun::Cos, a))
    }

    /// `tan(a)`, built as `sin(a) / cos(a)`.
    pub fn tan(&mut self, a: Id) -> Id {
        let s = self.sin(a);
        let c = self.cos(a);
        self.div(s, c)
    }

    /// `exp(a)` (`exp(0) = 1`).
    pub fn exp(&mut self, a: Id) -> Id {
        if self.is_undefined(a) {
            return a;
        }
        if a == self.zero() {
            return self.one();
        }
        self.intern(Node::Func(Fun::Exp, a))
    }

    /// `log(a)` (`log(1) = 0`; undefined for constants `<= 0`).
    pub fn log(&mut self, a: Id) -> Id {
        if self.is_undefined(a) {
            return a;
        }
        if let Some(q) = self.as_const(a) {
            if !q.is_positive() {
                return self.undefined_because(UndefinedReason::LogNotPositive);
            }
            if q.is_one() {
                return self.zero();
            }
        }
        self.intern(Node::Func(Fun::Log, a))
    }

    /// `sqrt(a)` (exact for squares of rationals; undefined for negative constants).
    pub fn sqrt(&mut self, a: Id) -> Id {
        if self.is_undefined(a) {
            return a;
        }
        if let Some(q) = self.as_const(a) {
            if q.is_negative() {
                return self.undefined_because(UndefinedReason::SqrtNegative);
            }
            let (n, d) = (q.numer().sqrt(), q.denom().sqrt());
            if &(&n * &n) == q.numer() && &(&d * &d) == q.denom() {
                return self.constant(Q::new(n, d));
            }
        }
        self.intern(Node::Func(Fun::Sqrt, a))
    }

    /// Applies a function by its kind.
    pub fn func(&mut self, f: Fun, a: Id) -> Id {
        match f {
            Fun::Sin => self.sin(a),
            Fun::Cos => self.cos(a),
            Fun::Exp => self.exp(a),
            Fun::Log => self.log(a),
            Fun::Sqrt => self.sqrt(a),
        }
    }

    /// If `a` is `k * pi/2` for an integer `k`, returns `k mod 4`.
    fn half_pi_multiple(&self, a: Id) -> Option<usize> {
        let k = match self.node(a) {
            Node::Const(q) if q.is_zero() => Q::zero(),
            Node::Pi => Q::one(),
            Node::Prod { coeff, factors } if factors.len() == 1 && factors[0].1 == 1 => {
                match self.node(factors[0].0) {
                    Node::Pi => coeff.clone(),
                    _ => return None,
                }
            }
            _ => return None,
        };
        let twice = k * Q::from_integer(BigInt::from(2));
        if !twice.is_integer() {
            return None;
        }
        let r = twice.numer() % BigInt::from(4);
        let r = if r.is_negative() {
            r + BigInt::from(4)
        } else {
            r
        };
        r.to_string().parse::<usize>().ok()
    }

    /// A canonical sign choice: a product with a negative coefficient, or a
    /// sum whose constant (else first term) is negative, "looks negated".
    fn looks_negated(&self, a: Id) -> bool {
        match self.node(a) {
            Node::Prod { coeff, .. } => coeff.is_negative(),
            Node::Sum { constant, terms } => {
                if !constant.is_zero() {
                    constant.is_negative()
                } else {
                    terms[0].0.is_negative()
                }
            }
            Node::Const(q) => q.is_negative(),
            _ => false,
        }
    }

    /// Rebuilds a node with its children replaced, through the canonical
    /// constructors.
    pub(crate) fn rebuild(&mut self, node: &Node, map: &impl Fn(Id) -> Id) -> Id {
        match node {
            Node::Sum { constant, terms } => {
                let t: Vec<(Q, Id)> = terms.iter().map(|(c, t)| (c.clone(), map(*t))).collect();
                self.linear(constant.clone(), t)
            }
            Node::Prod { coeff, factors } => {
                let f: Vec<(Id, i64)> = factors.iter().map(|(b, e)| (map(*b), *e)).collect();
                self.product_raw(coeff.clone(), f)
            }
            Node::Func(f, a) => self.func(*f, map(*a)),
            other => self.intern(other.clone()),
        }
    }

    /// All nodes reachable from `roots`, in increasing id order (a
    /// topological order: children first).
    pub fn reachable(&self, roots: &[Id]) -> Vec<Id> {
        let mut seen = vec![false; self.nodes.len()];
        let mut stack: Vec<Id> = roots.to_vec();
        let mut out = Vec::new();
        while let Some(id) = stack.pop() {
            if std::mem::replace(&mut seen[id.index()], true) {
                continue;
            }
            out.push(id);
            stack.extend(self.node(id).children());
        }
        out.sort_unstable();
        out
    }

    /// Whether `root` depends on any of the symbols `syms`.
    pub fn depends_on(&self, root: Id, syms: &[Id]) -> bool {
        self.reachable(&[root]).iter().any(|i| syms.contains(i))
    }
}

/// `k^e` for a rational constant, `None` for `0^negative` or huge exponents.
/// Why `const_pow(k, e)` failed: zero to a negative power, else the exponent.
fn pow_failure(k: &Q) -> UndefinedReason {
    if k.is_zero() {
        UndefinedReason::DivisionByZero
    } else {
        UndefinedReason::ExponentTooLarge
    }
}

fn const_pow(k: &Q, e: i64) -> Option<Q> {
    if e == 1 {
        return Some(k.clone());
    }
    if k.is_zero() {
        return if e < 0 { None } else { Some(Q::zero()) };
    }
    if k.is_one() {
        return Some(Q::one());
    }
    if e.abs() > MAX_EXPONENT {
        return None;
    }
    let p: Q = Pow::pow(k, e.unsigned_abs() as u32);
    Some(if e < 0 { p.recip() } else { p })
}
