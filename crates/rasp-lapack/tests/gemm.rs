//! `dgemm_` against a naive triple loop, plus hand-computed cases and
//! argument errors.

mod common;

use std::ffi::{c_char, c_int};
use std::ptr;

use common::{Mat, ci, rng};
use rasp_lapack::{BlasError, dgemm_, take_blas_error};

/// One call: C := alpha op(A) op(B) + beta C.
struct Call<'a> {
    ta: u8,
    tb: u8,
    m: c_int,
    n: c_int,
    k: c_int,
    alpha: f64,
    a: &'a Mat,
    b: &'a Mat,
    beta: f64,
    c: &'a mut Mat,
}

fn run(call: Call<'_>) -> Option<BlasError> {
    // SAFETY: the matrices own ld * cols elements, enough for every call
    // these tests make.
    unsafe {
        dgemm_(
            &(call.ta as c_char),
            &(call.tb as c_char),
            &call.m,
            &call.n,
            &call.k,
            &call.alpha,
            call.a.data.as_ptr(),
            &ci(call.a.ld),
            call.b.data.as_ptr(),
            &ci(call.b.ld),
            &call.beta,
            call.c.data.as_mut_ptr(),
            &ci(call.c.ld),
        )
    };
    take_blas_error()
}

/// A call with TRANSA = TRANSB = N and null A and B, which BLAS allows when
/// the sizes make it reference neither, so it cannot go through [`Call`].
fn run_without_operands(
    [m, n, k]: [c_int; 3],
    alpha: f64,
    [lda, ldb]: [c_int; 2],
    beta: f64,
    c: &mut [f64],
    ldc: c_int,
) -> Option<BlasError> {
    // SAFETY: dgemm_ rejects the null A and B wherever it would read them,
    // and the tests pass a C that covers M, N and LDC.
    unsafe {
        dgemm_(
            &(b'N' as c_char),
            &(b'N' as c_char),
            &m,
            &n,
            &k,
            &alpha,
            ptr::null(),
            &lda,
            ptr::null(),
            &ldb,
            &beta,
            c.as_mut_ptr(),
            &ldc,
        )
    };
    take_blas_error()
}

/// op(A)(i, j).
fn op(a: &Mat, t: u8, i: usize, j: usize) -> f64 {
    if t.eq_ignore_ascii_case(&b'N') {
        a.at(i, j)
    } else {
        a.at(j, i)
    }
}

/// Random case of the given shape with `pad` extra rows in every leading
/// dimension, checked against the triple loop.
fn check(ta: u8, tb: u8, (m, n, k): (usize, usize, usize), alpha: f64, beta: f64, pad: usize) {
    let mut r = rng((m * 10_000 + n * 100 + k) as u64);
    let (ar, ac) = if ta.eq_ignore_ascii_case(&b'N') {
        (m, k)
    } else {
        (k, m)
    };
    let (br, bc) = if tb.eq_ignore_ascii_case(&b'N') {
        (k, n)
    } else {
        (n, k)
    };
    let a = Mat::random(&mut r, ar, ac, ar + pad);
    let b = Mat::random(&mut r, br, bc, br + pad);
    let mut c = Mat::random(&mut r, m, n, m + pad);
    if beta == 0.0 {
        // BLAS never reads C when beta = 0: NaN there must not leak out.
        c = Mat::from_fn(m, n, m + pad, |_, _| f64::NAN);
    }
    let expect = Mat::from_fn(m, n, m + pad, |i, j| {
        let p: f64 = (0..k).map(|l| op(&a, ta, i, l) * op(&b, tb, l, j)).sum();
        alpha * p + if beta == 0.0 { 0.0 } else { beta * c.at(i, j) }
    });
    let case = format!(
        "{} {} m={m} n={n} k={k} alpha={alpha} beta={beta}",
        ta as char, tb as char
    );
    let call = Call {
        ta,
        tb,
        m: ci(m),
        n: ci(n),
        k: ci(k),
        alpha,
        a: &a,
        b: &b,
        beta,
        c: &mut c,
    };
    assert_eq!(run(call), None, "{case}");
    assert!(c.padding_intact(), "{case}: wrote into padding");
    let err = common::max_diff(&c.to_na(), &expect.to_na());
    assert!(err <= 1e-13 * (k as f64 + 1.0), "{case}: error {err}");
}

#[test]
fn matches_triple_loop_for_all_transposes_and_shapes() {
    // Small shapes take nalgebra's own loops, large ones matrixmultiply.
    let shapes = [
        (1, 1, 1),
        (2, 3, 4),
        (4, 4, 4),
        (5, 7, 3),
        (9, 6, 11),
        (33, 17, 20),
    ];
    for (ta, tb) in [
        (b'N', b'N'),
        (b'N', b'T'),
        (b'T', b'N'),
        (b'T', b'T'),
        (b'C', b'n'),
    ] {
        for shape in shapes {
            check(ta, tb, shape, 1.0, 0.0, 0);
            check(ta, tb, shape, 1.0, 1.0, 3);
            check(ta, tb, shape, -0.5, 2.5, 1);
        }
    }
}

#[test]
fn hand_computed_products() {
    // The column-major data of Clarabel's own dgemm test.
    let a = Mat::from_rows(&[&[1., 2., 3.], &[4., 5., 6.]], 2);
    let b = Mat::from_rows(
        &[&[1., 2., 3., 4.], &[5., 6., 7., 8.], &[9., 10., 11., 12.]],
        3,
    );
    let mut c = Mat::from_rows(&[&[2., 6., 0., 4.], &[7., 2., 7., 2.]], 2);
    let call = Call {
        ta: b'N',
        tb: b'N',
        m: 2,
        n: 4,
        k: 3,
        alpha: 1.0,
        a: &a,
        b: &b,
        beta: 1.0,
        c: &mut c,
    };
    assert_eq!(run(call), None);
    assert_eq!(c.data, [40., 90., 50., 100., 50., 120., 60., 130.]);

    // C = B^T A^T, 4 x 2, with C's leading dimension 5.
    let mut c = Mat::from_fn(4, 2, 5, |_, _| 0.0);
    let call = Call {
        ta: b'T',
        tb: b'T',
        m: 4,
        n: 2,
        k: 3,
        alpha: 1.0,
        a: &b,
        b: &a,
        beta: 0.0,
        c: &mut c,
    };
    assert_eq!(run(call), None);
    let expect = Mat::from_rows(&[&[38., 83.], &[44., 98.], &[50., 113.], &[56., 128.]], 5);
    assert_eq!(c, expect);
}

#[test]
fn alpha_zero_or_empty_inner_dimension_only_scales_c() {
    let mut c = Mat::from_rows(&[&[1., 2.], &[3., 4.]], 2);
    // alpha = 0: A and B are not referenced, so null pointers are fine.
    assert_eq!(
        run_without_operands([2, 2, 3], 0.0, [2, 3], 3.0, &mut c.data, 2),
        None
    );
    assert_eq!(c.data, [3., 9., 6., 12.]);
    // k = 0 with beta = 0 clears C, NaN included.
    c.data[0] = f64::NAN;
    assert_eq!(
        run_without_operands([2, 2, 0], 1.0, [2, 1], 0.0, &mut c.data, 2),
        None
    );
    assert_eq!(c.data, [0.0; 4]);
}

#[test]
fn empty_output_does_nothing() {
    // Clarabel passes leading dimension 0 when a dimension is 0.
    let mut c = [5.0];
    // m = 0, so no matrix is referenced.
    assert_eq!(
        run_without_operands([0, 3, 2], 1.0, [0, 2], 0.0, &mut c, 0),
        None
    );
    assert_eq!(c, [5.0]);
}

#[test]
fn bad_arguments_are_reported_and_leave_c_alone() {
    let a = Mat::from_fn(3, 3, 3, |i, j| (i + j) as f64);
    let cases: [(u8, u8, [c_int; 3], usize, usize, c_int); 7] = [
        (b'X', b'N', [3, 3, 3], 3, 3, 1),
        (b'N', b'?', [3, 3, 3], 3, 3, 2),
        (b'N', b'N', [-1, 3, 3], 3, 3, 3),
        (b'N', b'N', [3, -2, 3], 3, 3, 4),
        (b'N', b'N', [3, 3, -3], 3, 3, 5),
        (b'N', b'N', [3, 3, 3], 2, 3, 8),
        (b'N', b'N', [3, 3, 3], 3, 2, 13),
    ];
    for (ta, tb, [m, n, k], lda, ldc, param) in cases {
        let mut c = Mat::from_fn(3, 3, 3, |_, _| 1.0);
        let a = Mat {
            ld: lda,
            ..a.clone()
        };
        let mut c2 = Mat {
            ld: ldc,
            ..c.clone()
        };
        let call = Call {
            ta,
            tb,
            m,
            n,
            k,
            alpha: 1.0,
            a: &a,
            b: &a,
            beta: 0.0,
            c: &mut c2,
        };
        assert_eq!(
            run(call),
            Some(BlasError {
                routine: "DGEMM",
                parameter: param
            })
        );
        c.ld = ldc;
        assert_eq!(c2, c, "parameter {param}: C changed");
    }
}
