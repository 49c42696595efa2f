//! `dsyrk_` and `dsyr2k_` against naive loops: the UPLO triangle gets the
//! update, the other triangle and the padding stay as they were.

mod common;

use std::ffi::{c_char, c_int};

use common::{Mat, ci, rng};
use rasp_lapack::{BlasError, dsyr2k_, dsyrk_, take_blas_error};

/// The flags and scalars of one update.
#[derive(Debug, Clone, Copy)]
struct Case {
    uplo: u8,
    trans: u8,
    n: c_int,
    k: c_int,
    alpha: f64,
    beta: f64,
}

fn syrk(c: Case, a: &Mat, out: &mut Mat) -> Option<BlasError> {
    // SAFETY: the matrices own ld * cols elements, enough for every call.
    unsafe {
        dsyrk_(
            &(c.uplo as c_char),
            &(c.trans as c_char),
            &c.n,
            &c.k,
            &c.alpha,
            a.data.as_ptr(),
            &ci(a.ld),
            &c.beta,
            out.data.as_mut_ptr(),
            &ci(out.ld),
        )
    };
    take_blas_error()
}

fn syr2k(c: Case, a: &Mat, b: &Mat, out: &mut Mat) -> Option<BlasError> {
    // SAFETY: the matrices own ld * cols elements, enough for every call.
    unsafe {
        dsyr2k_(
            &(c.uplo as c_char),
            &(c.trans as c_char),
            &c.n,
            &c.k,
            &c.alpha,
            a.data.as_ptr(),
            &ci(a.ld),
            b.data.as_ptr(),
            &ci(b.ld),
            &c.beta,
            out.data.as_mut_ptr(),
            &ci(out.ld),
        )
    };
    take_blas_error()
}

/// op(A)(i, l): A is n x k for TRANS = N, k x n otherwise.
fn op(a: &Mat, trans: u8, i: usize, l: usize) -> f64 {
    if trans == b'N' {
        a.at(i, l)
    } else {
        a.at(l, i)
    }
}

/// Checks `got` against `before` updated by `product(i, j)` on the triangle.
fn check_triangle(case: Case, before: &Mat, got: &Mat, product: impl Fn(usize, usize) -> f64) {
    let n = case.n as usize;
    for j in 0..n {
        for i in 0..n {
            let upper = i <= j;
            let stored = if case.uplo == b'U' { upper } else { i >= j };
            let expect = if stored {
                case.alpha * product(i, j)
                    + if case.beta == 0.0 {
                        0.0
                    } else {
                        case.beta * before.at(i, j)
                    }
            } else {
                before.at(i, j)
            };
            let got = got.at(i, j);
            let same = if stored {
                (got - expect).abs() <= 1e-13 * (case.k as f64 + 1.0)
            } else {
                got.to_bits() == expect.to_bits()
            };
            assert!(same, "{case:?} at ({i}, {j}): {got} vs {expect}");
        }
    }
    assert!(got.padding_intact(), "{case:?}: wrote into padding");
}

fn cases() -> Vec<Case> {
    let mut v = vec![];
    for uplo in [b'U', b'L'] {
        for trans in [b'N', b'T'] {
            for (n, k) in [(1, 1), (4, 2), (4, 7), (6, 6), (13, 9)] {
                for (alpha, beta) in [(1.0, 0.0), (2.0, 1.0), (-0.5, 0.25)] {
                    v.push(Case {
                        uplo,
                        trans,
                        n,
                        k,
                        alpha,
                        beta,
                    });
                }
            }
        }
    }
    v
}

#[test]
fn syrk_matches_naive_loop() {
    for case in cases() {
        let mut r = rng((case.n * 100 + case.k) as u64);
        let (n, k) = (case.n as usize, case.k as usize);
        let (ar, ac) = if case.trans == b'N' { (n, k) } else { (k, n) };
        let a = Mat::random(&mut r, ar, ac, ar + 2);
        let before = Mat::random(&mut r, n, n, n + 1);
        let mut c = before.clone();
        assert_eq!(syrk(case, &a, &mut c), None, "{case:?}");
        check_triangle(case, &before, &c, |i, j| {
            (0..case.k as usize)
                .map(|l| op(&a, case.trans, i, l) * op(&a, case.trans, j, l))
                .sum()
        });
    }
}

#[test]
fn syr2k_matches_naive_loop() {
    for case in cases() {
        let mut r = rng((case.n * 100 + case.k) as u64 + 7);
        let (n, k) = (case.n as usize, case.k as usize);
        let (ar, ac) = if case.trans == b'N' { (n, k) } else { (k, n) };
        let a = Mat::random(&mut r, ar, ac, ar + 1);
        let b = Mat::random(&mut r, ar, ac, ar + 3);
        let before = Mat::random(&mut r, n, n, n);
        let mut c = before.clone();
        assert_eq!(syr2k(case, &a, &b, &mut c), None, "{case:?}");
        check_triangle(case, &before, &c, |i, j| {
            (0..case.k as usize)
                .map(|l| {
                    op(&a, case.trans, i, l) * op(&b, case.trans, j, l)
                        + op(&b, case.trans, i, l) * op(&a, case.trans, j, l)
                })
                .sum()
        });
    }
}

#[test]
fn hand_computed_updates() {
    // Clarabel's own syrk and syr2k tests.
    let a = Mat::from_rows(&[&[1., 2., 3.], &[4., 5., 6.]], 2);
    let mut c = Mat::from_fn(2, 2, 2, |_, _| 0.0);
    let case = Case {
        uplo: b'U',
        trans: b'N',
        n: 2,
        k: 3,
        alpha: 1.0,
        beta: 0.0,
    };
    assert_eq!(syrk(case, &a, &mut c), None);
    assert_eq!(c, Mat::from_rows(&[&[14., 32.], &[0., 77.]], 2));

    let mut c = Mat::from_fn(3, 3, 3, |_, _| 1.0);
    let case = Case {
        uplo: b'U',
        trans: b'T',
        n: 3,
        k: 2,
        alpha: 2.0,
        beta: 1.0,
    };
    assert_eq!(syrk(case, &a, &mut c), None);
    assert_eq!(
        c,
        Mat::from_rows(&[&[35., 45., 55.], &[1., 59., 73.], &[1., 1., 91.]], 3)
    );

    let a = Mat::from_rows(&[&[1., -5.], &[-4., 3.], &[2., 6.]], 3);
    let b = Mat::from_rows(&[&[4., 5.], &[2., -2.], &[-3., -2.]], 3);
    let mut c = Mat::from_fn(3, 3, 3, |i, j| if i == j { 1.0 } else { 0.0 });
    let case = Case {
        uplo: b'U',
        trans: b'N',
        n: 3,
        k: 2,
        alpha: 2.0,
        beta: 1.0,
    };
    assert_eq!(syr2k(case, &a, &b, &mut c), None);
    assert_eq!(
        c,
        Mat::from_rows(&[&[-83., 22., 90.], &[0., -55., -4.], &[0., 0., -71.]], 3)
    );
}

#[test]
fn beta_zero_overwrites_nan() {
    let a = Mat::from_rows(&[&[1., 2.], &[3., 4.]], 2);
    let mut c = Mat::from_fn(2, 2, 2, |_, _| f64::NAN);
    let case = Case {
        uplo: b'L',
        trans: b'N',
        n: 2,
        k: 2,
        alpha: 1.0,
        beta: 0.0,
    };
    assert_eq!(syrk(case, &a, &mut c), None);
    assert_eq!([c.at(0, 0), c.at(1, 0), c.at(1, 1)], [5., 11., 25.]);
    assert!(c.at(0, 1).is_nan(), "the upper triangle is not referenced");
}

#[test]
fn bad_arguments_are_reported_and_leave_c_alone() {
    let a = Mat::from_fn(3, 3, 3, |i, j| (i * 3 + j) as f64);
    let base = Case {
        uplo: b'U',
        trans: b'N',
        n: 3,
        k: 3,
        alpha: 1.0,
        beta: 0.0,
    };
    let cases: [(Case, usize, usize, c_int, c_int); 6] = [
        (Case { uplo: b'X', ..base }, 3, 3, 1, 1),
        (
            Case {
                trans: b'Q',
                ..base
            },
            3,
            3,
            2,
            2,
        ),
        (Case { n: -1, ..base }, 3, 3, 3, 3),
        (base, 2, 3, 7, 7),
        (base, 3, 2, 10, 12),
        (
            Case {
                trans: b'T',
                k: 4,
                ..base
            },
            3,
            3,
            7,
            7,
        ),
    ];
    for (case, lda, ldc, syrk_param, syr2k_param) in cases {
        let a = Mat {
            ld: lda,
            ..a.clone()
        };
        let before = Mat {
            ld: ldc,
            ..Mat::from_fn(3, 3, 3, |_, _| 2.0)
        };
        let mut c = before.clone();
        let e = syrk(case, &a, &mut c);
        assert_eq!(
            e,
            Some(BlasError {
                routine: "DSYRK",
                parameter: syrk_param
            }),
            "{case:?}"
        );
        assert_eq!(c, before);
        let e = syr2k(case, &a, &a, &mut c);
        assert_eq!(
            e,
            Some(BlasError {
                routine: "DSYR2K",
                parameter: syr2k_param
            }),
            "{case:?}"
        );
        assert_eq!(c, before);
    }
}
