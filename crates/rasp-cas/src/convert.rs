//! Conversion between DAG expressions and `rasp_poly::Poly`.

use std::collections::HashMap;

use num_traits::Zero;
use rasp_poly::{Poly, Q};

use crate::cas::Cas;
use crate::node::{Id, Node};

impl Cas {
    /// The polynomial `root` is in the symbols `vars` (variable `k` is
    /// `vars[k]`), or `None` if it is not a polynomial in them (another symbol,
    /// a function, a negative power, pi). This expands: use it on
    /// expressions known to be small, never to test for zero.
    pub fn to_poly(&self, root: Id, vars: &[Id]) -> Option<Poly> {
        let n = vars.len();
        let mut memo: HashMap<Id, Poly> = HashMap::new();
        for id in self.reachable(&[root]) {
            let p = match self.node(id) {
                Node::Const(q) => Poly::constant(n, q.clone()),
                Node::Sym(_) => Poly::var(n, vars.iter().position(|&v| v == id)?),
                Node::Sum { constant, terms } => {
                    let mut acc = Poly::constant(n, constant.clone());
                    for (c, t) in terms.iter() {
                        acc += memo.get(t)?.scale(c);
                    }
                    acc
                }
                Node::Prod { coeff, factors } => {
                    let mut acc = Poly::constant(n, coeff.clone());
                    for (b, e) in factors.iter() {
                        let k = u32::try_from(*e).ok()?;
                        acc = acc * memo.get(b)?.pow(k);
                    }
                    acc
                }
                Node::Pi | Node::Func(..) | Node::Undefined => return None,
            };
            memo.insert(id, p);
        }
        memo.remove(&root)
    }

    /// The expression of a polynomial whose variable `k` is the symbol (or
    /// any expression) `vars[k]`.
    pub fn from_poly(&mut self, p: &Poly, vars: &[Id]) -> Id {
        let mut terms: Vec<(Q, Id)> = Vec::with_capacity(p.len());
        let mut constant = Q::zero();
        for (exps, c) in p.terms() {
            if exps.iter().all(|&e| e == 0) {
                constant += c;
                continue;
            }
            let factors: Vec<(Id, i64)> = exps
                .iter()
                .zip(vars)
                .filter(|(e, _)| **e > 0)
                .map(|(&e, &v)| (v, e as i64))
                .collect();
            let m = self.product_raw(Q::from_integer(1.into()), factors);
            terms.push((c.clone(), m));
        }
        self.linear(constant, terms)
    }
}
