//! A [`Program`] compiled for repeated evaluation (the simulator calls the
//! law millions of times): native code from Cranelift where the host and
//! the precision allow ([`crate::jit`]), and always one flat list of
//! operations, each naming its destination, with constant operands folded
//! into the operation, so that interpreting it is one `match` per
//! arithmetic operation and nothing else.
//!
//! [`Program::eval`] pays for an enum of inputs, constants and operations,
//! a second dispatch on the binary operator, and a growing `Vec` (a
//! capacity check per value); constants are never recomputed here, and the
//! register file is sized once and reused. The values are the same, bit
//! for bit, as [`Program::eval`]'s (a test checks it at random states of
//! random and real programs): the same IEEE operations on the same
//! operands, in the same order, only `c op a` for commutative `op` is
//! computed as `a op c`, which IEEE arithmetic defines to be the same.

use crate::error::CodegenError;
use crate::jit::Jit;
use crate::precision::Precision;
use crate::program::{BinOp, Func, Inst, Program};

/// One operation: destination register first.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Op {
    Input(u32, u32),
    Const(u32, f64),
    Neg(u32, u32),
    Add(u32, u32, u32),
    Sub(u32, u32, u32),
    Mul(u32, u32, u32),
    Div(u32, u32, u32),
    /// `a + c` (also `c + a`).
    AddC(u32, u32, f64),
    /// `a * c` (also `c * a`).
    MulC(u32, u32, f64),
    /// `a - c`.
    SubC(u32, u32, f64),
    /// `c - a`.
    CSub(u32, f64, u32),
    /// `a / c`.
    DivC(u32, u32, f64),
    /// `c / a`.
    CDiv(u32, f64, u32),
    Call(u32, Func, u32),
    /// `a * b + e`: a product used only by one sum, fused into it (a
    /// Horner step), each operation still rounded on its own.
    MulAdd(u32, [u32; 3]),
    /// `a * c + e`.
    MulCAdd(u32, u32, f64, u32),
    /// `a * b + k`.
    MulAddC(u32, u32, u32, f64),
    /// `a * c + k`.
    MulCAddC(u32, u32, f64, f64),
    /// `a * b - e`.
    MulSub(u32, [u32; 3]),
    /// `e - a * b`.
    SubMul(u32, [u32; 3]),
    /// `a * c - e`.
    MulCSub(u32, u32, f64, u32),
    /// `e - a * c`.
    SubMulC(u32, u32, u32, f64),
}

/// A product as an operand of a fused operation: `a * b` or `a * c`.
#[derive(Clone, Copy)]
enum Product {
    Regs(u32, u32),
    Konst(u32, f64),
}

/// Replaces each sum or difference with a product operand that nothing
/// else reads by one fused operation, and drops the product: half the
/// dispatches of a Horner chain. Moving the product down to its single use
/// changes no value (registers are written once, operations have no side
/// effects).
fn fuse(ops: Vec<Op>, n_regs: usize, outputs: &[u32]) -> Vec<Op> {
    let mut uses = vec![0usize; n_regs];
    let mut def = vec![usize::MAX; n_regs];
    for (i, op) in ops.iter().enumerate() {
        let (d, reads) = operands(op);
        def[d as usize] = i;
        for r in reads.into_iter().flatten() {
            uses[r as usize] += 1;
        }
    }
    for &r in outputs {
        uses[r as usize] += 1;
    }
    let mut dead = vec![false; ops.len()];
    let mut fused = ops.clone();
    // The product behind register `r`, if `r` is read once and is one.
    let product = |r: u32, dead: &mut [bool]| -> Option<Product> {
        if uses[r as usize] != 1 {
            return None;
        }
        let i = def[r as usize];
        let p = match ops.get(i)? {
            Op::Mul(_, a, b) => Product::Regs(*a, *b),
            Op::MulC(_, a, c) => Product::Konst(*a, *c),
            _ => return None,
        };
        dead[i] = true;
        Some(p)
    };
    for (i, op) in ops.iter().enumerate() {
        let new = match *op {
            Op::Add(d, x, y) => match (product(x, &mut dead), y) {
                (Some(p), e) => Some(plus(d, p, e)),
                (None, _) => product(y, &mut dead).map(|p| plus(d, p, x)),
            },
            Op::AddC(d, x, k) => product(x, &mut dead).map(|p| match p {
                Product::Regs(a, b) => Op::MulAddC(d, a, b, k),
                Product::Konst(a, c) => Op::MulCAddC(d, a, c, k),
            }),
            Op::Sub(d, x, y) => match product(x, &mut dead) {
                Some(Product::Regs(a, b)) => Some(Op::MulSub(d, [a, b, y])),
                Some(Product::Konst(a, c)) => Some(Op::MulCSub(d, a, c, y)),
                None => product(y, &mut dead).map(|p| match p {
                    Product::Regs(a, b) => Op::SubMul(d, [x, a, b]),
                    Product::Konst(a, c) => Op::SubMulC(d, x, a, c),
                }),
            },
            _ => None,
        };
        if let Some(new) = new {
            fused[i] = new;
        }
    }
    fused
        .into_iter()
        .zip(dead)
        .filter(|(_, dead)| !dead)
        .map(|(op, _)| op)
        .collect()
}

/// `p + e`.
fn plus(d: u32, p: Product, e: u32) -> Op {
    match p {
        Product::Regs(a, b) => Op::MulAdd(d, [a, b, e]),
        Product::Konst(a, c) => Op::MulCAdd(d, a, c, e),
    }
}

/// The destination and the registers read, of an unfused operation.
fn operands(op: &Op) -> (u32, [Option<u32>; 2]) {
    match *op {
        Op::Input(d, _) | Op::Const(d, _) => (d, [None, None]),
        Op::Neg(d, a)
        | Op::Call(d, _, a)
        | Op::AddC(d, a, _)
        | Op::MulC(d, a, _)
        | Op::SubC(d, a, _)
        | Op::CSub(d, _, a)
        | Op::DivC(d, a, _)
        | Op::CDiv(d, _, a) => (d, [Some(a), None]),
        Op::Add(d, a, b) | Op::Sub(d, a, b) | Op::Mul(d, a, b) | Op::Div(d, a, b) => {
            (d, [Some(a), Some(b)])
        }
        // Fusion runs once, on unfused operations only.
        Op::MulAdd(d, _)
        | Op::MulCAdd(d, ..)
        | Op::MulAddC(d, ..)
        | Op::MulCAddC(d, ..)
        | Op::MulSub(d, _)
        | Op::SubMul(d, _)
        | Op::MulCSub(d, ..)
        | Op::SubMulC(d, ..) => (d, [None, None]),
    }
}

/// A program compiled for fast repeated evaluation, with the same results
/// as [`Program::eval`] bit for bit: native code where Cranelift can
/// generate it (double precision), else the flat operation list.
#[derive(Clone, Debug)]
pub struct FlatProgram {
    precision: Precision,
    n_inputs: usize,
    n_regs: usize,
    ops: Vec<Op>,
    outputs: Vec<u32>,
    jit: Option<Jit>,
}

/// Two evaluators are equal when they evaluate the same operations; the
/// native code is a function of those and gives the same values.
impl PartialEq for FlatProgram {
    fn eq(&self, o: &Self) -> bool {
        (self.precision, self.n_inputs, self.n_regs) == (o.precision, o.n_inputs, o.n_regs)
            && self.ops == o.ops
            && self.outputs == o.outputs
    }
}

impl FlatProgram {
    /// Compiles `p` to native code where possible, with the flat
    /// operation list beside it.
    pub fn new(p: &Program) -> FlatProgram {
        FlatProgram {
            jit: Jit::compile(p),
            ..FlatProgram::interpreted(p)
        }
    }

    /// Whether evaluation runs native code (else the operation list).
    pub fn is_compiled(&self) -> bool {
        self.jit.is_some()
    }

    /// The same evaluator without its native code, as a baseline.
    pub fn without_native(&self) -> FlatProgram {
        FlatProgram {
            jit: None,
            ..self.clone()
        }
    }

    /// Only the flat operation list, never native code (the baseline the
    /// compiled code is measured and checked against): constants that
    /// feed arithmetic go into the operation; only constants that are
    /// outputs or arguments of a negation or a call keep a register.
    pub fn interpreted(p: &Program) -> FlatProgram {
        let insts = p.insts();
        let konst = |r: crate::program::Reg| match insts[r.index()] {
            Inst::Const(c) => Some(c),
            _ => None,
        };
        // Constants needed in a register: read by anything but a binary
        // operation with a non-constant other operand, or an output.
        let mut needs_reg = vec![false; insts.len()];
        for inst in insts {
            match *inst {
                Inst::Neg(a) | Inst::Call(_, a) => needs_reg[a.index()] = true,
                Inst::Bin(_, a, b) if konst(a).is_some() && konst(b).is_some() => {
                    needs_reg[a.index()] = true;
                    needs_reg[b.index()] = true;
                }
                _ => {}
            }
        }
        for r in p.outputs() {
            needs_reg[r.index()] = true;
        }
        let mut ops = Vec::with_capacity(insts.len());
        for (k, inst) in insts.iter().enumerate() {
            let d = k as u32;
            let op = match *inst {
                Inst::Input(i) => Op::Input(d, i),
                Inst::Const(c) if needs_reg[k] => Op::Const(d, c),
                Inst::Const(_) => continue,
                Inst::Neg(a) => Op::Neg(d, a.0),
                Inst::Call(f, a) => Op::Call(d, f, a.0),
                Inst::Bin(op, a, b) => match (op, konst(a), konst(b)) {
                    (_, Some(_), Some(_)) | (_, None, None) => match op {
                        BinOp::Add => Op::Add(d, a.0, b.0),
                        BinOp::Sub => Op::Sub(d, a.0, b.0),
                        BinOp::Mul => Op::Mul(d, a.0, b.0),
                        BinOp::Div => Op::Div(d, a.0, b.0),
                    },
                    (BinOp::Add, Some(c), None) => Op::AddC(d, b.0, c),
                    (BinOp::Add, None, Some(c)) => Op::AddC(d, a.0, c),
                    (BinOp::Mul, Some(c), None) => Op::MulC(d, b.0, c),
                    (BinOp::Mul, None, Some(c)) => Op::MulC(d, a.0, c),
                    (BinOp::Sub, Some(c), None) => Op::CSub(d, c, b.0),
                    (BinOp::Sub, None, Some(c)) => Op::SubC(d, a.0, c),
                    (BinOp::Div, Some(c), None) => Op::CDiv(d, c, b.0),
                    (BinOp::Div, None, Some(c)) => Op::DivC(d, a.0, c),
                },
            };
            ops.push(op);
        }
        let outputs: Vec<u32> = p.outputs().iter().map(|r| r.0).collect();
        FlatProgram {
            precision: p.precision(),
            n_inputs: p.n_inputs(),
            n_regs: insts.len(),
            ops: fuse(ops, insts.len(), &outputs),
            outputs,
            jit: None,
        }
    }

    /// Number of inputs it reads.
    pub fn n_inputs(&self) -> usize {
        self.n_inputs
    }

    /// Number of outputs it writes.
    pub fn n_outputs(&self) -> usize {
        self.outputs.len()
    }

    /// Evaluates into `outputs`; `regs` is the register file, sized on the
    /// first call and reused (no allocation after that).
    pub fn eval(
        &self,
        inputs: &[f64],
        outputs: &mut [f64],
        regs: &mut Vec<f64>,
    ) -> Result<(), CodegenError> {
        if inputs.len() != self.n_inputs {
            return Err(CodegenError::Arity {
                what: "inputs",
                got: inputs.len(),
                want: self.n_inputs,
            });
        }
        if outputs.len() != self.outputs.len() {
            return Err(CodegenError::Arity {
                what: "outputs",
                got: outputs.len(),
                want: self.outputs.len(),
            });
        }
        if let Some(jit) = &self.jit {
            jit.call(inputs, outputs);
            return Ok(());
        }
        if regs.len() < self.n_regs {
            regs.resize(self.n_regs, 0.0);
        }
        match self.precision {
            Precision::Double => self.run::<false>(inputs, regs),
            Precision::Single => self.run::<true>(inputs, regs),
        }
        for (o, &r) in outputs.iter_mut().zip(&self.outputs) {
            *o = regs[r as usize];
        }
        Ok(())
    }

    /// The operations in order; `SINGLE` rounds every value to f32 as
    /// [`Program::eval`] does for single precision.
    fn run<const SINGLE: bool>(&self, inputs: &[f64], regs: &mut [f64]) {
        let r = |x: f64| if SINGLE { f64::from(x as f32) } else { x };
        for op in &self.ops {
            let (d, v) = match *op {
                Op::Input(d, k) => (d, r(inputs.get(k as usize).copied().unwrap_or(f64::NAN))),
                Op::Const(d, c) => (d, c),
                Op::Neg(d, a) => (d, -regs[a as usize]),
                Op::Add(d, a, b) => (d, r(regs[a as usize] + regs[b as usize])),
                Op::Sub(d, a, b) => (d, r(regs[a as usize] - regs[b as usize])),
                Op::Mul(d, a, b) => (d, r(regs[a as usize] * regs[b as usize])),
                Op::Div(d, a, b) => (d, r(regs[a as usize] / regs[b as usize])),
                Op::AddC(d, a, c) => (d, r(regs[a as usize] + c)),
                Op::MulC(d, a, c) => (d, r(regs[a as usize] * c)),
                Op::SubC(d, a, c) => (d, r(regs[a as usize] - c)),
                Op::CSub(d, c, a) => (d, r(c - regs[a as usize])),
                Op::DivC(d, a, c) => (d, r(regs[a as usize] / c)),
                Op::CDiv(d, c, a) => (d, r(c / regs[a as usize])),
                Op::MulAdd(d, [a, b, e]) => (
                    d,
                    r(r(regs[a as usize] * regs[b as usize]) + regs[e as usize]),
                ),
                Op::MulCAdd(d, a, c, e) => (d, r(r(regs[a as usize] * c) + regs[e as usize])),
                Op::MulAddC(d, a, b, k) => (d, r(r(regs[a as usize] * regs[b as usize]) + k)),
                Op::MulCAddC(d, a, c, k) => (d, r(r(regs[a as usize] * c) + k)),
                Op::MulSub(d, [a, b, e]) => (
                    d,
                    r(r(regs[a as usize] * regs[b as usize]) - regs[e as usize]),
                ),
                Op::SubMul(d, [e, a, b]) => (
                    d,
                    r(regs[e as usize] - r(regs[a as usize] * regs[b as usize])),
                ),
                Op::MulCSub(d, a, c, e) => (d, r(r(regs[a as usize] * c) - regs[e as usize])),
                Op::SubMulC(d, e, a, c) => (d, r(regs[e as usize] - r(regs[a as usize] * c))),
                Op::Call(d, f, a) => {
                    let x = regs[a as usize];
                    let v = if SINGLE {
                        Precision::Single.call(f, x)
                    } else {
                        f.apply(x)
                    };
                    (d, v)
                }
            };
            regs[d as usize] = v;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::builder::Builder;

    /// Every kind of operation, constants on either side and on both.
    #[test]
    fn every_operation_matches_the_interpreter() {
        for precision in [Precision::Double, Precision::Single] {
            let mut b = Builder::with_precision(2, precision);
            let (x, y) = (b.input(0), b.input(1));
            let (c, k) = (b.constant(0.3), b.constant(-7.25));
            let mut outs = vec![c];
            for (p, q) in [(x, y), (c, x), (x, c), (y, k)] {
                for op in [BinOp::Add, BinOp::Sub, BinOp::Mul, BinOp::Div] {
                    outs.push(b.bin(op, p, q));
                }
            }
            let s = b.call(Func::Sin, x);
            let n = b.neg(s);
            let e = b.call(Func::Exp, k);
            outs.extend([n, e, b.mul(n, e)]);
            let p = b.finish(&outs);
            let flat = FlatProgram::new(&p);
            assert!(flat.ops.iter().any(|o| matches!(o, Op::CDiv(..))));
            assert!(flat.ops.iter().any(|o| matches!(o, Op::CSub(..))));
            let (mut want, mut got) = (vec![0.0; outs.len()], vec![0.0; outs.len()]);
            for xy in [[0.5, -1.5], [3.0, 0.0], [-0.0, 1e-310], [f64::NAN, 2.0]] {
                p.eval(&xy, &mut want, &mut Vec::new()).expect("arity");
                flat.eval(&xy, &mut got, &mut Vec::new()).expect("arity");
                for (g, w) in got.iter().zip(&want) {
                    assert!(g.to_bits() == w.to_bits() || (g.is_nan() && w.is_nan()));
                }
            }
        }
    }

    /// Products read once by a sum or a difference become one operation.
    #[test]
    fn products_read_once_are_fused() {
        let mut b = Builder::new(3);
        let (x, y, z) = (b.input(0), b.input(1), b.input(2));
        let half = b.constant(0.5);
        let three = b.constant(3.0);
        let xy = b.mul(x, y);
        let p1 = b.add(xy, half);
        let x3 = b.mul(three, x);
        let p2 = b.sub(x3, z);
        let zz = b.mul(z, z);
        let p3 = b.sub(y, zz);
        let yz = b.mul(y, z);
        let p4 = b.add(x, yz);
        let shared = b.mul(x, z);
        let p5 = b.add(shared, y);
        let p6 = b.sub(shared, y);
        let outs = [p1, p2, p3, p4, p5, p6];
        let p = b.finish(&outs);
        let flat = FlatProgram::new(&p);
        let count = |f: fn(&Op) -> bool| flat.ops.iter().filter(|o| f(o)).count();
        assert_eq!(count(|o| matches!(o, Op::MulAddC(..))), 1, "{:?}", flat.ops);
        assert_eq!(count(|o| matches!(o, Op::MulCSub(..))), 1, "{:?}", flat.ops);
        assert_eq!(count(|o| matches!(o, Op::SubMul(..))), 1, "{:?}", flat.ops);
        assert_eq!(count(|o| matches!(o, Op::MulAdd(..))), 1, "{:?}", flat.ops);
        // x * z has two readers: computed once, not fused.
        assert_eq!(count(|o| matches!(o, Op::Mul(..))), 1, "{:?}", flat.ops);
        let (mut want, mut got) = (vec![0.0; 6], vec![0.0; 6]);
        for xyz in [[0.5, -1.5, 2.25], [1e308, 3.0, -1e-300]] {
            p.eval(&xyz, &mut want, &mut Vec::new()).expect("arity");
            flat.eval(&xyz, &mut got, &mut Vec::new()).expect("arity");
            assert_eq!(
                got.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
                want.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
            );
        }
    }
}
