//! `dpotrf_` and `dpotrs_`: factors that reproduce A, LAPACK's INFO on
//! matrices that are not positive definite, solve residuals, bad arguments.

mod common;

use std::ffi::{c_char, c_int};
use std::ptr;

use common::{Mat, ci, rng};
use rasp_lapack::{dpotrf_, dpotrs_};

fn potrf(uplo: u8, n: c_int, a: &mut Mat) -> c_int {
    let mut info = 99;
    // SAFETY: the matrix owns ld * cols elements.
    unsafe {
        dpotrf_(
            &(uplo as c_char),
            &n,
            a.data.as_mut_ptr(),
            &ci(a.ld),
            &mut info,
        )
    };
    info
}

fn potrs(uplo: u8, n: c_int, nrhs: c_int, a: &Mat, b: &mut Mat) -> c_int {
    let mut info = 99;
    // SAFETY: the matrices own ld * cols elements.
    unsafe {
        dpotrs_(
            &(uplo as c_char),
            &n,
            &nrhs,
            a.data.as_ptr(),
            &ci(a.ld),
            b.data.as_mut_ptr(),
            &ci(b.ld),
            &mut info,
        )
    };
    info
}

/// The triangular factor as a lower-triangular L with A = L L^T.
fn lower_factor(uplo: u8, f: &Mat) -> nalgebra::DMatrix<f64> {
    let n = f.rows;
    nalgebra::DMatrix::from_fn(n, n, |i, j| match (i >= j, uplo) {
        (false, _) => 0.0,
        (true, b'L') => f.at(i, j),
        (true, _) => f.at(j, i),
    })
}

/// Factors `a` and checks INFO; on success also that the factor reproduces
/// A, that the unreferenced triangle is untouched and, when given, that the
/// factor equals `factor` (lower triangular, row by row).
fn check(uplo: u8, a: &Mat, info: c_int, factor: Option<&[&[f64]]>) {
    let mut f = a.clone();
    assert_eq!(
        potrf(uplo, ci(a.rows), &mut f),
        info,
        "{} {a:?}",
        uplo as char
    );
    assert!(f.padding_intact());
    if info != 0 {
        return;
    }
    let n = a.rows;
    for j in 0..n {
        for i in 0..n {
            let referenced = if uplo == b'L' { i >= j } else { i <= j };
            if !referenced {
                assert_eq!(
                    f.at(i, j).to_bits(),
                    a.at(i, j).to_bits(),
                    "({i}, {j}) changed"
                );
            }
        }
    }
    let l = lower_factor(uplo, &f);
    let sym = nalgebra::DMatrix::from_fn(n, n, |i, j| a.at(i.max(j), i.min(j)));
    let sym = if uplo == b'L' {
        sym
    } else {
        nalgebra::DMatrix::from_fn(n, n, |i, j| a.at(i.min(j), i.max(j)))
    };
    let err = common::max_diff(&(&l * l.transpose()), &sym);
    assert!(
        err < 1e-12 * n as f64 * sym.amax().max(1.0),
        "n = {n}: |L L^T - A| = {err}"
    );
    if let Some(expect) = factor {
        let expect = Mat::from_rows(expect, n).to_na();
        assert!(common::max_diff(&l, &expect) < 1e-14, "{l} vs {expect}");
    }
}

#[test]
fn hand_computed_factors() {
    let a = Mat::from_rows(
        &[&[4., 12., -16.], &[12., 37., -43.], &[-16., -43., 98.]],
        3,
    );
    let l: &[&[f64]] = &[&[2., 0., 0.], &[6., 1., 0.], &[-8., 5., 3.]];
    check(b'L', &a, 0, Some(l));
    check(b'U', &a, 0, Some(l));
    // A = L L^T with row i of L equal to (1, 2, ..., i + 1).
    let a = Mat::from_rows(
        &[
            &[1., 1., 1., 1.],
            &[1., 5., 5., 5.],
            &[1., 5., 14., 14.],
            &[1., 5., 14., 30.],
        ],
        6,
    );
    let l: &[&[f64]] = &[
        &[1., 0., 0., 0.],
        &[1., 2., 0., 0.],
        &[1., 2., 3., 0.],
        &[1., 2., 3., 4.],
    ];
    check(b'L', &a, 0, Some(l));
    check(b'u', &a, 0, Some(l));
}

#[test]
fn random_spd_matrices_factor() {
    let mut r = rng(1);
    for n in [1, 2, 4, 7, 16, 40] {
        for (uplo, pad) in [(b'L', 0), (b'U', 0), (b'L', 3), (b'U', 5)] {
            check(uplo, &Mat::random_spd(&mut r, n, n + pad), 0, None);
        }
    }
}

#[test]
fn info_names_the_first_leading_minor_that_is_not_positive() {
    let cases: [(&[&[f64]], c_int); 6] = [
        (&[&[0., 0.], &[0., 0.]], 1),
        (&[&[-1., 0.], &[0., 1.]], 1),
        (&[&[1., 2.], &[2., 1.]], 2),
        // Positive semidefinite but singular: minor 2 is exactly zero.
        (&[&[1., 1.], &[1., 1.]], 2),
        (
            &[
                &[1., 0., 0., 0.],
                &[0., 1., 0., 0.],
                &[0., 0., -1., 0.],
                &[0., 0., 0., 1.],
            ],
            3,
        ),
        (
            &[
                &[2., 1., 0., 0.],
                &[1., 2., 1., 0.],
                &[0., 1., 2., 1.],
                &[0., 0., 1., -5.],
            ],
            4,
        ),
    ];
    for (rows, info) in cases {
        let a = Mat::from_rows(rows, rows.len() + 1);
        check(b'L', &a, info, None);
        check(b'U', &a, info, None);
    }
}

#[test]
fn non_finite_entries_are_rejected_only_where_referenced() {
    for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let mut a = Mat::random_spd(&mut rng(2), 5, 5);
        a.data[3 + 5] = bad; // (3, 1), in the lower triangle
        check(b'L', &a, -3, None);
        check(b'U', &a, 0, None);
        a.data[4 * 5 + 4] = bad; // (4, 4), on the diagonal
        check(b'U', &a, -3, None);
    }
}

#[test]
fn potrf_bad_arguments() {
    let a = Mat::random_spd(&mut rng(3), 4, 4);
    for (uplo, n, ld, info) in [
        (b'X', 4, 4, -1),
        (b'L', -1, 4, -2),
        (b'L', 4, 3, -4),
        (b'U', 4, 0, -4),
    ] {
        let mut f = Mat { ld, ..a.clone() };
        assert_eq!(potrf(uplo, n, &mut f), info);
        assert_eq!(f.data, a.data, "INFO = {info} but A changed");
    }
    // N = 0 arrives with LDA = 0 and no matrix at all.
    let mut info = 99;
    // SAFETY: N = 0, so A is not referenced.
    unsafe { dpotrf_(&(b'L' as c_char), &0, ptr::null_mut(), &0, &mut info) };
    assert_eq!(info, 0);
}

#[test]
fn potrs_solves_with_small_residual() {
    let mut r = rng(4);
    for n in [1, 4, 9, 30] {
        for (uplo, nrhs, pad) in [(b'L', 1, 0), (b'L', 3, 2), (b'U', 2, 1), (b'U', 5, 0)] {
            let a = Mat::random_spd(&mut r, n, n + pad);
            let b = Mat::random(&mut r, n, nrhs, n + pad);
            let mut f = a.clone();
            assert_eq!(potrf(uplo, ci(n), &mut f), 0);
            let mut x = b.clone();
            assert_eq!(potrs(uplo, ci(n), ci(nrhs), &f, &mut x), 0);
            assert!(x.padding_intact());
            let sym = nalgebra::DMatrix::from_fn(n, n, |i, j| a.at(i, j));
            let residual = common::max_diff(&(&sym * x.to_na()), &b.to_na());
            assert!(residual < 1e-12 * n as f64, "n = {n}: residual {residual}");
        }
    }
}

#[test]
fn potrs_hand_computed() {
    // With L = [[2, 0], [1, 3]], A = [[4, 2], [2, 10]] and A (1, 2) = (8, 22).
    let f = Mat::from_rows(&[&[2., 0.], &[1., 3.]], 2);
    let mut b = Mat::from_rows(&[&[8.], &[22.]], 2);
    assert_eq!(potrs(b'L', 2, 1, &f, &mut b), 0);
    assert_eq!(b.data, [1., 2.]);
}

/// UPLO, N, NRHS, A, LDA, B, LDB and the INFO expected.
type PotrsCase<'a> = (u8, c_int, c_int, &'a Mat, usize, &'a Mat, usize, c_int);

#[test]
fn potrs_bad_arguments_and_non_finite_input() {
    let f = Mat::random_spd(&mut rng(5), 4, 4);
    let b = Mat::random(&mut rng(6), 4, 2, 4);
    let nan_b = Mat::from_fn(4, 2, 4, |i, _| if i == 2 { f64::NAN } else { 1.0 });
    let nan_f = Mat::from_fn(4, 4, 4, |i, j| {
        if (i, j) == (3, 0) {
            f64::NAN
        } else {
            f.at(i, j)
        }
    });
    let cases: [PotrsCase<'_>; 7] = [
        (b'Z', 4, 2, &f, 4, &b, 4, -1),
        (b'L', -4, 2, &f, 4, &b, 4, -2),
        (b'L', 4, -2, &f, 4, &b, 4, -3),
        (b'L', 4, 2, &f, 3, &b, 4, -5),
        (b'L', 4, 2, &f, 4, &b, 2, -7),
        (b'L', 4, 2, &nan_f, 4, &b, 4, -4),
        (b'L', 4, 2, &f, 4, &nan_b, 4, -6),
    ];
    for (uplo, n, nrhs, a, lda, b, ldb, info) in cases {
        let a = Mat {
            ld: lda,
            ..a.clone()
        };
        let mut x = Mat {
            ld: ldb,
            ..b.clone()
        };
        assert_eq!(potrs(uplo, n, nrhs, &a, &mut x), info);
        assert_eq!(
            x.data.iter().map(|v| v.to_bits()).collect::<Vec<_>>(),
            b.data.iter().map(|v| v.to_bits()).collect::<Vec<_>>()
        );
    }
    // NaN in the unreferenced triangle is fine.
    let mut x = b.clone();
    assert_eq!(potrs(b'U', 4, 2, &nan_f, &mut x), 0);
}
