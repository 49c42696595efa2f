//! `dsyrk_` and `dsyr2k_`: symmetric rank-k and rank-2k updates of one
//! triangle of C.
//!
//! Both form the full n x n product with nalgebra's `gemm` and keep one
//! triangle: twice the flops of a triangular kernel, but `matrixmultiply` is
//! far faster than a hand-written triangular loop at the sizes Clarabel uses.

use std::ffi::{c_char, c_int};

use nalgebra::DMatrix;

use crate::ffi::{BadArg, Trans, Uplo, blas_guard, dim, flag, lead, real, span, view, view_mut};
use crate::gemm::{op_span, operand};

/// Writes `value(i, j)` + beta C(i, j) over the stored triangle of C.
fn update_triangle(
    c: &mut [f64],
    n: usize,
    ldc: usize,
    uplo: Uplo,
    beta: f64,
    value: impl Fn(usize, usize) -> f64,
) {
    for j in 0..n {
        for i in 0..n {
            if uplo.holds(i, j) {
                let old = &mut c[i + j * ldc];
                // beta = 0 overwrites without reading, as BLAS specifies.
                let kept = if beta == 0.0 { 0.0 } else { beta * *old };
                *old = value(i, j) + kept;
            }
        }
    }
}

/// C := alpha A A^T + beta C (TRANS = N, A n x k) or alpha A^T A + beta C
/// (TRANS = T or C, A k x n), updating only the UPLO triangle of C
/// (reference BLAS DSYRK).
///
/// A bad argument leaves C untouched and is recorded for
/// [`take_blas_error`](crate::take_blas_error).
///
/// # Safety
/// Every pointer is valid for the reads and writes its BLAS meaning implies
/// for the given sizes and leading dimensions, and C does not overlap A.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dsyrk_(
    uplo: *const c_char,
    trans: *const c_char,
    n: *const c_int,
    k: *const c_int,
    alpha: *const f64,
    a: *const f64,
    lda: *const c_int,
    beta: *const f64,
    c: *mut f64,
    ldc: *const c_int,
) {
    blas_guard("DSYRK", || {
        // SAFETY: each read below is of a pointer the caller vouches for.
        unsafe {
            let uplo = Uplo::parse(flag(uplo, 1)?, 1)?;
            let t = Trans::parse(flag(trans, 2)?, 2)?;
            let n = dim(n, 3)?;
            let k = dim(k, 4)?;
            let alpha = real(alpha, 5)?;
            let lda = lead(lda, if t == Trans::No { n } else { k }, 7)?;
            let beta = real(beta, 8)?;
            let ldc = lead(ldc, n, 10)?;
            if n == 0 || ((alpha == 0.0 || k == 0) && beta == 1.0) {
                return Ok(());
            }
            let c = view_mut(c, span(n, n, ldc), 9)?;
            if alpha == 0.0 || k == 0 {
                update_triangle(c, n, ldc, uplo, beta, |_, _| 0.0);
                return Ok(());
            }
            let a = view(a, op_span(n, k, lda, t), 6)?;
            let a = operand(a, n, k, lda, t);
            let mut p = DMatrix::<f64>::zeros(n, n);
            p.gemm(alpha, &a, &a.transpose(), 0.0);
            update_triangle(c, n, ldc, uplo, beta, |i, j| p[(i, j)]);
        }
        Ok::<(), BadArg>(())
    })
}

/// C := alpha (A B^T + B A^T) + beta C (TRANS = N, A and B n x k) or
/// alpha (A^T B + B^T A) + beta C (TRANS = T or C, A and B k x n), updating
/// only the UPLO triangle of C (reference BLAS DSYR2K).
///
/// A bad argument leaves C untouched and is recorded for
/// [`take_blas_error`](crate::take_blas_error).
///
/// # Safety
/// Every pointer is valid for the reads and writes its BLAS meaning implies
/// for the given sizes and leading dimensions, and C overlaps neither A nor B.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dsyr2k_(
    uplo: *const c_char,
    trans: *const c_char,
    n: *const c_int,
    k: *const c_int,
    alpha: *const f64,
    a: *const f64,
    lda: *const c_int,
    b: *const f64,
    ldb: *const c_int,
    beta: *const f64,
    c: *mut f64,
    ldc: *const c_int,
) {
    blas_guard("DSYR2K", || {
        // SAFETY: each read below is of a pointer the caller vouches for.
        unsafe {
            let uplo = Uplo::parse(flag(uplo, 1)?, 1)?;
            let t = Trans::parse(flag(trans, 2)?, 2)?;
            let n = dim(n, 3)?;
            let k = dim(k, 4)?;
            let alpha = real(alpha, 5)?;
            let rows = if t == Trans::No { n } else { k };
            let lda = lead(lda, rows, 7)?;
            let ldb = lead(ldb, rows, 9)?;
            let beta = real(beta, 10)?;
            let ldc = lead(ldc, n, 12)?;
            if n == 0 || ((alpha == 0.0 || k == 0) && beta == 1.0) {
                return Ok(());
            }
            let c = view_mut(c, span(n, n, ldc), 11)?;
            if alpha == 0.0 || k == 0 {
                update_triangle(c, n, ldc, uplo, beta, |_, _| 0.0);
                return Ok(());
            }
            let a = view(a, op_span(n, k, lda, t), 6)?;
            let b = view(b, op_span(n, k, ldb, t), 8)?;
            let (a, b) = (operand(a, n, k, lda, t), operand(b, n, k, ldb, t));
            let mut p = DMatrix::<f64>::zeros(n, n);
            p.gemm(alpha, &a, &b.transpose(), 0.0);
            update_triangle(c, n, ldc, uplo, beta, |i, j| p[(i, j)] + p[(j, i)]);
        }
        Ok::<(), BadArg>(())
    })
}
