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

/// Whether a JOBZ, JOBU or JOBVT flag wants its factor, accepting A only
/// where `full_is_thin`, because the thin factor is all this crate computes.
fn wants_factor(job: u8, full_is_thin: bool, pos: c_int) -> Result<bool, BadArg> {
    match job {
        b'N' => Ok(false),
        b'S' => Ok(true),
        b'A' if full_is_thin => Ok(true),
        _ => Err(BadArg(pos)),
    }
}

/// A, LDA, S, U, LDU, VT, LDVT, WORK and LWORK, which both drivers take in
/// this order (from position 4 in DGESDD, 5 in DGESVD), so one reader checks
/// them for both.
struct Arrays(
    *mut f64,
    *const c_int,
    *mut f64,
    *mut f64,
    *const c_int,
    *mut f64,
    *const c_int,
    *mut f64,
    *const c_int,
);

/// Borrows a wanted output factor of `rows` x `cols`, so that an unwanted
/// one is never dereferenced (LAPACK lets it be a dummy).
///
/// # Safety
/// When wanted, `p` is null or valid for the factor's span.
unsafe fn factor_out<'a>(
    wanted: bool,
    p: *mut f64,
    rows: usize,
    cols: usize,
    ld: usize,
    pos: c_int,
) -> Result<Option<Out<'a>>, BadArg> {
    if !wanted {
        return Ok(None);
    }
    // SAFETY: the caller's contract.
    let data = unsafe { view_mut(p, span(rows, cols, ld), pos) }?;
    Ok(Some(Out { data, ld }))
}

/// Everything both drivers do once their job flags are read, so that they
/// check A to LWORK (A at position `first`) identically; `minimum(min(M, N),
/// max(M, N))` is the LWORK LAPACK documents for a non-empty A.
///
/// # Safety
/// As for the drivers.
unsafe fn drive(
    args: Arrays,
    first: c_int,
    (m, n): (usize, usize),
    want_u: bool,
    want_vt: bool,
    minimum: impl FnOnce(i64, i64) -> i64,
) -> Result<(), c_int> {
    let Arrays(a, lda, s, u, ldu, vt, ldvt, work, lwork) = args;
    let [pa, plda, ps, pu, pldu, pvt, pldvt, pwork, plwork] =
        std::array::from_fn(|i| first + i as c_int);
    let k = m.min(n);
    // SAFETY: each access below is of a pointer the caller vouches for.
    unsafe {
        let lda = lead(lda, m, plda)?;
        // Unreferenced outputs still need LD >= 1, as in LAPACK, unless the
        // matrix is empty (Clarabel passes LD = M or min(M, N)).
        let ldu = lead(ldu, if want_u { m } else { m.min(1) }, pldu)?;
        let ldvt = lead(ldvt, if want_vt { k } else { k.min(1) }, pldvt)?;
        let minimum = if k == 0 {
            1
        } else {
            minimum(k as i64, m.max(n) as i64)
        };
        let query = check_lwork(int(lwork, plwork)?, minimum, plwork)?;
        report_size(work, minimum as f64, pwork)?;
        if query || k == 0 {
            return Ok(());
        }
        let a = input(view(a, span(m, n, lda), pa)?, m, n, lda, pa)?;
        let s = view_mut(s, Some(k), ps)?;
        let u = factor_out(want_u, u, m, k, ldu, pu)?;
        let vt = factor_out(want_vt, vt, k, n, ldvt, pvt)?;
        thin_svd(a, s, u, vt)
    }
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
            let vectors = wants_factor(job, m == n, 1)?;
            let args = Arrays(a, lda, s, u, ldu, vt, ldvt, work, lwork);
            drive(args, 4, (m, n), vectors, vectors, |mn, mx| match job {
                b'N' => 3 * mn + mx.max(7 * mn),
                b'S' => 4 * mn * mn + 7 * mn,
                _ => 4 * mn * mn + 6 * mn + mx,
            })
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
            let want_u = wants_factor(ju, m <= n, 1)?;
            let want_vt = wants_factor(jv, n <= m, 2)?;
            let args = Arrays(a, lda, s, u, ldu, vt, ldvt, work, lwork);
            drive(args, 5, (m, n), want_u, want_vt, |mn, mx| {
                (3 * mn + mx).max(5 * mn)
            })
        }
    })
}
