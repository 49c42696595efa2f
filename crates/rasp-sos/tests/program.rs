//! Building programs: affine polynomial algebra, bases, and input errors.

mod common;

use common::{poly, q};
use rasp_poly::Poly;
use rasp_sos::{LinExpr, LinPoly, SolveOptions, SosError, SosProgram, Status};

#[test]
fn linpoly_algebra() {
    let mut prog = SosProgram::new(2);
    let a = prog.new_scalar("a");
    let b = prog.new_scalar("b");
    let x = Poly::var(2, 0);
    let y = Poly::var(2, 1);
    // (a x + b) * y - a x y + 3 = b y + 3
    let p = (a * &x + b * &Poly::one(2)) * &y - a * &(&x * &y) + &Poly::constant(2, q("3"));
    assert_eq!(p.vars().collect::<Vec<_>>(), vec![b]);
    assert_eq!(p.coeff(&[0, 1]), LinExpr::from(b));
    assert_eq!(p.coeff(&[0, 0]), LinExpr::constant(q("3")));
    assert_eq!(p.support(), vec![vec![0, 0], vec![0, 1]]);
    assert_eq!(
        p.eval(&[q("5"), q("-1/2")]).unwrap(),
        poly(2, &[("3", &[0, 0]), ("-1/2", &[0, 1])])
    );
    // d/dy (b y^2 + a x) = 2 b y
    let r = b * &y.pow(2) + a * &x;
    assert_eq!(r.deriv(1), b * &y.scale(&q("2")));
    assert_eq!((&r - &r).vars().count(), 0);
    assert_eq!(r.scale(&q("0")), LinPoly::zero(2));
}

#[test]
fn polynomial_and_sos_variables() {
    let mut prog = SosProgram::new(2);
    let k = prog.new_poly_deg("k", 0, 2);
    assert_eq!(k.coeffs.len(), 6);
    let s = prog.new_sos_deg("s", 2);
    // Basis 1, x, y: six Gram entries, polynomial of degree 2.
    assert_eq!(s.basis.len(), 3);
    assert_eq!(s.poly.vars().count(), 6);
    assert_eq!(s.poly.degree(), Some(2));
    assert_eq!(prog.num_vars(), 12);
}

#[test]
fn input_errors() {
    let mut prog = SosProgram::new(2);
    let three = Poly::var(3, 0);
    let err = |r: Result<_, SosError>| r.err();
    assert_eq!(
        err(prog.add_sos("p", LinPoly::known(three.clone())).map(|_| ())),
        Some(SosError::WrongNvars {
            expected: 2,
            found: 3
        })
    );
    assert_eq!(
        err(prog.new_poly("k", &[vec![1, 0], vec![1, 0]]).map(|_| ())),
        Some(SosError::DuplicateMonomial("[1, 0]".into()))
    );
    assert_eq!(
        err(prog.new_sos("s", &[vec![1]]).map(|_| ())),
        Some(SosError::WrongNvars {
            expected: 2,
            found: 1
        })
    );
    let mut other = SosProgram::new(2);
    other.new_scalar("u");
    let foreign = other.new_scalar("v");
    assert_eq!(err(prog.minimize(foreign)), Some(SosError::UnknownVar(1)));
    assert_eq!(
        err(prog
            .add_nonneg_on("n", LinPoly::zero(2), &[three], 2)
            .map(|_| ())),
        Some(SosError::WrongNvars {
            expected: 2,
            found: 3
        })
    );
}

#[test]
fn degenerate_programs_do_not_panic() {
    for form in [rasp_sos::SdpForm::Image, rasp_sos::SdpForm::Kernel] {
        let opts = SolveOptions {
            form,
            ..SolveOptions::default()
        };
        // Nothing at all.
        let _ = SosProgram::new(2).solve(&opts);
        // A free objective with no constraint: unbounded or an error, never a panic.
        let mut prog = SosProgram::new(2);
        let c = prog.new_scalar("c");
        prog.minimize(c).unwrap();
        if let Ok(sol) = prog.solve(&opts) {
            assert!(!sol.status.is_solved(), "{:?}", sol.status);
        }
        // The zero polynomial is SOS with an empty basis.
        let mut prog = SosProgram::new(2);
        let id = prog.add_sos("0", LinPoly::zero(2)).unwrap();
        assert_eq!(prog.sos_basis(id).unwrap().len(), 0);
        let _ = prog.solve(&opts);
    }
    assert_eq!(
        LinExpr::from(SosProgram::new(1).new_scalar("a")).eval(&[]),
        None
    );
}

#[test]
fn odd_leading_term_is_infeasible_without_solving() {
    // x^3 + 1 has no Gram representation (its Newton basis cannot reach x^3).
    let mut prog = SosProgram::new(1);
    prog.add_sos(
        "x^3+1",
        LinPoly::known(poly(1, &[("1", &[3]), ("1", &[0])])),
    )
    .unwrap();
    let sol = prog.solve(&SolveOptions::default()).unwrap();
    assert_eq!(
        sol.status,
        Status::PrimalInfeasible {
            reduced_accuracy: false
        }
    );
    assert!(sol.clarabel_status.starts_with("not run"));
}

#[test]
fn unbounded_program_is_dual_infeasible() {
    // maximise c with c x^2 SOS: unbounded.
    for form in [rasp_sos::SdpForm::Image, rasp_sos::SdpForm::Kernel] {
        let mut prog = SosProgram::new(1);
        let c = prog.new_scalar("c");
        prog.add_sos("c x^2", c * &Poly::var(1, 0).pow(2)).unwrap();
        prog.maximize(c).unwrap();
        let sol = prog
            .solve(&SolveOptions {
                form,
                ..SolveOptions::default()
            })
            .unwrap();
        assert!(
            matches!(sol.status, Status::DualInfeasible { .. }),
            "{form:?}: {:?}",
            sol.status
        );
    }
}
