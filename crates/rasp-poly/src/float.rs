//! Polynomials with `f64` coefficients, for evaluating the same polynomial
//! at many points (searches, sampling, plots): the exact coefficients are
//! rounded once instead of at every evaluation.

use crate::Poly;
use num_traits::ToPrimitive;

/// A polynomial with coefficients rounded to `f64`.
#[derive(Clone, Debug, PartialEq)]
pub struct F64Poly {
    nvars: usize,
    coeffs: Vec<f64>,
    /// The distinct powers `x_var^exp` (exponent at least 2) the terms use.
    powers: Vec<(usize, i32)>,
    /// Per term, in variable order: a variable (`Factor::Var`) or an entry
    /// of `powers` (`Factor::Power`).
    factors: Vec<Factor>,
    /// Where each term's factors start in `factors` (one more entry than terms).
    starts: Vec<usize>,
}

/// One factor of a term.
#[derive(Clone, Copy, Debug, PartialEq)]
enum Factor {
    Var(usize),
    Power(usize),
}

/// Power tables up to this many entries live on the stack.
const STACK_TABLE: usize = 32;

impl F64Poly {
    /// Number of variables.
    pub fn nvars(&self) -> usize {
        self.nvars
    }

    /// The value at `x` (which must have `nvars` entries).
    pub fn eval(&self, x: &[f64]) -> f64 {
        assert_eq!(x.len(), self.nvars, "point dimension differs from nvars");
        // Each distinct power is computed once per call (by `powi`, so the
        // value is the same as term-by-term `powi`) and shared by the terms:
        // `powi` per term and variable took half of a guided synthesis.
        let mut stack = [0.0; STACK_TABLE];
        let mut heap = Vec::new();
        let table: &mut [f64] = if self.powers.len() <= STACK_TABLE {
            &mut stack[..self.powers.len()]
        } else {
            heap.resize(self.powers.len(), 0.0);
            &mut heap
        };
        for (slot, &(var, exp)) in table.iter_mut().zip(&self.powers) {
            *slot = x[var].powi(exp);
        }
        let mut sum = 0.0;
        for (k, c) in self.coeffs.iter().enumerate() {
            let mut t = *c;
            for f in &self.factors[self.starts[k]..self.starts[k + 1]] {
                t *= match *f {
                    Factor::Var(i) => x[i],
                    Factor::Power(j) => table[j],
                };
            }
            sum += t;
        }
        sum
    }
}

impl Poly {
    /// The polynomial with its coefficients rounded to `f64`, for fast evaluation.
    pub fn to_f64_poly(&self) -> F64Poly {
        let mut coeffs = Vec::with_capacity(self.len());
        let mut powers: Vec<(usize, i32)> = Vec::new();
        let mut factors = Vec::new();
        let mut starts = vec![0];
        for (e, c) in self.terms() {
            coeffs.push(c.to_f64().unwrap_or(f64::NAN));
            for (var, &exp) in e.iter().enumerate() {
                match exp {
                    0 => {}
                    1 => factors.push(Factor::Var(var)),
                    _ => {
                        let key = (var, i32::try_from(exp).unwrap_or(i32::MAX));
                        let j = powers.iter().position(|p| *p == key).unwrap_or_else(|| {
                            powers.push(key);
                            powers.len() - 1
                        });
                        factors.push(Factor::Power(j));
                    }
                }
            }
            starts.push(factors.len());
        }
        F64Poly {
            nvars: self.nvars(),
            coeffs,
            powers,
            factors,
            starts,
        }
    }
}

#[cfg(test)]
mod tests {
    use crate::{Poly, Q};

    /// More distinct powers than fit the stack table, and repeated ones.
    #[test]
    fn large_power_tables_agree_with_the_exact_value() {
        let m = 6;
        let mut terms = Vec::new();
        for v in 0..m {
            for e in 0..=8u32 {
                let mut exps = vec![0; m];
                exps[v] = e;
                exps[(v + 1) % m] = (e + 3) % 5;
                terms.push((exps, Q::new((e as i64 - 4).into(), (v as i64 + 1).into())));
            }
        }
        let p = Poly::from_terms(m, terms);
        let x = [0.9, -1.1, 0.5, 1.3, -0.7, 1.05];
        let fast = p.to_f64_poly().eval(&x);
        let slow = p.eval_f64(&x);
        assert!(
            (fast - slow).abs() <= 1e-12 * slow.abs().max(1.0),
            "{fast} vs {slow}"
        );
        assert!(p.to_f64_poly().powers.len() > super::STACK_TABLE);
    }
}
