//! The Motzkin polynomial: nonnegative, not SOS; SOS times `x^2 + y^2 + 1`.

mod common;

use common::{check_certificate, poly};
use rasp_poly::Poly;
use rasp_sos::{CertifyOptions, LinPoly, SdpForm, SolveOptions, SosProgram, Status};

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

/// Not SOS: Clarabel must return an infeasibility certificate.
fn motzkin_solution() -> Status {
    Status::PrimalInfeasible {
        reduced_accuracy: false,
    }
}

fn opts(form: SdpForm) -> SolveOptions {
    SolveOptions {
        form,
        ..SolveOptions::default()
    }
}

#[test]
fn motzkin_is_not_sos() {
    for form in [SdpForm::Image, SdpForm::Kernel] {
        let mut prog = SosProgram::new(2);
        prog.add_sos("motzkin", LinPoly::known(motzkin_data()))
            .unwrap();
        let sol = prog.solve(&opts(form)).unwrap();
        assert!(
            matches!(sol.status, Status::PrimalInfeasible { .. }),
            "{form:?}: {:?} ({})",
            sol.status,
            sol.clarabel_status
        );
        assert_eq!(sol.status, motzkin_solution(), "{form:?}");
        assert!(prog.certify(&sol, &CertifyOptions::default()).is_err());
    }
}

#[test]
fn motzkin_times_quadratic_is_certified() {
    let q = poly(2, &[("1", &[2, 0]), ("1", &[0, 2]), ("1", &[0, 0])]);
    let p: Poly = &motzkin_data() * &q;
    for form in [SdpForm::Image, SdpForm::Kernel] {
        let mut prog = SosProgram::new(2);
        prog.add_sos("motzkin*(x^2+y^2+1)", LinPoly::known(p.clone()))
            .unwrap();
        let sol = prog.solve(&opts(form)).unwrap();
        assert!(sol.status.is_solved(), "{form:?}: {:?}", sol.status);
        let cert = prog.certify(&sol, &CertifyOptions::default()).unwrap();
        check_certificate(&cert);
    }
}
