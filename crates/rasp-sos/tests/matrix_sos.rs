//! Matrix SOS constraints.
//!
//! - SOSTOOLS' `sosdemo9`: `P(x1, x2, x3)` is an SOS matrix (here
//!   `P = H^T H` with `H` of five rows, checked exactly below), certified
//!   exactly (a strictly feasible Gram matrix of side 7 exists, so
//!   rounding alone succeeds and no face is taken).
//! - The largest `gamma` with `[[1 + x^2, x], [x, 1 + x^2]] - gamma I` SOS
//!   is the least eigenvalue's minimum `min (1 + x^2 - |x|) = 3/4` (for one
//!   variable, PSD matrix polynomials are SOS); `gamma = 3/4 - 10^-4`
//!   certifies with a margin and `3/4 + 10^-4` has no strict solution; at
//!   the bound itself, `P - 3/4 I = ((x + 1/2)^2 u u^T + (x - 1/2)^2 v v^T) / 2`
//!   with `u = (1, 1)`, `v = (1, -1)`, so the Gram matrix has rank 2 of 4
//!   and `gamma = 3/4` is certified exactly (by [`SosProgram::certify_on_faces`]).

mod common;

use common::{check_certificate, poly, q};
use rasp_poly::Poly;
use rasp_sos::{
    CertifyOptions, FaceOptions, LinExpr, LinPoly, SolveOptions, SosProgram, Status, Var,
};

fn sosdemo9_data() -> Vec<Vec<Poly>> {
    // Variables x1, x2, x3, then z1, z2.
    let p11 = poly(
        5,
        &[
            ("1", &[4, 0, 0, 0, 0]),
            ("1", &[2, 2, 0, 0, 0]),
            ("1", &[2, 0, 2, 0, 0]),
        ],
    );
    let p12 = poly(
        5,
        &[
            ("1", &[1, 1, 2, 0, 0]),
            ("-1", &[3, 1, 0, 0, 0]),
            ("-1", &[1, 3, 0, 0, 0]),
            ("-2", &[1, 1, 2, 0, 0]),
        ],
    );
    let p22 = poly(
        5,
        &[
            ("1", &[2, 2, 0, 0, 0]),
            ("1", &[0, 2, 2, 0, 0]),
            ("1", &[0, 4, 0, 0, 0]),
            ("4", &[0, 2, 2, 0, 0]),
            ("4", &[0, 0, 4, 0, 0]),
        ],
    );
    vec![vec![p11, p12.clone()], vec![p12, p22]]
}

/// `H` with `P = H^T H`: columns `(x1^2, x1 x2, x1 x3, 0, 0)` and
/// `(-x1 x2, -x2^2, -x2 x3, 2 x2 x3, 2 x3^2)`.
fn sosdemo9_solution() -> Vec<[Poly; 2]> {
    let m = |c: &str, e: &[u32]| poly(5, &[(c, e)]);
    let zero = Poly::zero(5);
    vec![
        [m("1", &[2, 0, 0, 0, 0]), m("-1", &[1, 1, 0, 0, 0])],
        [m("1", &[1, 1, 0, 0, 0]), m("-1", &[0, 2, 0, 0, 0])],
        [m("1", &[1, 0, 1, 0, 0]), m("-1", &[0, 1, 1, 0, 0])],
        [zero.clone(), m("2", &[0, 1, 1, 0, 0])],
        [zero, m("2", &[0, 0, 2, 0, 0])],
    ]
}

#[test]
fn sosdemo9_is_an_sos_matrix() {
    let p = sosdemo9_data();
    let h = sosdemo9_solution();
    for k in 0..2 {
        for l in 0..2 {
            let hth = h
                .iter()
                .fold(Poly::zero(5), |acc, row| acc + &row[k] * &row[l]);
            assert_eq!(hth, p[k][l], "P = H^T H at ({k}, {l})");
        }
    }
    let mut prog = SosProgram::new(5);
    let entries: Vec<Vec<LinPoly>> = p
        .iter()
        .map(|row| row.iter().map(|e| LinPoly::known(e.clone())).collect())
        .collect();
    let id = prog.add_matrix_sos("P", &entries, &[3, 4]).unwrap();
    assert_eq!(prog.sos_basis(id).unwrap().len(), 7);
    let sol = prog.solve(&SolveOptions::default()).unwrap();
    assert!(sol.status.is_solved(), "{:?}", sol.attempts);
    assert!(sol.residuals[0] < 1e-6, "{:?}", sol.residuals);
    let found = prog
        .certify_on_faces(
            &sol,
            &SolveOptions::default(),
            &FaceOptions::default(),
            &CertifyOptions::default(),
        )
        .unwrap();
    assert!(found.faces.is_empty(), "{:?}", found.faces);
    check_certificate(&found.certificate);
}

fn shifted(gamma_fixed: Option<&str>) -> (SosProgram, Var) {
    let mut prog = SosProgram::new(3);
    let gamma = prog.new_scalar("gamma");
    let one = Poly::one(3);
    let diag = LinPoly::known(poly(3, &[("1", &[0, 0, 0]), ("1", &[2, 0, 0])])) - gamma * &one;
    let off = LinPoly::known(poly(3, &[("1", &[1, 0, 0])]));
    let entries = vec![vec![diag.clone(), off.clone()], vec![off, diag]];
    prog.add_matrix_sos("P - gamma I", &entries, &[1, 2])
        .unwrap();
    match gamma_fixed {
        Some(g) => prog.add_eq(gamma, LinExpr::constant(q(g))).unwrap(),
        None => prog.maximize(gamma).unwrap(),
    }
    (prog, gamma)
}

#[test]
fn least_eigenvalue_bound_is_three_quarters() {
    let (prog, _) = shifted(None);
    let sol = prog.solve(&SolveOptions::default()).unwrap();
    assert!(sol.status.is_solved(), "{:?}", sol.attempts);
    let b = sol.objective.unwrap();
    assert!((b - 0.75).abs() < 1e-6, "{b}");

    let margin = common::margin_options();
    let (prog, _) = shifted(Some("7499/10000"));
    let sol = prog.solve(&margin).unwrap();
    assert_eq!(sol.status, Status::Solved);
    let cert = prog.certify(&sol, &CertifyOptions::default()).unwrap();
    assert_eq!(cert.value_of("gamma"), Some(&q("7499/10000")));
    check_certificate(&cert);

    let (prog, _) = shifted(Some("7501/10000"));
    let sol = prog.solve(&margin).unwrap();
    assert!(!sol.status.is_solved(), "{:?} {:?}", sol.status, sol.margin);
    assert!(prog.certify(&sol, &CertifyOptions::default()).is_err());
}

#[test]
fn three_quarters_certified_exactly() {
    let (prog, _) = shifted(None);
    let opts = SolveOptions::default();
    let sol = prog.solve(&opts).unwrap();
    let found = prog
        .certify_on_faces(
            &sol,
            &opts,
            &FaceOptions::default(),
            &CertifyOptions::default(),
        )
        .unwrap();
    // The Gram matrix at the bound is unique with entries in eighths, so
    // rounding at 1/10^4 may land on it exactly; otherwise the face of side
    // 2 is taken. Either way the bound is 3/4 exactly.
    assert!(
        found.faces.iter().all(|f| f.face_side == 2),
        "{:?}",
        found.faces
    );
    assert_eq!(found.certificate.value_of("gamma"), Some(&q("3/4")));
    check_certificate(&found.certificate);
}
