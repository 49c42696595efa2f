//! Ring laws, calculus and serialisation of `Poly`, checked against evaluation.

use num_traits::Zero;
use proptest::prelude::*;
use rasp_poly::{Poly, Q, q_int, q_parse};

fn q(s: &str) -> Q {
    q_parse(s).unwrap()
}

fn arb_poly(nvars: usize) -> impl Strategy<Value = Poly> {
    prop::collection::vec(
        (prop::collection::vec(0u32..4, nvars), -6i64..7, 1i64..4),
        0..6,
    )
    .prop_map(move |ts| {
        Poly::from_terms(
            nvars,
            ts.into_iter()
                .map(|(e, n, d)| (e, Q::new(n.into(), d.into()))),
        )
    })
}

fn arb_point(nvars: usize) -> impl Strategy<Value = Vec<Q>> {
    prop::collection::vec((-9i64..10, 1i64..5), nvars).prop_map(|v| {
        v.into_iter()
            .map(|(n, d)| Q::new(n.into(), d.into()))
            .collect()
    })
}

proptest! {
    #[test]
    fn ring_operations_agree_with_evaluation(a in arb_poly(3), b in arb_poly(3), x in arb_point(3)) {
        prop_assert_eq!((&a + &b).eval(&x), a.eval(&x) + b.eval(&x));
        prop_assert_eq!((&a - &b).eval(&x), a.eval(&x) - b.eval(&x));
        prop_assert_eq!((&a * &b).eval(&x), a.eval(&x) * b.eval(&x));
        prop_assert_eq!(a.pow(3).eval(&x), a.eval(&x) * a.eval(&x) * a.eval(&x));
        prop_assert!((&a - &a).is_zero());
        prop_assert_eq!(&a * &b, &b * &a);
    }

    #[test]
    fn derivative_is_linear_and_obeys_leibniz(a in arb_poly(2), b in arb_poly(2)) {
        for i in 0..2 {
            prop_assert_eq!((&a * &b).deriv(i), &a.deriv(i) * &b + &a * &b.deriv(i));
        }
    }

    #[test]
    fn compose_agrees_with_evaluation(a in arb_poly(2), s0 in arb_poly(3), s1 in arb_poly(3), x in arb_point(3)) {
        let c = a.compose(&[s0.clone(), s1.clone()]);
        prop_assert_eq!(c.eval(&x), a.eval(&[s0.eval(&x), s1.eval(&x)]));
    }

    #[test]
    fn float_evaluation_agrees_with_exact(a in arb_poly(3), x in arb_point(3)) {
        let xf: Vec<f64> = x.iter().map(|q| num_traits::ToPrimitive::to_f64(q).unwrap()).collect();
        let exact = num_traits::ToPrimitive::to_f64(&a.eval(&x)).unwrap();
        let fast = a.to_f64_poly().eval(&xf);
        prop_assert!((fast - exact).abs() <= 1e-9 * (1.0 + exact.abs()), "{} vs {}", fast, exact);
        prop_assert_eq!(fast, a.eval_f64(&xf));
    }

    #[test]
    fn json_round_trip(a in arb_poly(3)) {
        let text = serde_json::to_string(&a).unwrap();
        let back: Poly = serde_json::from_str(&text).unwrap();
        prop_assert_eq!(back, a);
    }
}

#[test]
fn display_uses_the_language_syntax() {
    let x = Poly::var(2, 0);
    let y = Poly::var(2, 1);
    let p = x.pow(2).scale(&q("3/7")) * &y - &x + Poly::constant(2, q("1/2"));
    assert_eq!(
        p.display(&["y1", "y2"]).to_string(),
        "3/7*y1^2*y2 - y1 + 1/2"
    );
    let n = -(&x * &y) + y.pow(2).scale(&q("-2"));
    assert_eq!(n.display(&["a", "b"]).to_string(), "-a*b - 2*b^2");
    assert_eq!(Poly::zero(2).display(&["a", "b"]).to_string(), "0");
}

#[test]
fn structure_queries() {
    let x = Poly::var(2, 0);
    let y = Poly::var(2, 1);
    let p = &x.pow(3) * &y + x.scale(&q_int(-5));
    assert_eq!(p.degree(), Some(4));
    assert_eq!(p.degree_in(1), 1);
    assert_eq!(p.coeff(&[1, 0]), q_int(-5));
    assert!(p.coeff(&[2, 0]).is_zero());
    assert_eq!(p.max_abs_coeff(), q_int(5));
    assert_eq!(p.remap(3, &[2, 0]).coeff(&[1, 0, 3]), q_int(1));
    assert_eq!(Poly::zero(2).degree(), None);
    assert_eq!(p.gradient()[1], x.pow(3));
    assert_eq!(p.eval_f64(&[2.0, 1.0]), -2.0);
}

#[test]
fn malformed_json_is_an_error() {
    for bad in [
        r#"{"nvars": 2, "terms": [[[1], "1"]]}"#,
        r#"{"nvars": 1, "terms": [[[1], "x"]]}"#,
    ] {
        assert!(serde_json::from_str::<Poly>(bad).is_err(), "{bad}");
    }
}
