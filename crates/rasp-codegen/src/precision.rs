//! The floating-point type the generated code computes in.

use rasp_poly::Q;

use crate::program::{BinOp, Func};
use crate::round::{q_to_f32, q_to_f64};

/// The floating-point type of the generated code (and of the interpreter).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Precision {
    /// IEEE binary64: C `double`, Rust `f64`.
    #[default]
    Double,
    /// IEEE binary32: C `float`, Rust `f32`, for single-precision FPUs.
    Single,
}

impl Precision {
    /// The nearest value of this type to the exact rational `q`, rounded once (as `f64`).
    pub fn of_q(self, q: &Q) -> f64 {
        match self {
            Precision::Double => q_to_f64(q),
            Precision::Single => f64::from(q_to_f32(q)),
        }
    }

    /// `x` rounded to this type (the identity for double).
    pub fn round(self, x: f64) -> f64 {
        match self {
            Precision::Double => x,
            Precision::Single => f64::from(x as f32),
        }
    }

    /// `a op b` in this type: for single, the exact f64 result of two floats
    /// rounded to float, which is the float operation (53 >= 2 * 24 + 2 bits).
    pub fn bin(self, op: BinOp, a: f64, b: f64) -> f64 {
        self.round(op.apply(a, b))
    }

    /// `f(a)` in this type, with the same libm function the generated code calls.
    pub fn call(self, f: Func, a: f64) -> f64 {
        match self {
            Precision::Double => f.apply(a),
            Precision::Single => f64::from(f.apply_f32(a as f32)),
        }
    }

    /// The C type name.
    pub fn c_type(self) -> &'static str {
        match self {
            Precision::Double => "double",
            Precision::Single => "float",
        }
    }

    /// The Rust type name.
    pub fn rust_type(self) -> &'static str {
        match self {
            Precision::Double => "f64",
            Precision::Single => "f32",
        }
    }
}
