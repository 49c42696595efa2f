//! `dgesdd_` and `dgesvd_`: A = U S V^T with orthonormal factors and
//! descending singular values, workspace queries, INFO on bad input.

mod common;

use std::ffi::{c_char, c_int};
use std::ptr;

use common::{Mat, PAD, ci, rng};
use rasp_lapack::{dgesdd_, dgesvd_};

/// Which LAPACK driver, with its job flags (DGESDD uses only the first).
#[derive(Debug, Clone, Copy)]
enum Driver {
    Gesdd(u8),
    Gesvd(u8, u8),
}

/// The sizes of one call; `lwork = None` gives exactly the documented
/// minimum the routine reports.
#[derive(Debug, Clone, Copy)]
struct Args {
    driver: Driver,
    m: c_int,
    n: c_int,
    ldu: usize,
    ldvt: usize,
    lwork: Option<c_int>,
}

#[derive(Debug)]
struct Out {
    info: c_int,
    s: Vec<f64>,
    u: Mat,
    vt: Mat,
    work0: f64,
    a: Mat,
}

fn call(args: Args, a: &Mat) -> Out {
    let (m, n) = (a.rows, a.cols);
    let k = m.min(n);
    let mut a = a.clone();
    let mut s = vec![PAD; k.max(1)];
    let mut u = Mat::from_fn(m.min(args.ldu), k, args.ldu.max(1), |_, _| PAD);
    let mut vt = Mat::from_fn(k.min(args.ldvt), n, args.ldvt.max(1), |_, _| PAD);
    let lwork = match args.lwork {
        Some(l) => l,
        None => {
            call(
                Args {
                    lwork: Some(-1),
                    ..args
                },
                &a,
            )
            .work0 as c_int
        }
    };
    let mut work = vec![PAD; usize::try_from(lwork).unwrap_or(1).max(1)];
    let mut iwork = vec![0; 8 * k.max(1)];
    let mut info = 99;
    let (lda, ldu, ldvt) = (ci(a.ld), ci(args.ldu), ci(args.ldvt));
    // SAFETY: every array is at least as long as LAPACK's rules make the
    // routine read or write for these arguments.
    unsafe {
        match args.driver {
            Driver::Gesdd(jobz) => dgesdd_(
                &(jobz as c_char),
                &args.m,
                &args.n,
                a.data.as_mut_ptr(),
                &lda,
                s.as_mut_ptr(),
                u.data.as_mut_ptr(),
                &ldu,
                vt.data.as_mut_ptr(),
                &ldvt,
                work.as_mut_ptr(),
                &lwork,
                iwork.as_mut_ptr(),
                &mut info,
            ),
            Driver::Gesvd(ju, jv) => dgesvd_(
                &(ju as c_char),
                &(jv as c_char),
                &args.m,
                &args.n,
                a.data.as_mut_ptr(),
                &lda,
                s.as_mut_ptr(),
                u.data.as_mut_ptr(),
                &ldu,
                vt.data.as_mut_ptr(),
                &ldvt,
                work.as_mut_ptr(),
                &lwork,
                &mut info,
            ),
        }
    };
    Out {
        info,
        s,
        u,
        vt,
        work0: work[0],
        a,
    }
}

/// Thin factors for an m x n matrix, leading dimensions padded by `pad`.
fn thin(driver: Driver, a: &Mat, pad: usize) -> Args {
    let k = a.rows.min(a.cols);
    Args {
        driver,
        m: ci(a.rows),
        n: ci(a.cols),
        ldu: a.rows + pad,
        ldvt: k + pad,
        lwork: None,
    }
}

/// Checks the decomposition of `a`; `expect` lists the singular values, or
/// is empty to compare with nalgebra's.
fn check(driver: Driver, a: &Mat, pad: usize, expect: &[f64]) {
    let (m, n) = (a.rows, a.cols);
    let k = m.min(n);
    let case = format!("{driver:?} {m} x {n}");
    let expect = if expect.is_empty() {
        let mut e: Vec<f64> = a.to_na().singular_values().iter().copied().collect();
        e.sort_by(|x, y| y.total_cmp(x));
        e
    } else {
        expect.to_vec()
    };
    let out = call(thin(driver, a, pad), a);
    assert_eq!(out.info, 0, "{case}");
    assert_eq!(out.a, *a, "{case}: A changed");
    let s = &out.s[..k];
    assert!(
        s.windows(2).all(|p| p[0] >= p[1]) && s.iter().all(|&x| x >= 0.0),
        "{case}: {s:?}"
    );
    let scale = a.to_na().amax().max(1.0);
    let tol = 1e-12 * scale * (m + n) as f64;
    for (got, want) in s.iter().zip(&expect) {
        assert!((got - want).abs() < tol, "{case}: {s:?} vs {expect:?}");
    }
    let (want_u, want_vt) = match driver {
        Driver::Gesdd(j) => (
            !j.eq_ignore_ascii_case(&b'N'),
            !j.eq_ignore_ascii_case(&b'N'),
        ),
        Driver::Gesvd(ju, jv) => (
            !ju.eq_ignore_ascii_case(&b'N'),
            !jv.eq_ignore_ascii_case(&b'N'),
        ),
    };
    assert!(
        want_u || out.u.data.iter().all(|&x| x == PAD),
        "{case}: U written"
    );
    assert!(
        want_vt || out.vt.data.iter().all(|&x| x == PAD),
        "{case}: VT written"
    );
    assert!(
        out.u.padding_intact() && out.vt.padding_intact(),
        "{case}: padding written"
    );
    let (u, vt, a_na) = (out.u.to_na(), out.vt.to_na(), a.to_na());
    let eye = nalgebra::DMatrix::identity(k, k);
    if want_u {
        assert!(
            common::max_diff(&(u.transpose() * &u), &eye) < 1e-12 * (m as f64),
            "{case}: U"
        );
        // Each left singular vector: |A^T u_i| = s_i.
        for (i, &si) in s.iter().enumerate() {
            assert!(
                ((a_na.transpose() * u.column(i)).norm() - si).abs() < tol,
                "{case}: u_{i}"
            );
        }
    }
    if want_vt {
        assert!(
            common::max_diff(&(&vt * vt.transpose()), &eye) < 1e-12 * (n as f64),
            "{case}: V^T"
        );
        for (i, &si) in s.iter().enumerate() {
            assert!(
                ((&a_na * vt.row(i).transpose()).norm() - si).abs() < tol,
                "{case}: v_{i}"
            );
        }
    }
    if want_u && want_vt {
        let sigma = nalgebra::DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(s));
        let err = common::max_diff(&(&u * sigma * &vt), &a_na);
        assert!(err < tol, "{case}: |U S V^T - A| = {err}");
    }
}

const DRIVERS: [Driver; 4] = [
    Driver::Gesdd(b'S'),
    Driver::Gesdd(b'n'),
    Driver::Gesvd(b'S', b'S'),
    Driver::Gesvd(b's', b'N'),
];

#[test]
fn hand_computed_singular_values() {
    let a = Mat::from_rows(&[&[3., 0.], &[4., 5.]], 2);
    let d = Mat::from_rows(
        &[
            &[1., 0., 0., 0.],
            &[0., -3., 0., 0.],
            &[0., 0., 2., 0.],
            &[0., 0., 0., 0.5],
        ],
        5,
    );
    for driver in DRIVERS {
        check(driver, &a, 0, &[45f64.sqrt(), 5f64.sqrt()]);
        check(driver, &d, 1, &[3., 2., 1., 0.5]);
    }
}

#[test]
fn clarabel_test_matrices() {
    // Square, wide and tall, from Clarabel's own SVD tests.
    let sq = Mat::from_rows(
        &[
            &[10., 2., 3., 1.],
            &[2., 8., 0., 3.],
            &[3., 0., 6., 2.],
            &[1., 3., 2., 9.],
        ],
        4,
    );
    let wide = Mat::from_rows(&[&[10., 2., 3., 1.], &[2., 8., 0., 3.]], 2);
    let tall = Mat::from_rows(&[&[10., 2.], &[2., 8.], &[3., 1.], &[0., 3.]], 4);
    for driver in DRIVERS {
        for a in [&sq, &wide, &tall] {
            check(driver, a, 0, &[]);
        }
    }
}

#[test]
fn random_matrices_of_every_shape() {
    let mut r = rng(21);
    for (m, n) in [
        (1, 1),
        (1, 5),
        (5, 1),
        (4, 4),
        (6, 3),
        (3, 6),
        (12, 12),
        (25, 9),
    ] {
        for (driver, pad) in DRIVERS.into_iter().zip([0, 2, 1, 0]) {
            check(driver, &Mat::random(&mut r, m, n, m + pad), pad, &[]);
        }
    }
}

#[test]
fn full_jobs_where_they_equal_thin_ones() {
    let mut r = rng(22);
    let sq = Mat::random(&mut r, 5, 5, 5);
    let wide = Mat::random(&mut r, 3, 6, 3);
    let tall = Mat::random(&mut r, 6, 3, 7);
    check(Driver::Gesdd(b'A'), &sq, 0, &[]);
    check(Driver::Gesvd(b'A', b'A'), &sq, 0, &[]);
    check(Driver::Gesvd(b'A', b'S'), &wide, 0, &[]);
    check(Driver::Gesvd(b'S', b'A'), &tall, 0, &[]);
    check(Driver::Gesvd(b'N', b'S'), &tall, 0, &[]);
}

#[test]
fn size_queries_report_the_documented_minimum_and_touch_nothing_else() {
    let a5 = Mat::random(&mut rng(23), 5, 5, 5);
    let a63 = Mat::random(&mut rng(24), 6, 3, 6);
    let cases = [
        (Driver::Gesdd(b'S'), &a5, 4.0 * 25.0 + 35.0),
        (Driver::Gesdd(b'N'), &a5, 15.0 + 35.0),
        (Driver::Gesdd(b'A'), &a5, 100.0 + 30.0 + 5.0),
        (Driver::Gesdd(b'S'), &a63, 36.0 + 21.0),
        (Driver::Gesvd(b'S', b'S'), &a5, 25.0),
        (Driver::Gesvd(b'S', b'S'), &a63, 15.0),
    ];
    for (driver, a, size) in cases {
        let out = call(
            Args {
                lwork: Some(-1),
                ..thin(driver, a, 0)
            },
            a,
        );
        assert_eq!((out.info, out.work0), (0, size), "{driver:?}");
        assert!(
            out.s
                .iter()
                .chain(&out.u.data)
                .chain(&out.vt.data)
                .all(|&x| x == PAD)
        );
        assert_eq!(out.a, *a);
        let short = call(
            Args {
                lwork: Some(size as c_int - 1),
                ..thin(driver, a, 0)
            },
            a,
        );
        let pos = if matches!(driver, Driver::Gesdd(_)) {
            -12
        } else {
            -13
        };
        assert_eq!(short.info, pos, "{driver:?}: LWORK one short");
    }
}

#[test]
fn empty_matrices_return_at_once() {
    // Clarabel passes LDA = M = 0; the query must still say at least 1.
    for lwork in [-1, 1] {
        let (mut work, mut info) = ([0.0], 99);
        // SAFETY: M = 0, so only WORK(1) and INFO are touched.
        unsafe {
            dgesdd_(
                &(b'S' as c_char),
                &0,
                &4,
                ptr::null_mut(),
                &0,
                ptr::null_mut(),
                ptr::null_mut(),
                &0,
                ptr::null_mut(),
                &0,
                work.as_mut_ptr(),
                &lwork,
                ptr::null_mut(),
                &mut info,
            )
        };
        assert_eq!((info, work[0]), (0, 1.0));
        let (mut work, mut info) = ([0.0], 99);
        // SAFETY: as above.
        unsafe {
            dgesvd_(
                &(b'S' as c_char),
                &(b'S' as c_char),
                &3,
                &0,
                ptr::null_mut(),
                &3,
                ptr::null_mut(),
                ptr::null_mut(),
                &3,
                ptr::null_mut(),
                &0,
                work.as_mut_ptr(),
                &lwork,
                &mut info,
            )
        };
        assert_eq!((info, work[0]), (0, 1.0));
    }
}

#[test]
fn bad_arguments_and_non_finite_input() {
    let a = Mat::random(&mut rng(25), 4, 2, 4);
    let sq = Mat::random(&mut rng(26), 3, 3, 3);
    let base = |d| thin(d, &a, 0);
    let (sdd, svd) = (base(Driver::Gesdd(b'S')), base(Driver::Gesvd(b'S', b'S')));
    let cases = [
        (base(Driver::Gesdd(b'O')), &a, -1),
        (base(Driver::Gesdd(b'A')), &a, -1),
        (base(Driver::Gesdd(b'X')), &a, -1),
        (Args { m: -1, ..sdd }, &a, -2),
        (Args { n: -1, ..sdd }, &a, -3),
        (Args { m: 5, ..sdd }, &a, -5),
        (Args { ldu: 3, ..sdd }, &a, -8),
        (Args { ldvt: 1, ..sdd }, &a, -10),
        (
            Args {
                ldvt: 0,
                ..base(Driver::Gesdd(b'N'))
            },
            &a,
            -10,
        ),
        (base(Driver::Gesvd(b'O', b'S')), &a, -1),
        (base(Driver::Gesvd(b'A', b'S')), &a, -1),
        (base(Driver::Gesvd(b'S', b'O')), &a, -2),
        (base(Driver::Gesvd(b'S', b'?')), &a, -2),
        (Args { m: -3, ..svd }, &a, -3),
        (Args { n: -3, ..svd }, &a, -4),
        (Args { m: 5, ..svd }, &a, -6),
        (Args { ldu: 2, ..svd }, &a, -9),
        (Args { ldvt: 1, ..svd }, &a, -11),
        (
            Args {
                driver: Driver::Gesvd(b'A', b'A'),
                ..thin(Driver::Gesvd(b'S', b'S'), &sq, 0)
            },
            &sq,
            0,
        ),
    ];
    for (args, a, info) in cases {
        let out = call(
            Args {
                lwork: Some(1000),
                ..args
            },
            a,
        );
        assert_eq!(out.info, info, "{args:?}");
        if info != 0 {
            assert!(out.s.iter().all(|&x| x == PAD), "{args:?}: S written");
        }
    }
    for bad in [f64::NAN, f64::NEG_INFINITY] {
        let mut b = a.clone();
        b.data[5] = bad;
        assert_eq!(call(sdd, &b).info, -4);
        assert_eq!(call(svd, &b).info, -5);
    }
}
