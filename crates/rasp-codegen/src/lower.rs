//! Lowering CAS expressions (the hash-consed DAG) to instructions.
//!
//! The DAG already shares subexpressions; lowering each node once (memoised
//! by id) keeps that sharing, and the builder's hash-consing adds the
//! sharing that appears only after lowering (`x^2` inside `x^3` and `x^4`).

use std::collections::{HashMap, HashSet};

use num_traits::{One, Signed, Zero};
use rasp_cas::{Cas, Fun, Id, Node};
use rasp_poly::Q;

use crate::builder::Builder;
use crate::error::CodegenError;
use crate::program::{Func, Program, Reg};

/// Lowers `roots` (expressions in the symbols `inputs`, input `k` being
/// `inputs[k]`) into one program whose outputs are the roots, in order.
pub fn lower(cas: &Cas, roots: &[Id], inputs: &[Id]) -> Result<Program, CodegenError> {
    let mut b = Builder::new(inputs.len());
    let mut low = CasLowerer::new(cas, inputs);
    low.prepare(roots);
    let regs = roots
        .iter()
        .map(|&r| low.lower(&mut b, r))
        .collect::<Result<Vec<_>, _>>()?;
    Ok(b.finish(&regs))
}

/// A term of a sum or product waiting to be combined, with its sign.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Signed1 {
    pub negative: bool,
    pub reg: Reg,
}

/// Memoised lowering of CAS nodes into one builder.
pub(crate) struct CasLowerer<'a> {
    cas: &'a Cas,
    inputs: HashMap<Id, usize>,
    memo: HashMap<Id, Reg>,
    /// Bases that appear with a negative exponent in more than one product:
    /// their reciprocal is computed once and multiplied in, instead of one
    /// division per product (a division costs several multiplications).
    shared_denominators: HashSet<Id>,
}

impl<'a> CasLowerer<'a> {
    /// A lowerer reading symbol `inputs[k]` as input `k`.
    pub fn new(cas: &'a Cas, inputs: &[Id]) -> CasLowerer<'a> {
        let mut map = HashMap::new();
        for (k, &id) in inputs.iter().enumerate() {
            // The first occurrence wins if a symbol is listed twice.
            map.entry(id).or_insert(k);
        }
        CasLowerer {
            cas,
            inputs: map,
            memo: HashMap::new(),
            shared_denominators: HashSet::new(),
        }
    }

    /// Looks at everything `roots` need before lowering them, to find the
    /// denominators shared between products. Call it once with all roots of
    /// a program; ids outside the arena are ignored here and reported by
    /// [`CasLowerer::lower`].
    pub fn prepare(&mut self, roots: &[Id]) {
        let n = self.cas.len();
        let roots: Vec<Id> = roots.iter().copied().filter(|r| r.index() < n).collect();
        let mut count: HashMap<Id, usize> = HashMap::new();
        for id in self.cas.reachable(&roots) {
            if let Node::Prod { factors, .. } = self.cas.node(id) {
                for &(base, e) in factors.iter() {
                    if e < 0 {
                        *count.entry(base).or_insert(0) += 1;
                    }
                }
            }
        }
        self.shared_denominators = count
            .into_iter()
            .filter(|&(_, c)| c > 1)
            .map(|(id, _)| id)
            .collect();
    }

    /// The register holding `root`, lowering what is not lowered yet
    /// (children first, in id order: no recursion on deep DAGs).
    pub fn lower(&mut self, b: &mut Builder, root: Id) -> Result<Reg, CodegenError> {
        if let Some(&r) = self.memo.get(&root) {
            return Ok(r);
        }
        if root.index() >= self.cas.len() {
            return Err(CodegenError::UnknownNode(root.0));
        }
        for id in self.cas.reachable(&[root]) {
            if self.memo.contains_key(&id) {
                continue;
            }
            let r = self.node(b, id)?;
            self.memo.insert(id, r);
        }
        self.memo
            .get(&root)
            .copied()
            .ok_or(CodegenError::UnknownNode(root.0))
    }

    fn get(&self, id: Id) -> Result<Reg, CodegenError> {
        self.memo
            .get(&id)
            .copied()
            .ok_or(CodegenError::UnknownNode(id.0))
    }

    fn node(&mut self, b: &mut Builder, id: Id) -> Result<Reg, CodegenError> {
        Ok(match self.cas.node(id) {
            Node::Const(q) => b.constant_q(q),
            Node::Pi => b.constant(std::f64::consts::PI),
            Node::Sym(_) => match self.inputs.get(&id) {
                Some(&k) => b.input(k),
                None => {
                    let name = self.cas.symbol_name(id).unwrap_or("?").to_string();
                    return Err(CodegenError::UnboundSymbol(name));
                }
            },
            Node::Undefined => return Err(CodegenError::Undefined),
            Node::Func(f, a) => {
                let a = self.get(*a)?;
                b.call(func(*f), a)
            }
            Node::Sum { constant, terms } => {
                let mut items = Vec::with_capacity(terms.len() + 1);
                for (c, t) in terms.iter() {
                    let t = self.get(*t)?;
                    items.push(scaled(b, c, t));
                }
                if !constant.is_zero() {
                    let k = b.constant_q(&constant.abs());
                    items.push(Signed1 {
                        negative: constant.is_negative(),
                        reg: k,
                    });
                }
                signed_sum(b, &items)
            }
            Node::Prod { coeff, factors } => {
                let mut num = Vec::new();
                let mut den = Vec::new();
                for &(base_id, e) in factors.iter() {
                    let base = self.get(base_id)?;
                    if e < 0 && self.shared_denominators.contains(&base_id) {
                        let one = b.constant(1.0);
                        let r = b.div(one, base);
                        num.push(power(b, r, e.unsigned_abs()));
                        continue;
                    }
                    let p = power(b, base, e.unsigned_abs());
                    if e > 0 { num.push(p) } else { den.push(p) }
                }
                let mono = match (product(b, &num), product(b, &den)) {
                    (Some(n), Some(d)) => b.div(n, d),
                    (Some(n), None) => n,
                    (None, Some(d)) => {
                        let one = b.constant(1.0);
                        b.div(one, d)
                    }
                    (None, None) => b.constant(1.0),
                };
                let s = scaled(b, coeff, mono);
                if s.negative { b.neg(s.reg) } else { s.reg }
            }
        })
    }
}

/// The instruction-level function of a CAS function.
fn func(f: Fun) -> Func {
    match f {
        Fun::Sin => Func::Sin,
        Fun::Cos => Func::Cos,
        Fun::Exp => Func::Exp,
        Fun::Log => Func::Log,
        Fun::Sqrt => Func::Sqrt,
    }
}

/// `c * t` as a signed term: no multiplication for `c = ±1`.
pub(crate) fn scaled(b: &mut Builder, c: &Q, t: Reg) -> Signed1 {
    let negative = c.is_negative();
    let mag = c.abs();
    let reg = if mag.is_one() {
        t
    } else {
        let k = b.constant_q(&mag);
        b.mul(k, t)
    };
    Signed1 { negative, reg }
}

/// `sum ± items`, always adding the two terms that are ready first (a
/// Huffman tree on the latency depth): terms ready together are combined
/// pairwise, so error growth and depth stay logarithmic in the number of
/// terms, and a term that is ready late (behind a `sin` or a long product)
/// enters only the last addition instead of waiting in a balanced tree.
pub(crate) fn signed_sum(b: &mut Builder, items: &[Signed1]) -> Reg {
    use std::cmp::Reverse;
    use std::collections::BinaryHeap;
    if items.is_empty() {
        return b.constant(0.0);
    }
    // Ordered by (depth, position): ties combine in the order written, so
    // the result does not depend on the heap's internals.
    let mut heap: BinaryHeap<Reverse<(usize, usize)>> = BinaryHeap::new();
    let mut slots: Vec<Signed1> = items.to_vec();
    for (k, it) in items.iter().enumerate() {
        heap.push(Reverse((b.depth(it.reg), k)));
    }
    while heap.len() > 1 {
        let (Some(Reverse((_, i))), Some(Reverse((_, j)))) = (heap.pop(), heap.pop()) else {
            break;
        };
        let c = combine(b, slots[i], slots[j]);
        slots.push(c);
        heap.push(Reverse((b.depth(c.reg), slots.len() - 1)));
    }
    let s = heap.pop().map_or(slots[0], |Reverse((_, k))| slots[k]);
    if s.negative { b.neg(s.reg) } else { s.reg }
}

fn combine(b: &mut Builder, x: Signed1, y: Signed1) -> Signed1 {
    match (x.negative, y.negative) {
        (false, false) => Signed1 {
            negative: false,
            reg: b.add(x.reg, y.reg),
        },
        (false, true) => Signed1 {
            negative: false,
            reg: b.sub(x.reg, y.reg),
        },
        (true, false) => Signed1 {
            negative: false,
            reg: b.sub(y.reg, x.reg),
        },
        (true, true) => Signed1 {
            negative: true,
            reg: b.add(x.reg, y.reg),
        },
    }
}

/// `base^e` by square-and-multiply; the builder shares the intermediate
/// powers between all uses of the same base.
pub(crate) fn power(b: &mut Builder, base: Reg, e: u64) -> Reg {
    match e {
        0 => b.constant(1.0),
        1 => base,
        _ if e & 1 == 0 => {
            let h = power(b, base, e / 2);
            b.mul(h, h)
        }
        _ => {
            let p = power(b, base, e - 1);
            b.mul(p, base)
        }
    }
}

/// The product of `factors`, combined pairwise; `None` when empty.
pub(crate) fn product(b: &mut Builder, factors: &[Reg]) -> Option<Reg> {
    let mut level: Vec<Reg> = factors.to_vec();
    while level.len() > 1 {
        let mut next = Vec::with_capacity(level.len().div_ceil(2));
        for pair in level.chunks(2) {
            next.push(match *pair {
                [x, y] => b.mul(x, y),
                [x] => x,
                _ => continue,
            });
        }
        level = next;
    }
    level.first().copied()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::program::{BinOp, Inst};

    /// Lowers `build`'s expression over `x, y` and checks the operation
    /// count and the value against the CAS evaluator at a few points.
    fn check(build: impl Fn(&mut Cas, Id, Id) -> Id, ops: usize) {
        let mut cas = Cas::new();
        let x = cas.symbol("x");
        let y = cas.symbol("y");
        let e = build(&mut cas, x, y);
        let prog = lower(&cas, &[e], &[x, y]).expect("lowers");
        assert_eq!(prog.op_count(), ops, "{}: {prog:?}", cas.to_text(e));
        for (px, py) in [(0.3, -1.7), (2.5, 0.25), (-1.1, 3.0)] {
            let want = cas.eval_f64(&[e], &[(x, px), (y, py)])[0];
            let mut out = [0.0];
            prog.eval(&[px, py], &mut out, &mut Vec::new())
                .expect("arity");
            let tol = 1e-13 * want.abs().max(1.0);
            assert!(
                (out[0] - want).abs() <= tol,
                "{}: {} vs {want}",
                cas.to_text(e),
                out[0]
            );
        }
    }

    #[test]
    fn power_chains() {
        // x^7: x2, x3, x6, x7.
        check(|c, x, _| c.pow(x, 7), 4);
        // x^2 + x^4 + x^3: x2, x4 = x2*x2, x3 = x2*x, and two additions.
        check(
            |c, x, _| {
                let a = c.pow(x, 2);
                let b = c.pow(x, 4);
                let d = c.pow(x, 3);
                c.sum(&[a, b, d])
            },
            5,
        );
        // x^-3 / y: one division of 1 by x^3 * y.
        check(
            |c, x, y| {
                let p = c.pow(x, -3);
                c.div(p, y)
            },
            4,
        );
    }

    #[test]
    fn signs_and_coefficients() {
        // 1 - x: one subtraction, no negation.
        check(
            |c, x, _| {
                let one = c.one();
                c.sub(one, x)
            },
            1,
        );
        // -2*x*y - y: (2*(x*y)) + y, then one negation.
        check(
            |c, x, y| {
                let xy = c.mul(x, y);
                let t = c.scale(&Q::from_integer((-2).into()), xy);
                c.sub(t, y)
            },
            4,
        );
        // sin(x)*sin(x) + 3/7: shares sin(x).
        check(
            |c, x, _| {
                let s = c.sin(x);
                let s2 = c.mul(s, s);
                let k = c.constant(Q::new(3.into(), 7.into()));
                c.add(s2, k)
            },
            3,
        );
    }

    #[test]
    fn shared_dag_is_lowered_once() {
        let mut cas = Cas::new();
        let x = cas.symbol("x");
        let y = cas.symbol("y");
        let s = cas.add(x, y);
        let c = cas.cos(s);
        let r1 = cas.mul(c, x);
        let r2 = cas.mul(c, y);
        let prog = lower(&cas, &[r1, r2], &[x, y]).expect("lowers");
        let calls = prog
            .insts()
            .iter()
            .filter(|i| matches!(i, Inst::Call(..)))
            .count();
        assert_eq!(calls, 1);
        let adds = prog
            .insts()
            .iter()
            .filter(|i| matches!(i, Inst::Bin(BinOp::Add, ..)))
            .count();
        assert_eq!(adds, 1);
    }

    #[test]
    fn shared_denominators_are_one_division() {
        // x/(x+y) and y/(x+y): one reciprocal, two multiplications.
        let mut cas = Cas::new();
        let x = cas.symbol("x");
        let y = cas.symbol("y");
        let s = cas.add(x, y);
        let r1 = cas.div(x, s);
        let r2 = cas.div(y, s);
        let prog = lower(&cas, &[r1, r2], &[x, y]).expect("lowers");
        let divs = prog.op_counts().div;
        assert_eq!((divs, prog.op_count()), (1, 4), "{prog:?}");
        // A denominator used once stays a division.
        check(|c, x, y| c.div(x, y), 1);
    }

    #[test]
    fn unbound_symbols_and_undefined_are_errors() {
        let mut cas = Cas::new();
        let x = cas.symbol("x");
        let z = cas.symbol("z");
        let e = cas.mul(x, z);
        assert_eq!(
            lower(&cas, &[e], &[x]),
            Err(CodegenError::UnboundSymbol("z".into()))
        );
        let u = cas.undefined();
        assert_eq!(lower(&cas, &[u], &[x]), Err(CodegenError::Undefined));
        assert_eq!(
            lower(&cas, &[Id(10_000)], &[x]),
            Err(CodegenError::UnknownNode(10_000))
        );
    }
}
