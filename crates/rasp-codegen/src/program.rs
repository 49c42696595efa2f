//! The flat SSA instruction list and its f64 interpreter.

use crate::error::CodegenError;
use crate::precision::Precision;

/// A value of a [`Program`]: the index of the instruction that defines it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct Reg(pub u32);

impl Reg {
    /// The index as `usize`.
    pub fn index(self) -> usize {
        self.0 as usize
    }
}

/// Elementary functions an instruction can apply.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Func {
    /// Sine.
    Sin,
    /// Cosine.
    Cos,
    /// Natural exponential.
    Exp,
    /// Natural logarithm.
    Log,
    /// Square root.
    Sqrt,
}

impl Func {
    /// Applies the function in f64 (the same libm calls the generated code makes).
    pub fn apply(self, x: f64) -> f64 {
        match self {
            Func::Sin => x.sin(),
            Func::Cos => x.cos(),
            Func::Exp => x.exp(),
            Func::Log => x.ln(),
            Func::Sqrt => x.sqrt(),
        }
    }

    /// Applies the function in f32 (`sinf`, `cosf`, ... as the single-precision code).
    pub fn apply_f32(self, x: f32) -> f32 {
        match self {
            Func::Sin => x.sin(),
            Func::Cos => x.cos(),
            Func::Exp => x.exp(),
            Func::Log => x.ln(),
            Func::Sqrt => x.sqrt(),
        }
    }
}

/// Binary arithmetic operators.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum BinOp {
    /// `a + b`.
    Add,
    /// `a - b`.
    Sub,
    /// `a * b`.
    Mul,
    /// `a / b`.
    Div,
}

impl BinOp {
    /// Applies the operator in f64.
    pub fn apply(self, a: f64, b: f64) -> f64 {
        match self {
            BinOp::Add => a + b,
            BinOp::Sub => a - b,
            BinOp::Mul => a * b,
            BinOp::Div => a / b,
        }
    }

    /// Whether `a op b == b op a`.
    pub fn commutes(self) -> bool {
        matches!(self, BinOp::Add | BinOp::Mul)
    }
}

/// One SSA instruction; operands always name earlier instructions.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Inst {
    /// Input number `k`.
    Input(u32),
    /// A double constant.
    Const(f64),
    /// `-a`.
    Neg(Reg),
    /// `a op b`.
    Bin(BinOp, Reg, Reg),
    /// `f(a)`.
    Call(Func, Reg),
}

impl Inst {
    /// The operands of the instruction.
    pub fn operands(&self) -> impl Iterator<Item = Reg> {
        let (a, b) = match *self {
            Inst::Input(_) | Inst::Const(_) => (None, None),
            Inst::Neg(a) | Inst::Call(_, a) => (Some(a), None),
            Inst::Bin(_, a, b) => (Some(a), Some(b)),
        };
        a.into_iter().chain(b)
    }

    /// Whether the instruction is arithmetic (not an input or a constant).
    pub fn is_operation(&self) -> bool {
        !matches!(self, Inst::Input(_) | Inst::Const(_))
    }
}

/// A straight-line program: inputs in, instructions in order, outputs out.
#[derive(Clone, Debug, PartialEq)]
pub struct Program {
    pub(crate) precision: Precision,
    pub(crate) n_inputs: usize,
    pub(crate) insts: Vec<Inst>,
    pub(crate) outputs: Vec<Reg>,
}

/// Operation counts of a program, by kind.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct OpCounts {
    /// Additions and subtractions.
    pub add: usize,
    /// Multiplications.
    pub mul: usize,
    /// Divisions.
    pub div: usize,
    /// Negations.
    pub neg: usize,
    /// Calls of elementary functions.
    pub call: usize,
}

impl OpCounts {
    /// All scalar operations together.
    pub fn total(&self) -> usize {
        self.add + self.mul + self.div + self.neg + self.call
    }
}

impl Program {
    /// The floating-point type it computes in.
    pub fn precision(&self) -> Precision {
        self.precision
    }

    /// Number of inputs the program reads.
    pub fn n_inputs(&self) -> usize {
        self.n_inputs
    }

    /// Number of outputs it writes.
    pub fn n_outputs(&self) -> usize {
        self.outputs.len()
    }

    /// The instructions in execution order.
    pub fn insts(&self) -> &[Inst] {
        &self.insts
    }

    /// The registers holding the outputs, in order.
    pub fn outputs(&self) -> &[Reg] {
        &self.outputs
    }

    /// Number of arithmetic instructions (the SSA instruction count).
    pub fn op_count(&self) -> usize {
        self.insts.iter().filter(|i| i.is_operation()).count()
    }

    /// Length of the longest chain of dependent operations, in operations
    /// (a division or a function call counts as four): a lower bound on the
    /// latency of the program, where the operation count bounds its
    /// throughput.
    pub fn critical_path(&self) -> usize {
        let mut depth = vec![0usize; self.insts.len()];
        for (k, inst) in self.insts.iter().enumerate() {
            let own = match inst {
                Inst::Input(_) | Inst::Const(_) => 0,
                Inst::Bin(BinOp::Div, ..) | Inst::Call(..) => 4,
                _ => 1,
            };
            depth[k] = own + inst.operands().map(|r| depth[r.index()]).max().unwrap_or(0);
        }
        self.outputs
            .iter()
            .map(|r| depth[r.index()])
            .max()
            .unwrap_or(0)
    }

    /// Operation counts by kind.
    pub fn op_counts(&self) -> OpCounts {
        let mut c = OpCounts::default();
        for inst in &self.insts {
            match inst {
                Inst::Bin(BinOp::Add | BinOp::Sub, ..) => c.add += 1,
                Inst::Bin(BinOp::Mul, ..) => c.mul += 1,
                Inst::Bin(BinOp::Div, ..) => c.div += 1,
                Inst::Neg(_) => c.neg += 1,
                Inst::Call(..) => c.call += 1,
                Inst::Input(_) | Inst::Const(_) => {}
            }
        }
        c
    }

    /// How many times each instruction's value is used (outputs count once each).
    pub fn use_counts(&self) -> Vec<usize> {
        let mut uses = vec![0usize; self.insts.len()];
        for inst in &self.insts {
            for r in inst.operands() {
                uses[r.index()] += 1;
            }
        }
        for r in &self.outputs {
            uses[r.index()] += 1;
        }
        uses
    }

    /// Evaluates the program in f64; `scratch` is resized as needed and can
    /// be reused between calls to avoid allocation.
    pub fn eval(
        &self,
        inputs: &[f64],
        outputs: &mut [f64],
        scratch: &mut Vec<f64>,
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
        scratch.clear();
        scratch.reserve(self.insts.len());
        if self.precision == Precision::Single {
            self.eval_single(inputs, scratch);
        } else {
            self.eval_double(inputs, scratch);
        }
        for (o, r) in outputs.iter_mut().zip(&self.outputs) {
            *o = scratch[r.index()];
        }
        Ok(())
    }

    fn eval_double(&self, inputs: &[f64], scratch: &mut Vec<f64>) {
        for inst in &self.insts {
            let v = match *inst {
                // Builders only emit inputs below n_inputs; NaN keeps a
                // hand-made program with a bad index from panicking.
                Inst::Input(k) => inputs.get(k as usize).copied().unwrap_or(f64::NAN),
                Inst::Const(c) => c,
                Inst::Neg(a) => -scratch[a.index()],
                Inst::Bin(op, a, b) => op.apply(scratch[a.index()], scratch[b.index()]),
                Inst::Call(f, a) => f.apply(scratch[a.index()]),
            };
            scratch.push(v);
        }
    }

    /// Every value rounded to f32 as the single-precision code computes it
    /// (inputs included; constants are already floats).
    fn eval_single(&self, inputs: &[f64], scratch: &mut Vec<f64>) {
        let p = Precision::Single;
        for inst in &self.insts {
            let v = match *inst {
                Inst::Input(k) => p.round(inputs.get(k as usize).copied().unwrap_or(f64::NAN)),
                Inst::Const(c) => c,
                Inst::Neg(a) => -scratch[a.index()],
                Inst::Bin(op, a, b) => p.bin(op, scratch[a.index()], scratch[b.index()]),
                Inst::Call(f, a) => p.call(f, scratch[a.index()]),
            };
            scratch.push(v);
        }
    }
}
