//! Facial reduction: exact certificates where no strictly feasible Gram
//! matrix exists.
//!
//! At a tight bound every feasible Gram matrix `Q` of a constraint shares a
//! kernel (for `p - gamma*` with minimiser `x*`, `Q m(x*) = 0`, since
//! `m(x*)^T Q m(x*) = 0` and `Q` is PSD), so rounding `Q` leaves the PSD
//! cone. The interior-point answer lies in the relative interior of the
//! optimal face, so its near-kernel (eigenvalues below a threshold) is that
//! common kernel. When the kernel has a rational basis (reconstructed from
//! the numerical one by continued fractions), the constraint is restricted
//! exactly to `Q = V W V^T` with `V` a rational basis of the kernel's
//! orthogonal complement; the restricted program is solved again, `W` is
//! rounded, projected exactly onto `{W : m^T V W V^T m = p}` and checked PSD,
//! and the certificate holds `Q = V W V^T` over the original basis.
//! A kernel without a rational basis at the given denominators is
//! reported as such: the face, hence possibly every certificate, is irrational.

use crate::certificate::Certificate;
use crate::certify::{CertifyOptions, NumericalOnly};
use crate::cone::Shape;
use crate::eig::sym_eigen;
use crate::program::SosProgram;
use crate::solution::Solution;
use crate::solve::SolveOptions;
use num_integer::Integer;
use num_traits::{Signed, ToPrimitive, Zero};
use rasp_poly::Q;
use std::sync::Arc;
use thiserror::Error;

/// Thresholds of [`SosProgram::restrict_to_faces`].
#[derive(Clone, Debug, PartialEq)]
pub struct FaceOptions {
    /// An eigenvalue at most `kernel_tol` times the largest is taken as zero.
    pub kernel_tol: f64,
    /// Largest denominator of a kernel vector entry (after reduction to
    /// row echelon form).
    pub max_denominator: u64,
    /// How close the rational entry must be to the numerical one.
    pub match_tol: f64,
}

impl Default for FaceOptions {
    fn default() -> FaceOptions {
        FaceOptions {
            kernel_tol: 1e-6,
            max_denominator: 10_000,
            match_tol: 1e-5,
        }
    }
}

/// What facial reduction did to one SOS constraint.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct FaceReport {
    /// The constraint's name.
    pub constraint: String,
    /// Side of its Gram matrix (the basis size).
    pub side: usize,
    /// Side of the face's `W` after this step.
    pub face_side: usize,
}

/// Why no face could be taken.
#[derive(Clone, Debug, PartialEq, Error)]
pub enum FaceError {
    /// The solution has no finite Gram matrix (not solved).
    #[error("no finite Gram matrix to read a face from")]
    NotSolved,
    /// The near-kernel has no rational basis within the denominators.
    #[error(
        "SOS constraint {constraint}: its Gram matrix's near-kernel has no rational basis with denominators up to {max_denominator} (entry {value}); the face, and any exact certificate on it, may be irrational"
    )]
    Irrational {
        /// Which constraint.
        constraint: String,
        /// The entry that has no close rational.
        value: f64,
        /// The denominator bound tried.
        max_denominator: u64,
    },
}

/// The rational with denominator at most `max_den` nearest `x` among the
/// continued-fraction convergents, if one lies within `tol`.
fn rationalize(x: f64, max_den: u64, tol: f64) -> Option<Q> {
    if x.abs() <= tol {
        return Some(Q::zero());
    }
    let (mut h0, mut h1) = (0i128, 1i128);
    let (mut k0, mut k1) = (1i128, 0i128);
    let mut r = x;
    for _ in 0..64 {
        let a = r.floor();
        let ai = a as i128;
        let (h2, k2) = (ai * h1 + h0, ai * k1 + k0);
        if k2 > max_den as i128 {
            break;
        }
        (h0, h1, k0, k1) = (h1, h2, k1, k2);
        if (x - h1 as f64 / k1 as f64).abs() <= tol * x.abs().max(1.0) {
            return Some(Q::new(h1.into(), k1.into()));
        }
        let frac = r - a;
        if frac.abs() < 1e-300 {
            break;
        }
        r = 1.0 / frac;
    }
    None
}

/// A rational basis (columns, `n` by `n - d`) of the orthogonal complement
/// of the numerical kernel `ker` (columns, `n` by `d`).
fn complement(ker: &[Vec<f64>], d: usize, opts: &FaceOptions) -> Result<Vec<Vec<Q>>, f64> {
    let n = ker.len();
    // Rows of K^T to reduced row echelon form with complete pivoting.
    let mut a: Vec<Vec<f64>> = (0..d)
        .map(|c| (0..n).map(|r| ker[r][c]).collect())
        .collect();
    let mut pivots = Vec::with_capacity(d);
    for r in 0..d {
        let Some((pr, pc)) = (r..d)
            .flat_map(|i| (0..n).map(move |j| (i, j)))
            .filter(|(_, j)| !pivots.contains(j))
            .max_by(|&(i, j), &(k, l)| a[i][j].abs().total_cmp(&a[k][l].abs()))
        else {
            break;
        };
        a.swap(r, pr);
        let piv = a[r][pc];
        for x in a[r].iter_mut() {
            *x /= piv;
        }
        let row = a[r].clone();
        for (i, other) in a.iter_mut().enumerate() {
            if i != r {
                let f = other[pc];
                for (x, y) in other.iter_mut().zip(&row) {
                    *x -= f * y;
                }
            }
        }
        pivots.push(pc);
    }
    let mut exact = vec![vec![Q::zero(); n]; pivots.len()];
    for (r, row) in a.iter().take(pivots.len()).enumerate() {
        for (j, &x) in row.iter().enumerate() {
            exact[r][j] = if pivots.contains(&j) {
                Q::from_integer(i64::from(pivots[r] == j).into())
            } else {
                rationalize(x, opts.max_denominator, opts.match_tol).ok_or(x)?
            };
        }
    }
    let free: Vec<usize> = (0..n).filter(|j| !pivots.contains(j)).collect();
    let mut v = vec![vec![Q::zero(); free.len()]; n];
    for (c, &f) in free.iter().enumerate() {
        v[f][c] = Q::from_integer(1.into());
        for (r, &p) in pivots.iter().enumerate() {
            v[p][c] = -exact[r][f].clone();
        }
    }
    Ok(v)
}

/// Scales each column of `v` to integers with coprime entries (the face is
/// the same; shorter numbers in the certificate).
fn integral_columns(v: &mut [Vec<Q>]) {
    let cols = v.first().map_or(0, |r| r.len());
    for c in 0..cols {
        let lcm = v
            .iter()
            .fold(num_bigint::BigInt::from(1), |l, r| l.lcm(r[c].denom()));
        let g = v
            .iter()
            .map(|r| (&r[c] * Q::from_integer(lcm.clone())).to_integer())
            .fold(num_bigint::BigInt::zero(), |g, x| g.gcd(&x));
        if g.is_zero() {
            continue;
        }
        let s = Q::new(lcm, g.abs());
        for r in v.iter_mut() {
            r[c] = &r[c] * &s;
        }
    }
}

fn mat_mul(a: &[Vec<Q>], b: &[Vec<Q>]) -> Vec<Vec<Q>> {
    let k = b.first().map_or(0, |r| r.len());
    a.iter()
        .map(|row| {
            (0..k)
                .map(|j| {
                    row.iter()
                        .zip(b)
                        .filter(|(x, _)| !x.is_zero())
                        .fold(Q::zero(), |s, (x, br)| s + x * &br[j])
                })
                .collect()
        })
        .collect()
}

pub(crate) fn to_f64(v: &[Vec<Q>]) -> Vec<Vec<f64>> {
    v.iter()
        .map(|r| r.iter().map(|x| x.to_f64().unwrap_or(f64::NAN)).collect())
        .collect()
}

impl SosProgram {
    /// Restricts every SOS constraint whose Gram matrix in `sol` has a
    /// near-kernel to the face it spans (composing with a face taken
    /// before); solve the program again, then [`SosProgram::certify`].
    /// Constraints without a near-kernel are left alone.
    pub fn restrict_to_faces(
        &mut self,
        sol: &Solution,
        opts: &FaceOptions,
    ) -> Result<Vec<FaceReport>, FaceError> {
        let mut reports = Vec::new();
        for (k, c) in self.sos.iter_mut().enumerate() {
            // The matrix the solver kept PSD: W on a face, Q otherwise.
            let m = match (&c.face, sol.face_grams.get(k).and_then(|w| w.as_ref())) {
                (Some(_), Some(w)) => w,
                (Some(_), None) => return Err(FaceError::NotSolved),
                (None, _) => sol.sos_grams.get(k).ok_or(FaceError::NotSolved)?,
            };
            if m.iter().flatten().any(|x| !x.is_finite()) {
                return Err(FaceError::NotSolved);
            }
            if m.is_empty() {
                continue;
            }
            let (vals, vecs) = sym_eigen(m);
            let top = vals.last().copied().unwrap_or(0.0).max(f64::MIN_POSITIVE);
            let d = vals.iter().filter(|&&l| l <= opts.kernel_tol * top).count();
            if d == 0 {
                continue;
            }
            let ker: Vec<Vec<f64>> = vecs.iter().map(|r| r[..d].to_vec()).collect();
            let mut v = complement(&ker, d, opts).map_err(|value| FaceError::Irrational {
                constraint: c.name.clone(),
                value,
                max_denominator: opts.max_denominator,
            })?;
            integral_columns(&mut v);
            let v = match &c.face {
                Some(v0) => mat_mul(v0, &v),
                None => v,
            };
            let face_side = v.first().map_or(0, |r| r.len());
            c.shape = Shape::Face(Arc::new(to_f64(&v)));
            c.face = Some(Arc::new(v));
            reports.push(FaceReport {
                constraint: c.name.clone(),
                side: c.basis.len(),
                face_side,
            });
        }
        Ok(reports)
    }
}

/// Rounds of facial reduction [`SosProgram::certify_on_faces`] tries.
pub const FACE_ROUNDS: usize = 3;

/// A certificate found by [`SosProgram::certify_on_faces`].
#[derive(Clone, Debug)]
pub struct BoundaryCertificate {
    /// The exact certificate (Gram matrices over the original bases).
    pub certificate: Certificate,
    /// The program as restricted to the faces (equal to the input when no face was needed).
    pub program: SosProgram,
    /// Each restriction made, in order.
    pub faces: Vec<FaceReport>,
}

impl SosProgram {
    /// [`SosProgram::certify`], and when rounding fails, up to
    /// [`FACE_ROUNDS`] rounds of: restrict to the faces of `sol`'s Gram
    /// matrices, solve again with `solve`, certify.
    pub fn certify_on_faces(
        &self,
        sol: &Solution,
        solve: &SolveOptions,
        face: &FaceOptions,
        certify: &CertifyOptions,
    ) -> Result<BoundaryCertificate, NumericalOnly> {
        let mut last = match self.certify(sol, certify) {
            Ok(certificate) => {
                return Ok(BoundaryCertificate {
                    certificate,
                    program: self.clone(),
                    faces: Vec::new(),
                });
            }
            Err(NumericalOnly::Failed(f)) => NumericalOnly::Failed(f),
            Err(e) => return Err(e),
        };
        let mut prog = self.clone();
        let mut sol = sol.clone();
        let mut faces = Vec::new();
        for _ in 0..FACE_ROUNDS {
            let step = prog
                .restrict_to_faces(&sol, face)
                .map_err(|e| NumericalOnly::Face(e.to_string()))?;
            if step.is_empty() {
                break;
            }
            faces.extend(step);
            sol = prog
                .solve(solve)
                .map_err(|e| NumericalOnly::Face(format!("solving on the face: {e}")))?;
            match prog.certify(&sol, certify) {
                Ok(certificate) => {
                    return Ok(BoundaryCertificate {
                        certificate,
                        program: prog,
                        faces,
                    });
                }
                Err(e) => last = e,
            }
        }
        Err(last)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn convergents() {
        assert_eq!(
            rationalize(2.0 / 3.0, 100, 1e-9),
            Some(Q::new(2.into(), 3.into()))
        );
        assert_eq!(
            rationalize(-16.0 / 81.0 + 1e-8, 100, 1e-6),
            Some(Q::new((-16).into(), 81.into()))
        );
        assert_eq!(rationalize(std::f64::consts::SQRT_2, 100, 1e-9), None);
        assert_eq!(rationalize(1e-9, 100, 1e-6), Some(Q::zero()));
    }

    #[test]
    fn complement_of_a_rational_kernel() {
        // Kernel spanned by (1, 0, -1) / sqrt 2: complement (1, 0, 1), (0, 1, 0).
        let s = std::f64::consts::FRAC_1_SQRT_2;
        let ker = vec![vec![s], vec![0.0], vec![-s]];
        let mut v = complement(&ker, 1, &FaceOptions::default()).unwrap();
        integral_columns(&mut v);
        for c in 0..2 {
            let dot = &v[0][c] - &v[2][c];
            assert!(dot.is_zero(), "{v:?}");
        }
        assert_eq!(v.len(), 3);
        assert_eq!(v[0].len(), 2);
    }
}
