//! `dgesdd_` and `dgesvd_`: the thin singular value decomposition of a
//! general matrix, on nalgebra's `SVD`; both LAPACK drivers share one core
//! since only their workspace rules and flag sets differ.

use std::ffi::{c_char, c_int};

use nalgebra::{DMatrix, SVD};

use crate::ffi::{
    BadArg, INTERNAL_ERROR_INFO, dim, flag, int, lapack_guard, lead, report_size, require_finite,
    span, view, view_mut,
};

/// INFO for "the iteration did not converge".
const NO_CONVERGENCE: c_int = 1;

/// An output matrix: where it goes and its leading dimension.
struct Out<'a> {
    data: &'a mut [f64],
    ld: usize,
}

/// Writes S (descending), the first min(m, n) columns of U and the first
/// min(m, n) rows of V^T for the m x n matrix `a`.
fn thin_svd(
    a: DMatrix<f64>,
    s: &mut [f64],
    u: Option<Out<'_>>,
    vt: Option<Out<'_>>,
) -> Result<(), c_int> {
    let (m, n) = a.shape();
    let k = m.min(n);
    // nalgebra counts implicit QR sweeps; a few per singular value is
    // typical, so this only stops a pathological non-convergence.
    let max_sweeps = 100 * k + 1000;
    let svd = SVD::try_new_unordered(a, u.is_some(), vt.is_some(), f64::EPSILON, max_sweeps)
        .ok_or(NO_CONVERGENCE)?;
    let sv = &svd.singular_values;
    let mut order: Vec<usize> = (0..k).collect();
    // LAPACK orders singular values descending; nalgebra leaves them unsorted.
    order.sort_by(|&i, &j| sv[j].abs().total_cmp(&sv[i].abs()));
    for (r, &i) in order.iter().enumerate() {
        s[r] = sv[i].abs();
    }
    // A negative value from the iteration is made positive by flipping the
    // matching singular vector, U's column when there is one.
    let sign = |i: usize| if sv[i] < 0.0 { -1.0 } else { 1.0 };
    let flip_in_u = u.is_some();
    if let Some(out) = u {
        let uu = svd.u.as_ref().ok_or(INTERNAL_ERROR_INFO)?;
        for (c, &i) in order.iter().enumerate() {
            for r in 0..m {
                out.data[r + c * out.ld] = sign(i) * uu[(r, i)];
            }
        }
    }
    if let Some(out) = vt {
        let v = svd.v_t.as_ref().ok_or(INTERNAL_ERROR_INFO)?;
        for (r, &i) in order.iter().enumerate() {
            let f = if flip_in_u { 1.0 } else { sign(i) };
            for c in 0..n {
                out.data[r + c * out.ld] = f * v[(i, c)];
            }
        }
    }
    Ok(())
}

/// Reads the input matrix after checking it is finite.
fn input(a: &[f64], m: usize, n: usize, lda: usize, pos: c_int) -> Result<DMatrix<f64>, BadArg> {
    require_finite(a, m, n, lda, pos)?;
    Ok(DMatrix::from_fn(m, n, |i, j| a[i + j * lda]))
}

/// Compares LWORK with the minimum; true for a size query (LWORK = -1).
fn check_lwork(lwork: c_int, minimum: i64, pos: c_int) -> Result<bool, BadArg> {
    if lwork == -1 {
        return Ok(true);
    }
    if i64::from(lwork) < minimum {
        return Err(BadArg(pos));
    }
    Ok(false)
}

/// Singular value decomposition A = U S V^T, LAPACK DGESDD interface.
///
/// JOBZ = N (values only) and S (thin U and V^T) are supported, and A when
/// M = N, where it means S; JOBZ = O, and A with M != N, give INFO = -1.
/// Singular values come out descending. LWORK = -1 is a size query: WORK(1)
/// receives LAPACK's documented minimum and nothing else is touched. IWORK
/// and A are left intact. INFO = 0 on success, -i when argument i is invalid
/// (a non-finite entry makes A invalid, -4), 1 when the iteration does not
/// converge.
///
/// # Safety
/// Every pointer is valid for the reads and writes its LAPACK meaning implies
/// for the given sizes and leading dimensions, and the arrays do not overlap.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dgesdd_(
    jobz: *const c_char,
    m: *const c_int,
    n: *const c_int,
    a: *mut f64,
    lda: *const c_int,
    s: *mut f64,
    u: *mut f64,
    ldu: *const c_int,
    vt: *mut f64,
    ldvt: *const c_int,
    work: *mut f64,
    lwork: *const c_int,
    _iwork: *mut c_int,
    info: *mut c_int,
) {
    lapack_guard(info, || {
        // SAFETY: each access below is of a pointer the caller vouches for.
        unsafe {
            let job = flag(jobz, 1)?;
            let m = dim(m, 2)?;
            let n = dim(n, 3)?;
            let vectors = match job {
                b'N' => false,
                b'S' => true,
                b'A' if m == n => true,
                _ => return Err(BadArg(1).into()),
            };
            let k = m.min(n);
            let lda = lead(lda, m, 5)?;
            // Unreferenced outputs still need LD >= 1, as in LAPACK, unless the
            // matrix is empty (Clarabel passes LD = M or min(M, N)).
            let ldu = lead(ldu, if vectors { m } else { m.min(1) }, 8)?;
            let ldvt = lead(ldvt, if vectors { k } else { k.min(1) }, 10)?;
            let (mn, mx) = (k as i64, m.max(n) as i64);
            let minimum = match (k, job) {
                (0, _) => 1,
                (_, b'N') => 3 * mn + mx.max(7 * mn),
                (_, b'S') => 4 * mn * mn + 7 * mn,
                _ => 4 * mn * mn + 6 * mn + mx,
            };
            let query = check_lwork(int(lwork, 12)?, minimum, 12)?;
            report_size(work, minimum as f64, 11)?;
            if query || k == 0 {
                return Ok(());
            }
            let a = input(view(a, span(m, n, lda), 4)?, m, n, lda, 4)?;
            let s = view_mut(s, Some(k), 6)?;
            let (u, vt) = if vectors {
                let u = Out {
                    data: view_mut(u, span(m, k, ldu), 7)?,
                    ld: ldu,
                };
                let vt = Out {
                    data: view_mut(vt, span(k, n, ldvt), 9)?,
                    ld: ldvt,
                };
                (Some(u), Some(vt))
            } else {
                (None, None)
            };
            thin_svd(a, s, u, vt)
        }
    })
}

/// Singular value decomposition A = U S V^T, LAPACK DGESVD interface.
///
/// JOBU and JOBVT are each N or S, or A where it means S (JOBU = A needs
/// M <= N, JOBVT = A needs N <= M); O and the other uses of A give INFO = -1
/// (JOBU) or -2 (JOBVT). Singular values come out descending. LWORK = -1 is a
/// size query: WORK(1) receives LAPACK's documented minimum and nothing else
/// is touched. A is left intact. INFO = 0 on success, -i when argument i is
/// invalid (a non-finite entry makes A invalid, -5), 1 when the iteration
/// does not converge.
///
/// # Safety
/// Every pointer is valid for the reads and writes its LAPACK meaning implies
/// for the given sizes and leading dimensions, and the arrays do not overlap.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dgesvd_(
    jobu: *const c_char,
    jobvt: *const c_char,
    m: *const c_int,
    n: *const c_int,
    a: *mut f64,
    lda: *const c_int,
    s: *mut f64,
    u: *mut f64,
    ldu: *const c_int,
    vt: *mut f64,
    ldvt: *const c_int,
    work: *mut f64,
    lwork: *const c_int,
    info: *mut c_int,
) {
    lapack_guard(info, || {
        // SAFETY: each access below is of a pointer the caller vouches for.
        unsafe {
            let (ju, jv) = (flag(jobu, 1)?, flag(jobvt, 2)?);
            let m = dim(m, 3)?;
            let n = dim(n, 4)?;
            let want_u = match ju {
                b'N' => false,
                b'S' => true,
                b'A' if m <= n => true,
                _ => return Err(BadArg(1).into()),
            };
            let want_vt = match jv {
                b'N' => false,
                b'S' => true,
                b'A' if n <= m => true,
                _ => return Err(BadArg(2).into()),
            };
            let k = m.min(n);
            let lda = lead(lda, m, 6)?;
            let ldu = lead(ldu, if want_u { m } else { m.min(1) }, 9)?;
            let ldvt = lead(ldvt, if want_vt { k } else { k.min(1) }, 11)?;
            let (mn, mx) = (k as i64, m.max(n) as i64);
            let minimum = if k == 0 { 1 } else { (3 * mn + mx).max(5 * mn) };
            let query = check_lwork(int(lwork, 13)?, minimum, 13)?;
            report_size(work, minimum as f64, 12)?;
            if query || k == 0 {
                return Ok(());
            }
            let a = input(view(a, span(m, n, lda), 5)?, m, n, lda, 5)?;
            let s = view_mut(s, Some(k), 7)?;
            let u = match want_u {
                true => Some(Out {
                    data: view_mut(u, span(m, k, ldu), 8)?,
                    ld: ldu,
                }),
                false => None,
            };
            let vt = match want_vt {
                true => Some(Out {
                    data: view_mut(vt, span(k, n, ldvt), 10)?,
                    ld: ldvt,
                }),
                false => None,
            };
            thin_svd(a, s, u, vt)
        }
    })
}
