//! Polynomials with `f64` coefficients, for evaluating the same polynomial
//! at many points (searches, sampling, plots): the exact coefficients are
//! rounded once instead of at every evaluation.

use crate::Poly;
use num_traits::ToPrimitive;

/// A polynomial with coefficients rounded to `f64`.
#[derive(Clone, Debug, PartialEq)]
pub struct F64Poly {
    nvars: usize,
    exps: Vec<u32>,
    coeffs: Vec<f64>,
}

impl F64Poly {
    /// Number of variables.
    pub fn nvars(&self) -> usize {
        self.nvars
    }

    /// The value at `x` (which must have `nvars` entries).
    pub fn eval(&self, x: &[f64]) -> f64 {
        assert_eq!(x.len(), self.nvars, "point dimension differs from nvars");
        let n = self.nvars;
        let mut sum = 0.0;
        for (k, c) in self.coeffs.iter().enumerate() {
            let mut t = *c;
            for (xi, &e) in x.iter().zip(&self.exps[k * n..(k + 1) * n]) {
                if e > 0 {
                    t *= xi.powi(e as i32);
                }
            }
            sum += t;
        }
        sum
    }
}

impl Poly {
    /// The polynomial with its coefficients rounded to `f64`, for fast evaluation.
    pub fn to_f64_poly(&self) -> F64Poly {
        let mut exps = Vec::with_capacity(self.len() * self.nvars());
        let mut coeffs = Vec::with_capacity(self.len());
        for (e, c) in self.terms() {
            exps.extend_from_slice(e);
            coeffs.push(c.to_f64().unwrap_or(f64::NAN));
        }
        F64Poly {
            nvars: self.nvars(),
            exps,
            coeffs,
        }
    }
}
