//! Constrained bounds through the S-procedure: the minimum of `x + y` on
//! the unit disk is `-sqrt 2`; of `x^2 y` on the box `[-1, 1]^2`, `-1`.
//! At the bound itself, `-1` is certified exactly by facial reduction,
//! while `-sqrt 2` is irrational and reported so.

mod common;

use common::{check_certificate, poly, q};
use rasp_poly::Poly;
use rasp_sos::{
    CertifyOptions, FaceOptions, LinExpr, LinPoly, Margin, NumericalOnly, SolveOptions, SosProgram,
    Var,
};

struct Case {
    objective: Poly,
    constraints: Vec<Poly>,
    mult_degree: u32,
}

fn disk_data() -> Case {
    Case {
        objective: poly(2, &[("1", &[1, 0]), ("1", &[0, 1])]),
        constraints: vec![poly(2, &[("1", &[0, 0]), ("-1", &[2, 0]), ("-1", &[0, 2])])],
        mult_degree: 0,
    }
}

fn disk_solution() -> f64 {
    -std::f64::consts::SQRT_2
}

fn box_data() -> Case {
    Case {
        objective: poly(2, &[("1", &[2, 1])]),
        constraints: vec![
            poly(2, &[("1", &[0, 0]), ("-1", &[2, 0])]),
            poly(2, &[("1", &[0, 0]), ("-1", &[0, 2])]),
        ],
        mult_degree: 2,
    }
}

fn box_solution() -> f64 {
    -1.0
}

fn program(case: &Case) -> (SosProgram, Var) {
    let mut prog = SosProgram::new(2);
    let gamma = prog.new_scalar("gamma");
    let p = LinPoly::known(case.objective.clone()) - gamma * &Poly::one(2);
    prog.add_nonneg_on("bound", p, &case.constraints, case.mult_degree)
        .unwrap();
    prog.maximize(gamma).unwrap();
    (prog, gamma)
}

fn check(case: Case, expect: f64, certified: &str) {
    let (prog, gamma) = program(&case);
    let sol = prog.solve(&SolveOptions::default()).unwrap();
    assert!(sol.status.is_solved(), "{:?}", sol.status);
    assert!(
        (sol.value(gamma) - expect).abs() < 1e-6,
        "{}",
        sol.value(gamma)
    );

    let (mut prog, gamma) = program(&case);
    prog.add_eq(gamma, LinExpr::constant(q(certified))).unwrap();
    let opts = SolveOptions {
        margin: Some(Margin { cap: 1.0 }),
        ..SolveOptions::default()
    };
    let sol = prog.solve(&opts).unwrap();
    assert!(sol.margin.unwrap() > 0.0, "{:?}", sol.margin);
    let cert = prog.certify(&sol, &CertifyOptions::default()).unwrap();
    assert_eq!(cert.value_of("gamma"), Some(&q(certified)));
    check_certificate(&cert);
}

#[test]
fn disk_minimum_of_linear_function() {
    check(disk_data(), disk_solution(), "-14143/10000");
}

#[test]
fn box_minimum_of_cubic() {
    check(box_data(), box_solution(), "-10001/10000");
}

fn at_the_bound(
    case: Case,
    certify: &CertifyOptions,
) -> Result<rasp_sos::BoundaryCertificate, NumericalOnly> {
    let (prog, _) = program(&case);
    let opts = SolveOptions::default();
    let sol = prog.solve(&opts).unwrap();
    prog.certify_on_faces(&sol, &opts, &FaceOptions::default(), certify)
}

#[test]
fn box_bound_certified_exactly_at_minus_one() {
    let found = at_the_bound(box_data(), &CertifyOptions::default()).unwrap();
    assert!(!found.faces.is_empty());
    assert_eq!(found.certificate.value_of("gamma"), Some(&q("-1")));
    assert_eq!(box_solution(), -1.0);
    check_certificate(&found.certificate);
}

#[test]
fn disk_bound_is_irrational() {
    // Rounding may land just below -sqrt 2 (a valid, not tight, bound) ...
    if let Ok(found) = at_the_bound(disk_data(), &CertifyOptions::default()) {
        let g = found.certificate.value_of("gamma").unwrap();
        assert!(g * g > q("2") && g < &q("0"), "{g} is not below -sqrt 2");
        check_certificate(&found.certificate);
    }
    // ... but where it lands above, no face can help, and the error says why.
    let coarse = CertifyOptions {
        denominators: vec![10_000],
    };
    let why = at_the_bound(disk_data(), &coarse).unwrap_err().to_string();
    assert!(why.contains("gamma = -1.414"), "{why}");
    assert!(why.contains("may be irrational"), "{why}");
    assert!(disk_solution() * disk_solution() - 2.0 < 1e-15);
}
