//! `dpotrf_` and `dpotrs_`: Cholesky factorization and the solve with it.
//!
//! Written as plain loops rather than on nalgebra's `Cholesky`, because
//! Clarabel relies on LAPACK's INFO = i ("the leading minor of order i is not
//! positive") and nalgebra only says "not positive definite".

use std::ffi::{c_char, c_int};

use crate::ffi::{
    Uplo, dim, flag, lapack_guard, lead, require_finite, require_finite_triangle, span, view,
    view_mut,
};

/// Factors the symmetric matrix in the stored triangle in place: A = L L^T
/// with L in the lower triangle (UPLO = L) or A = U^T U with U in the upper
/// triangle (UPLO = U); the other triangle is not touched.
///
/// Returns LAPACK's INFO = j + 1 when the leading minor of order j + 1 is not
/// positive (NaN counts as not positive).
fn factor(a: &mut [f64], n: usize, lda: usize, uplo: Uplo) -> Result<(), c_int> {
    match uplo {
        Uplo::Lower => factor_lower(a, n, lda),
        Uplo::Upper => {
            // U = L^T: factor a lower copy, so one contiguous kernel serves
            // both; the O(n^2) copies are small next to the O(n^3) work.
            let mut l = vec![0.0; n * n];
            for j in 0..n {
                for i in j..n {
                    l[i + j * n] = a[j + i * lda];
                }
            }
            let result = factor_lower(&mut l, n, n);
            for j in 0..n {
                for i in j..n {
                    a[j + i * lda] = l[i + j * n];
                }
            }
            result
        }
    }
}

/// [`factor`] for the lower triangle, column by column: column j is A's
/// minus a combination of the finished columns (left-looking, so every inner
/// loop runs down contiguous memory).
fn factor_lower(a: &mut [f64], n: usize, lda: usize) -> Result<(), c_int> {
    for j in 0..n {
        let (done, rest) = a.split_at_mut(j * lda);
        let col = &mut rest[j..n];
        for p in 0..j {
            let prev = &done[p * lda + j..p * lda + n];
            let f = prev[0];
            col.iter_mut().zip(prev).for_each(|(x, y)| *x -= f * y);
        }
        let d = col[0];
        if d.is_nan() || d <= 0.0 {
            return Err(j as c_int + 1);
        }
        let d = d.sqrt();
        col[0] = d;
        col[1..].iter_mut().for_each(|x| *x /= d);
    }
    Ok(())
}

/// Solves L L^T x = b in place for one right-hand side, L as [`factor`]
/// leaves it.
fn solve(a: &[f64], n: usize, lda: usize, uplo: Uplo, b: &mut [f64]) {
    let at = |i: usize, j: usize| uplo.index(i, j, lda);
    for j in 0..n {
        b[j] /= a[at(j, j)];
        let bj = b[j];
        for i in j + 1..n {
            b[i] -= a[at(i, j)] * bj;
        }
    }
    for j in (0..n).rev() {
        let mut s = b[j];
        for i in j + 1..n {
            s -= a[at(i, j)] * b[i];
        }
        b[j] = s / a[at(j, j)];
    }
}

/// Cholesky factorization of a symmetric positive definite matrix (LAPACK
/// DPOTRF; UPLO in U, L).
///
/// INFO = 0 on success, -i when argument i is invalid (a non-finite entry in
/// the stored triangle makes A invalid, -3), i > 0 when the leading minor of
/// order i is not positive definite.
///
/// # Safety
/// Every pointer is valid for the reads and writes its LAPACK meaning implies
/// for the given sizes and leading dimension.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dpotrf_(
    uplo: *const c_char,
    n: *const c_int,
    a: *mut f64,
    lda: *const c_int,
    info: *mut c_int,
) {
    lapack_guard(info, || {
        // SAFETY: each read below is of a pointer the caller vouches for.
        unsafe {
            let uplo = Uplo::parse(flag(uplo, 1)?, 1)?;
            let n = dim(n, 2)?;
            let lda = lead(lda, n, 4)?;
            if n == 0 {
                return Ok(());
            }
            let a = view_mut(a, span(n, n, lda), 3)?;
            require_finite_triangle(a, n, lda, uplo, 3)?;
            factor(a, n, lda, uplo)
        }
    })
}

/// Solves A X = B with the Cholesky factor `dpotrf_` left in A (LAPACK
/// DPOTRS; UPLO as given to `dpotrf_`); X overwrites B.
///
/// INFO = 0 on success, -i when argument i is invalid (non-finite entries
/// make A, -4, or B, -6, invalid).
///
/// # Safety
/// Every pointer is valid for the reads and writes its LAPACK meaning implies
/// for the given sizes and leading dimensions, and B does not overlap A.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dpotrs_(
    uplo: *const c_char,
    n: *const c_int,
    nrhs: *const c_int,
    a: *const f64,
    lda: *const c_int,
    b: *mut f64,
    ldb: *const c_int,
    info: *mut c_int,
) {
    lapack_guard(info, || {
        // SAFETY: each read below is of a pointer the caller vouches for.
        unsafe {
            let uplo = Uplo::parse(flag(uplo, 1)?, 1)?;
            let n = dim(n, 2)?;
            let nrhs = dim(nrhs, 3)?;
            let lda = lead(lda, n, 5)?;
            let ldb = lead(ldb, n, 7)?;
            if n == 0 || nrhs == 0 {
                return Ok(());
            }
            let a = view(a, span(n, n, lda), 4)?;
            let b = view_mut(b, span(n, nrhs, ldb), 6)?;
            require_finite_triangle(a, n, lda, uplo, 4)?;
            require_finite(b, n, nrhs, ldb, 6)?;
            for col in 0..nrhs {
                solve(a, n, lda, uplo, &mut b[col * ldb..col * ldb + n]);
            }
        }
        Ok(())
    })
}
