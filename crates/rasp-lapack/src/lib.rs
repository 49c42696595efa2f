//! The BLAS/LAPACK routines Clarabel's SDP path links, written in Rust on
//! nalgebra, so that a solver build needs no system libraries.
//!
//! Clarabel 0.11.1 built with `default-features = false` and the features
//! `sdp`, `blas-src`, `lapack-src` declares these Fortran symbols and expects
//! someone to define them: [`dsyevr_`], [`dpotrf_`], [`dpotrs_`],
//! [`dgesdd_`], [`dgesvd_`], [`dgemm_`], [`dsyrk_`] and [`dsyr2k_`]. This
//! crate defines exactly those, with the reference Fortran ABI: every
//! argument by pointer, integers as `c_int`, flags as one byte, no hidden
//! string lengths.
//!
//! # Linking
//!
//! Rust links a dependency only if some code names it, and nothing names
//! these symbols from Rust. Every crate (or test, or binary) that uses
//! Clarabel's SDP path must therefore write
//!
//! ```
//! use rasp_lapack as _;
//! ```
//!
//! or the link fails with undefined references to `dsyevr_` and friends.
//!
//! # Behaviour
//!
//! - The general parameter values of the BLAS/LAPACK specification are
//!   handled where that is cheap (both triangles, both transposes, any alpha
//!   and beta, every leading dimension); what is not supported, as well as
//!   any invalid argument, gives LAPACK's INFO = -i for argument i.
//! - LAPACK routines reject non-finite matrix entries with INFO = -i instead
//!   of iterating on NaN (LAPACKE's convention), and never panic: a caught
//!   panic reports [`INTERNAL_ERROR_INFO`].
//! - BLAS routines have no INFO: a bad argument leaves the output untouched
//!   and is recorded for [`take_blas_error`] (reference BLAS would stop the
//!   program in XERBLA).
//! - Size queries (LWORK = -1) report LAPACK's documented minimum workspace,
//!   at least 1, because callers allocate exactly that and then write
//!   WORK(1). The workspace itself is never used: the routines allocate
//!   their own scratch.
//! - A leading dimension of 0 is accepted for a matrix without rows (LAPACK
//!   demands LD >= 1, but Clarabel passes LD = 0 with N = 0).
//!
//! # OpenBLAS
//!
//! The cargo feature `openblas` compiles none of these symbols and links the
//! system OpenBLAS instead (`openblas-src` with its `system` feature; needs
//! `libopenblas-dev` or equivalent). That pays off for PSD blocks larger than
//! about 100 x 100, where nalgebra's unblocked factorizations fall 2-3x behind
//! OpenBLAS; up to 50 x 50 the two are within 1.5x of each other, and most
//! SOS Gram matrices are far smaller.

#[cfg(not(feature = "openblas"))]
mod cholesky;
#[cfg(not(feature = "openblas"))]
mod eigen;
// With `openblas` only the public error items of ffi remain in use.
#[cfg_attr(feature = "openblas", allow(dead_code))]
mod ffi;
#[cfg(not(feature = "openblas"))]
mod gemm;
#[cfg(not(feature = "openblas"))]
mod rank_k;
#[cfg(not(feature = "openblas"))]
mod svd;

#[cfg(feature = "openblas")]
extern crate openblas_src;

#[cfg(not(feature = "openblas"))]
pub use cholesky::{dpotrf_, dpotrs_};
#[cfg(not(feature = "openblas"))]
pub use eigen::dsyevr_;
pub use ffi::{BlasError, INTERNAL_ERROR_INFO, take_blas_error};
#[cfg(not(feature = "openblas"))]
pub use gemm::dgemm_;
#[cfg(not(feature = "openblas"))]
pub use rank_k::{dsyr2k_, dsyrk_};
#[cfg(not(feature = "openblas"))]
pub use svd::{dgesdd_, dgesvd_};
