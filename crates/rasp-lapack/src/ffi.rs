//! Reading Fortran-ABI arguments safely: flags, integers, scalars and
//! column-major matrices behind raw pointers, plus the guards that keep a
//! panic from crossing the `extern "C"` boundary.

use std::cell::Cell;
use std::ffi::{c_char, c_int};
use std::panic::{AssertUnwindSafe, catch_unwind};

/// INFO reported when a routine fails in a way LAPACK has no code for
/// (a caught panic): positive, like LAPACK's "algorithm failed" codes, so
/// callers that only test `INFO != 0` stop, and far from any real code.
pub const INTERNAL_ERROR_INFO: c_int = c_int::MAX;

/// The 1-based position of the first invalid argument, as LAPACK's INFO = -i
/// and BLAS's XERBLA report it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct BadArg(pub c_int);

/// A BLAS routine rejected its arguments (the call did nothing), as reported
/// by [`take_blas_error`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct BlasError {
    /// Upper-case routine name, e.g. `"DGEMM"`.
    pub routine: &'static str,
    /// 1-based position of the offending argument; 0 for an internal failure.
    pub parameter: c_int,
}

thread_local! {
    static LAST_BLAS_ERROR: Cell<Option<BlasError>> = const { Cell::new(None) };
}

/// Returns and clears the last argument error a BLAS routine of this crate
/// recorded on the calling thread.
///
/// BLAS routines have no INFO argument; reference BLAS calls XERBLA, which
/// stops the program. Stopping is not acceptable inside a solver, so the call
/// returns without touching its output and the error is recorded here.
pub fn take_blas_error() -> Option<BlasError> {
    LAST_BLAS_ERROR.with(|e| e.take())
}

/// Runs a LAPACK body and stores its INFO, turning a panic into
/// [`INTERNAL_ERROR_INFO`] instead of an abort.
pub(crate) fn lapack_guard(info: *mut c_int, body: impl FnOnce() -> Result<(), c_int>) {
    let code = match catch_unwind(AssertUnwindSafe(body)) {
        Ok(Ok(())) => 0,
        Ok(Err(code)) => code,
        Err(_) => INTERNAL_ERROR_INFO,
    };
    if !info.is_null() {
        // SAFETY: the caller passes INFO as a valid pointer to one c_int.
        unsafe { info.write(code) };
    }
}

/// Runs a BLAS body; an argument error or a panic is recorded for
/// [`take_blas_error`] and the call returns.
pub(crate) fn blas_guard(routine: &'static str, body: impl FnOnce() -> Result<(), BadArg>) {
    let parameter = match catch_unwind(AssertUnwindSafe(body)) {
        Ok(Ok(())) => return,
        Ok(Err(BadArg(p))) => p,
        Err(_) => 0,
    };
    LAST_BLAS_ERROR.with(|e| e.set(Some(BlasError { routine, parameter })));
}

/// Converts an argument error to LAPACK's INFO convention.
impl From<BadArg> for c_int {
    fn from(b: BadArg) -> c_int {
        -b.0
    }
}

/// Reads a one-byte flag, upper-cased because LSAME ignores case; `None` for
/// a null pointer.
///
/// # Safety
/// `p` is null or points to a readable byte.
pub(crate) unsafe fn flag(p: *const c_char, pos: c_int) -> Result<u8, BadArg> {
    if p.is_null() {
        return Err(BadArg(pos));
    }
    // SAFETY: non-null, and the caller promises it is readable.
    Ok((unsafe { p.read() } as u8).to_ascii_uppercase())
}

/// Reads an integer argument.
///
/// # Safety
/// `p` is null or points to a readable c_int.
pub(crate) unsafe fn int(p: *const c_int, pos: c_int) -> Result<c_int, BadArg> {
    if p.is_null() {
        return Err(BadArg(pos));
    }
    // SAFETY: non-null, and the caller promises it is readable.
    Ok(unsafe { p.read() })
}

/// Reads a dimension: an integer that must not be negative.
///
/// # Safety
/// As [`int`].
pub(crate) unsafe fn dim(p: *const c_int, pos: c_int) -> Result<usize, BadArg> {
    let v = unsafe { int(p, pos) }?;
    usize::try_from(v).map_err(|_| BadArg(pos))
}

/// Reads a scalar argument.
///
/// # Safety
/// `p` is null or points to a readable f64.
pub(crate) unsafe fn real(p: *const f64, pos: c_int) -> Result<f64, BadArg> {
    if p.is_null() {
        return Err(BadArg(pos));
    }
    // SAFETY: non-null, and the caller promises it is readable.
    Ok(unsafe { p.read() })
}

/// Reads a leading dimension, which must cover `rows`.
///
/// LAPACK also demands LD >= 1, but Clarabel passes LD = 0 with N = 0, so a
/// matrix without rows accepts any non-negative LD.
///
/// # Safety
/// As [`int`].
pub(crate) unsafe fn lead(p: *const c_int, rows: usize, pos: c_int) -> Result<usize, BadArg> {
    let ld = unsafe { dim(p, pos) }?;
    if ld < rows.max(1) && rows > 0 {
        return Err(BadArg(pos));
    }
    Ok(ld)
}

/// How many elements a column-major `rows` x `cols` matrix with leading
/// dimension `ld` spans; `None` on overflow.
pub(crate) fn span(rows: usize, cols: usize, ld: usize) -> Option<usize> {
    if rows == 0 || cols == 0 {
        return Some(0);
    }
    ld.checked_mul(cols - 1)?.checked_add(rows)
}

/// Borrows `len` elements behind `p` (nothing for `len == 0`, whatever `p`).
///
/// # Safety
/// When `len > 0` and `p` is non-null, `p` points to `len` readable elements
/// that nothing writes during `'a`.
pub(crate) unsafe fn view<'a, T>(
    p: *const T,
    len: Option<usize>,
    pos: c_int,
) -> Result<&'a [T], BadArg> {
    match len {
        Some(0) => Ok(&[]),
        Some(len) if !p.is_null() && len <= isize::MAX as usize / size_of::<T>() => {
            // SAFETY: the caller's contract, checked for null and size.
            Ok(unsafe { std::slice::from_raw_parts(p, len) })
        }
        _ => Err(BadArg(pos)),
    }
}

/// Mutably borrows `len` elements behind `p`.
///
/// # Safety
/// When `len > 0` and `p` is non-null, `p` points to `len` writable elements
/// that nothing else accesses during `'a`.
pub(crate) unsafe fn view_mut<'a, T>(
    p: *mut T,
    len: Option<usize>,
    pos: c_int,
) -> Result<&'a mut [T], BadArg> {
    match len {
        Some(0) => Ok(&mut []),
        Some(len) if !p.is_null() && len <= isize::MAX as usize / size_of::<T>() => {
            // SAFETY: the caller's contract, checked for null and size.
            Ok(unsafe { std::slice::from_raw_parts_mut(p, len) })
        }
        _ => Err(BadArg(pos)),
    }
}

/// Writes a workspace size into WORK(1) / IWORK(1); a size query must report
/// at least 1, because callers allocate what it says and then write WORK(1).
///
/// # Safety
/// `p` is null or points to one writable element.
pub(crate) unsafe fn report_size<T>(p: *mut T, size: T, pos: c_int) -> Result<(), BadArg> {
    if p.is_null() {
        return Err(BadArg(pos));
    }
    // SAFETY: non-null, and the caller promises it is writable.
    unsafe { p.write(size) };
    Ok(())
}

/// Fails with `pos` unless every element of the `rows` x `cols` block is
/// finite; the factorizations behind this crate may loop or panic on NaN.
pub(crate) fn require_finite(
    a: &[f64],
    rows: usize,
    cols: usize,
    ld: usize,
    pos: c_int,
) -> Result<(), BadArg> {
    for j in 0..cols {
        let col = &a[j * ld..j * ld + rows];
        if !col.iter().all(|x| x.is_finite()) {
            return Err(BadArg(pos));
        }
    }
    Ok(())
}

/// Fails with `pos` unless every element in the stored triangle of the
/// symmetric `n` x `n` matrix is finite.
pub(crate) fn require_finite_triangle(
    a: &[f64],
    n: usize,
    ld: usize,
    uplo: Uplo,
    pos: c_int,
) -> Result<(), BadArg> {
    for j in 0..n {
        let rows = match uplo {
            Uplo::Upper => 0..j + 1,
            Uplo::Lower => j..n,
        };
        if !a[j * ld + rows.start..j * ld + rows.end]
            .iter()
            .all(|x| x.is_finite())
        {
            return Err(BadArg(pos));
        }
    }
    Ok(())
}

/// Which triangle of a symmetric matrix is stored.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Uplo {
    /// The upper triangle, 'U'.
    Upper,
    /// The lower triangle, 'L'.
    Lower,
}

impl Uplo {
    /// Parses 'U' or 'L'.
    pub(crate) fn parse(f: u8, pos: c_int) -> Result<Uplo, BadArg> {
        match f {
            b'U' => Ok(Uplo::Upper),
            b'L' => Ok(Uplo::Lower),
            _ => Err(BadArg(pos)),
        }
    }

    /// Whether element (i, j) lies in the stored triangle.
    pub(crate) fn holds(self, i: usize, j: usize) -> bool {
        match self {
            Uplo::Upper => i <= j,
            Uplo::Lower => i >= j,
        }
    }

    /// Index, in a column-major array with leading dimension `ld`, of the
    /// stored copy of symmetric element (i, j).
    pub(crate) fn index(self, i: usize, j: usize, ld: usize) -> usize {
        if self.holds(i, j) {
            i + j * ld
        } else {
            j + i * ld
        }
    }
}

/// Whether an operand is used as is or transposed.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Trans {
    /// 'N'.
    No,
    /// 'T', or 'C' which means the same for real matrices.
    Yes,
}

impl Trans {
    /// Parses 'N', 'T' or 'C'.
    pub(crate) fn parse(f: u8, pos: c_int) -> Result<Trans, BadArg> {
        match f {
            b'N' => Ok(Trans::No),
            b'T' | b'C' => Ok(Trans::Yes),
            _ => Err(BadArg(pos)),
        }
    }

    /// Rows of the stored matrix whose op is `rows` x `cols`: what its
    /// leading dimension must cover.
    pub(crate) fn stored_rows(self, rows: usize, cols: usize) -> usize {
        match self {
            Trans::No => rows,
            Trans::Yes => cols,
        }
    }
}
