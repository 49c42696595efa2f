//! Where the target lies: empty, disjoint from the safe set, or outside the
//! plot box. Each is a warning (the model is valid), given before `synth`
//! would blame a critical point of `psi` for what no guide can repair.
//!
//! `phi > 0` everywhere is proven exactly when it can be (a positive
//! definite Gram matrix); otherwise the verdicts come from looking: sampled
//! outputs in the plot box (else the image of the simulate box, else
//! `[-10, 10]^m`) that satisfy the domain facts, plus descents of `phi`
//! from the best of them, which find small targets that sampling misses.

use rasp_dsl::Model;
use rasp_poly::{F64Poly, Poly};

use crate::analysis::{Analysis, CasWarning};
use crate::cas::Cas;
use crate::nonsingular::positive_by_gram;
use crate::sampling::{box_points, default_box, plot_box, state_box};

/// Sampled points per region.
const SAMPLES: usize = 4_000;
/// Descents of `phi` started from the lowest samples.
const DESCENTS: usize = 24;
/// Steps per descent.
const STEPS: usize = 200;

/// The polynomials of the sets in f64.
struct Sets {
    psi: F64Poly,
    phi: F64Poly,
    grad_phi: Vec<F64Poly>,
    domain: Vec<F64Poly>,
}

impl Sets {
    fn new(a: &Analysis) -> Sets {
        Sets {
            psi: a.psi.to_f64_poly(),
            phi: a.phi.to_f64_poly(),
            grad_phi: a.phi.gradient().iter().map(Poly::to_f64_poly).collect(),
            domain: a.domain.iter().map(Poly::to_f64_poly).collect(),
        }
    }

    fn admissible(&self, y: &[f64]) -> bool {
        self.domain.iter().all(|d| d.eval(y) >= 0.0)
    }

    fn in_target(&self, y: &[f64]) -> bool {
        self.phi.eval(y) < 0.0 && self.admissible(y)
    }

    fn in_both(&self, y: &[f64]) -> bool {
        self.in_target(y) && self.psi.eval(y) > 0.0
    }

    /// Gradient descent on `phi` with a backtracking step.
    fn descend(&self, start: &[f64]) -> Vec<f64> {
        let mut y = start.to_vec();
        let mut value = self.phi.eval(&y);
        let mut step = 1.0;
        for _ in 0..STEPS {
            let g: Vec<f64> = self.grad_phi.iter().map(|p| p.eval(&y)).collect();
            let norm = g.iter().map(|v| v * v).sum::<f64>().sqrt();
            if norm.is_nan() || norm <= 1e-12 {
                break;
            }
            loop {
                let next: Vec<f64> = y.iter().zip(&g).map(|(v, d)| v - step * d / norm).collect();
                let nv = self.phi.eval(&next);
                if nv < value {
                    (y, value) = (next, nv);
                    step *= 1.5;
                    break;
                }
                step /= 2.0;
                if step < 1e-9 {
                    return y;
                }
            }
        }
        y
    }
}

/// Candidate outputs: samples and the ends of descents from the lowest of them.
fn candidates(sets: &Sets, samples: Vec<Vec<f64>>) -> Vec<Vec<f64>> {
    let mut scored: Vec<(f64, usize)> = samples
        .iter()
        .enumerate()
        .map(|(i, y)| (sets.phi.eval(y), i))
        .filter(|(v, _)| v.is_finite())
        .collect();
    scored.sort_by(|a, b| a.0.total_cmp(&b.0));
    let ends: Vec<Vec<f64>> = scored
        .iter()
        .take(DESCENTS)
        .map(|&(_, i)| sets.descend(&samples[i]))
        .collect();
    let mut all = samples;
    all.extend(ends);
    all
}

fn box_samples(bounds: &[(f64, f64)], seed: u64) -> Vec<Vec<f64>> {
    box_points(bounds, seed, SAMPLES)
}

fn inside(y: &[f64], bounds: &[(f64, f64)]) -> bool {
    y.iter().zip(bounds).all(|(v, (lo, hi))| lo <= v && v <= hi)
}

/// Warnings about the target set of a valid model.
pub(crate) fn target_warnings(cas: &Cas, model: &Model, a: &Analysis) -> Vec<CasWarning> {
    let span = Some(model.target.span);
    if positive_by_gram(&a.phi) {
        return vec![CasWarning::EmptyTarget {
            proven: true,
            region: String::new(),
            span,
        }];
    }
    let sets = Sets::new(a);
    let m = a.outputs.len();
    let plot = plot_box(model);
    let (region, samples) = match (&plot, state_box(model)) {
        (Some(b), _) => ("the plot box".to_string(), box_samples(b, 0x7A67_00E7)),
        (None, Some(states)) => (
            "the image of the simulate box".to_string(),
            box_samples(&states, 0x7A67_00E7)
                .iter()
                .filter_map(|x| outputs_at(cas, a, x))
                .collect(),
        ),
        (None, None) => (
            "[-10, 10] for every output".to_string(),
            box_samples(&default_box(m), 0x7A67_00E7),
        ),
    };
    let near = candidates(&sets, samples);
    // Descents may leave the plot box; only what lies inside it counts there.
    let shown = |y: &Vec<f64>| plot.as_ref().is_none_or(|b| inside(y, b));
    if near.iter().any(|y| sets.in_both(y) && shown(y)) {
        return Vec::new();
    }
    // Look further out before saying the target is missing or disjoint.
    let far = candidates(&sets, box_samples(&default_box(m), 0x0FA2));
    let both_far: Vec<&Vec<f64>> = far.iter().filter(|y| sets.in_both(y)).collect();
    match &plot {
        Some(b) if !both_far.is_empty() && both_far.iter().all(|y| !inside(y, b)) => {
            vec![CasWarning::TargetOutsidePlot { span }]
        }
        _ if !both_far.is_empty() => Vec::new(),
        _ if near.iter().chain(&far).any(|y| sets.in_target(y)) => {
            let distance = gap(&sets, near.iter().chain(&far));
            vec![CasWarning::TargetDisjoint {
                region,
                distance,
                span,
            }]
        }
        _ => vec![CasWarning::EmptyTarget {
            proven: false,
            region,
            span,
        }],
    }
}

/// The least distance between a safe and a target point among `points`.
fn gap<'a>(sets: &Sets, points: impl Iterator<Item = &'a Vec<f64>>) -> Option<f64> {
    let (mut safe, mut target) = (Vec::new(), Vec::new());
    for y in points {
        if sets.in_target(y) {
            target.push(y);
        } else if sets.psi.eval(y) > 0.0 && sets.admissible(y) {
            safe.push(y);
        }
    }
    let d = |a: &Vec<f64>, b: &Vec<f64>| {
        a.iter()
            .zip(b)
            .map(|(u, v)| (u - v) * (u - v))
            .sum::<f64>()
            .sqrt()
    };
    safe.iter()
        .flat_map(|a| target.iter().map(move |b| d(a, b)))
        .min_by(f64::total_cmp)
}

/// `h(x)` at a state, when finite.
fn outputs_at(cas: &Cas, a: &Analysis, x: &[f64]) -> Option<Vec<f64>> {
    let point: Vec<_> = a
        .system
        .states
        .iter()
        .copied()
        .zip(x.iter().copied())
        .collect();
    let y = cas.eval_f64(&a.system.h, &point);
    y.iter().all(|v| v.is_finite()).then_some(y)
}
