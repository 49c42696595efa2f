//! Building programs: hash-consed instructions (common subexpressions are
//! one register), constant folding, sign peepholes and dead-code removal.
//!
//! Every rewrite here is exact in IEEE arithmetic (`a + (-b) == a - b`,
//! `(-a) * b == -(a * b)`), so what the generated code computes is what the
//! CAS expression means up to the rounding of each remaining operation.

use std::collections::HashMap;

use crate::precision::Precision;
use crate::program::{BinOp, Func, Inst, Program, Reg};

/// Hashable identity of an instruction (constants by their bits).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
enum Key {
    Input(u32),
    Const(u64),
    Neg(Reg),
    Bin(BinOp, Reg, Reg),
    Call(Func, Reg),
}

/// An instruction list under construction.
#[derive(Clone, Debug)]
pub struct Builder {
    precision: Precision,
    n_inputs: usize,
    insts: Vec<Inst>,
    /// Latency depth of each instruction (see [`Builder::depth`]), kept as
    /// they are pushed so sums can be ordered by it cheaply.
    depths: Vec<usize>,
    memo: HashMap<Key, Reg>,
}

impl Builder {
    /// An empty program reading `n_inputs` inputs.
    pub fn new(n_inputs: usize) -> Builder {
        Builder::with_precision(n_inputs, Precision::Double)
    }

    /// An empty program computing in `precision`: constants and folded
    /// values are rounded to it.
    pub fn with_precision(n_inputs: usize, precision: Precision) -> Builder {
        Builder {
            precision,
            n_inputs,
            insts: Vec::new(),
            depths: Vec::new(),
            memo: HashMap::new(),
        }
    }

    /// The instruction behind a register.
    #[cfg(test)]
    pub fn inst(&self, r: Reg) -> Inst {
        self.insts[r.index()]
    }

    fn push(&mut self, key: Key, inst: Inst) -> Reg {
        if let Some(&r) = self.memo.get(&key) {
            return r;
        }
        let r = Reg(self.insts.len() as u32);
        let own = latency(&inst);
        let d = own
            + inst
                .operands()
                .map(|a| self.depths[a.index()])
                .max()
                .unwrap_or(0);
        self.insts.push(inst);
        self.depths.push(d);
        self.memo.insert(key, r);
        r
    }

    fn const_of(&self, r: Reg) -> Option<f64> {
        match self.insts[r.index()] {
            Inst::Const(c) => Some(c),
            _ => None,
        }
    }

    /// `Some(a)` when `r` is `-a`: a negation, or a negative constant
    /// (then `a` is its absolute value, interned on the way).
    fn negated(&mut self, r: Reg) -> Option<Reg> {
        match self.insts[r.index()] {
            Inst::Neg(a) => Some(a),
            Inst::Const(c) if c.is_sign_negative() && !c.is_nan() => Some(self.constant(-c)),
            _ => None,
        }
    }

    /// Input number `k` (clamped to the declared inputs by the caller).
    pub fn input(&mut self, k: usize) -> Reg {
        let k = k as u32;
        self.push(Key::Input(k), Inst::Input(k))
    }

    /// A constant, rounded to the program's precision.
    pub fn constant(&mut self, c: f64) -> Reg {
        let c = self.precision.round(c);
        self.push(Key::Const(c.to_bits()), Inst::Const(c))
    }

    /// The exact rational `q` rounded once to the program's precision.
    pub fn constant_q(&mut self, q: &rasp_poly::Q) -> Reg {
        let c = self.precision.of_q(q);
        self.constant(c)
    }

    /// `-a`.
    pub fn neg(&mut self, a: Reg) -> Reg {
        if let Some(c) = self.const_of(a) {
            return self.constant(-c);
        }
        if let Inst::Neg(inner) = self.insts[a.index()] {
            return inner;
        }
        self.push(Key::Neg(a), Inst::Neg(a))
    }

    /// `f(a)`, folded for constant arguments.
    pub fn call(&mut self, f: Func, a: Reg) -> Reg {
        if let Some(c) = self.const_of(a) {
            return self.constant(self.precision.call(f, c));
        }
        self.push(Key::Call(f, a), Inst::Call(f, a))
    }

    /// `a + b`.
    pub fn add(&mut self, a: Reg, b: Reg) -> Reg {
        self.bin(BinOp::Add, a, b)
    }

    /// `a - b`.
    pub fn sub(&mut self, a: Reg, b: Reg) -> Reg {
        self.bin(BinOp::Sub, a, b)
    }

    /// `a * b`.
    pub fn mul(&mut self, a: Reg, b: Reg) -> Reg {
        self.bin(BinOp::Mul, a, b)
    }

    /// `a / b`.
    pub fn div(&mut self, a: Reg, b: Reg) -> Reg {
        self.bin(BinOp::Div, a, b)
    }

    /// `a op b` after folding and sign rewrites.
    pub fn bin(&mut self, op: BinOp, a: Reg, b: Reg) -> Reg {
        let (ca, cb) = (self.const_of(a), self.const_of(b));
        if let (Some(x), Some(y)) = (ca, cb) {
            return self.constant(self.precision.bin(op, x, y));
        }
        match op {
            BinOp::Add | BinOp::Sub => {
                // Identities that hold bit for bit except for the sign of a
                // zero result, which no later operation of a control law
                // can observe except through a division by it.
                if cb == Some(0.0) {
                    return a;
                }
                if ca == Some(0.0) {
                    return if op == BinOp::Add { b } else { self.neg(b) };
                }
                let plus = op == BinOp::Add;
                match (self.negated(a), self.negated(b)) {
                    // a + (-b) = a - b ;  a - (-b) = a + b
                    (_, Some(nb)) => {
                        let op2 = if plus { BinOp::Sub } else { BinOp::Add };
                        return self.bin(op2, a, nb);
                    }
                    // (-a) + b = b - a ;  (-a) - b = -(a + b)
                    (Some(na), None) => {
                        return if plus {
                            self.bin(BinOp::Sub, b, na)
                        } else {
                            let s = self.bin(BinOp::Add, na, b);
                            self.neg(s)
                        };
                    }
                    (None, None) => {}
                }
            }
            BinOp::Mul | BinOp::Div => {
                if cb == Some(1.0) {
                    return a;
                }
                if cb == Some(-1.0) {
                    return self.neg(a);
                }
                if op == BinOp::Mul {
                    if ca == Some(1.0) {
                        return b;
                    }
                    if ca == Some(-1.0) {
                        return self.neg(b);
                    }
                }
                // Signs move outwards, where a sum can absorb them.
                let (na, nb) = (self.negated(a), self.negated(b));
                if na.is_some() || nb.is_some() {
                    let inner = self.bin(op, na.unwrap_or(a), nb.unwrap_or(b));
                    return if na.is_some() != nb.is_some() {
                        self.neg(inner)
                    } else {
                        inner
                    };
                }
            }
        }
        // Commutative operations are stored with the constant (else the
        // older operand) first, so `2 * t` and `t * 2` are one register.
        let (a, b) = if op.commutes() && self.order_key(b) < self.order_key(a) {
            (b, a)
        } else {
            (a, b)
        };
        self.push(Key::Bin(op, a, b), Inst::Bin(op, a, b))
    }

    /// When the value of `r` is ready, in operations after the inputs,
    /// counting a division as 4 and a function call as 20 (a `sin` costs
    /// tens of multiplications).
    pub fn depth(&self, r: Reg) -> usize {
        self.depths[r.index()]
    }

    fn order_key(&self, r: Reg) -> (u8, u32) {
        match self.insts[r.index()] {
            Inst::Const(_) => (0, r.0),
            _ => (1, r.0),
        }
    }

    /// The program computing `outputs`, with unused instructions removed.
    pub fn finish(&self, outputs: &[Reg]) -> Program {
        let mut live = vec![false; self.insts.len()];
        for r in outputs {
            live[r.index()] = true;
        }
        for k in (0..self.insts.len()).rev() {
            if live[k] {
                for r in self.insts[k].operands() {
                    live[r.index()] = true;
                }
            }
        }
        let mut map = vec![Reg(0); self.insts.len()];
        let mut insts = Vec::new();
        for (k, inst) in self.insts.iter().enumerate() {
            if !live[k] {
                continue;
            }
            let m = |r: Reg| map[r.index()];
            let renamed = match *inst {
                Inst::Input(i) => Inst::Input(i),
                Inst::Const(c) => Inst::Const(c),
                Inst::Neg(a) => Inst::Neg(m(a)),
                Inst::Bin(op, a, b) => Inst::Bin(op, m(a), m(b)),
                Inst::Call(f, a) => Inst::Call(f, m(a)),
            };
            map[k] = Reg(insts.len() as u32);
            insts.push(renamed);
        }
        Program {
            precision: self.precision,
            n_inputs: self.n_inputs,
            insts,
            outputs: outputs.iter().map(|r| map[r.index()]).collect(),
        }
    }
}

/// Latency of one instruction in the units of [`Builder::depth`]: a
/// division costs about four additions, a libm call about twenty.
fn latency(inst: &Inst) -> usize {
    match inst {
        Inst::Input(_) | Inst::Const(_) => 0,
        Inst::Bin(BinOp::Div, ..) => 4,
        Inst::Call(..) => 20,
        _ => 1,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shares_and_folds() {
        let mut b = Builder::new(2);
        let x = b.input(0);
        let y = b.input(1);
        let s1 = b.mul(x, y);
        let s2 = b.mul(y, x);
        assert_eq!(s1, s2, "commuted product is one register");
        let two = b.constant(2.0);
        let three = b.constant(3.0);
        let six = b.mul(two, three);
        assert_eq!(b.inst(six), Inst::Const(6.0));
        let ny = b.neg(y);
        let d = b.add(x, ny);
        assert_eq!(b.inst(d), Inst::Bin(BinOp::Sub, x, y));
        assert_eq!(b.neg(ny), y);
        let nx = b.neg(x);
        let p = b.mul(nx, ny);
        assert_eq!(p, s1, "(-x)(-y) is x y");
        let m = b.constant(-0.5);
        let q = b.mul(x, m);
        assert!(matches!(b.inst(q), Inst::Neg(_)));
        let prog = b.finish(&[s1]);
        assert_eq!(prog.insts().len(), 3, "dead code removed: {prog:?}");
        let mut out = [0.0];
        prog.eval(&[3.0, 4.0], &mut out, &mut Vec::new())
            .expect("arity matches");
        assert_eq!(out, [12.0]);
    }
}
