//! Known zeros and known nonzeros through the exact-in-probability test.

mod common;

use common::expr;
use rasp_cas::{Cas, ZeroVerdict};

/// `text` must be judged identically zero (`true`) or nonzero (`false`).
fn check(text: &str, zero: bool) {
    let mut cas = Cas::new();
    let e = expr(&mut cas, text);
    match cas.zero_test(e) {
        ZeroVerdict::Zero { error_bound } => {
            assert!(zero, "{text} judged zero");
            assert!(error_bound < 1e-12, "{text}: weak bound {error_bound}");
        }
        ZeroVerdict::NonZero { certain, .. } => {
            assert!(!zero, "{text} judged nonzero");
            let _ = certain;
        }
        ZeroVerdict::Undetermined { reason } => panic!("{text}: undetermined: {reason}"),
    }
}

#[test]
fn known_zeros() {
    for t in [
        "sin(x)^2 + cos(x)^2 - 1",
        "sin(a + b) - sin(a)*cos(b) - cos(a)*sin(b)",
        "cos(a + b) - cos(a)*cos(b) + sin(a)*sin(b)",
        "cos(2*q) - 2*cos(q)^2 + 1",
        "sin(3*q) - 3*sin(q) + 4*sin(q)^3",
        "sin(q/2)^2 - (1 - cos(q))/2",
        "(x + 1)^2 - x^2 - 2*x - 1",
        "(x^2 - 1)/(x - 1) - x - 1",
        "1/(x*(x+1)) - 1/x + 1/(x+1)",
        "tan(x)*cos(x) - sin(x)",
        "sin(x + pi/2) - cos(x)",
        "cos(x + pi) + cos(x)",
        "exp(a + b) - exp(a)*exp(b)",
        "exp(2*x) - exp(x)^2",
        "sin(x*y + x) - sin(x*(y + 1))",
        "(a + b)*(a - b) - a^2 + b^2",
        "sqrt(x)^2 - x",
        "(sqrt(x^2 + 1) - x)*(sqrt(x^2 + 1) + x) - 1",
        "1/sqrt(x) - sqrt(x)/x",
        "sin(pi)",
        "1/3 + 1/6 - 1/2",
    ] {
        check(t, true);
    }
}

#[test]
fn known_nonzeros() {
    for t in [
        "sin(x)^2 + cos(x)^2",
        "sin(a + b) - sin(a)*cos(b)",
        "cos(2*q) - cos(q)^2",
        "(x + 1)^2 - x^2 - 2*x",
        "x - y",
        "sin(x) - x",
        "exp(x) - 1 - x",
        "1/x - 1/y",
        "cos(x + pi/2) - sin(x)",
        "pi - 3",
        "x^100 - x^99",
    ] {
        check(t, false);
    }
}

#[test]
fn nonzero_witness_is_a_real_point() {
    let mut cas = Cas::new();
    let e = expr(&mut cas, "x*y - 1");
    let ZeroVerdict::NonZero {
        certain,
        witness,
        value,
    } = cas.zero_test(e)
    else {
        panic!("expected nonzero")
    };
    assert!(certain);
    let x = cas.symbol("x");
    let y = cas.symbol("y");
    let pt: Vec<_> = witness
        .iter()
        .map(|(n, v)| (if n == "x" { x } else { y }, *v))
        .collect();
    assert_eq!(cas.eval_f64(&[e], &pt)[0], value);
    assert!(value != 0.0);
}

#[test]
fn log_verdicts_are_flagged_uncertain() {
    let mut cas = Cas::new();
    // The test does not know log(a*b) = log(a) + log(b): a flagged false alarm.
    let e = expr(&mut cas, "log(x*y) - log(x) - log(y)");
    match cas.zero_test(e) {
        ZeroVerdict::NonZero { certain, .. } => assert!(!certain),
        v => panic!("{v:?}"),
    }
}

#[test]
fn singular_everywhere_is_undetermined() {
    let mut cas = Cas::new();
    let e = expr(&mut cas, "1/(x - x + 0)");
    assert!(matches!(cas.zero_test(e), ZeroVerdict::Undetermined { .. }));
}

#[test]
fn square_roots_of_constants_that_are_not_squares_modulo_p_are_decided() {
    // 3 and 17 have no square root modulo 2^61 - 1; 2 has one.
    check("sqrt(3)*sqrt(3) - 3", true);
    check(
        "sqrt(17)/((x + y)^2 + 1) - sqrt(17)/(y^2 + 2*x*y + x^2 + 1)",
        true,
    );
    check("sqrt(3)*x - sqrt(2)*x", false);
    check("sqrt(3)*x", false);
}
