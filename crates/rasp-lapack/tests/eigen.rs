//! `dsyevr_`: ascending eigenvalues equal to nalgebra's, eigenvectors that
//! diagonalise A, the RANGE subsets, size queries and INFO on bad input.

mod common;

use std::ffi::{c_char, c_int};
use std::ptr;

use common::{Mat, PAD, ci, rng};
use rasp_lapack::dsyevr_;

/// The flags and sizes of one call; `lwork`/`liwork` < 0 asks for a query.
#[derive(Debug, Clone, Copy)]
struct Args {
    jobz: u8,
    range: u8,
    uplo: u8,
    n: c_int,
    vl: f64,
    vu: f64,
    il: c_int,
    iu: c_int,
    ldz: c_int,
    lwork: c_int,
    liwork: c_int,
}

impl Args {
    /// All eigenvalues of an n x n matrix, with enough workspace.
    fn all(jobz: u8, uplo: u8, n: usize) -> Args {
        let n = ci(n);
        Args {
            jobz,
            range: b'A',
            uplo,
            n,
            vl: 0.0,
            vu: 0.0,
            il: 0,
            iu: 0,
            ldz: n.max(1),
            lwork: 26 * n.max(1),
            liwork: 10 * n.max(1),
        }
    }
}

/// What a call left behind.
#[derive(Debug)]
struct Out {
    info: c_int,
    m: c_int,
    w: Vec<f64>,
    z: Mat,
    isuppz: Vec<c_int>,
    work0: f64,
    iwork0: c_int,
    a: Mat,
}

fn syevr(args: Args, a: &Mat) -> Out {
    let n = a.rows;
    let mut a = a.clone();
    let mut m = -5;
    let mut w = vec![PAD; n.max(1)];
    let ldz = usize::try_from(args.ldz).unwrap_or(1).max(1);
    let mut z = Mat::from_fn(ldz.min(n), n, ldz, |_, _| PAD);
    let mut isuppz = vec![-3; 2 * n.max(1)];
    let mut work = vec![PAD; usize::try_from(args.lwork).unwrap_or(1).max(1)];
    let mut iwork = vec![-3; usize::try_from(args.liwork).unwrap_or(1).max(1)];
    let mut info = 99;
    // SAFETY: every array is at least as long as LAPACK's rules make dsyevr
    // read or write for these arguments.
    unsafe {
        dsyevr_(
            &(args.jobz as c_char),
            &(args.range as c_char),
            &(args.uplo as c_char),
            &args.n,
            a.data.as_mut_ptr(),
            &ci(a.ld),
            &args.vl,
            &args.vu,
            &args.il,
            &args.iu,
            &-1.0,
            &mut m,
            w.as_mut_ptr(),
            z.data.as_mut_ptr(),
            &args.ldz,
            isuppz.as_mut_ptr(),
            work.as_mut_ptr(),
            &args.lwork,
            iwork.as_mut_ptr(),
            &args.liwork,
            &mut info,
        )
    };
    Out {
        info,
        m,
        w,
        z,
        isuppz,
        work0: work[0],
        iwork0: iwork[0],
        a,
    }
}

/// The symmetric matrix whose `uplo` triangle is stored in `a`, with the
/// other triangle overwritten by NaN to prove it is never read.
fn stored(a: &Mat, uplo: u8) -> Mat {
    Mat::from_fn(a.rows, a.cols, a.ld, |i, j| {
        let keep = if uplo == b'U' { i <= j } else { i >= j };
        if keep { a.at(i, j) } else { f64::NAN }
    })
}

/// Checks eigenvalues (and with JOBZ = V eigenvectors) of the symmetric `a`
/// against `expect` ascending, or nalgebra's sorted eigenvalues when empty.
fn check(jobz: u8, uplo: u8, a: &Mat, expect: &[f64]) {
    let n = a.rows;
    let sym = a.to_na();
    let expect = if expect.is_empty() {
        let mut e: Vec<f64> = sym
            .clone()
            .symmetric_eigen()
            .eigenvalues
            .iter()
            .copied()
            .collect();
        e.sort_by(f64::total_cmp);
        e
    } else {
        expect.to_vec()
    };
    let input = stored(a, uplo);
    let out = syevr(Args::all(jobz, uplo, n), &input);
    let case = format!("{} {} n = {n}", jobz as char, uplo as char);
    assert_eq!((out.info, out.m), (0, ci(n)), "{case}");
    assert!(
        out.w.windows(2).all(|p| p[0] <= p[1]),
        "{case}: not ascending {:?}",
        out.w
    );
    let scale = sym.amax().max(1.0);
    for (got, want) in out.w.iter().zip(&expect) {
        assert!(
            (got - want).abs() < 1e-12 * scale * n as f64,
            "{case}: {:?} vs {expect:?}",
            out.w
        );
    }
    let same_bits = |x: &Mat, y: &Mat| {
        x.data
            .iter()
            .zip(&y.data)
            .all(|(p, q)| p.to_bits() == q.to_bits())
    };
    assert!(same_bits(&out.a, &input), "{case}: A changed");
    if jobz == b'V' {
        let z = out.z.to_na();
        let d = nalgebra::DMatrix::from_diagonal(&nalgebra::DVector::from_column_slice(&out.w));
        let residual = common::max_diff(&(&sym * &z), &(&z * d));
        assert!(
            residual < 1e-12 * scale * n as f64,
            "{case}: |A Z - Z W| = {residual}"
        );
        let ortho = common::max_diff(&(z.transpose() * &z), &nalgebra::DMatrix::identity(n, n));
        assert!(ortho < 1e-12 * n as f64, "{case}: |Z^T Z - I| = {ortho}");
        for c in 0..n {
            let (lo, hi) = (out.isuppz[2 * c], out.isuppz[2 * c + 1]);
            assert!(
                1 <= lo && lo <= hi && hi <= ci(n),
                "{case}: ISUPPZ {lo} {hi}"
            );
        }
    }
}

#[test]
fn hand_computed_spectra() {
    // Clarabel's own test matrix, and an unsorted diagonal.
    let a = Mat::from_rows(
        &[
            &[3., 2., 4., 0.],
            &[2., 0., 2., 0.],
            &[4., 2., 3., 0.],
            &[0., 0., 0., 9.],
        ],
        4,
    );
    let d = Mat::from_rows(
        &[
            &[3., 0., 0., 0.],
            &[0., 1., 0., 0.],
            &[0., 0., 2., 0.],
            &[0., 0., 0., -5.],
        ],
        6,
    );
    for jobz in [b'N', b'V'] {
        for uplo in [b'U', b'L'] {
            check(jobz, uplo, &a, &[-1., -1., 8., 9.]);
            check(jobz, uplo, &d, &[-5., 1., 2., 3.]);
        }
    }
}

#[test]
fn random_symmetric_matrices() {
    let mut r = rng(11);
    for n in [1, 2, 4, 5, 10, 31] {
        for (jobz, uplo, pad) in [
            (b'N', b'U', 0),
            (b'N', b'L', 2),
            (b'V', b'U', 1),
            (b'V', b'l', 0),
        ] {
            check(jobz, uplo, &Mat::random_symmetric(&mut r, n, n + pad), &[]);
        }
    }
}

#[test]
fn ranges_select_by_index_and_by_value() {
    let a = Mat::random_symmetric(&mut rng(12), 9, 9);
    let all = syevr(Args::all(b'V', b'U', 9), &a);
    assert_eq!(all.info, 0);
    for (il, iu) in [(1, 9), (1, 1), (4, 6), (9, 9)] {
        let out = syevr(
            Args {
                range: b'I',
                il,
                iu,
                ..Args::all(b'V', b'U', 9)
            },
            &a,
        );
        assert_eq!((out.info, out.m), (0, iu - il + 1));
        let (lo, hi) = (il as usize - 1, iu as usize);
        assert_eq!(out.w[..hi - lo], all.w[lo..hi]);
        for c in 0..hi - lo {
            // Eigenvectors are determined up to sign.
            let dot: f64 = (0..9).map(|i| out.z.at(i, c) * all.z.at(i, lo + c)).sum();
            assert!((dot.abs() - 1.0).abs() < 1e-10, "IL = {il}, column {c}");
        }
    }
    // JOBZ = N takes another algorithm, so compare with a tolerance and
    // put the interval ends between eigenvalues.
    let (vl, vu) = ((all.w[2] + all.w[3]) / 2.0, (all.w[6] + all.w[7]) / 2.0);
    let out = syevr(
        Args {
            jobz: b'N',
            range: b'V',
            vl,
            vu,
            ..Args::all(b'N', b'U', 9)
        },
        &a,
    );
    assert_eq!((out.info, out.m), (0, 4));
    assert!(
        out.w[..4]
            .iter()
            .zip(&all.w[3..7])
            .all(|(x, y)| (x - y).abs() < 1e-12)
    );
    let out = syevr(
        Args {
            range: b'V',
            vl: 1e3,
            vu: 2e3,
            ..Args::all(b'N', b'U', 9)
        },
        &a,
    );
    assert_eq!((out.info, out.m), (0, 0));
    // Powers of two come out exact, which shows (vl, vu] is half open.
    let d = Mat::from_fn(5, 5, 5, |i, j| if i == j { f64::from(1 << i) } else { 0.0 });
    for jobz in [b'N', b'V'] {
        let out = syevr(
            Args {
                range: b'V',
                vl: 2.0,
                vu: 8.0,
                ..Args::all(jobz, b'L', 5)
            },
            &d,
        );
        assert_eq!(
            (out.info, out.m, &out.w[..2]),
            (0, 2, &[4.0, 8.0][..]),
            "{}",
            jobz as char
        );
    }
}

#[test]
fn size_query_reports_workspace_and_touches_nothing_else() {
    let a = Mat::random_symmetric(&mut rng(13), 6, 6);
    for (lwork, liwork) in [(-1, -1), (-1, 60), (156, -1)] {
        let out = syevr(
            Args {
                lwork,
                liwork,
                ..Args::all(b'N', b'U', 6)
            },
            &a,
        );
        assert_eq!(out.info, 0);
        assert_eq!(
            (out.work0, out.iwork0),
            (156.0, 60.0 as c_int),
            "26 N and 10 N"
        );
        assert_eq!(out.m, -5, "M untouched");
        assert!(out.w.iter().all(|&w| w == PAD), "W untouched");
        assert_eq!(out.a, a);
    }
}

#[test]
fn empty_matrix_arrives_with_zero_leading_dimension() {
    // What Clarabel does for N = 0: query, then call with the reported sizes.
    for lwork in [-1, 1] {
        let mut m = -5;
        let (mut work, mut iwork, mut info) = ([0.0], [0], 99);
        // SAFETY: N = 0, so only M, WORK(1), IWORK(1) and INFO are touched.
        unsafe {
            dsyevr_(
                &(b'N' as c_char),
                &(b'A' as c_char),
                &(b'U' as c_char),
                &0,
                ptr::null_mut(),
                &0,
                &0.0,
                &0.0,
                &0,
                &0,
                &-1.0,
                &mut m,
                ptr::null_mut(),
                ptr::null_mut(),
                &0,
                ptr::null_mut(),
                work.as_mut_ptr(),
                &lwork,
                iwork.as_mut_ptr(),
                &lwork,
                &mut info,
            )
        };
        assert_eq!(info, 0);
        assert_eq!(
            (work[0], iwork[0]),
            (1.0, 1),
            "a size query reports at least 1"
        );
        if lwork == 1 {
            assert_eq!(m, 0);
        }
    }
}

#[test]
fn bad_arguments_and_non_finite_input() {
    let a = Mat::random_symmetric(&mut rng(14), 5, 5);
    let base = Args::all(b'V', b'U', 5);
    let cases = [
        (Args { jobz: b'X', ..base }, -1),
        (
            Args {
                range: b'B',
                ..base
            },
            -2,
        ),
        (Args { uplo: b'A', ..base }, -3),
        (Args { n: -1, ..base }, -4),
        (
            Args {
                range: b'V',
                vl: 1.0,
                vu: 1.0,
                ..base
            },
            -8,
        ),
        (
            Args {
                range: b'I',
                il: 0,
                iu: 3,
                ..base
            },
            -9,
        ),
        (
            Args {
                range: b'I',
                il: 6,
                iu: 6,
                ..base
            },
            -9,
        ),
        (
            Args {
                range: b'I',
                il: 3,
                iu: 2,
                ..base
            },
            -10,
        ),
        (
            Args {
                range: b'I',
                il: 3,
                iu: 6,
                ..base
            },
            -10,
        ),
        (Args { ldz: 4, ..base }, -15),
        (
            Args {
                jobz: b'N',
                ldz: 0,
                ..base
            },
            -15,
        ),
        (Args { lwork: 129, ..base }, -18),
        (Args { liwork: 49, ..base }, -20),
    ];
    for (args, info) in cases {
        let out = syevr(args, &a);
        assert_eq!(out.info, info, "{args:?}");
        assert!(out.w.iter().all(|&w| w == PAD));
    }
    let short = Mat { ld: 4, ..a.clone() };
    assert_eq!(syevr(base, &short).info, -6);
    for bad in [f64::NAN, f64::INFINITY] {
        let mut b = a.clone();
        b.data[1 + 3 * 5] = bad; // (1, 3): upper triangle
        assert_eq!(syevr(base, &b).info, -5);
        assert_eq!(syevr(Args { uplo: b'L', ..base }, &b).info, 0);
    }
}

#[test]
fn extreme_scales_and_degenerate_spectra() {
    let base: [&[f64]; 4] = [
        &[3., 2., 4., 0.],
        &[2., 0., 2., 0.],
        &[4., 2., 3., 0.],
        &[0., 0., 0., 9.],
    ];
    for scale in [1e-150, 1e-20, 1e20, 1e150] {
        let a = Mat::from_fn(4, 4, 4, |i, j| base[i][j] * scale);
        for jobz in [b'N', b'V'] {
            let out = syevr(Args::all(jobz, b'U', 4), &a);
            assert_eq!(out.info, 0);
            for (got, want) in out.w.iter().zip([-1., -1., 8., 9.]) {
                assert!(
                    (got / scale - want).abs() < 1e-12,
                    "scale {scale}: {:?}",
                    out.w
                );
            }
        }
    }
    let zero = Mat::from_fn(5, 5, 5, |_, _| 0.0);
    let eye = Mat::from_fn(6, 6, 6, |i, j| if i == j { 1.0 } else { 0.0 });
    for jobz in [b'N', b'V'] {
        check(jobz, b'U', &zero, &[0.0; 5]);
        check(jobz, b'L', &eye, &[1.0; 6]);
    }
    // A larger case keeps the QL iteration busy with clustered values.
    let mut r = rng(15);
    let wide = Mat::random_symmetric(&mut r, 80, 80);
    check(b'N', b'U', &wide, &[]);
    check(b'N', b'L', &second_difference(60), &[]);
}

/// tridiag(-1, 2, -1): eigenvalues cluster at both ends of (0, 4).
fn second_difference(n: usize) -> Mat {
    Mat::from_fn(n, n, n, |i, j| match i.abs_diff(j) {
        0 => 2.0,
        1 => -1.0,
        _ => 0.0,
    })
}
