//! Event location: outcomes and their times on loops with known solutions.

mod common;

use common::{DoubleIntegrator, Scalar};
use rasp_sim::{Outcome, SimConfig, simulate_one};

fn cfg() -> SimConfig {
    SimConfig {
        horizon: 10.0,
        ..SimConfig::default()
    }
}

// Simulates `loop_` from `x0` and expects `outcome` at `time` (to `tol`).
fn check(loop_: &Scalar, x0: f64, outcome: Outcome, time: f64, tol: f64) {
    let t = simulate_one(loop_, &[x0], &cfg(), 0, true).expect("valid setup");
    assert_eq!(t.outcome, outcome, "{t:?}");
    assert!(
        (t.t_end - time).abs() <= tol,
        "event at {}, expected {time} (error {:e})",
        t.t_end,
        (t.t_end - time).abs()
    );
    let path = t.path.expect("path stored");
    assert_eq!(
        *path.t.last().expect("points"),
        t.t_end,
        "path ends at the event"
    );
}

#[test]
fn target_reached_at_the_crossing_time() {
    let decay = Scalar {
        a: -1.0,
        psi_at: 10.0,
        phi_at: 0.5,
        singular_at: f64::INFINITY,
    };
    check(&decay, 1.0, Outcome::Reached, 2f64.ln(), 1e-6);
    let fast = Scalar { a: -7.0, ..decay };
    check(&fast, 3.0, Outcome::Reached, 6f64.ln() / 7.0, 1e-6);
}

#[test]
fn safe_set_left_at_the_crossing_time() {
    let growth = Scalar {
        a: 1.0,
        psi_at: 2.0,
        phi_at: -1.0,
        singular_at: f64::INFINITY,
    };
    check(&growth, 1.0, Outcome::LeftSafeSet, 2f64.ln(), 1e-6);
}

#[test]
fn singular_controller_located_by_step_halving() {
    let growth = Scalar {
        a: 1.0,
        psi_at: 100.0,
        phi_at: -1.0,
        singular_at: 3.0,
    };
    check(&growth, 1.0, Outcome::Singular, 3f64.ln(), 1e-6);
}

#[test]
fn horizon_and_immediate_outcomes() {
    let still = Scalar {
        a: 0.0,
        psi_at: 2.0,
        phi_at: 0.0,
        singular_at: f64::INFINITY,
    };
    check(&still, 1.0, Outcome::TimedOut, 10.0, 0.0);
    check(&still, -1.0, Outcome::Reached, 0.0, 0.0);
    check(&still, 3.0, Outcome::LeftSafeSet, 0.0, 0.0);
    let singular = Scalar {
        singular_at: 0.5,
        ..still
    };
    check(&singular, 1.0, Outcome::Singular, 0.0, 0.0);
    let t = simulate_one(&still, &[f64::NAN], &cfg(), 0, false).expect("valid setup");
    assert_eq!(t.outcome, Outcome::NonFinite);
}

#[test]
fn double_integrator_reaches_target_with_the_certificate_growing() {
    let loop_ = DoubleIntegrator::certified();
    let t = simulate_one(&loop_, &[0.5, 0.0, -0.3, 0.2], &cfg(), 0, true).expect("valid");
    assert_eq!(t.outcome, Outcome::Reached);
    let y = [t.x_end[0], t.x_end[2]];
    let r = y[0].hypot(y[1]);
    assert!(
        (r - loop_.r).abs() < 1e-7,
        "ends on the target boundary, |y| = {r}"
    );
    let path = t.path.expect("stored");
    // Psi(t) >= Psi(0) exp(lambda t) along the path (to integration error).
    for (ti, c) in path.t.iter().zip(&path.certificate) {
        let bound = path.certificate[0] * (loop_.lambda * ti).exp();
        assert!(*c >= bound - 1e-7, "Psi {c} below {bound} at t = {ti}");
    }
    assert!(t.min_psi_margin.expect("checked") >= -1e-9);
    assert!(t.certificate_violation.is_none());
}

#[test]
fn wrong_dimensions_are_errors() {
    let loop_ = DoubleIntegrator::certified();
    assert!(simulate_one(&loop_, &[0.0; 3], &cfg(), 0, false).is_err());
    let bad = SimConfig {
        event_samples: 0,
        ..cfg()
    };
    assert!(simulate_one(&loop_, &[0.0; 4], &bad, 0, false).is_err());
}
