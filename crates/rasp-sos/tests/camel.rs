//! Global lower bound of the six-hump camel function
//! `4x^2 - 2.1x^4 + x^6/3 + xy - 4y^2 + 4y^4`.

mod common;

use common::{check_certificate, poly, q};
use rasp_poly::Poly;
use rasp_sos::{CertifyOptions, LinExpr, LinPoly, SdpForm, SolveOptions, SosId, SosProgram, Var};

fn camel_data() -> Poly {
    poly(
        2,
        &[
            ("4", &[2, 0]),
            ("-21/10", &[4, 0]),
            ("1/3", &[6, 0]),
            ("1", &[1, 1]),
            ("-4", &[0, 2]),
            ("4", &[0, 4]),
        ],
    )
}

fn camel_solution() -> f64 {
    -1.0316284535
}

/// `f - gamma` SOS, returning the program, `gamma` and the constraint.
fn bound_program() -> (SosProgram, Var, SosId) {
    let mut prog = SosProgram::new(2);
    let gamma = prog.new_scalar("gamma");
    let p = LinPoly::known(camel_data()) - gamma * &Poly::one(2);
    let id = prog.add_sos("f - gamma", p).unwrap();
    prog.maximize(gamma).unwrap();
    (prog, gamma, id)
}

#[test]
fn camel_lower_bound() {
    for form in [SdpForm::Image, SdpForm::Kernel] {
        let (prog, gamma, id) = bound_program();
        // Newton basis 1, x, y, x^2, xy, y^2, x^3 (the dense one has 10).
        assert_eq!(prog.sos_basis(id).unwrap().len(), 7);
        let opts = SolveOptions {
            form,
            ..SolveOptions::default()
        };
        let sol = prog.solve(&opts).unwrap();
        assert!(sol.status.is_solved(), "{form:?}: {:?}", sol.status);
        let got = sol.value(gamma);
        assert!((got - camel_solution()).abs() < 1e-6, "{form:?}: {got}");
    }
}

#[test]
fn camel_certified_bound_below_the_minimum() {
    // Fix gamma a little below the optimum and maximise the margin.
    let (mut prog, gamma, _) = bound_program();
    prog.add_eq(gamma, LinExpr::constant(q("-10317/10000")))
        .unwrap();
    let opts = common::margin_options();
    let sol = prog.solve(&opts).unwrap();
    assert!(sol.status.is_solved());
    assert!(sol.margin.unwrap() > 0.0);
    let cert = prog.certify(&sol, &CertifyOptions::default()).unwrap();
    assert_eq!(cert.value_of("gamma"), Some(&q("-10317/10000")));
    check_certificate(&cert);
}
