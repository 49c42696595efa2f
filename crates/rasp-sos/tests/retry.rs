//! Retries after numerical trouble: the degree-8 Chebyshev problem
//! (largest leading coefficient of a polynomial bounded by 1 on `[-1, 1]`,
//! `2^7 = 128`, attained by `T_8`), and which attempt answered.

mod common;

use common::poly;
use rasp_poly::Poly;
use rasp_sos::{DirectSolver, LinPoly, SdpForm, SolveOptions, SosProgram, Status, Var};

/// `max c_8` with `1 - p` and `1 + p` nonnegative on `[-1, 1]`
/// (`s0 + s1 (1 - x^2)`, exact for univariate polynomials).
fn chebyshev_data(degree: u32) -> (SosProgram, Var) {
    let mut prog = SosProgram::new(1);
    let p = prog.new_poly_deg("p", 0, degree);
    let lead = p.coeffs.last().expect("a leading coefficient").1;
    let one = LinPoly::known(Poly::one(1));
    let interval = poly(1, &[("1", &[0]), ("-1", &[2])]);
    prog.add_nonneg_on(
        "1 - p",
        &one - &p.poly,
        std::slice::from_ref(&interval),
        degree - 2,
    )
    .unwrap();
    prog.add_nonneg_on("1 + p", &one + &p.poly, &[interval], degree - 2)
        .unwrap();
    prog.maximize(lead).unwrap();
    (prog, lead)
}

/// `2^(degree - 1)`, the leading coefficient of `T_degree`.
fn chebyshev_solution(degree: u32) -> f64 {
    2f64.powi(degree as i32 - 1)
}

fn opts(form: SdpForm, solver: DirectSolver, retry: bool) -> SolveOptions {
    SolveOptions {
        form,
        solver,
        retry,
        ..SolveOptions::default()
    }
}

#[test]
fn chebyshev_degree_8_is_128_whichever_attempt_answers() {
    let (prog, lead) = chebyshev_data(8);
    for form in [SdpForm::Image, SdpForm::Kernel] {
        for solver in [DirectSolver::Qdldl, DirectSolver::Faer] {
            let sol = prog.solve(&opts(form, solver, true)).unwrap();
            let k = sol.answered_by.expect("Clarabel ran");
            let answer = &sol.attempts[k];
            assert_eq!(
                answer.status,
                Some(Status::Solved),
                "{form:?} {solver:?}: {:?}",
                sol.attempts
            );
            assert_eq!(sol.status, Status::Solved);
            // Every earlier attempt was numerical trouble, or it would have answered.
            for a in &sol.attempts[..k] {
                assert_ne!(a.status, Some(Status::Solved), "{a:?}");
            }
            assert_eq!(sol.size.form, answer.form);
            let c8 = sol.objective.expect("solved, so an objective");
            assert!(
                (c8 - chebyshev_solution(8)).abs() < 1e-4 * chebyshev_solution(8),
                "{form:?} {solver:?}: {c8}"
            );
            assert!((sol.value(lead) - c8).abs() < 1e-9);
        }
    }
}

#[test]
fn chebyshev_128_is_found_after_a_retry() {
    // At tolerance 1e-12 the kernel form stops at Clarabel's reduced
    // accuracy (measured: AlmostSolved after 14 iterations, with QDLDL and
    // with faer); the retry in the image form solves it to full accuracy.
    let (prog, lead) = chebyshev_data(8);
    let tight = SolveOptions {
        tol: 1e-12,
        retry_reduced_accuracy: true,
        ..opts(SdpForm::Kernel, DirectSolver::Qdldl, true)
    };
    let sol = prog.solve(&tight).unwrap();
    assert_eq!(sol.attempts[0].form, SdpForm::Kernel);
    assert_eq!(
        sol.attempts[0].status,
        Some(Status::AlmostSolved),
        "{:?}",
        sol.attempts
    );
    let k = sol.answered_by.expect("Clarabel ran");
    assert!(k > 0, "{:?}", sol.attempts);
    assert_eq!(sol.attempts[k].status, Some(Status::Solved));
    assert_eq!(sol.attempts[k].form, SdpForm::Image);
    assert_eq!(sol.status, Status::Solved);
    let c8 = sol.objective.expect("solved");
    assert!((c8 - chebyshev_solution(8)).abs() < 1e-6, "{c8}");
    assert!((sol.value(lead) - c8).abs() < 1e-9);
    // Without retries the reduced-accuracy answer is all there is.
    let once = prog
        .solve(&SolveOptions {
            retry: false,
            ..tight
        })
        .unwrap();
    assert_eq!(once.status, Status::AlmostSolved);
    assert_eq!(once.attempts.len(), 1);
}

#[test]
fn every_attempt_is_tried_and_a_failure_reports_no_objective() {
    // Degree 24 (true value 2^23): measured, every form and solver ends in
    // numerical error or insufficient progress.
    let (prog, lead) = chebyshev_data(24);
    let sol = prog
        .solve(&opts(SdpForm::Image, DirectSolver::Qdldl, true))
        .unwrap();
    let plan: Vec<_> = sol.attempts.iter().map(|a| (a.form, a.solver)).collect();
    let full = [
        (SdpForm::Image, DirectSolver::Qdldl),
        (SdpForm::Kernel, DirectSolver::Qdldl),
        (SdpForm::Image, DirectSolver::Faer),
        (SdpForm::Kernel, DirectSolver::Faer),
    ];
    assert_eq!(plan[..], full[..plan.len()]);
    if sol.status.is_solved() {
        let c = sol.objective.expect("solved");
        assert!(
            (c - chebyshev_solution(24)).abs() < 1e-3 * chebyshev_solution(24),
            "{c}"
        );
    } else {
        assert_eq!(plan.len(), full.len(), "{:?}", sol.attempts);
        assert_eq!(sol.objective, None);
        assert!(sol.value(lead).is_finite());
        let k = sol.answered_by.expect("Clarabel ran");
        assert_eq!(sol.attempts[k].status, Some(sol.status));
    }
}

#[test]
fn auto_resolves_by_the_largest_gram_side() {
    let side = rasp_sos::FAER_FROM_SIDE;
    assert_eq!(DirectSolver::Auto.resolve(side - 1), DirectSolver::Qdldl);
    assert_eq!(DirectSolver::Auto.resolve(side), DirectSolver::Faer);
    assert_eq!(DirectSolver::Qdldl.resolve(1000), DirectSolver::Qdldl);
    assert_eq!(DirectSolver::Faer.other(), DirectSolver::Qdldl);
}
