//! Reading the dual: minimiser extraction from a lower-bound problem's
//! moment matrix.
//!
//! For `max gamma s.t. p - gamma = m^T Q m, Q PSD`, the dual is
//! `min L(p) s.t. L(1) = 1, M = L(m m^T) PSD` over linear functionals `L`;
//! [`crate::Solution::moment_matrices`] holds `M`. When `p` has a unique
//! global minimiser `x*` and the bound is exact, the optimal `L` is the
//! evaluation at `x*`, so `M = m(x*) m(x*)^T` has rank one and `x*` is read
//! off the entries of the degree-one monomials.

use crate::program::{SosId, SosProgram};
use crate::solution::Solution;
use thiserror::Error;

/// Why no minimiser could be read from a moment matrix.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum ExtractError {
    /// The constraint's basis lacks `1` or some `x_i`.
    #[error("the Gram basis lacks the monomial 1 or a degree-one monomial")]
    NoLinearMonomials,
    /// No such constraint, or no finite moments (the solve did not succeed).
    #[error("no finite moment matrix for this constraint")]
    NoMoments,
    /// The moment matrix is not numerically rank one (several minimisers, or
    /// a relaxation that is not exact).
    #[error("the moment matrix is not rank one (relative distance {distance:e})")]
    NotRankOne {
        /// `|M - u u^T / M_00| / |M|` in the Frobenius norm, `u` the column of `1`.
        distance: f64,
    },
}

impl Solution {
    /// The minimiser a rank-one moment matrix of SOS constraint `id`
    /// describes, when its relative distance to rank one is at most `tol`.
    pub fn minimizer(
        &self,
        prog: &SosProgram,
        id: SosId,
        tol: f64,
    ) -> Result<Vec<f64>, ExtractError> {
        let basis = prog.sos_basis(id).ok_or(ExtractError::NoMoments)?;
        let m = self
            .moment_matrices
            .get(id.0)
            .ok_or(ExtractError::NoMoments)?;
        let n = prog.nvars();
        let find = |e: &[u32]| basis.iter().position(|b| b.as_slice() == e);
        let i0 = find(&vec![0; n]).ok_or(ExtractError::NoLinearMonomials)?;
        let lin: Vec<usize> = (0..n)
            .map(|k| {
                let mut e = vec![0; n];
                e[k] = 1;
                find(&e)
            })
            .collect::<Option<_>>()
            .ok_or(ExtractError::NoLinearMonomials)?;
        let m00 = m[i0][i0];
        if !m.iter().flatten().all(|x| x.is_finite()) || m00 <= 0.0 {
            return Err(ExtractError::NoMoments);
        }
        let (mut off, mut norm) = (0.0, 0.0);
        for (i, row) in m.iter().enumerate() {
            for (j, &x) in row.iter().enumerate() {
                let r = x - m[i][i0] * m[j][i0] / m00;
                off += r * r;
                norm += x * x;
            }
        }
        let distance = (off / norm).sqrt();
        if distance > tol {
            return Err(ExtractError::NotRankOne { distance });
        }
        Ok(lin.iter().map(|&k| m[i0][k] / m00).collect())
    }
}
