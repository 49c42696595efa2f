//! The certificate's JSON form and the verifier's rejection of bad files.

mod common;

use common::{poly, q};
use rasp_sos::{
    CertValue, Certificate, CertifyOptions, LinPoly, SolveOptions, SosProgram, VerifyError, verify,
};

/// A small certificate with a free variable: `x^2 - 2 a x + 1` SOS, `a == 1/2`... solved.
fn certificate_data() -> Certificate {
    let mut prog = SosProgram::new(1);
    let a = prog.new_scalar("a");
    let p = LinPoly::known(poly(1, &[("1", &[2]), ("1", &[0])])) - a * &poly(1, &[("2", &[1])]);
    prog.add_sos("p", p).unwrap();
    prog.add_eq(a, rasp_sos::LinExpr::constant(q("1/2")))
        .unwrap();
    let sol = prog.solve(&SolveOptions::default()).unwrap();
    prog.certify(&sol, &CertifyOptions::default()).unwrap()
}

#[test]
fn rationals_are_strings() {
    let cert = certificate_data();
    let text = cert.to_json_string();
    assert!(text.contains("\"1/2\""), "{text}");
    let v: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v["format"], "rasp-sos certificate v1");
    assert_eq!(v["variables"][0]["value"]["free"], "1/2");
    assert_eq!(v["scalar_constraints"][0]["kind"], "==0");
    common::check_certificate(&cert);
}

#[test]
fn bad_files_are_rejected() {
    let cert = certificate_data();
    let text = cert.to_json_string();
    assert!(Certificate::from_json_str(&text.replace("\"1/2\"", "\"one half\"")).is_err());
    assert!(Certificate::from_json_str("{}").is_err());

    let mut bad = cert.clone();
    bad.format = "other".into();
    assert!(matches!(verify(&bad), Err(VerifyError::Malformed(_))));

    let mut bad = cert.clone();
    bad.variables[0].value = CertValue::Free(q("1/3"));
    assert!(matches!(
        verify(&bad),
        Err(VerifyError::Scalar { .. } | VerifyError::Mismatch { .. })
    ));

    let mut bad = cert.clone();
    bad.sos_constraints[0].gram.pop();
    assert!(matches!(verify(&bad), Err(VerifyError::Malformed(_))));

    let mut bad = cert;
    bad.sos_constraints[0].p.terms[0].0 = 99;
    assert!(matches!(verify(&bad), Err(VerifyError::Malformed(_))));
}

#[test]
fn equalities_off_the_rounding_grid_are_repaired() {
    // a + b == 1/3 and a - b == 1/7 have no solution on any 1/10^k grid.
    let mut prog = SosProgram::new(1);
    let a = prog.new_scalar("a");
    let b = prog.new_scalar("b");
    let x2 = poly(1, &[("1", &[2])]);
    let one = poly(1, &[("1", &[0])]);
    prog.add_eq(
        rasp_sos::LinExpr::from(a) + rasp_sos::LinExpr::from(b),
        rasp_sos::LinExpr::constant(q("1/3")),
    )
    .unwrap();
    prog.add_eq(
        rasp_sos::LinExpr::from(a) - rasp_sos::LinExpr::from(b),
        rasp_sos::LinExpr::constant(q("1/7")),
    )
    .unwrap();
    prog.add_sos("a x^2 + b", a * &x2 + b * &one).unwrap();
    let sol = prog.solve(&SolveOptions::default()).unwrap();
    let cert = prog.certify(&sol, &CertifyOptions::default()).unwrap();
    assert_eq!(cert.value_of("a"), Some(&q("5/21")));
    assert_eq!(cert.value_of("b"), Some(&q("2/21")));
    common::check_certificate(&cert);
}
