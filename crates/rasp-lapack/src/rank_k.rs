//! `dsyrk_` and `dsyr2k_`: symmetric rank-k and rank-2k updates of one
//! triangle of C.
//!
//! Both form the full n x n product with nalgebra's `gemm` and keep one
//! triangle: twice the flops of a triangular kernel, but `matrixmultiply` is
//! far faster than a hand-written triangular loop at the sizes Clarabel uses.

use std::ffi::{c_char, c_int};

use nalgebra::DMatrix;

use crate::ffi::{BadArg, Trans, Uplo, blas_guard, dim, flag, lead, real};
use crate::gemm::{Output, output, read_operand};

/// UPLO, TRANS, N, K and ALPHA, which both routines take first and in the
/// same order, so one reader keeps their argument positions in step.
struct Head {
    uplo: Uplo,
    trans: Trans,
    n: usize,
    k: usize,
    alpha: f64,
}

impl Head {
    /// Reads arguments 1 to 5, numbered alike in both routines.
    ///
    /// # Safety
    /// Each pointer is null or readable.
    unsafe fn read(
        uplo: *const c_char,
        trans: *const c_char,
        n: *const c_int,
        k: *const c_int,
        alpha: *const f64,
    ) -> Result<Head, BadArg> {
        // SAFETY: the caller's contract.
        unsafe {
            Ok(Head {
                uplo: Uplo::parse(flag(uplo, 1)?, 1)?,
                trans: Trans::parse(flag(trans, 2)?, 2)?,
                n: dim(n, 3)?,
                k: dim(k, 4)?,
                alpha: real(alpha, 5)?,
            })
        }
    }

    /// Rows of the stored A (and B), which LDA (and LDB) must cover.
    fn operand_rows(&self) -> usize {
        self.trans.stored_rows(self.n, self.k)
    }

    /// [`output`] for the n x n C, finishing the scale-only case here because
    /// it touches the triangle alone; `None` when nothing is left to do.
    ///
    /// # Safety
    /// As [`output`].
    unsafe fn output<'a>(
        &self,
        beta: *const f64,
        c: *mut f64,
        ldc: *const c_int,
        pos: c_int,
    ) -> Result<Option<Output<'a>>, BadArg> {
        let a_unused = self.alpha == 0.0 || self.k == 0;
        // SAFETY: the caller's contract.
        match unsafe { output(self.n, self.n, a_unused, beta, c, ldc, pos) }? {
            Some(out) if out.scale_only => {
                self.update_triangle(out, |_, _| 0.0);
                Ok(None)
            }
            out => Ok(out),
        }
    }

    /// alpha op(A) op(B)^T in full, since `matrixmultiply` beats a
    /// triangular loop even at twice the flops (see the module docs).
    fn product(&self, a: &DMatrix<f64>, b: &DMatrix<f64>) -> DMatrix<f64> {
        let mut p = DMatrix::<f64>::zeros(self.n, self.n);
        p.gemm(self.alpha, a, &b.transpose(), 0.0);
        p
    }

    /// Writes `value(i, j)` + beta C(i, j) over the stored triangle of C.
    fn update_triangle(&self, out: Output<'_>, value: impl Fn(usize, usize) -> f64) {
        for j in 0..self.n {
            for i in 0..self.n {
                if self.uplo.holds(i, j) {
                    let old = &mut out.c[i + j * out.ld];
                    // beta = 0 overwrites without reading, as BLAS specifies.
                    let kept = if out.beta == 0.0 {
                        0.0
                    } else {
                        out.beta * *old
                    };
                    *old = value(i, j) + kept;
                }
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
            let h = Head::read(uplo, trans, n, k, alpha)?;
            let lda = lead(lda, h.operand_rows(), 7)?;
            let Some(out) = h.output(beta, c, ldc, 8)? else {
                return Ok(());
            };
            let a = read_operand(a, h.n, h.k, lda, h.trans, 6)?;
            let p = h.product(&a, &a);
            h.update_triangle(out, |i, j| p[(i, j)]);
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
            let h = Head::read(uplo, trans, n, k, alpha)?;
            let lda = lead(lda, h.operand_rows(), 7)?;
            let ldb = lead(ldb, h.operand_rows(), 9)?;
            let Some(out) = h.output(beta, c, ldc, 10)? else {
                return Ok(());
            };
            let a = read_operand(a, h.n, h.k, lda, h.trans, 6)?;
            let b = read_operand(b, h.n, h.k, ldb, h.trans, 8)?;
            let p = h.product(&a, &b);
            h.update_triangle(out, |i, j| p[(i, j)] + p[(j, i)]);
        }
        Ok::<(), BadArg>(())
    })
}
