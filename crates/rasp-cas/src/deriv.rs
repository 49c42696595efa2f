//! Partial derivatives and Lie derivatives, memoised per node.

use num_traits::One;
use rasp_poly::Q;

use crate::cas::Cas;
use crate::node::{Fun, Id, Node};

impl Cas {
    /// `d root / d x` for a symbol `x`; memoised across calls, so shared
    /// subexpressions (and repeated requests) are differentiated once.
    pub fn deriv(&mut self, root: Id, x: Id) -> Id {
        if let Some(&d) = self.deriv_memo.get(&(root, x)) {
            return d;
        }
        for id in self.reachable(&[root]) {
            if self.deriv_memo.contains_key(&(id, x)) {
                continue;
            }
            let d = self.deriv_node(id, x);
            self.deriv_memo.insert((id, x), d);
        }
        self.deriv_memo.get(&(root, x)).copied().unwrap_or(Id(0))
    }

    /// Derivative of one node, children's derivatives already memoised.
    fn deriv_node(&mut self, id: Id, x: Id) -> Id {
        let d = |cas: &Cas, c: Id| cas.deriv_memo.get(&(c, x)).copied().unwrap_or(Id(0));
        match self.node(id).clone() {
            Node::Const(_) | Node::Pi => self.zero(),
            Node::Sym(_) => {
                if id == x {
                    self.one()
                } else {
                    self.zero()
                }
            }
            Node::Undefined => id,
            Node::Sum { terms, .. } => {
                let parts: Vec<(Q, Id)> = terms
                    .iter()
                    .map(|(c, t)| (c.clone(), d(self, *t)))
                    .collect();
                self.linear(Q::from_integer(0.into()), parts)
            }
            Node::Prod { coeff, factors } => {
                let mut parts = Vec::new();
                for (k, &(b, e)) in factors.iter().enumerate() {
                    let db = d(self, b);
                    if db == self.zero() {
                        continue;
                    }
                    let mut fs: Vec<(Id, i64)> = factors.to_vec();
                    fs[k].1 = e - 1;
                    fs.push((db, 1));
                    let c = &coeff * Q::from_integer(e.into());
                    parts.push((Q::one(), self.product_raw(c, fs)));
                }
                self.linear(Q::from_integer(0.into()), parts)
            }
            Node::Func(f, a) => {
                let da = d(self, a);
                if da == self.zero() {
                    return self.zero();
                }
                let outer = match f {
                    Fun::Sin => self.cos(a),
                    Fun::Cos => {
                        let s = self.sin(a);
                        self.neg(s)
                    }
                    Fun::Exp => id,
                    Fun::Log => self.recip(a),
                    Fun::Sqrt => {
                        let half = Q::new(1.into(), 2.into());
                        self.product_raw(half, vec![(id, -1)])
                    }
                };
                self.mul(outer, da)
            }
        }
    }

    /// The gradient of `root` in the symbols `xs`.
    pub fn gradient(&mut self, root: Id, xs: &[Id]) -> Vec<Id> {
        xs.iter().map(|&x| self.deriv(root, x)).collect()
    }

    /// The Lie derivative `L_v p = sum_k (dp/dx_k) v_k`.
    pub fn lie(&mut self, p: Id, xs: &[Id], v: &[Id]) -> Id {
        let mut terms = Vec::with_capacity(xs.len());
        for (&x, &vk) in xs.iter().zip(v) {
            if vk == self.zero() {
                continue;
            }
            let dp = self.deriv(p, x);
            terms.push(self.mul(dp, vk));
        }
        self.sum(&terms)
    }
}
