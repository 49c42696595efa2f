//! The dual moment matrix of a lower bound and minimiser extraction.
//!
//! `p = (x - 1)^2 + (y - 2)^2 + (x y - 2)^2 + 3` has the unique global
//! minimiser `(1, 2)` with value 3; its moment matrix is rank one at the
//! optimum and gives the point back. The six-hump camel has two global
//! minimisers, so its moment matrix is not rank one and nothing is extracted.

mod common;

use common::poly;
use rasp_poly::Poly;
use rasp_sos::{ExtractError, LinPoly, SdpForm, SolveOptions, SosProgram};

fn data() -> Poly {
    let x = Poly::var(2, 0);
    let y = Poly::var(2, 1);
    let c = |k: &str| poly(2, &[(k, &[0, 0])]);
    let a = &x - &c("1");
    let b = &y - &c("2");
    let d = &(&x * &y) - &c("2");
    &(&(&a * &a) + &(&b * &b)) + &(&(&d * &d) + &c("3"))
}

fn solution() -> ([f64; 2], f64) {
    ([1.0, 2.0], 3.0)
}

fn lower_bound(p: Poly, form: SdpForm) -> (SosProgram, rasp_sos::SosId, rasp_sos::Solution) {
    let mut prog = SosProgram::new(2);
    let gamma = prog.new_scalar("gamma");
    let id = prog
        .add_sos("p - gamma", LinPoly::known(p) - gamma * &Poly::one(2))
        .unwrap();
    prog.maximize(gamma).unwrap();
    let sol = prog
        .solve(&SolveOptions {
            form,
            ..SolveOptions::default()
        })
        .unwrap();
    assert!(sol.status.is_solved(), "{:?}", sol.attempts);
    (prog, id, sol)
}

#[test]
fn unique_minimiser_from_the_moment_matrix() {
    let p = data();
    let (point, value) = solution();
    assert_eq!(p.eval_f64(&point), value);
    for form in [SdpForm::Image, SdpForm::Kernel] {
        let (prog, id, sol) = lower_bound(p.clone(), form);
        let bound = sol.objective.unwrap();
        assert!((bound - value).abs() < 1e-6, "{form:?}: {bound}");
        let m = &sol.moment_matrices[id.index()];
        let basis = prog.sos_basis(id).unwrap();
        let i0 = basis.iter().position(|e| e == &vec![0, 0]).unwrap();
        // L(1) = 1: the multiplier of the constant coefficient matches gamma's.
        assert!((m[i0][i0] - 1.0).abs() < 1e-6, "{form:?}: {}", m[i0][i0]);
        let x = sol.minimizer(&prog, id, 1e-4).unwrap();
        assert!(
            (x[0] - point[0]).abs() < 1e-3 && (x[1] - point[1]).abs() < 1e-3,
            "{form:?}: {x:?}"
        );
        // The point attains the bound.
        assert!(
            (p.eval_f64(&x) - bound).abs() < 1e-5,
            "{form:?}: {}",
            p.eval_f64(&x)
        );
    }
}

#[test]
fn two_minimisers_give_no_point() {
    // Six-hump camel: minimum -1.0316 at (0.0898, -0.7126) and its negative.
    let p = poly(
        2,
        &[
            ("4", &[2, 0]),
            ("-21/10", &[4, 0]),
            ("1/3", &[6, 0]),
            ("1", &[1, 1]),
            ("-4", &[0, 2]),
            ("4", &[0, 4]),
        ],
    );
    let (prog, id, sol) = lower_bound(p, SdpForm::Image);
    assert!((sol.objective.unwrap() + 1.031628).abs() < 1e-4);
    match sol.minimizer(&prog, id, 1e-4) {
        Err(ExtractError::NotRankOne { distance }) => assert!(distance > 1e-2, "{distance}"),
        other => panic!("{other:?}"),
    }
}
