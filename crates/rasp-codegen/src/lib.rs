//! rasp-codegen: the synthesised controller as embeddable C99 and Rust.
//!
//! A [`ControlLaw`] (CAS expressions for `eta(x)`, `A(x)`, `alpha(x)` and
//! polynomials `v(eta)`, `Psi(eta)`) is lowered to flat SSA programs
//! ([`Program`]): the DAG's sharing kept, constants folded, integer powers
//! by square-and-multiply, negative powers as one division, sums and
//! products combined pairwise, polynomials through a shared monomial table
//! (or Horner), dead code removed. [`LoweredLaw`] interprets those programs
//! with the generated code's exact operation order, including the inlined
//! `m x m` Gaussian elimination with partial pivoting and a relative pivot
//! threshold; the printers ([`emit_c`], [`emit_rust`]) write the same
//! programs as source text, parenthesised by precedence, with constants as
//! correctly rounded, round-tripping double literals.

mod builder;
mod c;
mod casadi;
mod deployment;
mod error;
mod fits;
mod flat;
mod formatter;
mod header;
mod jit;
mod law;
mod lower;
mod lowered;
mod polyeval;
mod precision;
mod program;
mod render;
mod round;
mod rust;
mod solve;
pub mod timing;
mod write;

pub use casadi::emit_casadi;
pub use deployment::{Deployment, InputBound, q_to_f64_down};
pub use error::CodegenError;
pub use flat::FlatProgram;
pub use law::{Certification, ControlLaw, sanitise_ident};
pub use lower::lower;
pub use lowered::{Config, LawInfo, LoweredLaw, Scratch, Status};
pub use polyeval::PolyStrategy;
pub use precision::Precision;
pub use program::{BinOp, Func, Inst, OpCounts, Program, Reg};
pub use round::{f64_to_q, q_to_f32, q_to_f64};
pub use solve::{DET_TOLERANCE, PIVOT_TOLERANCE};
pub use write::{Lang, sources, write_lowered, write_sources};

/// The C header and source, `(NAME_controller.h, NAME_controller.c)`.
pub fn emit_c(law: &ControlLaw) -> Result<(String, String), CodegenError> {
    Ok(c::emit(&LoweredLaw::new(law)?))
}

/// The Rust module `NAME_controller.rs`.
pub fn emit_rust(law: &ControlLaw) -> Result<String, CodegenError> {
    Ok(rust::emit(&LoweredLaw::new(law)?))
}

/// [`emit_c`] for a law that is already lowered.
pub fn emit_c_lowered(law: &LoweredLaw) -> (String, String) {
    c::emit(law)
}

/// [`emit_rust`] for a law that is already lowered.
pub fn emit_rust_lowered(law: &LoweredLaw) -> String {
    rust::emit(law)
}
