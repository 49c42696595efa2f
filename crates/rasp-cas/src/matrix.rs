//! Matrices of DAG ids: product, determinant, solve and inverse, built
//! without expansion.

use std::collections::HashMap;

use crate::cas::Cas;
use crate::error::CasError;
use crate::node::Id;
use crate::zero::ZeroConfig;

/// A dense matrix of expression ids, row-major.
pub type Matrix = Vec<Vec<Id>>;

/// Largest size for the cofactor determinant (it memoises `2^m` minors).
pub const MAX_DET_SIZE: usize = 16;

impl Cas {
    /// `a * b`.
    #[allow(clippy::needless_range_loop)] // index loops read like the formula
    pub fn mat_mul(&mut self, a: &Matrix, b: &Matrix) -> Result<Matrix, CasError> {
        let inner = b.len();
        let cols = b.first().map_or(0, |r| r.len());
        if a.iter().any(|r| r.len() != inner) || b.iter().any(|r| r.len() != cols) {
            return Err(CasError::Shape(format!(
                "{}x{} times {}x{}",
                a.len(),
                a.first().map_or(0, |r| r.len()),
                inner,
                cols
            )));
        }
        let mut out = Vec::with_capacity(a.len());
        for row in a {
            let mut r = Vec::with_capacity(cols);
            for j in 0..cols {
                let terms: Vec<Id> = (0..inner).map(|k| self.mul(row[k], b[k][j])).collect();
                r.push(self.sum(&terms));
            }
            out.push(r);
        }
        Ok(out)
    }

    /// `det a` by cofactor expansion along rows, sharing every minor (no
    /// division, so it is exact wherever the entries are defined).
    pub fn det(&mut self, a: &Matrix) -> Result<Id, CasError> {
        let m = a.len();
        if a.iter().any(|r| r.len() != m) {
            return Err(CasError::Shape("determinant of a non-square matrix".into()));
        }
        if m > MAX_DET_SIZE {
            return Err(CasError::TooLarge(format!(
                "determinant of a {m}x{m} matrix"
            )));
        }
        if m == 0 {
            return Ok(self.one());
        }
        // minors[cols] = det of the last |cols| rows restricted to cols.
        let mut minors: HashMap<u32, Id> = HashMap::new();
        minors.insert(0, self.one());
        for size in 1..=m {
            let row = m - size;
            for mask in 0u32..(1u32 << m) {
                if mask.count_ones() as usize != size {
                    continue;
                }
                let mut terms = Vec::new();
                let mut sign = 1i64;
                for j in 0..m {
                    if mask & (1 << j) == 0 {
                        continue;
                    }
                    let rest = minors[&(mask & !(1 << j))];
                    let t = self.mul(a[row][j], rest);
                    terms.push(if sign > 0 { t } else { self.neg(t) });
                    sign = -sign;
                }
                let d = self.sum(&terms);
                minors.insert(mask, d);
            }
        }
        Ok(minors[&((1u32 << m) - 1)])
    }

    /// Solves `a x = b` by Gaussian elimination on DAG nodes; pivots are the
    /// first entries of their column that the zero test finds nonzero.
    pub fn solve(&mut self, a: &Matrix, b: &[Id]) -> Result<Vec<Id>, CasError> {
        let cols: Matrix = b.iter().map(|&x| vec![x]).collect();
        let x = self.solve_many(a, &cols)?;
        Ok(x.into_iter().map(|r| r[0]).collect())
    }

    /// `a^-1` by Gauss-Jordan elimination on DAG nodes.
    pub fn inverse(&mut self, a: &Matrix) -> Result<Matrix, CasError> {
        let m = a.len();
        let eye: Matrix = (0..m)
            .map(|i| {
                (0..m)
                    .map(|j| if i == j { self.one() } else { self.zero() })
                    .collect()
            })
            .collect();
        self.solve_many(a, &eye)
    }

    /// Solves `a X = b` for a matrix right-hand side.
    #[allow(clippy::needless_range_loop)] // row operations read best with indices
    pub fn solve_many(&mut self, a: &Matrix, b: &Matrix) -> Result<Matrix, CasError> {
        let m = a.len();
        if a.iter().any(|r| r.len() != m) || b.len() != m {
            return Err(CasError::Shape(format!(
                "solve with a {}x{} matrix and {} right-hand rows",
                m,
                a.first().map_or(0, |r| r.len()),
                b.len()
            )));
        }
        let k = b.first().map_or(0, |r| r.len());
        let mut w: Matrix = a
            .iter()
            .zip(b)
            .map(|(r, s)| r.iter().chain(s).copied().collect())
            .collect();
        let cfg = ZeroConfig::default();
        for col in 0..m {
            let cands: Vec<Id> = (col..m).map(|r| w[r][col]).collect();
            let verdicts = self.zero_test_many(&cands, &cfg);
            let Some(off) = verdicts.iter().position(|v| v.is_nonzero()) else {
                return Err(CasError::Singular(format!(
                    "no nonzero pivot in column {}",
                    col + 1
                )));
            };
            w.swap(col, col + off);
            let inv = self.recip(w[col][col]);
            for j in col..m + k {
                w[col][j] = self.mul(w[col][j], inv);
            }
            for r in 0..m {
                if r == col || w[r][col] == self.zero() {
                    continue;
                }
                let f = w[r][col];
                for j in col..m + k {
                    let t = self.mul(f, w[col][j]);
                    w[r][j] = self.sub(w[r][j], t);
                }
            }
        }
        Ok(w.into_iter().map(|r| r[m..].to_vec()).collect())
    }
}
