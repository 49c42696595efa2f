//! Sampled-data control and disturbances on a scalar loop solved by hand:
//! `xdot = u + w`, `u = -x`, safe `x < 2`, target `x < 1/10`, `Psi = 2 - x`.

use rasp_sim::{
    ClosedLoop, ControlStatus, DisturbanceDrive, DisturbanceMode, Outcome, SimConfig, simulate_one,
};

struct Pushed;

impl ClosedLoop for Pushed {
    fn nx(&self) -> usize {
        1
    }
    fn nu(&self) -> usize {
        1
    }
    fn ny(&self) -> usize {
        1
    }
    fn control(&self, x: &[f64], u: &mut [f64]) -> ControlStatus {
        u[0] = -x[0];
        ControlStatus::Ok
    }
    fn dynamics(&self, _x: &[f64], u: &[f64], xdot: &mut [f64]) {
        xdot[0] = u[0];
    }
    fn outputs(&self, x: &[f64], y: &mut [f64]) {
        y[0] = x[0];
    }
    fn psi(&self, y: &[f64]) -> f64 {
        2.0 - y[0]
    }
    fn phi(&self, y: &[f64]) -> f64 {
        y[0] - 0.1
    }
    fn certificate(&self, x: &[f64]) -> f64 {
        2.0 - x[0]
    }
    fn certificate_rate(&self, _x: &[f64], xdot: &[f64]) -> f64 {
        -xdot[0]
    }
    fn lambda(&self) -> f64 {
        0.0
    }
    fn k1(&self, y: &[f64], v: &mut [f64]) {
        v[0] = -y[0];
    }
    fn nd(&self) -> usize {
        1
    }
    fn disturbance_fields(&self, _x: &[f64], p: &mut [f64]) {
        p[0] = 1.0;
    }
}

fn cfg() -> SimConfig {
    SimConfig {
        horizon: 20.0,
        event_tol: 1e-12,
        progress: false,
        ..SimConfig::new(vec![(0.0, 1.0)])
    }
}

fn run(cfg: &SimConfig) -> (Outcome, f64) {
    let t = simulate_one(&Pushed, &[1.0], cfg, 0, false).unwrap();
    (t.outcome, t.t_end)
}

/// Held over each period `H`, `x` falls by the factor `1 - H` per period
/// and linearly within it: with `H = 1/4`, `x = 0.75^8 (1 - s)` after 8
/// periods, which meets `1/10` at `s = 1 - 0.1 / 0.75^8`.
#[test]
fn zero_order_hold_follows_the_exact_sampled_solution() {
    let (outcome, t) = run(&SimConfig {
        period: Some(0.25),
        ..cfg()
    });
    let exact = 2.0 + 1.0 - 0.1 / 0.75f64.powi(8);
    assert_eq!(outcome, Outcome::Reached);
    assert!((t - exact).abs() < 1e-8, "{t} against {exact}");
    let (_, continuous) = run(&cfg());
    assert!((continuous - 10f64.ln()).abs() < 1e-6, "{continuous}");
}

fn pushed(mode: DisturbanceMode, d: f64) -> SimConfig {
    SimConfig {
        disturbance: Some(DisturbanceDrive {
            mode,
            bounds: vec![d],
            hold: 0.1,
        }),
        ..cfg()
    }
}

/// The worst push raises `x` (it lowers `Psi`): `xdot = -x + D`, so the
/// target `x < 1/10` is met at `ln((1 - D)/(1/10 - D))` when `D < 1/10`
/// and never when `D >= 1/10`.
#[test]
fn the_worst_disturbance_pushes_against_the_certificate() {
    let d = 0.05;
    let (outcome, t) = run(&pushed(DisturbanceMode::Worst, d));
    let exact = ((1.0 - d) / (0.1 - d)).ln();
    assert_eq!(outcome, Outcome::Reached);
    assert!((t - exact).abs() < 1e-6, "{t} against {exact}");
    let (outcome, _) = run(&pushed(DisturbanceMode::Worst, 0.2));
    assert_eq!(outcome, Outcome::TimedOut);
}

/// A random push within `[-D, D]` lands between the best and the worst
/// constant push, and the same seed gives the same run.
#[test]
fn random_disturbances_stay_in_their_box_and_repeat_with_the_seed() {
    let d = 0.05;
    let c = pushed(DisturbanceMode::Random, d);
    let (outcome, t) = run(&c);
    assert_eq!(outcome, Outcome::Reached);
    let fastest = ((1.0 + d) / (0.1 + d)).ln();
    let slowest = ((1.0 - d) / (0.1 - d)).ln();
    assert!(t > fastest && t < slowest, "{fastest} < {t} < {slowest}");
    assert_eq!(run(&c), (outcome, t));
    let (_, other) = run(&SimConfig { seed: 9, ..c });
    assert_ne!(other, t);
}
