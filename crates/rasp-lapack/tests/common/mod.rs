//! Shared by the routine tests: safe wrappers that call the exported
//! symbols exactly as Fortran callers do, and random column-major matrices.
#![allow(dead_code)]

use std::ffi::c_int;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Filler for the rows between a matrix's last row and its leading
/// dimension, so tests can see that nothing writes there.
pub const PAD: f64 = -777.25;

/// A column-major matrix with a leading dimension, as BLAS sees it.
#[derive(Debug, Clone, PartialEq)]
pub struct Mat {
    /// Number of rows.
    pub rows: usize,
    /// Number of columns.
    pub cols: usize,
    /// Leading dimension (>= rows).
    pub ld: usize,
    /// `ld * cols` elements; padding rows hold [`PAD`].
    pub data: Vec<f64>,
}

impl Mat {
    /// A matrix with entries `f(i, j)`.
    pub fn from_fn(rows: usize, cols: usize, ld: usize, f: impl Fn(usize, usize) -> f64) -> Mat {
        let mut data = vec![PAD; ld * cols];
        for j in 0..cols {
            for i in 0..rows {
                data[i + j * ld] = f(i, j);
            }
        }
        Mat {
            rows,
            cols,
            ld,
            data,
        }
    }

    /// A matrix from rows written out row by row, leading dimension `ld`.
    pub fn from_rows(rows: &[&[f64]], ld: usize) -> Mat {
        Mat::from_fn(rows.len(), rows[0].len(), ld, |i, j| rows[i][j])
    }

    /// Entries uniform in [-1, 1).
    pub fn random(rng: &mut ChaCha8Rng, rows: usize, cols: usize, ld: usize) -> Mat {
        let vals: Vec<f64> = (0..rows * cols).map(|_| rng.gen_range(-1.0..1.0)).collect();
        Mat::from_fn(rows, cols, ld, |i, j| vals[i + j * rows])
    }

    /// A random symmetric positive definite matrix, B B^T + n I.
    pub fn random_spd(rng: &mut ChaCha8Rng, n: usize, ld: usize) -> Mat {
        let b = Mat::random(rng, n, n, n);
        Mat::from_fn(n, n, ld, |i, j| {
            (0..n).map(|k| b.at(i, k) * b.at(j, k)).sum::<f64>()
                + if i == j { n as f64 } else { 0.0 }
        })
    }

    /// A random symmetric matrix.
    pub fn random_symmetric(rng: &mut ChaCha8Rng, n: usize, ld: usize) -> Mat {
        let b = Mat::random(rng, n, n, n);
        Mat::from_fn(n, n, ld, |i, j| b.at(i.min(j), i.max(j)))
    }

    /// Entry (i, j).
    pub fn at(&self, i: usize, j: usize) -> f64 {
        self.data[i + j * self.ld]
    }

    /// The padding rows still hold [`PAD`].
    pub fn padding_intact(&self) -> bool {
        (0..self.cols).all(|j| (self.rows..self.ld).all(|i| self.data[i + j * self.ld] == PAD))
    }

    /// The same entries without padding, as an nalgebra matrix.
    pub fn to_na(&self) -> nalgebra::DMatrix<f64> {
        nalgebra::DMatrix::from_fn(self.rows, self.cols, |i, j| self.at(i, j))
    }
}

/// A generator with a fixed seed, so failures reproduce.
pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// Largest entrywise difference between two equally shaped matrices.
pub fn max_diff(a: &nalgebra::DMatrix<f64>, b: &nalgebra::DMatrix<f64>) -> f64 {
    assert_eq!(a.shape(), b.shape());
    a.iter()
        .zip(b.iter())
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

/// Fortran `int` by value, for passing by pointer.
pub fn ci(v: usize) -> c_int {
    c_int::try_from(v).unwrap()
}
