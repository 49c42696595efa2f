//! Constrained bounds through the S-procedure: the minimum of `x + y` on
//! the unit disk is `-sqrt 2`; of `x^2 y` on the box `[-1, 1]^2`, `-1`.

mod common;

use common::{check_certificate, poly, q};
use rasp_poly::Poly;
use rasp_sos::{CertifyOptions, LinExpr, LinPoly, Margin, SolveOptions, SosProgram, Var};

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
