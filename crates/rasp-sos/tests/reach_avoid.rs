//! The step-one program of rasp on the unit disk: find `k1`, `s0`, `s1` with
//! `grad psi . k1 - lambda psi - s0 psi - s1 phi` SOS, for
//! `psi = 1 - |y|^2` (safe set) and `phi = |y|^2 - r^2` (target `|y| < r`).
//! With `lambda = 1` and every coefficient of `k1` (degree 1 to 3) bounded by 10,
//! `k1 = -10 y` already works for `r^2 = 49/100`; at `|y| = 1/10` every
//! admissible `k1` has `|grad psi . k1| = |2 y . k1| < 1/2 < psi = 99/100`,
//! so the target `r^2 = 1/100` must fail.

mod common;

use common::{check_certificate, poly, q};
use rasp_poly::Poly;
use rasp_sos::{CertifyOptions, LinExpr, SosProgram, Status};

fn reach_avoid_data(r2: &str) -> (Poly, Poly) {
    let psi = poly(2, &[("1", &[0, 0]), ("-1", &[2, 0]), ("-1", &[0, 2])]);
    let phi = poly(
        2,
        &[("1", &[2, 0]), ("1", &[0, 2]), (&format!("-{r2}"), &[0, 0])],
    );
    (psi, phi)
}

/// Feasible with margin for a large target, infeasible for a small one.
fn reach_avoid_solution() -> [(&'static str, bool); 2] {
    [("49/100", true), ("1/100", false)]
}

fn program(r2: &str) -> SosProgram {
    let (psi, phi) = reach_avoid_data(r2);
    let mut prog = SosProgram::new(2);
    let lambda = prog.new_scalar("lambda");
    prog.add_eq(lambda, LinExpr::constant(q("1"))).unwrap();
    let grad = psi.gradient();
    let mut p = -(lambda * &psi);
    for (i, g) in grad.iter().enumerate() {
        let k = prog.new_poly_deg(&format!("k1_{i}"), 1, 3);
        for (_, c) in &k.coeffs {
            prog.add_bound(*c, q("10")).unwrap();
        }
        p += k.poly.mul_poly(g);
    }
    prog.add_nonneg_on("sigma", p, &[psi, phi], 2).unwrap();
    prog
}

#[test]
fn step_one_on_the_disk() {
    for (r2, feasible) in reach_avoid_solution() {
        let prog = program(r2);
        let opts = common::margin_options();
        let sol = prog.solve(&opts).unwrap();
        let margin = sol.margin.unwrap_or(f64::NAN);
        if feasible {
            assert_eq!(sol.status, Status::Solved, "r^2 = {r2}");
            assert!(margin > 1e-3, "r^2 = {r2}: margin {margin}");
            let cert = prog.certify(&sol, &CertifyOptions::default()).unwrap();
            assert_eq!(cert.value_of("lambda"), Some(&q("1")));
            check_certificate(&cert);
        } else {
            // No strictly feasible point: the margin is not positive, and
            // nothing may be certified.
            assert!(
                margin.is_nan() || margin <= 1e-6,
                "r^2 = {r2}: margin {margin}"
            );
            assert!(prog.certify(&sol, &CertifyOptions::default()).is_err());
        }
    }
}
