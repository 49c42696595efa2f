//! Native code for a double-precision [`Program`], compiled at run time by
//! Cranelift, for the simulator's millions of law evaluations.
//!
//! The program is straight-line: each instruction becomes one Cranelift
//! value, the same IEEE operation on the same operands in the same order
//! (Cranelift neither reassociates nor fuses a multiply and an add unless
//! asked), `sqrt` is the correctly rounded instruction, and `sin`, `cos`,
//! `exp` and `log` call [`Func::apply`], the function the interpreter
//! calls. So the values are the interpreter's bit for bit; a test checks
//! it at random states of every example's programs. Single precision is
//! not compiled (the interpreter rounds every value to `f32`, which would
//! need a conversion after each operation to reproduce).

use std::sync::Arc;

use cranelift_codegen::Context;
use cranelift_codegen::ir::{
    AbiParam, FuncRef, Function, InstBuilder, MemFlagsData, UserFuncName, Value, types,
};
use cranelift_codegen::settings::{self, Configurable};
use cranelift_frontend::{FunctionBuilder, FunctionBuilderContext};
use cranelift_jit::{JITBuilder, JITModule};
use cranelift_module::{Linkage, Module, default_libcall_names};

use crate::precision::Precision;
use crate::program::{BinOp, Func, Inst, Program};

/// The compiled function: reads the inputs, writes the outputs.
type Entry = extern "C" fn(*const f64, *mut f64);

extern "C" fn call_sin(x: f64) -> f64 {
    Func::Sin.apply(x)
}

extern "C" fn call_cos(x: f64) -> f64 {
    Func::Cos.apply(x)
}

extern "C" fn call_exp(x: f64) -> f64 {
    Func::Exp.apply(x)
}

extern "C" fn call_log(x: f64) -> f64 {
    Func::Log.apply(x)
}

/// The library functions the code calls, by the symbol it knows them by.
const LIBRARY: [(Func, &str, extern "C" fn(f64) -> f64); 4] = [
    (Func::Sin, "rasp_sin", call_sin),
    (Func::Cos, "rasp_cos", call_cos),
    (Func::Exp, "rasp_exp", call_exp),
    (Func::Log, "rasp_log", call_log),
];

/// Native code of one program, shared between clones of its evaluator.
#[derive(Clone)]
pub(crate) struct Jit(Arc<Code>);

struct Code {
    /// Owns the executable memory `entry` points into; freed on drop.
    module: Option<JITModule>,
    entry: Entry,
    n_inputs: usize,
    n_outputs: usize,
}

// SAFETY: after `finalize_definitions` the module is never used again
// except to free its memory on drop, and the code it holds is immutable
// and reentrant (it touches only the two slices it is handed), so sharing
// it between threads is sound.
unsafe impl Send for Code {}
// SAFETY: as for `Send`: nothing reachable through `&Code` is mutated.
unsafe impl Sync for Code {}

impl Drop for Code {
    fn drop(&mut self) {
        if let Some(m) = self.module.take() {
            // SAFETY: `entry` dies with `self`, so nothing can call into
            // the freed memory.
            unsafe { m.free_memory() };
        }
    }
}

impl std::fmt::Debug for Jit {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(
            f,
            "Jit({} inputs, {} outputs)",
            self.0.n_inputs, self.0.n_outputs
        )
    }
}

impl Jit {
    /// Compiles `p`, or `None` for a single-precision program or a host
    /// Cranelift cannot generate code for (the caller interprets instead).
    pub(crate) fn compile(p: &Program) -> Option<Jit> {
        if p.precision() != Precision::Double {
            return None;
        }
        let mut flags = settings::builder();
        flags.set("opt_level", "speed").ok()?;
        flags.set("is_pic", "false").ok()?;
        let isa = cranelift_native::builder()
            .ok()?
            .finish(settings::Flags::new(flags))
            .ok()?;
        let mut jb = JITBuilder::with_isa(isa, default_libcall_names());
        for (_, name, f) in LIBRARY {
            jb.symbol(name, f as *const u8);
        }
        let mut module = JITModule::new(jb);
        let ptr = module.target_config().pointer_type();
        let mut sig = module.make_signature();
        sig.params.push(AbiParam::new(ptr));
        sig.params.push(AbiParam::new(ptr));
        let mut unary = module.make_signature();
        unary.params.push(AbiParam::new(types::F64));
        unary.returns.push(AbiParam::new(types::F64));
        let id = module
            .declare_function("rasp_program", Linkage::Local, &sig)
            .ok()?;
        let mut ctx = Context::new();
        ctx.func = Function::with_name_signature(UserFuncName::user(0, id.as_u32()), sig);
        let mut library: Vec<(Func, FuncRef)> = Vec::new();
        for (f, name, _) in LIBRARY {
            let lib_id = module
                .declare_function(name, Linkage::Import, &unary)
                .ok()?;
            library.push((f, module.declare_func_in_func(lib_id, &mut ctx.func)));
        }
        let mut fbc = FunctionBuilderContext::new();
        let mut b = FunctionBuilder::new(&mut ctx.func, &mut fbc);
        let block = b.create_block();
        b.append_block_params_for_function_params(block);
        b.switch_to_block(block);
        b.seal_block(block);
        let (inp, out) = (b.block_params(block)[0], b.block_params(block)[1]);
        let flags = MemFlagsData::trusted();
        let mut vals: Vec<Value> = Vec::with_capacity(p.insts().len());
        for inst in p.insts() {
            let v = match *inst {
                Inst::Input(k) => {
                    let off = i32::try_from(8 * k as usize).ok()?;
                    b.ins().load(types::F64, flags, inp, off)
                }
                Inst::Const(c) => b.ins().f64const(c),
                Inst::Neg(a) => b.ins().fneg(vals[a.index()]),
                Inst::Bin(op, x, y) => {
                    let (x, y) = (vals[x.index()], vals[y.index()]);
                    match op {
                        BinOp::Add => b.ins().fadd(x, y),
                        BinOp::Sub => b.ins().fsub(x, y),
                        BinOp::Mul => b.ins().fmul(x, y),
                        BinOp::Div => b.ins().fdiv(x, y),
                    }
                }
                Inst::Call(Func::Sqrt, a) => b.ins().sqrt(vals[a.index()]),
                Inst::Call(f, a) => {
                    let callee = library.iter().find(|l| l.0 == f)?.1;
                    let call = b.ins().call(callee, &[vals[a.index()]]);
                    b.inst_results(call)[0]
                }
            };
            vals.push(v);
        }
        for (j, r) in p.outputs().iter().enumerate() {
            let off = i32::try_from(8 * j).ok()?;
            b.ins().store(flags, vals[r.index()], out, off);
        }
        b.ins().return_(&[]);
        b.finalize(module.target_config());
        module.define_function(id, &mut ctx).ok()?;
        module.clear_context(&mut ctx);
        module.finalize_definitions().ok()?;
        let code = module.get_finalized_function(id);
        // SAFETY: `code` is the function just defined with signature
        // `(pointer, pointer) -> ()` in the host's default calling
        // convention, which is what `extern "C"` means on this host.
        let entry: Entry = unsafe { std::mem::transmute::<*const u8, Entry>(code) };
        Some(Jit(Arc::new(Code {
            module: Some(module),
            entry,
            n_inputs: p.n_inputs(),
            n_outputs: p.outputs().len(),
        })))
    }

    /// Evaluates: `inputs` and `outputs` must have the program's lengths
    /// (checked; a mismatch is a caller's bug and panics rather than let
    /// the code read or write out of bounds).
    pub(crate) fn call(&self, inputs: &[f64], outputs: &mut [f64]) {
        assert!(
            inputs.len() == self.0.n_inputs && outputs.len() == self.0.n_outputs,
            "compiled program called with wrong lengths"
        );
        (self.0.entry)(inputs.as_ptr(), outputs.as_mut_ptr());
    }
}
