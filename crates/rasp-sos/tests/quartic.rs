//! A plain SOS polynomial: `2x^4 + 2x^3 y - x^2 y^2 + 5y^4`.

mod common;

use common::{check_certificate, poly};
use rasp_poly::Poly;
use rasp_sos::{CertifyOptions, LinPoly, SdpForm, SolveOptions, SosProgram, Status};

fn quartic_data() -> Poly {
    poly(
        2,
        &[
            ("2", &[4, 0]),
            ("2", &[3, 1]),
            ("-1", &[2, 2]),
            ("5", &[0, 4]),
        ],
    )
}

/// Basis size of the Newton polytope basis: x^2, xy, y^2.
fn quartic_solution() -> usize {
    3
}

fn check(form: SdpForm) {
    let mut prog = SosProgram::new(2);
    let id = prog.add_sos("p", LinPoly::known(quartic_data())).unwrap();
    assert_eq!(prog.sos_basis(id).unwrap().len(), quartic_solution());
    let opts = SolveOptions {
        form,
        ..SolveOptions::default()
    };
    let sol = prog.solve(&opts).unwrap();
    assert_eq!(sol.status, Status::Solved, "{}", sol.clarabel_status);
    assert!(sol.residuals[0] < 1e-7, "residual {}", sol.residuals[0]);
    let cert = prog.certify(&sol, &CertifyOptions::default()).unwrap();
    assert_eq!(cert.denominator, 10_000);
    check_certificate(&cert);
}

#[test]
fn quartic_image_form() {
    check(SdpForm::Image);
}

#[test]
fn quartic_kernel_form() {
    check(SdpForm::Kernel);
}
