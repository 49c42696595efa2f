//! Facial reduction: exact certificates where no strictly feasible Gram
//! matrix exists.
//!
//! At a tight bound every feasible Gram matrix `Q` of a constraint shares a
//! kernel (for `p - gamma*` with minimiser `x*`, `Q m(x*) = 0`, since
//! `m(x*)^T Q m(x*) = 0` and `Q` is PSD), so rounding `Q` leaves the PSD
//! cone. The constraint is restricted exactly to the face `Q = V W V^T`,
//! `V` a rational basis of the kernel's orthogonal complement, the
//! restricted program is solved again, `W` is rounded, projected exactly
//! onto `{W : m^T V W V^T m = p}` and checked PSD, and the certificate holds
//! `Q = V W V^T` over the original basis (so the verifier needs nothing new).
//!
//! The kernel comes, in this order of preference, from:
//! 1. exact zeros ([`crate::zeros`]): with the free variables fixed at
//!    their rationalised values, the point read from the moment matrix and
//!    the rational zeros at infinity (two variables), each confirmed by
//!    exact evaluation, with the derivative vectors the Hessian's kernel
//!    gives; this face is provably shared by every Gram matrix;
//! 2. the numerical range of the top-degree block;
//! 3. the numerical near-kernel of `Q` (or `W` in later rounds), read as a
//!    rational space by continued fractions (range or kernel, whichever has
//!    fewer vectors). A wrong guess here can only make the exact check fail.
//!
//! The interior-point solver resolves singular directions only to about the
//! square root of its tolerance (on Goldstein-Price, kernel vectors came out
//! with errors near 10^-3), which is why exact zeros come first. A kernel
//! without a rational basis at the given denominators is reported as such:
//! the face, hence possibly every certificate on it, may be irrational.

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
    /// How close (relative) the rational entry must be to the numerical one;
    /// a denominator `q` also needs `10^-3 / q^2`.
    pub match_tol: f64,
}

impl Default for FaceOptions {
    fn default() -> FaceOptions {
        FaceOptions {
            kernel_tol: 1e-6,
            max_denominator: 10_000,
            match_tol: 1e-3,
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

/// The first continued-fraction convergent `p/q` of `x` with `q <= max_den`
/// within `tol` (relative) and within `10^-3 / q^2` of `x`.
pub(crate) fn rationalize(x: f64, max_den: u64, tol: f64) -> Option<Q> {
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
        let err = (x - h1 as f64 / k1 as f64).abs();
        // A true rational shows as a convergent far closer than the
        // 1 / q^2 every real number has: ask for 10^-3 / q^2.
        if err <= tol * x.abs().max(1.0) && err <= 1e-3 / (k1 as f64 * k1 as f64) {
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

/// Rational rows in reduced row echelon form spanning, to `opts.match_tol`,
/// the same space as the numerical `rows` (complete pivoting, then each
/// entry replaced by a continued-fraction convergent); the failing entry
/// when one has no close rational.
fn rational_span(mut a: Vec<Vec<f64>>, opts: &FaceOptions) -> Result<Vec<Vec<Q>>, f64> {
    let d = a.len();
    let n = a.first().map_or(0, |r| r.len());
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
    Ok(exact)
}

/// Exact reduced row echelon form: the nonzero rows and their pivot columns.
fn exact_rref(mut a: Vec<Vec<Q>>) -> (Vec<Vec<Q>>, Vec<usize>) {
    let n = a.first().map_or(0, |r| r.len());
    let mut pivots = Vec::new();
    let mut top = 0;
    for col in 0..n {
        let Some(p) = (top..a.len()).find(|&i| !a[i][col].is_zero()) else {
            continue;
        };
        a.swap(top, p);
        let piv = a[top][col].clone();
        for x in a[top].iter_mut() {
            *x /= &piv;
        }
        let row = a[top].clone();
        for (i, other) in a.iter_mut().enumerate() {
            if i != top && !other[col].is_zero() {
                let f = other[col].clone();
                for (x, y) in other.iter_mut().zip(&row) {
                    *x -= &f * y;
                }
            }
        }
        pivots.push(col);
        top += 1;
    }
    a.truncate(top);
    (a, pivots)
}

/// Columns (`n` by `n - rank`) spanning the vectors orthogonal to every row.
fn null_space(rows: Vec<Vec<Q>>, n: usize) -> Vec<Vec<Q>> {
    let (r, pivots) = exact_rref(rows);
    let free: Vec<usize> = (0..n).filter(|j| !pivots.contains(j)).collect();
    let mut v = vec![vec![Q::zero(); free.len()]; n];
    for (c, &f) in free.iter().enumerate() {
        v[f][c] = Q::from_integer(1.into());
        for (row, &p) in r.iter().zip(&pivots) {
            v[p][c] = -row[f].clone();
        }
    }
    v
}

/// Vectors spanning the orthogonal complement of the rows.
pub(crate) fn null_space_cols(rows: Vec<Vec<Q>>, n: usize) -> Vec<Vec<Q>> {
    let v = null_space(rows, n);
    let k = v.first().map_or(0, |r| r.len());
    (0..k)
        .map(|c| v.iter().map(|r| r[c].clone()).collect())
        .collect()
}

/// Columns spanning the same space as the rows.
fn transpose(rows: &[Vec<Q>], n: usize) -> Vec<Vec<Q>> {
    (0..n)
        .map(|i| rows.iter().map(|r| r[i].clone()).collect())
        .collect()
}

/// Eigenvectors of the eigenvalues below (`small`) or above the threshold, as rows.
fn eigen_rows(m: &[Vec<f64>], tol: f64) -> (Vec<Vec<f64>>, Vec<Vec<f64>>) {
    let (vals, vecs) = sym_eigen(m);
    let top = vals.last().copied().unwrap_or(0.0).max(f64::MIN_POSITIVE);
    let row = |c: usize| vecs.iter().map(|r| r[c]).collect::<Vec<f64>>();
    let (mut small, mut big) = (Vec::new(), Vec::new());
    for (c, &l) in vals.iter().enumerate() {
        if l <= tol * top {
            small.push(row(c));
        } else {
            big.push(row(c));
        }
    }
    (small, big)
}

/// Rational columns spanning the face of the numerical PSD `m`: its range
/// read from whichever of the range and the near-kernel has fewer
/// vectors; `None` when `m` has no near-kernel.
fn numerical_face(m: &[Vec<f64>], opts: &FaceOptions) -> Result<Option<Vec<Vec<Q>>>, f64> {
    let n = m.len();
    let (small, big) = eigen_rows(m, opts.kernel_tol);
    if small.is_empty() {
        return Ok(None);
    }
    if big.len() <= small.len() {
        let range = rational_span(big, opts)?;
        let (range, _) = exact_rref(range);
        return Ok(Some(transpose(&range, n)));
    }
    Ok(Some(null_space(rational_span(small, opts)?, n)))
}

/// The value a free variable is fixed to on a face: its nearest rational
/// of small denominator when that is within 10^-7 (relative), else its
/// rounding to 1/10^4.
pub(crate) fn fixed_value(x: f64) -> Option<Q> {
    rationalize(x, 10_000, 1e-7).or_else(|| rasp_poly::q_from_f64_rounded(x, 10_000))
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
    /// Faces from exact zeros hold on the slice where the free variables
    /// take their rationalised values ([`SosProgram::certify_on_faces`]
    /// fixes them first). Constraints without a near-kernel are left alone.
    pub fn restrict_to_faces(
        &mut self,
        sol: &Solution,
        opts: &FaceOptions,
    ) -> Result<Vec<FaceReport>, FaceError> {
        let mut reports = Vec::new();
        for k in 0..self.sos.len() {
            let irrational =
                |value: f64, c: &crate::program::SosConstraint| FaceError::Irrational {
                    constraint: c.name.clone(),
                    value,
                    max_denominator: opts.max_denominator,
                };
            let c = &self.sos[k];
            let v = match (&c.face, sol.face_grams.get(k).and_then(|w| w.as_ref())) {
                (Some(v0), Some(w)) => {
                    if w.iter().flatten().any(|x| !x.is_finite()) {
                        return Err(FaceError::NotSolved);
                    }
                    match numerical_face(w, opts).map_err(|x| irrational(x, c))? {
                        Some(v1) => mat_mul(v0, &v1),
                        None => continue,
                    }
                }
                (Some(_), None) => return Err(FaceError::NotSolved),
                (None, _) => match self.first_face(k, sol, opts)? {
                    Some(v) => v,
                    None => continue,
                },
            };
            let mut v = v;
            integral_columns(&mut v);
            let c = &mut self.sos[k];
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

    /// The first face of SOS constraint `k`, from exact kernel vectors where
    /// they exist: `m(x*)` for a point `x*` read from the moment matrix (the
    /// column of 1) with `p(x*) = 0` exactly, once the free variables are
    /// fixed ([`fixed_value`]); and, at infinity, the kernel of the
    /// top-degree block (which must represent `p`'s top-degree part alone),
    /// read from its numerical range. Otherwise the numerical face of `Q`.
    fn first_face(
        &self,
        k: usize,
        sol: &Solution,
        opts: &FaceOptions,
    ) -> Result<Option<Vec<Vec<Q>>>, FaceError> {
        let c = &self.sos[k];
        let n = c.basis.len();
        let q = sol.sos_grams.get(k).ok_or(FaceError::NotSolved)?;
        if n == 0 {
            return Ok(None);
        }
        if q.iter().flatten().any(|x| !x.is_finite()) {
            return Err(FaceError::NotSolved);
        }
        let irrational = |value: f64| FaceError::Irrational {
            constraint: c.name.clone(),
            value,
            max_denominator: opts.max_denominator,
        };
        if let Some(p) = self.fixed_poly(k, sol) {
            let points = self.zero_candidates(k, sol, &p);
            let rows = crate::zeros::zero_kernel(&p, &c.basis, &points);
            if !rows.is_empty() {
                return Ok(Some(null_space(rows, n)));
            }
        }
        let mut rows: Vec<Vec<Q>> = Vec::new();
        let deg = |m: &[u32]| m.iter().sum::<u32>();
        let d = c.basis.iter().map(|m| deg(m)).max().unwrap_or(0);
        let top: Vec<usize> = (0..n).filter(|&i| deg(&c.basis[i]) == d).collect();
        if d > 0 && top.len() < n {
            let block: Vec<Vec<f64>> = top
                .iter()
                .map(|&i| top.iter().map(|&j| q[i][j]).collect())
                .collect();
            if let Some(u) = numerical_face(&block, opts).map_err(irrational)? {
                // Kernel of the top block: orthogonal to the columns of u.
                let range = transpose(&u, u.first().map_or(0, |r| r.len()));
                for kv in null_space_cols(range, top.len()) {
                    let mut row = vec![Q::zero(); n];
                    for (x, &i) in kv.into_iter().zip(&top) {
                        row[i] = x;
                    }
                    rows.push(row);
                }
            }
        }
        if rows.is_empty() {
            return numerical_face(q, opts).map_err(irrational);
        }
        Ok(Some(null_space(rows, n)))
    }

    /// SOS constraint `k`'s polynomial with its free variables fixed
    /// ([`fixed_value`]), when it has no other decision variables.
    fn fixed_poly(&self, k: usize, sol: &Solution) -> Option<rasp_poly::Poly> {
        let c = &self.sos[k];
        let mut values = vec![Q::zero(); self.vars.len()];
        for v in c.p.vars() {
            if self.vars[v.0].kind != crate::program::VarKind::Free {
                return None;
            }
            values[v.0] = fixed_value(sol.value(v))?;
        }
        c.p.eval(&values)
    }

    /// Candidate zeros of constraint `k`'s polynomial `p`: the point the
    /// moment matrix's column of 1 gives, and `p`'s zeros at infinity.
    fn zero_candidates(&self, k: usize, sol: &Solution, p: &rasp_poly::Poly) -> Vec<Vec<Q>> {
        let c = &self.sos[k];
        let nv = self.nvars;
        let mut out = crate::zeros::zeros_at_infinity(p);
        let find = |e: &[u32]| c.basis.iter().position(|b| b.as_slice() == e);
        let m = sol.moment_matrices.get(k);
        if let (Some(m), Some(i0)) = (m, find(&vec![0; nv])) {
            let x: Option<Vec<f64>> = (0..nv)
                .map(|j| {
                    let mut e = vec![0; nv];
                    e[j] = 1;
                    Some(m[i0][find(&e)?] / m[i0][i0])
                })
                .collect();
            if let Some(z) = x.as_deref().and_then(crate::zeros::affine_candidate) {
                out.push(z);
            }
        }
        out
    }
}

/// Rounds of facial reduction [`SosProgram::certify_on_faces`] tries.
pub const FACE_ROUNDS: usize = 4;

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
        // The free variables of the SOS constraints are fixed (a face is
        // a face of the slice at the bound, not of the whole program).
        let mut free: Vec<crate::expr::Var> = self
            .sos
            .iter()
            .flat_map(|c| c.p.vars())
            .filter(|v| self.vars[v.0].kind == crate::program::VarKind::Free)
            .collect();
        free.sort();
        free.dedup();
        let mut rounded = Vec::new();
        for v in free {
            if rationalize(sol.value(v), 10_000, 1e-7).is_none() {
                rounded.push(format!("{} = {}", self.vars[v.0].name, sol.value(v)));
            }
            let value = fixed_value(sol.value(v))
                .ok_or_else(|| NumericalOnly::Face(format!("variable #{} has no value", v.0)))?;
            prog.add_eq(v, crate::expr::LinExpr::constant(value))
                .map_err(|e| NumericalOnly::Face(e.to_string()))?;
        }
        let mut sol = sol.clone();
        let mut faces = Vec::new();
        for _ in 0..FACE_ROUNDS {
            let step = match prog.restrict_to_faces(&sol, face) {
                Ok(step) if !step.is_empty() => step,
                Ok(_) => break,
                Err(e) => {
                    last = NumericalOnly::Face(e.to_string());
                    break;
                }
            };
            faces.extend(step);
            sol = match prog.solve(solve) {
                Ok(sol) => sol,
                Err(e) => {
                    last = NumericalOnly::Face(format!("solving on the face: {e}"));
                    break;
                }
            };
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
        if rounded.is_empty() {
            return Err(last);
        }
        Err(NumericalOnly::Face(format!(
            "{} has no rational value of small denominator, so an exact certificate at this value may not exist (the bound may be irrational); {last}",
            rounded.join(", ")
        )))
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
        let ker = [vec![s], vec![0.0], vec![-s]];
        let rows = rational_span(
            vec![ker.iter().map(|r| r[0]).collect()],
            &FaceOptions::default(),
        )
        .unwrap();
        let mut v = null_space(rows, 3);
        integral_columns(&mut v);
        for c in 0..2 {
            let dot = &v[0][c] - &v[2][c];
            assert!(dot.is_zero(), "{v:?}");
        }
        assert_eq!(v.len(), 3);
        assert_eq!(v[0].len(), 2);
    }
}
