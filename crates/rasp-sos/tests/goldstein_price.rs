//! Goldstein-Price: the SOS lower bound equals the global minimum 3 at
//! `(0, -1)`. The bound is tight, so `f - 3` has no strictly feasible Gram
//! matrix (every one annihilates `m(0, -1)`, and the leading form
//! `9 (x + y)^4 (2x - 3y)^4` adds kernel vectors at infinity), and rounding
//! alone cannot certify it exactly; facial reduction does.

use rasp_poly::{Poly, Q, q_int};
mod common;

use rasp_sos::{CertifyOptions, FaceOptions, LinPoly, SolveOptions, SosProgram};

fn goldstein_price_data() -> Poly {
    let x = Poly::var(2, 0);
    let y = Poly::var(2, 1);
    let c = |k: i64| Poly::one(2).scale(&q_int(k));
    let s = &x + &y + c(1);
    let a = c(19) - x.scale(&q_int(14)) + x.pow(2).scale(&q_int(3)) - y.scale(&q_int(14))
        + (&x * &y).scale(&q_int(6))
        + y.pow(2).scale(&q_int(3));
    let t = x.scale(&q_int(2)) - y.scale(&q_int(3));
    let b = c(18) - x.scale(&q_int(32)) + x.pow(2).scale(&q_int(12)) + y.scale(&q_int(48))
        - (&x * &y).scale(&q_int(36))
        + y.pow(2).scale(&q_int(27));
    let first = c(1) + &(&s * &s) * &a;
    let second = c(30) + &(&t * &t) * &b;
    &first * &second
}

fn goldstein_price_solution() -> Q {
    q_int(3)
}

#[test]
fn goldstein_price_bound_is_3() {
    let f = goldstein_price_data();
    assert_eq!(f.eval(&[q_int(0), q_int(-1)]), goldstein_price_solution());
    let mut prog = SosProgram::new(2);
    let gamma = prog.new_scalar("gamma");
    prog.add_sos("f - gamma", LinPoly::known(f) - gamma * &Poly::one(2))
        .unwrap();
    prog.maximize(gamma).unwrap();
    let sol = prog.solve(&SolveOptions::default()).unwrap();
    // Clarabel reaches only its reduced accuracy at this boundary optimum.
    assert!(sol.status.is_solved(), "{:?}", sol.attempts);
    let bound = sol.objective.expect("solved");
    assert!((bound - 3.0).abs() < 1e-4, "{bound}");
}

#[test]
fn goldstein_price_bound_3_certified_exactly_on_a_face() {
    let f = goldstein_price_data();
    let mut prog = SosProgram::new(2);
    let gamma = prog.new_scalar("gamma");
    prog.add_sos("f - gamma", LinPoly::known(f) - gamma * &Poly::one(2))
        .unwrap();
    prog.maximize(gamma).unwrap();
    let opts = SolveOptions::default();
    let sol = prog.solve(&opts).unwrap();
    assert!(sol.status.is_solved(), "{:?}", sol.attempts);
    let certify = CertifyOptions::default();
    // Rounding alone fails (or certifies a bound below 3, never above).
    if let Ok(c) = prog.certify(&sol, &certify) {
        assert!(c.value_of("gamma").unwrap() < &goldstein_price_solution());
    }
    let found = prog
        .certify_on_faces(&sol, &opts, &FaceOptions::default(), &certify)
        .unwrap();
    eprintln!("faces: {:?}", found.faces);
    assert!(!found.faces.is_empty());
    assert_eq!(
        found.certificate.value_of("gamma"),
        Some(&goldstein_price_solution()),
        "the bound is exactly the minimum"
    );
    common::check_certificate(&found.certificate);
}
