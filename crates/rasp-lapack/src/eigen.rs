//! `dsyevr_`: eigenvalues, and optionally eigenvectors, of a symmetric matrix
//! given by one triangle, on nalgebra's `SymmetricEigen`.

use std::ffi::{c_char, c_int};

use nalgebra::{DMatrix, SymmetricEigen, SymmetricTridiagonal};

use crate::ffi::{
    BadArg, INTERNAL_ERROR_INFO, Uplo, dim, flag, int, lapack_guard, lead, real, report_size,
    require_finite_triangle, span, view, view_mut,
};

/// INFO for "the iteration did not converge" (LAPACK's "internal error").
const NO_CONVERGENCE: c_int = 1;

/// Which eigenvalues RANGE asks for.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Range {
    /// 'A': all of them.
    All,
    /// 'V': those in the half-open interval (vl, vu].
    Values(f64, f64),
    /// 'I': the il-th through iu-th smallest, 1-based.
    Indices(usize, usize),
}

/// The workspace sizes LAPACK documents as minimal, max(1, 26 N) reals and
/// max(1, 10 N) integers; the Rust implementation allocates its own scratch,
/// so these are only checked, never used.
fn workspace(n: usize) -> (i64, i64) {
    let n = n as i64;
    ((26 * n).max(1), (10 * n).max(1))
}

/// Selected eigenvalues of a symmetric matrix, ascending, with optional
/// eigenvectors (the columns of the second field, same order).
fn eigen(
    sym: DMatrix<f64>,
    range: Range,
    vectors: bool,
) -> Result<(Vec<f64>, Option<DMatrix<f64>>), c_int> {
    let n = sym.nrows();
    let (values, vecs) = if vectors {
        // nalgebra counts QR sweeps over all subproblems; a few per
        // eigenvalue is typical, so this only stops a non-convergence.
        let max_sweeps = 100 * n + 1000;
        let eig = SymmetricEigen::try_new(sym, f64::EPSILON, max_sweeps).ok_or(NO_CONVERGENCE)?;
        (eig.eigenvalues.as_slice().to_vec(), Some(eig.eigenvectors))
    } else {
        (eigenvalues_only(sym)?, None)
    };
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&i, &j| values[i].total_cmp(&values[j]));
    let chosen: Vec<usize> = match range {
        Range::All => order,
        Range::Indices(il, iu) => order[il - 1..iu].to_vec(),
        Range::Values(vl, vu) => order
            .into_iter()
            .filter(|&i| vl < values[i] && values[i] <= vu)
            .collect(),
    };
    let vecs = vecs.map(|v| v.select_columns(&chosen));
    Ok((chosen.iter().map(|&i| values[i]).collect(), vecs))
}

/// Eigenvalues (unordered) without the cost of accumulating eigenvectors,
/// which nalgebra offers only with an unbounded iteration: Householder
/// tridiagonalisation, then [`tridiagonal_ql`].
fn eigenvalues_only(mut sym: DMatrix<f64>) -> Result<Vec<f64>, c_int> {
    // Scaling to entries of at most 1 keeps huge or tiny inputs from
    // overflowing or underflowing in the reduction.
    let scale = sym.amax();
    if scale == 0.0 {
        return Ok(vec![0.0; sym.nrows()]);
    }
    sym /= scale;
    let (diag, off) = SymmetricTridiagonal::new(sym).unpack_tridiagonal();
    let mut d: Vec<f64> = diag.iter().copied().collect();
    let mut e: Vec<f64> = off.iter().copied().chain([0.0]).collect();
    tridiagonal_ql(&mut d, &mut e)?;
    Ok(d.into_iter().map(|x| x * scale).collect())
}

/// Implicit QL with Wilkinson shifts on the symmetric tridiagonal matrix
/// with diagonal `d` and subdiagonal `e[..n-1]` (`e[n-1]` is scratch); the
/// eigenvalues replace `d`. At most 30 iterations per eigenvalue, as in
/// LAPACK's DSTERF, so a pathological input fails instead of hanging.
fn tridiagonal_ql(d: &mut [f64], e: &mut [f64]) -> Result<(), c_int> {
    let n = d.len();
    for l in 0..n {
        let mut iterations = 0;
        loop {
            // The first negligible subdiagonal entry at or after l splits
            // off the block [l, m] to iterate on.
            let mut m = l;
            while m + 1 < n && e[m].abs() > f64::EPSILON * (d[m].abs() + d[m + 1].abs()) {
                m += 1;
            }
            if m == l {
                break;
            }
            iterations += 1;
            if iterations > 30 {
                return Err(NO_CONVERGENCE);
            }
            let mut g = (d[l + 1] - d[l]) / (2.0 * e[l]);
            let mut r = g.hypot(1.0);
            g = d[m] - d[l] + e[l] / (g + r.copysign(g));
            let (mut s, mut c, mut p) = (1.0, 1.0, 0.0);
            let mut deflated = false;
            for i in (l..m).rev() {
                let f = s * e[i];
                let b = c * e[i];
                r = f.hypot(g);
                e[i + 1] = r;
                if r == 0.0 {
                    // The rotation underflowed: the block splits at i + 1.
                    d[i + 1] -= p;
                    e[m] = 0.0;
                    deflated = true;
                    break;
                }
                s = f / r;
                c = g / r;
                g = d[i + 1] - p;
                r = (d[i] - g) * s + 2.0 * c * b;
                p = s * r;
                d[i + 1] = g + p;
                g = c * r - b;
            }
            if !deflated {
                d[l] -= p;
                e[l] = g;
                e[m] = 0.0;
            }
        }
    }
    Ok(())
}

/// Selected eigenvalues and optionally eigenvectors of a symmetric matrix
/// (LAPACK DSYEVR; JOBZ in N, V; RANGE in A, V, I; UPLO in U, L).
///
/// Eigenvalues come out ascending in W(1..M). LWORK = -1 or LIWORK = -1 is a
/// size query: WORK(1) and IWORK(1) receive the workspace sizes and nothing
/// else is touched. ABSTOL is ignored (the QR iteration runs to machine
/// precision) and A is left intact. INFO = 0 on success, -i when argument i
/// is invalid (a non-finite entry in the stored triangle makes A invalid,
/// -5), 1 when the iteration does not converge.
///
/// # Safety
/// Every pointer is valid for the reads and writes its LAPACK meaning implies
/// for the given sizes and leading dimensions, and the arrays do not overlap.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dsyevr_(
    jobz: *const c_char,
    range: *const c_char,
    uplo: *const c_char,
    n: *const c_int,
    a: *mut f64,
    lda: *const c_int,
    vl: *const f64,
    vu: *const f64,
    il: *const c_int,
    iu: *const c_int,
    _abstol: *const f64,
    m: *mut c_int,
    w: *mut f64,
    z: *mut f64,
    ldz: *const c_int,
    isuppz: *mut c_int,
    work: *mut f64,
    lwork: *const c_int,
    iwork: *mut c_int,
    liwork: *const c_int,
    info: *mut c_int,
) {
    lapack_guard(info, || {
        // SAFETY: each access below is of a pointer the caller vouches for.
        unsafe {
            let vectors = match flag(jobz, 1)? {
                b'N' => false,
                b'V' => true,
                _ => return Err(BadArg(1).into()),
            };
            let range_flag = flag(range, 2)?;
            if !matches!(range_flag, b'A' | b'V' | b'I') {
                return Err(BadArg(2).into());
            }
            let uplo = Uplo::parse(flag(uplo, 3)?, 3)?;
            let n = dim(n, 4)?;
            let lda = lead(lda, n, 6)?;
            let range = match range_flag {
                b'V' => {
                    let (lo, hi) = (real(vl, 7)?, real(vu, 8)?);
                    if n > 0 && hi <= lo {
                        return Err(BadArg(8).into());
                    }
                    Range::Values(lo, hi)
                }
                b'I' => {
                    let (lo, hi) = (int(il, 9)?, int(iu, 10)?);
                    let top = n.max(1) as i64;
                    if !(1..=top).contains(&i64::from(lo)) {
                        return Err(BadArg(9).into());
                    }
                    if i64::from(hi) < (n as i64).min(i64::from(lo)) || i64::from(hi) > n as i64 {
                        return Err(BadArg(10).into());
                    }
                    Range::Indices(lo as usize, hi as usize)
                }
                _ => Range::All,
            };
            // LAPACK wants LDZ >= 1 even when Z is not referenced; Clarabel
            // passes LDZ = N, so N = 0 must accept LDZ = 0.
            let ldz = lead(ldz, if vectors { n } else { n.min(1) }, 15)?;
            let (lwork, liwork) = (int(lwork, 18)?, int(liwork, 20)?);
            let query = lwork == -1 || liwork == -1;
            let (lwmin, liwmin) = workspace(n);
            if !query && i64::from(lwork) < lwmin {
                return Err(BadArg(18).into());
            }
            if !query && i64::from(liwork) < liwmin {
                return Err(BadArg(20).into());
            }
            report_size(work, lwmin as f64, 17)?;
            report_size(iwork, c_int::try_from(liwmin).unwrap_or(c_int::MAX), 19)?;
            if query {
                return Ok(());
            }
            if m.is_null() {
                return Err(BadArg(12).into());
            }
            if n == 0 {
                m.write(0);
                return Ok(());
            }
            let a = view(a, span(n, n, lda), 5)?;
            require_finite_triangle(a, n, lda, uplo, 5)?;
            let sym = DMatrix::from_fn(n, n, |i, j| a[uplo.index(i, j, lda)]);
            let (values, vecs) = eigen(sym, range, vectors)?;
            let found = values.len();
            view_mut(w, Some(n), 13)?[..found].copy_from_slice(&values);
            m.write(c_int::try_from(found).map_err(|_| INTERNAL_ERROR_INFO)?);
            if let Some(vecs) = vecs {
                let z = view_mut(z, span(n, found, ldz), 14)?;
                for (c, col) in vecs.column_iter().enumerate() {
                    for (i, &x) in col.iter().enumerate() {
                        z[i + c * ldz] = x;
                    }
                }
                let whole = match range {
                    Range::All => true,
                    Range::Indices(lo, hi) => lo == 1 && hi == n,
                    Range::Values(..) => false,
                };
                if whole && found > 0 {
                    write_support(view_mut(isuppz, Some(2 * found), 16)?, &vecs);
                }
            }
        }
        Ok(())
    })
}

/// ISUPPZ: the 1-based first and last rows where each eigenvector is nonzero.
fn write_support(isuppz: &mut [c_int], vecs: &DMatrix<f64>) {
    for (c, col) in vecs.column_iter().enumerate() {
        let first = col.iter().position(|&x| x != 0.0).unwrap_or(0);
        let last = col.iter().rposition(|&x| x != 0.0).unwrap_or(0);
        isuppz[2 * c] = first as c_int + 1;
        isuppz[2 * c + 1] = last as c_int + 1;
    }
}
