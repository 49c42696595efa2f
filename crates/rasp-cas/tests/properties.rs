//! Property tests: derivatives against central differences, value-preserving
//! passes, polynomial conversion, hash-consing.

use proptest::prelude::*;
use rasp_cas::{Cas, Id};
use rasp_poly::Q;

/// A random expression over x, y, z, singularity-free on the reals.
#[derive(Clone, Debug)]
enum E {
    Var(usize),
    Int(i64),
    Add(Box<E>, Box<E>),
    Sub(Box<E>, Box<E>),
    Mul(Box<E>, Box<E>),
    /// `a / (1 + b^2)`.
    Div(Box<E>, Box<E>),
    Pow(Box<E>, i64),
    Sin(Box<E>),
    Cos(Box<E>),
    /// `exp(sin(a))`, bounded.
    Exp(Box<E>),
    /// `log(1 + a^2)`.
    Log(Box<E>),
    /// `sqrt(1 + a^2)`.
    Sqrt(Box<E>),
}

fn arb(poly_only: bool) -> impl Strategy<Value = E> {
    let leaf = prop_oneof![(0usize..3).prop_map(E::Var), (-3i64..4).prop_map(E::Int)];
    leaf.prop_recursive(4, 24, 2, move |inner| {
        let b = |e: E| Box::new(e);
        let poly = prop_oneof![
            (inner.clone(), inner.clone()).prop_map(move |(x, y)| E::Add(b(x), b(y))),
            (inner.clone(), inner.clone()).prop_map(move |(x, y)| E::Sub(b(x), b(y))),
            (inner.clone(), inner.clone()).prop_map(move |(x, y)| E::Mul(b(x), b(y))),
            (inner.clone(), 0i64..4).prop_map(move |(x, k)| E::Pow(b(x), k)),
        ];
        if poly_only {
            poly.boxed()
        } else {
            prop_oneof![
                4 => poly,
                1 => (inner.clone(), inner.clone()).prop_map(move |(x, y)| E::Div(b(x), b(y))),
                1 => inner.clone().prop_map(move |x| E::Sin(b(x))),
                1 => inner.clone().prop_map(move |x| E::Cos(b(x))),
                1 => inner.clone().prop_map(move |x| E::Exp(b(x))),
                1 => inner.clone().prop_map(move |x| E::Log(b(x))),
                1 => inner.clone().prop_map(move |x| E::Sqrt(b(x))),
            ]
            .boxed()
        }
    })
}

fn build(cas: &mut Cas, e: &E, vars: &[Id]) -> Id {
    match e {
        E::Var(i) => vars[*i],
        E::Int(k) => cas.int(*k),
        E::Add(a, b) => {
            let (a, b) = (build(cas, a, vars), build(cas, b, vars));
            cas.add(a, b)
        }
        E::Sub(a, b) => {
            let (a, b) = (build(cas, a, vars), build(cas, b, vars));
            cas.sub(a, b)
        }
        E::Mul(a, b) => {
            let (a, b) = (build(cas, a, vars), build(cas, b, vars));
            cas.mul(a, b)
        }
        E::Div(a, b) => {
            let (a, b) = (build(cas, a, vars), build(cas, b, vars));
            let d = one_plus_square(cas, b);
            cas.div(a, d)
        }
        E::Pow(a, k) => {
            let a = build(cas, a, vars);
            cas.pow(a, *k)
        }
        E::Sin(a) => {
            let a = build(cas, a, vars);
            cas.sin(a)
        }
        E::Cos(a) => {
            let a = build(cas, a, vars);
            cas.cos(a)
        }
        E::Exp(a) => {
            let a = build(cas, a, vars);
            let s = cas.sin(a);
            cas.exp(s)
        }
        E::Log(a) => {
            let a = build(cas, a, vars);
            let d = one_plus_square(cas, a);
            cas.log(d)
        }
        E::Sqrt(a) => {
            let a = build(cas, a, vars);
            let d = one_plus_square(cas, a);
            cas.sqrt(d)
        }
    }
}

fn one_plus_square(cas: &mut Cas, a: Id) -> Id {
    let s = cas.pow(a, 2);
    let one = cas.one();
    cas.add(one, s)
}

fn setup(e: &E) -> (Cas, Vec<Id>, Id) {
    let mut cas = Cas::new();
    let vars = vec![cas.symbol("x"), cas.symbol("y"), cas.symbol("z")];
    let root = build(&mut cas, e, &vars);
    (cas, vars, root)
}

fn point(vars: &[Id], p: &[f64]) -> Vec<(Id, f64)> {
    vars.iter().copied().zip(p.iter().copied()).collect()
}

/// `a` and `b` agree to a relative tolerance.
fn close(a: f64, b: f64, tol: f64) -> bool {
    (a - b).abs() <= tol * (1.0 + a.abs().max(b.abs()))
}

fn pt() -> impl Strategy<Value = Vec<f64>> {
    proptest::collection::vec(-1.0f64..1.0, 3)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(200))]

    #[test]
    fn derivative_matches_central_difference(e in arb(false), p in pt(), k in 0usize..3) {
        let (mut cas, vars, root) = setup(&e);
        let d = cas.deriv(root, vars[k]);
        let h = 1e-5;
        let mut lo = p.clone();
        lo[k] -= h;
        let mut hi = p.clone();
        hi[k] += h;
        let f = |q: &[f64]| cas.eval_f64(&[root], &point(&vars, q))[0];
        let fd = (f(&hi) - f(&lo)) / (2.0 * h);
        let exact = cas.eval_f64(&[d], &point(&vars, &p))[0];
        prop_assume!(fd.is_finite() && exact.is_finite() && fd.abs() < 1e6);
        prop_assert!(close(exact, fd, 1e-4), "d/d{} of {} = {} at {:?}: {} vs {}", k, cas.to_text(root), cas.to_text(d), p, exact, fd);
    }

    #[test]
    fn substitution_keeps_values(e in arb(false), s in arb(false), p in pt()) {
        let (mut cas, vars, root) = setup(&e);
        let sub = build(&mut cas, &s, &vars);
        let replaced = cas.subst1(root, &[(vars[0], sub)]);
        let sv = cas.eval_f64(&[sub], &point(&vars, &p))[0];
        let mut q = p.clone();
        q[0] = sv;
        let want = cas.eval_f64(&[root], &point(&vars, &q))[0];
        let got = cas.eval_f64(&[replaced], &point(&vars, &p))[0];
        prop_assume!(want.is_finite() && want.abs() < 1e8);
        prop_assert!(close(got, want, 1e-9), "{} vs {}", got, want);
    }

    #[test]
    fn simplify_keeps_values_and_is_equal(e in arb(false), p in pt()) {
        let (mut cas, vars, root) = setup(&e);
        if let Some(s) = cas.simplify(root) {
            let v = cas.eval_f64(&[root, s.id], &point(&vars, &p));
            prop_assume!(v[0].is_finite() && v[0].abs() < 1e8);
            prop_assert!(close(v[0], v[1], 1e-7), "{} -> {}: {} vs {}", cas.to_text(root), cas.to_text(s.id), v[0], v[1]);
            prop_assert!(cas.equal(root, s.id).is_zero(), "{} vs {}", cas.to_text(root), cas.to_text(s.id));
        }
    }

    #[test]
    fn to_poly_agrees_with_dag(e in arb(true), p in proptest::collection::vec(-5i64..6, 3)) {
        let (mut cas, vars, root) = setup(&e);
        let poly = cas.to_poly(root, &vars).expect("polynomial");
        let x: Vec<Q> = p.iter().map(|&k| Q::from_integer(k.into())).collect();
        let pt: Vec<(Id, Q)> = vars.iter().copied().zip(x.iter().cloned()).collect();
        prop_assert_eq!(cas.eval_exact(root, &pt), Some(poly.eval(&x)));
        // Back from the polynomial: the same function, exactly.
        let back = cas.from_poly(&poly, &vars);
        prop_assert!(cas.equal(root, back).is_zero());
    }

    #[test]
    fn printing_round_trips_through_values(e in arb(false), p in pt()) {
        let (cas, vars, root) = setup(&e);
        let text = cas.to_text(root);
        let mut again = Cas::new();
        let v2 = vec![again.symbol("x"), again.symbol("y"), again.symbol("z")];
        let reread = read(&mut again, &text);
        let a = cas.eval_f64(&[root], &point(&vars, &p))[0];
        let b = again.eval_f64(&[reread], &point(&v2, &p))[0];
        prop_assume!(a.is_finite() && a.abs() < 1e8);
        prop_assert!(close(a, b, 1e-9), "{}: {} vs {}", text, a, b);
    }

    #[test]
    fn hash_consing_ignores_construction_order(xs in proptest::collection::vec((arb(true), -3i64..4), 1..6)) {
        let mut cas = Cas::new();
        let vars = vec![cas.symbol("x"), cas.symbol("y"), cas.symbol("z")];
        let terms: Vec<Id> = xs.iter().map(|(e, c)| {
            let t = build(&mut cas, e, &vars);
            let c = cas.int(*c);
            cas.mul(c, t)
        }).collect();
        let mut rev = terms.clone();
        rev.reverse();
        let a = cas.sum(&terms);
        let b = rev.iter().fold(cas.zero(), |acc, &t| cas.add(t, acc));
        prop_assert_eq!(a, b);
        let pa = cas.product(&terms);
        let pb = rev.iter().fold(cas.one(), |acc, &t| cas.mul(t, acc));
        prop_assert_eq!(pa, pb);
    }
}

mod common;

fn read(cas: &mut Cas, text: &str) -> Id {
    common::expr(cas, text)
}

/// Derivative rules on a table of closed forms.
#[test]
fn derivative_table() {
    let cases = [
        ("x^3", "3*x^2"),
        ("sin(x)*cos(x)", "cos(x)^2 - sin(x)^2"),
        ("1/x", "-1/x^2"),
        ("sqrt(x)", "1/(2*sqrt(x))"),
        ("log(x)", "1/x"),
        ("exp(2*x)", "2*exp(2*x)"),
        ("tan(x)", "1/cos(x)^2"),
    ];
    for (f, d) in cases {
        let mut cas = Cas::new();
        let x = cas.symbol("x");
        let e = common::expr(&mut cas, f);
        let want = common::expr(&mut cas, d);
        let got = cas.deriv(e, x);
        assert!(
            cas.equal(got, want).is_zero(),
            "d/dx {f} = {}",
            cas.to_text(got)
        );
    }
}

/// Found by `simplify_keeps_values_and_is_equal`: `cos(64)` was expanded
/// into a degree-64 polynomial in `cos(1)` whose double value (0.3919) is
/// far from `cos(64)` (0.3950). Constant parts and large multiples of an
/// angle stay whole, and the value keeps every digit.
#[test]
fn simplify_keeps_constant_and_large_angle_multiples_whole() {
    let mut cas = Cas::new();
    let x = cas.symbol("x");
    let k = cas.constant(Q::from_integer(64.into()));
    let kx = cas.mul(k, x);
    let cases = [cas.cos(k), cas.sin(kx)];
    for root in cases {
        let s = cas.simplify(root).expect("small");
        let v = cas.eval_f64(&[root, s.id], &[(x, 0.37)]);
        assert!(
            (v[0] - v[1]).abs() < 1e-12,
            "{} -> {}: {v:?}",
            cas.to_text(root),
            cas.to_text(s.id)
        );
    }
}
