//! Evaluation in f64 (many roots, one pass) and in exact rationals.

use std::collections::HashMap;

use num_traits::{One, Signed, ToPrimitive, Zero};
use rasp_poly::Q;

use crate::cas::Cas;
use crate::node::{Fun, Id, Node};

/// f64 value of a rational constant (NaN-free for finite values).
pub(crate) fn q_f64(q: &Q) -> f64 {
    q.to_f64().unwrap_or(f64::NAN)
}

impl Cas {
    /// Evaluates every root in f64 at `point` (`(symbol, value)` pairs; other
    /// symbols are NaN), sharing work between roots.
    pub fn eval_f64(&self, roots: &[Id], point: &[(Id, f64)]) -> Vec<f64> {
        let mut val: HashMap<Id, f64> = HashMap::new();
        for id in self.reachable(roots) {
            let v = match self.node(id) {
                Node::Const(q) => q_f64(q),
                Node::Pi => std::f64::consts::PI,
                Node::Sym(_) => point
                    .iter()
                    .find(|p| p.0 == id)
                    .map(|p| p.1)
                    .unwrap_or(f64::NAN),
                Node::Undefined => f64::NAN,
                Node::Sum { constant, terms } => {
                    q_f64(constant) + terms.iter().map(|(c, t)| q_f64(c) * val[t]).sum::<f64>()
                }
                Node::Prod { coeff, factors } => {
                    let mut p = q_f64(coeff);
                    for (b, e) in factors.iter() {
                        p *= powi(val[b], *e);
                    }
                    p
                }
                Node::Func(f, a) => {
                    let x = val[a];
                    match f {
                        Fun::Sin => x.sin(),
                        Fun::Cos => x.cos(),
                        Fun::Exp => x.exp(),
                        Fun::Log => x.ln(),
                        Fun::Sqrt => x.sqrt(),
                    }
                }
            };
            val.insert(id, v);
        }
        roots.iter().map(|r| val[r]).collect()
    }

    /// Exact value at a rational point, `None` where it is undefined or not
    /// rational (a transcendental value such as `sin(1)` or `pi`).
    pub fn eval_exact(&self, root: Id, point: &[(Id, Q)]) -> Option<Q> {
        let mut val: HashMap<Id, Option<Q>> = HashMap::new();
        for id in self.reachable(&[root]) {
            let get = |c: &Id| val.get(c).cloned().flatten();
            let v: Option<Q> = match self.node(id) {
                Node::Const(q) => Some(q.clone()),
                Node::Pi | Node::Undefined => None,
                Node::Sym(_) => point.iter().find(|p| p.0 == id).map(|p| p.1.clone()),
                Node::Sum { constant, terms } => {
                    let mut s = constant.clone();
                    let mut ok = true;
                    for (c, t) in terms.iter() {
                        match get(t) {
                            Some(v) => s += c * v,
                            None => ok = false,
                        }
                    }
                    ok.then_some(s)
                }
                Node::Prod { coeff, factors } => {
                    let mut p = Some(coeff.clone());
                    for (b, e) in factors.iter() {
                        p = match (p, get(b)) {
                            (Some(p), Some(v)) => qpow(&v, *e).map(|x| p * x),
                            _ => None,
                        };
                    }
                    p
                }
                Node::Func(f, a) => get(a).and_then(|x| exact_func(*f, &x)),
            };
            val.insert(id, v);
        }
        val.get(&root).cloned().flatten()
    }
}

/// Integer power in f64.
fn powi(x: f64, e: i64) -> f64 {
    match i32::try_from(e) {
        Ok(e) => x.powi(e),
        Err(_) => x.powf(e as f64),
    }
}

/// `x^e` exactly, `None` for `0^negative`.
pub(crate) fn qpow(x: &Q, e: i64) -> Option<Q> {
    if x.is_zero() && e < 0 {
        return None;
    }
    let n = u32::try_from(e.unsigned_abs()).ok()?;
    let p: Q = num_traits::Pow::pow(x, n);
    Some(if e < 0 { p.recip() } else { p })
}

/// Elementary functions where the value at a rational is rational.
fn exact_func(f: Fun, x: &Q) -> Option<Q> {
    match f {
        Fun::Sin if x.is_zero() => Some(Q::zero()),
        Fun::Cos | Fun::Exp if x.is_zero() => Some(Q::one()),
        Fun::Log if x.is_one() => Some(Q::zero()),
        Fun::Sqrt if !x.is_negative() => {
            let (n, d) = (x.numer().sqrt(), x.denom().sqrt());
            (&(&n * &n) == x.numer() && &(&d * &d) == x.denom()).then(|| Q::new(n, d))
        }
        _ => None,
    }
}
