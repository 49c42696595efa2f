//! Infeasible programs and programs with no strictly feasible point are
//! reported as such, never as solved.
//!
//! - Max-cut on the 5-cycle: the degree-2 bound (Goemans-Williamson's SDP)
//!   is `(5/2)(1 - cos(4 pi / 5)) = 4.5225`, so asking for the bound 9/2 is
//!   infeasible and the best bound is 4.5225.
//! - Margin solves on nonnegative forms that are not SOS (Choi-Lam's `S`,
//!   Motzkin's `M`) have a best margin below zero: no strict solution.

mod common;

use common::poly;
use rasp_poly::{Poly, Q, q_int};
use rasp_sos::{
    CertifyOptions, LinExpr, LinPoly, NumericalOnly, SdpForm, SolveOptions, SosProgram, Status, Var,
};

/// `gamma - cut(x)` SOS modulo `x_i^2 = 1`, with `cut = sum_{ij} (1 - x_i x_j) / 2`
/// over the edges of the 5-cycle: a degree-2 Gram matrix on `1, x_1..x_5` and a
/// free constant multiplier per `x_i^2 - 1`.
fn maxcut_data(gamma: Option<Q>) -> (SosProgram, Var) {
    let n = 5;
    let mut prog = SosProgram::new(n);
    let g = prog.new_scalar("gamma");
    let mut p = LinPoly::from_expr(&LinExpr::term(q_int(1), g), &Poly::one(n));
    for i in 0..n {
        let j = (i + 1) % n;
        let mut e = vec![0u32; n];
        e[i] = 1;
        e[j] = 1;
        // - (1 - x_i x_j) / 2
        p -= LinPoly::known(
            Poly::one(n).scale(&Q::new(1.into(), 2.into()))
                - Poly::monomial(Q::new(1.into(), 2.into()), &e),
        );
    }
    for i in 0..n {
        let h = prog.new_poly(&format!("h{i}"), &[vec![0u32; n]]).unwrap();
        let mut sq = vec![0u32; n];
        sq[i] = 2;
        let xi2_minus_1 = Poly::monomial(q_int(1), &sq) - Poly::one(n);
        p -= h.poly.mul_poly(&xi2_minus_1);
    }
    let mut basis = vec![vec![0u32; n]];
    for i in 0..n {
        let mut e = vec![0u32; n];
        e[i] = 1;
        basis.push(e);
    }
    prog.add_sos_with_basis("gamma - cut", p, &basis).unwrap();
    match gamma {
        Some(v) => prog.add_eq(g, LinExpr::constant(v)).unwrap(),
        None => prog.minimize(g).unwrap(),
    }
    (prog, g)
}

fn maxcut_solution() -> f64 {
    2.5 * (1.0 - (4.0 * std::f64::consts::PI / 5.0).cos())
}

#[test]
fn maxcut_bound_of_the_five_cycle() {
    let (prog, g) = maxcut_data(None);
    for form in [SdpForm::Image, SdpForm::Kernel] {
        let sol = prog
            .solve(&SolveOptions {
                form,
                ..SolveOptions::default()
            })
            .unwrap();
        assert_eq!(sol.status, Status::Solved, "{form:?}: {:?}", sol.attempts);
        let bound = sol.objective.expect("solved");
        assert!((bound - maxcut_solution()).abs() < 1e-6, "{bound}");
        assert!((sol.value(g) - bound).abs() < 1e-9);
    }
}

#[test]
fn maxcut_below_the_bound_is_infeasible() {
    let (prog, _) = maxcut_data(Some(Q::new(9.into(), 2.into())));
    for form in [SdpForm::Image, SdpForm::Kernel] {
        let sol = prog
            .solve(&SolveOptions {
                form,
                ..SolveOptions::default()
            })
            .unwrap();
        assert!(
            matches!(sol.status, Status::PrimalInfeasible { .. }),
            "{form:?}: {:?}",
            sol.attempts
        );
        assert_eq!(sol.objective, None);
        assert!(matches!(
            prog.certify(&sol, &CertifyOptions::default()),
            Err(NumericalOnly::NotSolved(_))
        ));
    }
    // Just above the bound it is feasible again.
    let (prog, _) = maxcut_data(Some(Q::new(46.into(), 10.into())));
    let sol = prog.solve(&SolveOptions::default()).unwrap();
    assert_eq!(sol.status, Status::Solved);
}

fn choi_data() -> Poly {
    // S(x, y, z) = x^4 y^2 + y^4 z^2 + z^4 x^2 - 3 x^2 y^2 z^2.
    poly(
        3,
        &[
            ("1", &[4, 2, 0]),
            ("1", &[0, 4, 2]),
            ("1", &[2, 0, 4]),
            ("-3", &[2, 2, 2]),
        ],
    )
}

fn motzkin_data() -> Poly {
    poly(
        2,
        &[
            ("1", &[4, 2]),
            ("1", &[2, 4]),
            ("-3", &[2, 2]),
            ("1", &[0, 0]),
        ],
    )
}

fn margin_status(p: Poly, form: SdpForm) -> (Status, Option<f64>, Result<(), NumericalOnly>) {
    let mut prog = SosProgram::new(p.nvars());
    prog.add_sos("p", LinPoly::known(p)).unwrap();
    let sol = prog
        .solve(&SolveOptions {
            form,
            ..common::margin_options()
        })
        .unwrap();
    let cert = prog.certify(&sol, &CertifyOptions::default()).map(|_| ());
    (sol.status, sol.margin, cert)
}

#[test]
fn margins_of_choi_and_motzkin_are_not_strictly_feasible() {
    for (name, p) in [("Choi", choi_data()), ("Motzkin", motzkin_data())] {
        for form in [SdpForm::Image, SdpForm::Kernel] {
            let (status, margin, cert) = margin_status(p.clone(), form);
            // Either Clarabel proves the Gram space empty of PSD points, or it
            // finds the best margin, which is negative: never "solved".
            assert!(
                matches!(
                    status,
                    Status::NoStrictSolution | Status::PrimalInfeasible { .. }
                ),
                "{name} {form:?}: {status:?} {margin:?}"
            );
            if status == Status::NoStrictSolution {
                let t = margin.expect("a margin");
                assert!(t < -1e-6, "{name} {form:?}: margin {t}");
            }
            assert!(!status.is_solved());
            assert!(cert.is_err(), "{name} {form:?}");
        }
    }
}

#[test]
fn a_strict_margin_is_still_solved() {
    // x^4 + x^2 y^2 + y^4 + 1: strictly inside the SOS cone.
    let p = poly(
        2,
        &[
            ("1", &[4, 0]),
            ("1", &[2, 2]),
            ("1", &[0, 4]),
            ("1", &[0, 0]),
        ],
    );
    let (status, margin, cert) = margin_status(p, SdpForm::Image);
    assert_eq!(status, Status::Solved);
    assert!(margin.expect("a margin") > 1e-3);
    assert!(cert.is_ok());
}
