//! A Lyapunov function search for `xdot = -x + y, ydot = -x^3 - y`:
//! `V - eps (x^2 + y^2)` and `-dV/dt` SOS, with margins.

mod common;

use common::{check_certificate, poly};
use rasp_poly::Poly;
use rasp_sos::{CertifyOptions, LinPoly, SosProgram};

fn lyapunov_data() -> Vec<Poly> {
    vec![
        poly(2, &[("-1", &[1, 0]), ("1", &[0, 1])]),
        poly(2, &[("-1", &[3, 0]), ("-1", &[0, 1])]),
    ]
}

/// A known answer: `V = x^4 + 2 y^2`, `-dV/dt = 4x^4 + 4y^2`.
fn lyapunov_solution() -> Poly {
    poly(2, &[("1", &[4, 0]), ("2", &[0, 2])])
}

fn lie(v: &LinPoly, f: &[Poly]) -> LinPoly {
    let mut out = LinPoly::zero(2);
    for (i, fi) in f.iter().enumerate() {
        out += v.deriv(i) * fi;
    }
    out
}

#[test]
fn known_lyapunov_function_checks() {
    let f = lyapunov_data();
    let v = LinPoly::known(lyapunov_solution());
    let dv = lie(&v, &f);
    assert_eq!(
        dv.known_part(),
        &poly(2, &[("-4", &[4, 0]), ("-4", &[0, 2])])
    );
}

#[test]
fn lyapunov_search_is_certified() {
    let f = lyapunov_data();
    let mut prog = SosProgram::new(2);
    let monos = vec![vec![2, 0], vec![1, 1], vec![0, 2], vec![4, 0]];
    let v = prog.new_poly("v", &monos).unwrap();
    // Normalise: the program is homogeneous in V.
    prog.add_eq(v.coeffs[3].1, rasp_sos::LinExpr::constant(common::q("1")))
        .unwrap();
    prog.add_sos("V", v.poly.clone()).unwrap();
    prog.add_sos("-dV/dt", -lie(&v.poly, &f)).unwrap();
    let opts = common::margin_options();
    let sol = prog.solve(&opts).unwrap();
    assert!(sol.status.is_solved(), "{:?}", sol.status);
    assert!(sol.margin.unwrap() > 1e-4, "{:?}", sol.margin);
    let cert = prog.certify(&sol, &CertifyOptions::default()).unwrap();
    check_certificate(&cert);
}
