//! Evidence of the best level a law allows under its input limits: states
//! where the generated law breaks a limit or meets the singular set, pushed
//! up in `Psi` by a local search. Doubles, not proofs: a level set `S_c`
//! with `c` at most such a state's `Psi` holds the state, so no proof can
//! certify it; the highest such state brackets, from below, the lowest
//! level that could be certified.

use rasp_codegen::Status;
use rasp_sim::{ClosedLoop, admissible};

use crate::closed_loop::Loop;

/// Starting states of each kind climbed.
const STARTS: usize = 8;

/// Sweeps of one climb at most.
const SWEEPS: usize = 100;

/// Weights, in units of the largest sampled `Psi`, of the inputs' shortfall
/// from their limits, raised in turn until a limit is broken.
const PENALTIES: [f64; 5] = [1.0, 4.0, 16.0, 64.0, 256.0];

/// A climb stops when its step is below this share of the first.
const MIN_STEP: f64 = 1e-9;

/// A state with its `Psi`.
#[derive(Clone, Debug)]
pub struct Point {
    /// `Psi` at the state.
    pub psi: f64,
    /// The state.
    pub state: Vec<f64>,
}

/// How far the law's inputs at `x` go towards their limits: over limited
/// inputs, the largest distance of `u_i` from the middle of its limits
/// `[a_i, b_i]` in units of their half-width (`|u_i| / b_i` for symmetric
/// limits; above 1: a limit is broken), 0 without limits; infinite where
/// the law is singular or not finite.
pub fn ratio(closed: &Loop, x: &[f64], limits: &[Option<(f64, f64)>], u: &mut [f64]) -> f64 {
    if !matches!(closed.law().control(x, u), Status::Ok | Status::Outside) {
        return f64::INFINITY;
    }
    u.iter()
        .zip(limits)
        .filter_map(|(v, l)| l.map(|(a, b)| (v - 0.5 * (a + b)).abs() / (0.5 * (b - a))))
        .map(|r| if r.is_nan() { f64::INFINITY } else { r })
        .fold(0.0, f64::max)
}

/// The highest-`Psi` state breaking a limit found by local searches from
/// the sampled `states` (of `C_Psi` in the simulation box and of the
/// certified `S_c`): from those of highest `Psi`, those nearest their
/// limits and those breaking them already, each search trades `Psi` for
/// the inputs' excess under a rising penalty until a limit is broken,
/// then climbs `Psi` while it stays broken. `scale` sets the first step
/// per state.
pub fn highest(
    closed: &Loop,
    states: &[Point],
    limits: &[Option<(f64, f64)>],
    scale: &[f64],
) -> Option<Point> {
    let mut u = vec![0.0; closed.nu()];
    let rated: Vec<(f64, &Point)> = states
        .iter()
        .map(|w| (ratio(closed, &w.state, limits, &mut u), w))
        .collect();
    let top = |key: &dyn Fn(&(f64, &Point)) -> f64| {
        let mut v: Vec<&(f64, &Point)> = rated.iter().filter(|r| key(r) > f64::MIN).collect();
        v.sort_by(|a, b| key(b).total_cmp(&key(a)));
        v.into_iter().take(STARTS).map(|r| r.1).collect::<Vec<_>>()
    };
    let psi_scale = states.iter().map(|w| w.psi).fold(0.0, f64::max);
    let broken = top(&|r| {
        if r.0 > 1.0 {
            r.1.psi
        } else {
            f64::NEG_INFINITY
        }
    });
    // Without limits only the singular set breaks the law, which no
    // penalty on the inputs leads to.
    let starts = if limits.iter().any(Option::is_some) {
        vec![
            top(&|r| r.1.psi),
            top(&|r| if r.0 <= 1.0 { r.0 } else { f64::NEG_INFINITY }),
            broken,
        ]
    } else {
        vec![broken]
    };
    let mut best: Option<Point> = None;
    for w in starts.into_iter().flatten() {
        let mut x = w.state.clone();
        for k in PENALTIES {
            if ratio(closed, &x, limits, &mut u) > 1.0 {
                break;
            }
            climb(&mut x, scale, |x: &[f64]| {
                let r = ratio(closed, x, limits, &mut u);
                let excess = (1.0 - r).max(0.0);
                admissible(closed, x).then(|| closed.certificate(x) - k * psi_scale * excess)
            });
        }
        if ratio(closed, &x, limits, &mut u) <= 1.0 {
            continue;
        }
        climb(&mut x, scale, |x: &[f64]| {
            let broken = admissible(closed, x) && ratio(closed, x, limits, &mut u) > 1.0;
            broken.then(|| closed.certificate(x))
        });
        let psi = closed.certificate(&x);
        if best.as_ref().is_none_or(|b| psi > b.psi) {
            best = Some(Point { psi, state: x });
        }
    }
    best
}

/// Raises `objective` (`None`: not allowed) from `x`: a pattern search
/// along the axes and the diagonals of pairs of axes (a boundary that no
/// axis follows still has a diagonal that climbs along it), halving the
/// step when no move improves.
fn climb(x: &mut Vec<f64>, scale: &[f64], mut objective: impl FnMut(&[f64]) -> Option<f64>) {
    let n = x.len();
    let mut dirs: Vec<Vec<f64>> = Vec::new();
    for i in 0..n {
        for s in [1.0, -1.0] {
            let mut d = vec![0.0; n];
            d[i] = s * scale[i];
            dirs.push(d);
        }
        for j in i + 1..n {
            for (si, sj) in [(1.0, 1.0), (1.0, -1.0), (-1.0, 1.0), (-1.0, -1.0)] {
                let mut d = vec![0.0; n];
                d[i] = si * scale[i] * std::f64::consts::FRAC_1_SQRT_2;
                d[j] = sj * scale[j] * std::f64::consts::FRAC_1_SQRT_2;
                dirs.push(d);
            }
        }
    }
    let Some(mut value) = objective(x) else {
        return;
    };
    let mut step = 1.0;
    for _ in 0..SWEEPS {
        if step < MIN_STEP {
            break;
        }
        let mut moved = false;
        for d in &dirs {
            let y: Vec<f64> = x.iter().zip(d).map(|(x, d)| x + step * d).collect();
            if let Some(v) = objective(&y)
                && v > value
            {
                (*x, value) = (y, v);
                moved = true;
            }
        }
        if !moved {
            step *= 0.5;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use num_traits::ToPrimitive;

    /// The double integrator with `|a| <= 2` and a linear `k1(y) = k0 - k y`:
    /// in `(y, e)`, `u = (k^2 - 2 mu) y + (kappa - k) e - k k0` and `S_c` is
    /// the ellipse `y^2 + e^2 / (2 mu) <= 1 - c`, so the limit breaks on
    /// `S_c` exactly below `c* = 1 - ((2 - |k k0|) / norm)^2`, with `norm =
    /// sqrt(a^2 + 2 mu b^2)` (by hand). Climbing from states of the model's
    /// box, the search finds a state breaking the limit with `Psi` within
    /// half a percent below `c*`, and none above it.
    #[test]
    fn the_search_finds_the_highest_state_breaking_a_limit_by_hand() {
        let file = format!(
            "{}/../../tests/systems/double_integrator_limits.rasp",
            env!("CARGO_MANIFEST_DIR")
        );
        let source = std::fs::read_to_string(&file).unwrap();
        let model = crate::Model::parse(source, &file).unwrap();
        let cfg = rasp_synth::SynthConfig::default();
        let mut run = crate::synthesise(model, &cfg, &mut crate::Silent).unwrap();
        let closed = crate::law::prepare(&mut run, None).unwrap();
        let s = &run.synthesis;
        let k1 = &s.k1.as_ref().unwrap().k1[0];
        let (k0, k) = (
            k1.coeff(&[0]).to_f64().unwrap(),
            -k1.coeff(&[1]).to_f64().unwrap(),
        );
        let d = s.design.as_ref().unwrap();
        let (mu, kappa) = (
            d.mu[0][0].to_f64().unwrap(),
            d.kappa[0][0].to_f64().unwrap(),
        );
        let (a, b) = (k * k - 2.0 * mu, kappa - k);
        let norm = (a * a + 2.0 * mu * b * b).sqrt();
        let best = 1.0 - ((2.0 - (k * k0).abs()) / norm).powi(2);
        // A grid of the box [-1, 1]^2, kept where Psi > 0 outside the target.
        let points: Vec<Point> = (0..41 * 41)
            .map(|i| vec![(i % 41) as f64 / 20.0 - 1.0, (i / 41) as f64 / 20.0 - 1.0])
            .filter(|x| admissible(&closed, x))
            .map(|x| Point {
                psi: closed.certificate(&x),
                state: x,
            })
            .collect();
        let limits = [Some((-2.0, 2.0))];
        let w = highest(&closed, &points, &limits, &[0.1, 0.1]).expect("a state breaks the limit");
        let mut u = [0.0];
        let r = ratio(&closed, &w.state, &limits, &mut u);
        eprintln!("best {best:.6}: found Psi {:.6}, ratio {r:.6}", w.psi);
        assert!(r > 1.0, "{w:?}");
        assert!(
            w.psi <= best * (1.0 + 1e-9) && w.psi >= 0.995 * best,
            "{} against {best}",
            w.psi
        );
    }
}
