//! Exact LDL^T on PSD, PD, indefinite and singular matrices.

mod common;

use common::q;
use rasp_poly::Q;
use rasp_sos::ldl::{LdlError, check_psd, ldl};

fn mat(rows: &[&[&str]]) -> Vec<Vec<Q>> {
    rows.iter()
        .map(|r| r.iter().map(|t| q(t)).collect())
        .collect()
}

/// `Ok(rank)` or the error's kind, and the factorisation reproduces `m`.
fn check(rows: &[&[&str]], expect: Result<usize, &str>) {
    let m = mat(rows);
    let got = check_psd(&m);
    match (&got, expect) {
        (Ok(r), Ok(want)) => assert_eq!(*r, want),
        (Err(e), Err(kind)) => {
            let name = match e {
                LdlError::NotSquare => "square",
                LdlError::NotSymmetric { .. } => "symmetric",
                LdlError::NegativePivot { .. } => "negative",
                LdlError::ZeroPivotNonzeroRow { .. } => "zero-row",
            };
            assert_eq!(name, kind, "{e}");
        }
        _ => panic!("got {got:?}, expected {expect:?}"),
    }
    if let Ok(f) = ldl(&m) {
        let n = m.len();
        for a in 0..n {
            for b in 0..n {
                let mut s = Q::from_integer(0.into());
                for k in 0..n {
                    s += &f.l[a][k] * &f.d[k] * &f.l[b][k];
                }
                assert_eq!(s, m[f.perm[a]][f.perm[b]], "entry ({a}, {b})");
            }
        }
        assert!(f.d.iter().all(|d| *d >= Q::from_integer(0.into())));
        assert_eq!(Ok(f.rank()), got);
    }
}

#[test]
fn positive_definite() {
    check(
        &[
            &["4", "2", "-2"],
            &["2", "10", "1/2"],
            &["-2", "1/2", "7/3"],
        ],
        Ok(3),
    );
    check(&[&["1/3"]], Ok(1));
    check(&[], Ok(0));
}

#[test]
fn semidefinite_singular() {
    // Rank one: v v^T with v = (1, 2, -3).
    check(
        &[&["1", "2", "-3"], &["2", "4", "-6"], &["-3", "-6", "9"]],
        Ok(1),
    );
    // A zero row in the middle and a zero leading pivot.
    check(
        &[&["0", "0", "0"], &["0", "2", "1"], &["0", "1", "1"]],
        Ok(2),
    );
    check(&[&["0", "0"], &["0", "0"]], Ok(0));
    // Singular after one step: [[1,1,1],[1,1,1],[1,1,2]].
    check(
        &[&["1", "1", "1"], &["1", "1", "1"], &["1", "1", "2"]],
        Ok(2),
    );
}

#[test]
fn indefinite() {
    check(&[&["1", "2"], &["2", "1"]], Err("negative"));
    check(&[&["-1"]], Err("negative"));
    check(&[&["0", "1"], &["1", "5"]], Err("zero-row"));
    // Semidefinite up to a tiny negative Schur complement.
    check(
        &[&["1", "1", "0"], &["1", "1", "0"], &["0", "0", "1"]],
        Ok(2),
    );
    check(&[&["1", "1"], &["1", "999999/1000000"]], Err("negative"));
}

#[test]
fn malformed() {
    check(&[&["1", "2"], &["3", "1"]], Err("symmetric"));
    check(&[&["1", "2"]], Err("square"));
}
