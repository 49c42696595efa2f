//! Certified disturbance tolerance against the answer derived by hand.

use num_traits::ToPrimitive;
use rasp_bound::SearchOptions;
use rasp_poly::Q;
use rasp_synth::deploy::bound_problem;
use rasp_synth::{SynthConfig, synthesize};

/// A push `w` on the acceleration: the matched case.
const DISTURBED: &str = "model di
state p, v
input a
disturbance w
der(p) = v
der(v) = a + w
output y = p
safe psi = 1 - y^2
target phi = y^2 - 1/100
synthesis { mu = 1 k1_degree = 1 }
";

fn q(n: i64, d: i64) -> Q {
    Q::new(n.into(), d.into())
}

/// With `k1(y) = k0 - k y` and `e = v - k1(y)`, `Psi = 1 - y^2 - e^2/(2
/// mu)` and the exact identity give
/// `D Psi - lambda Psi / 2 = A(y) + B e^2 / mu`, with
/// `A(y) = (2k + lambda/2) y^2 - 2 k0 y - lambda/2` and
/// `B = lambda/4 - kappa`, while `L_p Psi = -e / mu`. So the tolerable `D`
/// is the infimum of `R = mu A(y) / |e| + B |e|` over `y^2 + e^2/(2 mu) <=
/// 1 - c`, `y^2 >= 1/100`: in `e` the minimum is `2 sqrt(mu A B)` at
/// `e* = sqrt(mu A / B)` when that lies inside the level set (and `B > 0`),
/// else at the edge `e_max(y) = sqrt(2 mu (1 - c - y^2))`; what is left is
/// a minimum over `y`, taken on a fine grid.
fn exact_tolerance(k0: f64, k: f64, lambda: f64, mu: f64, kappa: f64, c: f64) -> f64 {
    let b = lambda / 4.0 - kappa;
    let a_of = |y: f64| (2.0 * k + lambda / 2.0) * y * y - 2.0 * k0 * y - lambda / 2.0;
    let top = (1.0 - c).sqrt();
    let n = 200_000;
    let mut best = f64::INFINITY;
    for side in [-1.0, 1.0] {
        for i in 0..=n {
            let y = side * (0.1 + (top - 0.1) * i as f64 / n as f64);
            let a = a_of(y);
            assert!(
                a > 0.0,
                "the nominal margin must be positive on the level set"
            );
            let e_max = (2.0 * mu * (1.0 - c - y * y)).max(0.0).sqrt();
            if e_max == 0.0 {
                continue;
            }
            let edge = mu * a / e_max + b * e_max;
            let r = if b > 0.0 && (mu * a / b).sqrt() <= e_max {
                2.0 * (mu * a * b).sqrt()
            } else {
                edge
            };
            best = best.min(r);
        }
    }
    best
}

#[test]
fn the_matched_double_integrator_tolerance_is_a_lower_bound_within_a_factor_two() {
    let model = rasp_dsl::parse_model(DISTURBED, "di.rasp").unwrap();
    let mut s = synthesize(&model, &SynthConfig::default()).unwrap();
    assert!(s.certified, "{:?}", s.reason);
    let k1 = &s.k1.as_ref().unwrap().k1[0];
    assert!(k1.degree().unwrap_or(0) <= 1);
    let k0 = k1.coeff(&[0]).to_f64().unwrap();
    let k = -k1.coeff(&[1]).to_f64().unwrap();
    let d = s.design.clone().unwrap();
    let f = |q: &Q| q.to_f64().unwrap();
    let (lambda, mu, kappa) = (f(&d.lambda), f(&d.mu[0][0]), f(&d.kappa[0][0]));
    let p = bound_problem(&mut s).unwrap().unwrap();
    assert_eq!(p.nd(), 1);
    for c in [q(1, 10), q(1, 2), q(9, 10)] {
        let exact = exact_tolerance(k0, k, lambda, mu, kappa, f(&c));
        let r = p.region(&c).unwrap();
        let t = p.tolerance_on(&r, &[1.0], SearchOptions::default());
        let from_level = p.tolerance(&p.level_at(&c).unwrap(), &[1.0], SearchOptions::default());
        assert!(from_level.proven <= exact && from_level.proven >= exact / 2.0);
        assert!(
            t.proven <= exact,
            "c = {c}: proven {} above the exact {exact}",
            t.proven
        );
        assert!(
            t.proven >= exact / 2.0,
            "c = {c}: proven {} below half the exact {exact}",
            t.proven
        );
        // The least sampled ratio is a value of R: never below its infimum.
        assert!(t.sampled >= exact * (1.0 - 1e-6));
        eprintln!(
            "c = {c}: proven {:.6} exact {exact:.6} sampled {:.6} ({} boxes, settled {})",
            t.proven, t.sampled, t.boxes, t.settled
        );
    }
}
