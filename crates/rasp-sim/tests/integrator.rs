//! Accuracy of the Dormand-Prince integrator against exact solutions.

use std::f64::consts::PI;

use rasp_sim::{IntegrateError, IntegratorConfig, integrate};

fn tight() -> IntegratorConfig {
    IntegratorConfig {
        rtol: 1e-10,
        atol: 1e-12,
        ..IntegratorConfig::default()
    }
}

// Integrates `f` and compares each requested time with `exact` to `tol`.
fn check(
    f: impl FnMut(f64, &[f64], &mut [f64]),
    x0: &[f64],
    times: &[f64],
    exact: impl Fn(f64) -> Vec<f64>,
    cfg: &IntegratorConfig,
    tol: f64,
) {
    let got = integrate(f, 0.0, x0, times, cfg).expect("integration succeeds");
    for (t, x) in times.iter().zip(&got) {
        for (a, b) in x.iter().zip(exact(*t)) {
            assert!((a - b).abs() <= tol, "at t = {t}: got {a}, exact {b}");
        }
    }
}

#[test]
fn exponential_decay() {
    let times: Vec<f64> = (0..=20).map(|k| 0.5 * k as f64).collect();
    check(
        |_, x, dx| dx[0] = -x[0],
        &[1.0],
        &times,
        |t| vec![(-t).exp()],
        &tight(),
        1e-9,
    );
    // Looser tolerances give a proportionally looser answer, not a wrong one.
    let loose = IntegratorConfig {
        rtol: 1e-5,
        atol: 1e-7,
        ..IntegratorConfig::default()
    };
    check(
        |_, x, dx| dx[0] = -3.0 * x[0],
        &[2.0],
        &[0.1, 1.0, 2.0],
        |t| vec![2.0 * (-3.0 * t).exp()],
        &loose,
        1e-4,
    );
}

#[test]
fn time_dependent_right_hand_side() {
    // xdot = cos t, x = sin t: the stage times must be right.
    check(
        |t, _, dx| dx[0] = t.cos(),
        &[0.0],
        &[1.0, 2.5, 7.0],
        |t| vec![t.sin()],
        &tight(),
        1e-9,
    );
}

#[test]
fn harmonic_oscillator_keeps_its_energy_and_phase() {
    let times: Vec<f64> = (1..=100).map(|k| k as f64).collect();
    let got = integrate(
        |_, x, dx| {
            dx[0] = x[1];
            dx[1] = -x[0];
        },
        0.0,
        &[1.0, 0.0],
        &times,
        &tight(),
    )
    .expect("integration succeeds");
    for (t, x) in times.iter().zip(&got) {
        let energy = x[0] * x[0] + x[1] * x[1];
        assert!((energy - 1.0).abs() < 1e-8, "energy {energy} at t = {t}");
        assert!((x[0] - t.cos()).abs() < 1e-7, "phase drift at t = {t}");
    }
}

#[test]
fn dense_output_between_steps_is_accurate() {
    // Large steps allowed, many output times per step: values come from the interpolant.
    let times: Vec<f64> = (1..=400).map(|k| k as f64 * 2.0 * PI / 400.0).collect();
    let cfg = IntegratorConfig {
        rtol: 1e-9,
        atol: 1e-11,
        ..IntegratorConfig::default()
    };
    check(
        |_, x, dx| {
            dx[0] = x[1];
            dx[1] = -x[0];
        },
        &[0.0, 1.0],
        &times,
        |t| vec![t.sin(), t.cos()],
        &cfg,
        1e-7,
    );
}

// Error at t = 1 of x' = x with fixed steps 1/n: the error control is made
// inert (huge tolerances) and the step pinned by h_init = h_max.
fn fixed_step_error(n: usize) -> f64 {
    let h = 1.0 / n as f64;
    let cfg = IntegratorConfig {
        rtol: 1e6,
        atol: 1e6,
        h_init: Some(h),
        h_max: h,
        h_min: 1e-3 * h,
        ..IntegratorConfig::default()
    };
    let x = integrate(|_, x, dx| dx[0] = x[0], 0.0, &[1.0], &[1.0], &cfg).expect("runs");
    (x[0][0] - 1f64.exp()).abs()
}

#[test]
fn global_error_is_fifth_order() {
    let errors: Vec<f64> = [4, 8, 16, 32].into_iter().map(fixed_step_error).collect();
    for w in errors.windows(2) {
        let order = (w[0] / w[1]).log2();
        assert!(
            (4.6..5.6).contains(&order),
            "observed order {order} from {errors:?}"
        );
    }
}

#[test]
fn invalid_requests_are_errors() {
    let f = |_: f64, x: &[f64], dx: &mut [f64]| dx[0] = -x[0];
    let bad_cfg = IntegratorConfig {
        rtol: 0.0,
        ..IntegratorConfig::default()
    };
    assert!(matches!(
        integrate(f, 0.0, &[1.0], &[1.0], &bad_cfg),
        Err(IntegrateError::Invalid(_))
    ));
    assert!(matches!(
        integrate(f, 0.0, &[1.0], &[2.0, 1.0], &IntegratorConfig::default()),
        Err(IntegrateError::Invalid(_))
    ));
    // Blow-up of xdot = x^2 at t = 1.
    let blow = integrate(
        |_, x, dx| dx[0] = x[0] * x[0],
        0.0,
        &[1.0],
        &[2.0],
        &IntegratorConfig::default(),
    );
    assert!(
        matches!(blow, Err(IntegrateError::StepTooSmall { t } | IntegrateError::NonFinite { t }) if (t - 1.0).abs() < 1e-3),
        "{blow:?}"
    );
    let limited = IntegratorConfig {
        max_steps: 3,
        ..tight()
    };
    assert!(matches!(
        integrate(f, 0.0, &[1.0], &[50.0], &limited),
        Err(IntegrateError::StepLimit { .. })
    ));
}
