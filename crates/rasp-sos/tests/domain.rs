//! The S-procedure with equality constraints and products of inequalities.
//!
//! - `min x + y` on the circle `x^2 + y^2 = 2` is `-2` (at `(-1, -1)`):
//!   `x + y + 2 = ((x + 1)^2 + (y + 1)^2) / 2 - (x^2 + y^2 - 2) / 2`, so a
//!   free multiplier of degree 0 reaches it, and facial reduction (the
//!   Gram matrix annihilates `m(-1, -1)`) certifies `-2` itself.
//! - `min x y` on the box `[0, 1]^2` is `0`; with single inequalities
//!   (Putinar) at degree 2 no bound exists at all (the quadratic part `x y`
//!   is indefinite), while the product `x * y` of two box constraints gives 0.

mod common;

use common::{check_certificate, poly, q};
use rasp_poly::Poly;
use rasp_sos::{
    CertifyOptions, Domain, DomainOptions, FaceOptions, LinExpr, LinPoly, SProcedure, SolveOptions,
    SosProgram, Status,
};

fn circle_data() -> (Poly, Domain) {
    let obj = poly(2, &[("1", &[1, 0]), ("1", &[0, 1])]);
    let h = poly(2, &[("1", &[2, 0]), ("1", &[0, 2]), ("-2", &[0, 0])]);
    (
        obj,
        Domain {
            ineqs: vec![],
            eqs: vec![h],
        },
    )
}

fn circle_solution() -> f64 {
    -2.0
}

fn box_data() -> (Poly, Domain) {
    let obj = poly(2, &[("1", &[1, 1])]);
    let one = |e: &[u32]| poly(2, &[("1", &[0, 0]), ("-1", e)]);
    let ineqs = vec![
        poly(2, &[("1", &[1, 0])]),
        one(&[1, 0]),
        poly(2, &[("1", &[0, 1])]),
        one(&[0, 1]),
    ];
    (obj, Domain { ineqs, eqs: vec![] })
}

fn box_solution() -> f64 {
    0.0
}

fn bound(
    obj: &Poly,
    dom: &Domain,
    opts: &DomainOptions,
    fixed: Option<&str>,
) -> (SosProgram, Option<f64>) {
    let mut prog = SosProgram::new(2);
    let gamma = prog.new_scalar("gamma");
    let p = LinPoly::known(obj.clone()) - gamma * &Poly::one(2);
    let sp = prog.add_nonneg_on_domain("bound", p, dom, opts).unwrap();
    assert_eq!(sp.multipliers.len(), sp.factors.len());
    match fixed {
        Some(g) => prog.add_eq(gamma, LinExpr::constant(q(g))).unwrap(),
        None => prog.maximize(gamma).unwrap(),
    }
    let sol = prog.solve(&SolveOptions::default()).unwrap();
    (prog, sol.objective)
}

/// Proves `obj >= gamma` on the domain for the fixed `gamma` (margin form,
/// rounded to an exact certificate, which is checked); the S-procedure's
/// parts are returned for the caller's own assertions.
fn certify_fixed(obj: &Poly, dom: &Domain, opts: &DomainOptions, gamma: &str) -> SProcedure {
    let mut prog = SosProgram::new(2);
    let g = prog.new_scalar("gamma");
    let p = LinPoly::known(obj.clone()) - g * &Poly::one(2);
    let sp = prog.add_nonneg_on_domain("bound", p, dom, opts).unwrap();
    prog.add_eq(g, LinExpr::constant(q(gamma))).unwrap();
    let sol = prog.solve(&common::margin_options()).unwrap();
    assert_eq!(sol.status, Status::Solved);
    let cert = prog.certify(&sol, &CertifyOptions::default()).unwrap();
    check_certificate(&cert);
    sp
}

#[test]
fn free_multiplier_of_an_equality() {
    let (obj, dom) = circle_data();
    let opts = DomainOptions {
        degree: 2,
        products: 1,
    };
    let (_, b) = bound(&obj, &dom, &opts, None);
    let b = b.expect("solved");
    assert!((b - circle_solution()).abs() < 1e-6, "{b}");

    let sp = certify_fixed(&obj, &dom, &opts, "-20001/10000");
    assert_eq!(sp.eq_multipliers.len(), 1);
    assert_eq!(sp.eq_multipliers[0].coeffs.len(), 1, "degree 0");
}

#[test]
fn products_of_inequalities() {
    let (obj, dom) = box_data();
    let putinar = DomainOptions {
        degree: 2,
        products: 1,
    };
    let mut prog = SosProgram::new(2);
    let gamma = prog.new_scalar("gamma");
    let p = LinPoly::known(obj.clone()) - gamma * &Poly::one(2);
    prog.add_nonneg_on_domain("bound", p, &dom, &putinar)
        .unwrap();
    prog.maximize(gamma).unwrap();
    let sol = prog.solve(&SolveOptions::default()).unwrap();
    assert!(
        matches!(sol.status, Status::PrimalInfeasible { .. }),
        "{:?}",
        sol.status
    );
    assert_eq!(sol.objective, None);

    let schmuedgen = DomainOptions {
        degree: 2,
        products: 2,
    };
    let (prog, b) = bound(&obj, &dom, &schmuedgen, None);
    // 4 single constraints and 6 pairs, all of degree <= 2.
    assert_eq!(prog.basis_sizes().len(), 11);
    let b = b.expect("solved");
    assert!((b - box_solution()).abs() < 1e-6, "{b}");

    certify_fixed(&obj, &dom, &schmuedgen, "-1/10000");
}

#[test]
fn circle_bound_minus_two_certified_exactly_on_a_face() {
    let (obj, dom) = circle_data();
    let mut prog = SosProgram::new(2);
    let gamma = prog.new_scalar("gamma");
    let p = LinPoly::known(obj) - gamma * &Poly::one(2);
    prog.add_nonneg_on_domain(
        "bound",
        p,
        &dom,
        &DomainOptions {
            degree: 2,
            products: 1,
        },
    )
    .unwrap();
    prog.maximize(gamma).unwrap();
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
    assert_eq!(found.certificate.value_of("gamma"), Some(&q("-2")));
    assert_eq!(
        found.certificate.value_of("bound.l0[0, 0]"),
        Some(&q("-1/2"))
    );
    check_certificate(&found.certificate);
}
