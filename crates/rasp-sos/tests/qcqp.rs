//! A QCQP bound whose certificate needs the residual repair: minimise
//! `f = x^2 + y^2 + 3 z + 2 w` subject to `7 z - x y >= 0`,
//! `1 - x^2 - y^2 >= 0` and `3 w - y^2 >= 0`, with constant multipliers.
//! `z` and `w` appear only to the first power, so no pair of Newton-basis
//! monomials (`1, x, y`) produces them: their coefficients `3 - 7 l1` and
//! `2 - 3 l3` must vanish exactly, which fixes `l1 = 3/7` and `l3 = 2/3`,
//! values no rounding grid holds. The minimum is 0 (at the origin): on the
//! constraints `f >= x^2 + y^2 + (3/7) x y + (2/3) y^2 >= 0`.

mod common;

use common::{check_certificate, poly, q};
use rasp_poly::Poly;
use rasp_sos::{
    CertValue, CertifyOptions, LinExpr, LinPoly, SProcedure, SolveOptions, SosProgram, Status, Var,
};

fn qcqp_data() -> (Poly, Vec<Poly>) {
    // Variables (x, y, z, w).
    let f = poly(
        4,
        &[
            ("1", &[2, 0, 0, 0]),
            ("1", &[0, 2, 0, 0]),
            ("3", &[0, 0, 1, 0]),
            ("2", &[0, 0, 0, 1]),
        ],
    );
    let g = vec![
        poly(4, &[("7", &[0, 0, 1, 0]), ("-1", &[1, 1, 0, 0])]),
        poly(
            4,
            &[
                ("1", &[0, 0, 0, 0]),
                ("-1", &[2, 0, 0, 0]),
                ("-1", &[0, 2, 0, 0]),
            ],
        ),
        poly(4, &[("3", &[0, 0, 0, 1]), ("-1", &[0, 2, 0, 0])]),
    ];
    (f, g)
}

fn qcqp_solution() -> f64 {
    0.0
}

fn program(gamma: Option<&str>) -> (SosProgram, Var, SProcedure) {
    let (f, g) = qcqp_data();
    let mut prog = SosProgram::new(4);
    let gam = prog.new_scalar("gamma");
    let p = LinPoly::known(f) - gam * &Poly::one(4);
    let sp = prog.add_nonneg_on("f - gamma", p, &g, 0).unwrap();
    match gamma {
        Some(v) => prog.add_eq(gam, LinExpr::constant(q(v))).unwrap(),
        None => prog.maximize(gam).unwrap(),
    }
    (prog, gam, sp)
}

#[test]
fn qcqp_bound_is_zero() {
    let (prog, gam, _) = program(None);
    let sol = prog.solve(&SolveOptions::default()).unwrap();
    assert_eq!(sol.status, Status::Solved, "{:?}", sol.attempts);
    let bound = sol.objective.expect("solved");
    assert!((bound - qcqp_solution()).abs() < 1e-6, "{bound}");
    assert!((sol.value(gam) - bound).abs() < 1e-12);
}

#[test]
fn qcqp_bound_below_the_optimum_is_certified_with_exact_multipliers() {
    let (prog, _, sp) = program(Some("-1/100"));
    // The Newton basis leaves z and w out.
    let basis = prog.sos_basis(sp.sos).unwrap().to_vec();
    assert_eq!(basis.len(), 3, "{basis:?}");
    let sol = prog.solve(&common::margin_options()).unwrap();
    assert_eq!(sol.status, Status::Solved);
    assert!(sol.margin.unwrap() > 1e-4);
    // Numerically the multipliers are 3/7 and 2/3 only to the solver's tolerance.
    let l1 = sol.value(prog_entry(&sp.multipliers[0]));
    assert!((l1 - 3.0 / 7.0).abs() < 1e-6, "{l1}");
    let cert = prog.certify(&sol, &CertifyOptions::default()).unwrap();
    check_certificate(&cert);
    // The repaired multipliers are the exact values the identity forces.
    let gram_value = |g: usize| cert.sos_variables[g].gram[0][0].clone();
    assert_eq!(gram_value(0), q("3/7"));
    assert_eq!(gram_value(2), q("2/3"));
    assert!(gram_value(1) > q("0"));
    assert!(matches!(
        cert.variables.iter().find(|v| v.name == "gamma").map(|v| &v.value),
        Some(CertValue::Free(g)) if *g == q("-1/100")
    ));
}

fn prog_entry(s: &rasp_sos::SosVar) -> Var {
    s.poly.vars().next().expect("a Gram entry")
}

/// At the bound 0 itself the Gram matrix's row of the monomial 1 vanishes
/// (the disk's multiplier is 0); rounding lands on exact zeros there, so
/// the exact LDL^T accepts the singular matrix and no face is needed.
#[test]
fn qcqp_bound_zero_certified_exactly() {
    let (prog, _, _) = program(None);
    let opts = SolveOptions::default();
    let sol = prog.solve(&opts).unwrap();
    let found = prog
        .certify_on_faces(
            &sol,
            &opts,
            &rasp_sos::FaceOptions::default(),
            &CertifyOptions::default(),
        )
        .unwrap();
    assert_eq!(found.certificate.value_of("gamma"), Some(&q("0")));
    check_certificate(&found.certificate);
}
