//! Helpers shared by the problem-class test files.
#![allow(dead_code)]

use rasp_poly::{Poly, Q, q_parse};
use rasp_sos::{CertValue, Certificate, Margin, SolveOptions, verify};

/// A polynomial from `(coefficient text, exponents)` pairs.
pub fn poly(nvars: usize, terms: &[(&str, &[u32])]) -> Poly {
    Poly::from_terms(
        nvars,
        terms
            .iter()
            .map(|(c, e)| (e.to_vec(), q_parse(c).expect("test coefficient"))),
    )
}

/// The rational `text`.
pub fn q(text: &str) -> Q {
    q_parse(text).expect("test rational")
}

/// Solve options of the margin form with cap 1, the form certificates are
/// rounded from; the rest default.
pub fn margin_options() -> SolveOptions {
    SolveOptions {
        margin: Some(Margin { cap: 1.0 }),
        ..SolveOptions::default()
    }
}

/// Verifies `cert`, its JSON round trip, and that tampering is caught.
pub fn check_certificate(cert: &Certificate) {
    verify(cert).expect("certificate verifies");
    let text = cert.to_json_string();
    let back = Certificate::from_json_str(&text).expect("certificate parses");
    assert_eq!(&back, cert);
    verify(&back).expect("round-tripped certificate verifies");

    // One Gram entry changed (symmetrically, so it is not a symmetry error).
    let mut bad = back.clone();
    let c = bad
        .sos_constraints
        .iter_mut()
        .find(|c| !c.basis.is_empty())
        .expect("a nonempty Gram matrix");
    let n = c.gram.len();
    let (i, j) = (n - 1, 0);
    c.gram[i][j] += q("1/1000");
    if i != j {
        c.gram[j][i] += q("1/1000");
    }
    assert!(verify(&bad).is_err(), "tampered Gram entry accepted");

    // One coefficient of the constrained polynomial changed.
    let mut bad = back.clone();
    let c = &mut bad.sos_constraints[0];
    let nv = c.p.known.nvars();
    c.p.known = &c.p.known + &Poly::constant(nv, q("1/1000000"));
    assert!(verify(&bad).is_err(), "tampered coefficient accepted");

    // One free variable's value changed, when there is one in use.
    if let Some(k) = back
        .variables
        .iter()
        .position(|v| matches!(v.value, CertValue::Free(_)))
    {
        let used = back
            .sos_constraints
            .iter()
            .any(|c| c.p.terms.iter().any(|(v, _)| *v == k));
        if used {
            let mut bad = back.clone();
            if let CertValue::Free(x) = &mut bad.variables[k].value {
                *x += q("1/1000");
            }
            assert!(verify(&bad).is_err(), "tampered variable accepted");
        }
    }
}
