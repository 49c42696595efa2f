//! `dgemm_`: general matrix product, C := alpha op(A) op(B) + beta C, on
//! nalgebra's `gemm` (which hands large products to `matrixmultiply`).

use std::ffi::{c_char, c_int};

use nalgebra::{DMatrix, DMatrixViewMut};

use crate::ffi::{BadArg, Trans, blas_guard, dim, flag, lead, real, span, view, view_mut};

/// op(A), of shape `rows` x `cols`, copied out of column-major storage with
/// leading dimension `ld`.
///
/// A copy rather than a strided view: nalgebra 0.33's gemm for matrices of
/// dimension <= 5 indexes a view with row stride > 1 (a transposed view) past
/// its end. The copy costs O(rows cols) against the product's O(m n k).
fn operand(a: &[f64], rows: usize, cols: usize, ld: usize, op: Trans) -> DMatrix<f64> {
    match op {
        Trans::No => DMatrix::from_fn(rows, cols, |i, j| a[i + j * ld]),
        Trans::Yes => DMatrix::from_fn(rows, cols, |i, j| a[j + i * ld]),
    }
}

/// How many elements op(A) of shape `rows` x `cols` spans in storage.
fn op_span(rows: usize, cols: usize, ld: usize, op: Trans) -> Option<usize> {
    match op {
        Trans::No => span(rows, cols, ld),
        Trans::Yes => span(cols, rows, ld),
    }
}

/// C := beta C over the `rows` x `cols` block, where beta = 0 overwrites
/// (BLAS never reads C then, so NaN garbage in C must not survive).
fn scale(c: &mut [f64], rows: usize, cols: usize, ld: usize, beta: f64) {
    for j in 0..cols {
        let col = &mut c[j * ld..j * ld + rows];
        if beta == 0.0 {
            col.fill(0.0);
        } else {
            col.iter_mut().for_each(|x| *x *= beta);
        }
    }
}

/// Borrows op(A) (argument `pos`) and copies it out in one step, so that no
/// routine copies an operand whose span it has not checked.
///
/// # Safety
/// `a` is null or valid for reading the span op(A) occupies.
pub(crate) unsafe fn read_operand(
    a: *const f64,
    rows: usize,
    cols: usize,
    ld: usize,
    op: Trans,
    pos: c_int,
) -> Result<DMatrix<f64>, BadArg> {
    // SAFETY: the caller's contract, for the span checked here.
    let a = unsafe { view(a, op_span(rows, cols, ld, op), pos) }?;
    Ok(operand(a, rows, cols, ld, op))
}

/// C, its leading dimension and beta, as [`output`] leaves them for an update
/// that still has work to do.
pub(crate) struct Output<'a> {
    pub(crate) c: &'a mut [f64],
    pub(crate) ld: usize,
    pub(crate) beta: f64,
    /// A is not referenced (alpha = 0 or k = 0): C only gets scaled, and the
    /// operands must not be read, since BLAS lets them be null then.
    pub(crate) scale_only: bool,
}

/// Reads BETA, C and LDC, which every BLAS routine here takes in this order
/// from position `pos`, and takes BLAS's quick return (`None`: C empty, or A
/// not referenced and beta = 1), where C must stay unread and untouched.
///
/// # Safety
/// The pointers are null or valid for the BLAS meaning of these arguments.
pub(crate) unsafe fn output<'a>(
    rows: usize,
    cols: usize,
    a_unused: bool,
    beta: *const f64,
    c: *mut f64,
    ldc: *const c_int,
    pos: c_int,
) -> Result<Option<Output<'a>>, BadArg> {
    // SAFETY: the caller's contract; C is borrowed only past the quick return.
    unsafe {
        let beta = real(beta, pos)?;
        let ld = lead(ldc, rows, pos + 2)?;
        if rows == 0 || cols == 0 || (a_unused && beta == 1.0) {
            return Ok(None);
        }
        let c = view_mut(c, span(rows, cols, ld), pos + 1)?;
        Ok(Some(Output {
            c,
            ld,
            beta,
            scale_only: a_unused,
        }))
    }
}

/// C := alpha op(A) op(B) + beta C for column-major A, B, C (reference BLAS
/// DGEMM; TRANSA/TRANSB in N, T, C).
///
/// A bad argument leaves C untouched and is recorded for
/// [`take_blas_error`](crate::take_blas_error).
///
/// # Safety
/// Every pointer is valid for the reads and writes its BLAS meaning implies
/// for the given sizes and leading dimensions, and C does not overlap A or B.
#[unsafe(no_mangle)]
pub unsafe extern "C" fn dgemm_(
    transa: *const c_char,
    transb: *const c_char,
    m: *const c_int,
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
    blas_guard("DGEMM", || {
        // SAFETY: each read below is of a pointer the caller vouches for.
        unsafe {
            let ta = Trans::parse(flag(transa, 1)?, 1)?;
            let tb = Trans::parse(flag(transb, 2)?, 2)?;
            let m = dim(m, 3)?;
            let n = dim(n, 4)?;
            let k = dim(k, 5)?;
            let alpha = real(alpha, 6)?;
            let lda = lead(lda, ta.stored_rows(m, k), 8)?;
            let ldb = lead(ldb, tb.stored_rows(k, n), 10)?;
            let Some(out) = output(m, n, alpha == 0.0 || k == 0, beta, c, ldc, 11)? else {
                return Ok(());
            };
            if out.scale_only {
                scale(out.c, m, n, out.ld, out.beta);
                return Ok(());
            }
            let a = read_operand(a, m, k, lda, ta, 7)?;
            let b = read_operand(b, k, n, ldb, tb, 9)?;
            gemm(alpha, &a, &b, out.beta, out.c, out.ld);
        }
        Ok::<(), BadArg>(())
    })
}

/// C := alpha A B + beta C into the column-major buffer `c`.
fn gemm(alpha: f64, a: &DMatrix<f64>, b: &DMatrix<f64>, beta: f64, c: &mut [f64], ldc: usize) {
    // Row stride 1 keeps C clear of the strided-view bug described at
    // `operand`; large products go to matrixmultiply, which takes strides.
    let mut cv = DMatrixViewMut::from_slice_with_strides_mut(c, a.nrows(), b.ncols(), 1, ldc);
    cv.gemm(alpha, a, b, beta);
}
