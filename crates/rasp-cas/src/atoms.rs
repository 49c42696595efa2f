//! Arguments of `sin`, `cos` and `exp` as rational-linear combinations of
//! monomials, the basis of angle addition (`sin(q1 + q2)`, `cos(2*q)`) in the
//! zero test and in `simplify`.

use std::collections::{BTreeMap, HashMap};

use num_traits::{One, Zero};
use rasp_poly::Q;

use crate::cas::Cas;
use crate::node::{Id, Node};

/// A monomial in symbols (and pi): `(symbol or pi node, exponent)` sorted.
pub(crate) type Mono = Vec<(Id, u32)>;

/// A sparse polynomial over symbols and pi.
pub(crate) type SparsePoly = BTreeMap<Mono, Q>;

/// Terms allowed in the expansion of one argument.
const ARG_BUDGET: usize = 256;

/// What an atom of a linear form is.
#[derive(Clone, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub(crate) enum AtomKey {
    /// A monomial in symbols and pi (the empty monomial is the constant 1).
    Mono(Mono),
    /// An argument that does not expand to a polynomial: the node itself.
    Node(Id),
}

/// `arg = quarter * pi/2 + sum coeff * atom`.
#[derive(Clone, Debug)]
pub(crate) struct LinearForm {
    /// Multiple of pi/2 split off exactly (only when asked for).
    pub quarter: u8,
    /// Atoms with rational coefficients.
    pub terms: Vec<(AtomKey, Q)>,
    /// Whether the atoms are linearly independent functions (a polynomial
    /// expansion succeeded), which makes verdicts built on them exact.
    pub exact: bool,
}

impl Cas {
    /// Expands `root` into a polynomial over symbols and pi, `None` if it is
    /// not one or exceeds `budget` terms in some intermediate result.
    pub(crate) fn expand_sparse(&self, root: Id, budget: usize) -> Option<SparsePoly> {
        let mut memo: HashMap<Id, SparsePoly> = HashMap::new();
        for id in self.reachable(&[root]) {
            let p = match self.node(id) {
                Node::Const(q) => constant(q.clone()),
                Node::Sym(_) | Node::Pi => {
                    let mut m = SparsePoly::new();
                    m.insert(vec![(id, 1)], Q::one());
                    m
                }
                Node::Sum { constant: c, terms } => {
                    let mut acc = constant(c.clone());
                    for (k, t) in terms.iter() {
                        for (m, v) in memo.get(t)? {
                            add_term(&mut acc, m.clone(), k * v);
                        }
                    }
                    acc
                }
                Node::Prod { coeff, factors } => {
                    let mut acc = constant(coeff.clone());
                    for (b, e) in factors.iter() {
                        let base = memo.get(b)?;
                        if *e < 0 {
                            return None;
                        }
                        for _ in 0..*e {
                            acc = mul(&acc, base);
                            if acc.len() > budget {
                                return None;
                            }
                        }
                    }
                    acc
                }
                Node::Func(..) | Node::Undefined => return None,
            };
            if p.len() > budget {
                return None;
            }
            memo.insert(id, p);
        }
        memo.remove(&root)
    }

    /// The linear form of a function argument. With `split_pi`, a rational
    /// multiple of pi with denominator 1 or 2 is taken out as quarter turns.
    pub(crate) fn linear_form(&self, arg: Id, split_pi: bool) -> LinearForm {
        let Some(poly) = self.expand_sparse(arg, ARG_BUDGET) else {
            return LinearForm {
                quarter: 0,
                terms: vec![(AtomKey::Node(arg), Q::one())],
                exact: false,
            };
        };
        let mut quarter = 0u8;
        let mut terms = Vec::new();
        for (m, c) in poly {
            if split_pi && m.len() == 1 && m[0].1 == 1 && matches!(self.node(m[0].0), Node::Pi) {
                let twice = &c * Q::from_integer(2.into());
                if twice.is_integer() {
                    let r = twice.numer() % num_bigint::BigInt::from(4);
                    let r: i64 = r.to_string().parse().unwrap_or(0);
                    quarter = r.rem_euclid(4) as u8;
                    continue;
                }
            }
            terms.push((AtomKey::Mono(m), c));
        }
        LinearForm {
            quarter,
            terms,
            exact: true,
        }
    }
}

fn constant(q: Q) -> SparsePoly {
    let mut m = SparsePoly::new();
    if !q.is_zero() {
        m.insert(Vec::new(), q);
    }
    m
}

fn add_term(acc: &mut SparsePoly, m: Mono, c: Q) {
    let slot = acc.entry(m.clone()).or_insert_with(Q::zero);
    *slot += c;
    if slot.is_zero() {
        acc.remove(&m);
    }
}

fn mul(a: &SparsePoly, b: &SparsePoly) -> SparsePoly {
    let mut out = SparsePoly::new();
    for (ma, ca) in a {
        for (mb, cb) in b {
            add_term(&mut out, mono_mul(ma, mb), ca * cb);
        }
    }
    out
}

fn mono_mul(a: &Mono, b: &Mono) -> Mono {
    let mut m: BTreeMap<Id, u32> = a.iter().copied().collect();
    for &(v, e) in b {
        *m.entry(v).or_insert(0) += e;
    }
    m.into_iter().collect()
}
