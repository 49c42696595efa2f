//! Can `psi` guide at all? (method spec, "When no `k1` exists").
//!
//! At a critical point `y*` of `psi` with `psi(y*) > 0` and `phi(y*) >= 0`
//! the condition `grad psi . k1 >= lambda psi` reads `0 >= lambda psi(y*) > 0`,
//! so no `k1` exists. This module finds such points (multistart damped Newton
//! on `grad psi = 0` from a grid over a box, each point refined, classified by
//! its Hessian and, where it is rational, confirmed exactly) and checks
//! whether the safe set is unbounded. It is floating point on purpose: it is
//! a diagnostic run before any SDP; the certificate itself is exact.

use nalgebra::{DMatrix, DVector, SymmetricEigen};
use rasp_poly::{F64Poly, Poly, Q};
use rayon::prelude::*;
use serde::Serialize;

/// The kind of a critical point, from the eigenvalues of the Hessian.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum CriticalKind {
    /// Strict local maximum.
    Maximum,
    /// Strict local minimum.
    Minimum,
    /// Saddle point.
    Saddle,
    /// The Hessian is singular there.
    Degenerate,
}

impl std::fmt::Display for CriticalKind {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(match self {
            CriticalKind::Maximum => "maximum",
            CriticalKind::Minimum => "minimum",
            CriticalKind::Saddle => "saddle",
            CriticalKind::Degenerate => "degenerate critical point",
        })
    }
}

/// A critical point of `psi` inside the safe set and outside the target.
#[derive(Clone, Debug, Serialize)]
pub struct CriticalPoint {
    /// Coordinates in the outputs.
    pub y: Vec<f64>,
    /// `psi(y)`.
    pub psi: f64,
    /// `phi(y)`.
    pub phi: f64,
    /// Classification by the Hessian.
    pub kind: CriticalKind,
    /// Norm of `grad psi` at `y` after refinement.
    pub grad_norm: f64,
    /// The point as exact rationals (strings), when `grad psi` vanishes there exactly.
    pub exact: Option<Vec<String>>,
}

/// Evidence that the safe set is unbounded: points of `C` far away.
#[derive(Clone, Debug, Serialize)]
pub struct Unbounded {
    /// A point of `C` found at the largest radius searched.
    pub y: Vec<f64>,
    /// `psi` there (positive).
    pub psi: f64,
    /// Whether that point also satisfies every `domain` fact, i.e. the set
    /// that matters, `C` within the domain, is itself unbounded.
    pub within_domain: bool,
}

/// Everything that stops `psi` from guiding.
#[derive(Clone, Debug, Default, Serialize)]
pub struct Obstructions {
    /// Critical points of `psi` in the closure of `C \ Xr` (within the domain).
    pub critical_points: Vec<CriticalPoint>,
    /// Present when the safe set reaches arbitrarily far.
    pub unbounded: Option<Unbounded>,
}

impl Obstructions {
    /// Whether some obstruction rules out any `k1` (a critical point, or an
    /// unbounded safe set within the domain).
    pub fn blocks(&self) -> bool {
        !self.critical_points.is_empty() || self.unbounded.as_ref().is_some_and(|u| u.within_domain)
    }
}

/// A box in the output space, `lo[i] <= y_i <= hi[i]`.
#[derive(Clone, Debug, PartialEq)]
pub struct OutputBox {
    /// Lower corner.
    pub lo: Vec<f64>,
    /// Upper corner.
    pub hi: Vec<f64>,
}

struct Calculus {
    grad: Vec<F64Poly>,
    hess: Vec<Vec<F64Poly>>,
}

impl Calculus {
    fn new(psi: &Poly) -> Calculus {
        let grad = psi.gradient();
        let hess = grad
            .iter()
            .map(|g| g.gradient().iter().map(Poly::to_f64_poly).collect())
            .collect();
        Calculus {
            grad: grad.iter().map(Poly::to_f64_poly).collect(),
            hess,
        }
    }

    fn grad_at(&self, y: &[f64]) -> DVector<f64> {
        DVector::from_iterator(y.len(), self.grad.iter().map(|g| g.eval(y)))
    }

    fn hess_at(&self, y: &[f64]) -> DMatrix<f64> {
        let m = y.len();
        DMatrix::from_fn(m, m, |i, j| self.hess[i][j].eval(y))
    }

    /// Damped Newton on `grad psi = 0`, falling back to a gradient step where
    /// the Hessian is singular; `None` when it diverges or leaves the box.
    fn newton(&self, start: &[f64], region: &OutputBox) -> Option<Vec<f64>> {
        let mut y = DVector::from_column_slice(start);
        let width: f64 = region
            .lo
            .iter()
            .zip(&region.hi)
            .map(|(l, h)| h - l)
            .fold(0.0, f64::max);
        // Degenerate points converge linearly, so a hundred steps still
        // reach full precision; divergent starts stop much earlier.
        for _ in 0..100 {
            let g = self.grad_at(y.as_slice());
            let gn = g.norm();
            if !gn.is_finite() {
                return None;
            }
            if gn < 1e-13 {
                break;
            }
            let h = self.hess_at(y.as_slice());
            let step = h.clone().lu().solve(&g).unwrap_or_else(|| g.clone() * 1e-3);
            let mut t = 1.0;
            let mut improved = false;
            for _ in 0..30 {
                let cand = &y - &step * t;
                let cn = self.grad_at(cand.as_slice()).norm();
                if cn.is_finite() && cn < gn {
                    y = cand;
                    improved = true;
                    break;
                }
                t *= 0.5;
            }
            if !improved {
                break;
            }
            for i in 0..y.len() {
                let margin = 0.5 * width;
                if y[i] < region.lo[i] - margin || y[i] > region.hi[i] + margin {
                    return None;
                }
            }
        }
        Some(y.as_slice().to_vec())
    }
}

/// Finds the critical points of `psi` with `psi > 0`, `phi >= 0` and every
/// domain fact `>= 0` inside `region`, and checks whether `C` is unbounded.
pub fn find_obstructions(
    psi: &Poly,
    phi: &Poly,
    domain: &[Poly],
    region: &OutputBox,
) -> Obstructions {
    let calc = Calculus::new(psi);
    let exact_grad = psi.gradient();
    let (psi_f, phi_f) = (psi.to_f64_poly(), phi.to_f64_poly());
    let domain_f: Vec<F64Poly> = domain.iter().map(Poly::to_f64_poly).collect();
    let scale = psi.max_abs_coeff();
    let scale = num_traits::ToPrimitive::to_f64(&scale)
        .unwrap_or(1.0)
        .max(1e-300);
    let width: f64 = region
        .lo
        .iter()
        .zip(&region.hi)
        .map(|(l, h)| h - l)
        .fold(0.0, f64::max);
    let mut found: Vec<CriticalPoint> = Vec::new();
    // The starts are independent: refine them in parallel, then merge in
    // grid order so the result does not depend on the thread count.
    let refined: Vec<Option<Vec<f64>>> = grid(region)
        .par_iter()
        .map(|start| calc.newton(start, region))
        .collect();
    for y in refined {
        let Some(y) = y else {
            continue;
        };
        let inside = y
            .iter()
            .zip(region.lo.iter().zip(&region.hi))
            .all(|(v, (l, h))| *v >= *l - 1e-9 && *v <= *h + 1e-9);
        if !inside {
            continue;
        }
        let gn = calc.grad_at(&y).norm();
        // Degenerate points converge only linearly: accept a small gradient
        // relative to the size of psi's coefficients.
        if gn > 1e-7 * scale {
            continue;
        }
        if found.iter().any(|c| dist(&c.y, &y) < 1e-4 * width.max(1.0)) {
            continue;
        }
        let psi_v = psi_f.eval(&y);
        let phi_v = phi_f.eval(&y);
        if psi_v <= 1e-9 * scale || phi_v < 0.0 || domain_f.iter().any(|d| d.eval(&y) < 0.0) {
            continue;
        }
        let kind = classify(&calc.hess_at(&y), scale);
        let exact = exact_critical_point(&exact_grad, &y);
        let (y, psi_v, phi_v) = match &exact {
            Some(q) => {
                let yq: Vec<f64> = q
                    .iter()
                    .map(|v| num_traits::ToPrimitive::to_f64(v).unwrap_or(f64::NAN))
                    .collect();
                let (p, f) = (psi.eval_f64(&yq), phi.eval_f64(&yq));
                (yq, p, f)
            }
            None => (y, psi_v, phi_v),
        };
        found.push(CriticalPoint {
            grad_norm: calc.grad_at(&y).norm(),
            y,
            psi: psi_v,
            phi: phi_v,
            kind,
            exact: exact.map(|q| q.iter().map(rasp_poly::q_to_string).collect()),
        });
    }
    found.sort_by(|a, b| b.psi.total_cmp(&a.psi));
    Obstructions {
        critical_points: found,
        unbounded: unbounded(&psi_f, &calc.grad, &domain_f, region),
    }
}

fn dist(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y) * (x - y))
        .sum::<f64>()
        .sqrt()
}

fn classify(h: &DMatrix<f64>, scale: f64) -> CriticalKind {
    let eig = SymmetricEigen::new(h.clone()).eigenvalues;
    let tol = 1e-6 * scale.max(h.norm());
    if eig.iter().any(|e| e.abs() <= tol) {
        CriticalKind::Degenerate
    } else if eig.iter().all(|e| *e < 0.0) {
        CriticalKind::Maximum
    } else if eig.iter().all(|e| *e > 0.0) {
        CriticalKind::Minimum
    } else {
        CriticalKind::Saddle
    }
}

/// Most Newton starts in high dimension.
const MAX_STARTS: usize = 4096;

/// `count` seeded uniform points of the box (the same on every run).
fn random_starts(region: &OutputBox, count: usize) -> Vec<Vec<f64>> {
    use rand::{Rng, SeedableRng};
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(0x0B57_AC1E);
    (0..count)
        .map(|_| {
            region
                .lo
                .iter()
                .zip(&region.hi)
                .map(|(&l, &h)| if l < h { rng.gen_range(l..h) } else { l })
                .collect()
        })
        .collect()
}

/// A grid of starting points over the box, sized by the dimension.
fn grid(region: &OutputBox) -> Vec<Vec<f64>> {
    let m = region.lo.len();
    let per_dim = match m {
        0 => return Vec::new(),
        1 => 400,
        2 => 48,
        3 => 14,
        4 => 7,
        // Beyond four outputs the grid would grow as 4^m (a million starts
        // and seconds of Newton at ten outputs): the largest of 4, 3, 2
        // points per axis within MAX_STARTS, else seeded uniform starts.
        _ => match (2..=4usize).rev().find(|k| k.pow(m as u32) <= MAX_STARTS) {
            Some(k) => k,
            None => return random_starts(region, MAX_STARTS),
        },
    };
    let mut points = vec![Vec::new()];
    for i in 0..m {
        let mut next = Vec::with_capacity(points.len() * per_dim);
        for p in &points {
            for k in 0..per_dim {
                let t = (k as f64 + 0.5) / per_dim as f64;
                let mut q = p.clone();
                q.push(region.lo[i] + t * (region.hi[i] - region.lo[i]));
                next.push(q);
            }
        }
        points = next;
    }
    points
}

/// Tries small-denominator rationals near `y` and keeps the point if the
/// gradient vanishes there exactly.
fn exact_critical_point(grad: &[Poly], y: &[f64]) -> Option<Vec<Q>> {
    for denom in [1u64, 2, 3, 4, 5, 6, 8, 10, 12, 16, 20, 25, 50, 100, 1000] {
        let q: Option<Vec<Q>> = y
            .iter()
            .map(|v| rasp_poly::q_from_f64_rounded(*v, denom))
            .collect();
        let q = q?;
        if grad.iter().all(|g| num_traits::Zero::is_zero(&g.eval(&q))) {
            return Some(q);
        }
    }
    None
}

/// Looks for points of `C` on spheres of growing radius around the box centre:
/// the best sampled directions are refined by gradient ascent of `psi` on the
/// sphere, since a band of `C` can be far thinner than the sampling.
fn unbounded(
    psi: &F64Poly,
    grad: &[F64Poly],
    domain: &[F64Poly],
    region: &OutputBox,
) -> Option<Unbounded> {
    let m = region.lo.len();
    let centre: Vec<f64> = region
        .lo
        .iter()
        .zip(&region.hi)
        .map(|(l, h)| 0.5 * (l + h))
        .collect();
    let half: f64 = region
        .lo
        .iter()
        .zip(&region.hi)
        .map(|(l, h)| 0.5 * (h - l))
        .fold(0.0, f64::max)
        .max(1.0);
    let directions = sphere_points(m);
    let mut last = None;
    for factor in [10.0, 100.0, 1000.0] {
        let r = half * factor;
        let at = |u: &[f64]| -> Vec<f64> { centre.iter().zip(u).map(|(c, x)| c + r * x).collect() };
        let mut scored: Vec<(f64, &Vec<f64>)> =
            directions.iter().map(|u| (psi.eval(&at(u)), u)).collect();
        scored.sort_by(|a, b| b.0.total_cmp(&a.0));
        let mut best: Option<(bool, f64, Vec<f64>)> = None;
        for (_, u0) in scored.iter().take(24) {
            let u = ascend_on_sphere(psi, grad, &centre, r, u0);
            let y = at(&u);
            let p = psi.eval(&y);
            if p > 0.0 {
                // Prefer a point within the domain: that is the set that matters.
                let within = domain.iter().all(|g| g.eval(&y) >= 0.0);
                if best.as_ref().is_none_or(|b| (within, p) > (b.0, b.1)) {
                    best = Some((within, p, y));
                }
            }
        }
        let (within_domain, psi_v, y) = best?;
        last = Some(Unbounded {
            y,
            psi: psi_v,
            within_domain,
        });
    }
    last
}

/// Projected gradient ascent of `psi(centre + r u)` over unit vectors `u`.
fn ascend_on_sphere(
    psi: &F64Poly,
    grad: &[F64Poly],
    centre: &[f64],
    r: f64,
    u0: &[f64],
) -> Vec<f64> {
    let at = |u: &[f64]| -> Vec<f64> { centre.iter().zip(u).map(|(c, x)| c + r * x).collect() };
    let mut u = u0.to_vec();
    let mut value = psi.eval(&at(&u));
    let mut step = 1e-3;
    for _ in 0..200 {
        let y = at(&u);
        let g: Vec<f64> = grad.iter().map(|p| p.eval(&y)).collect();
        let radial: f64 = g.iter().zip(&u).map(|(a, b)| a * b).sum();
        let tangent: Vec<f64> = g.iter().zip(&u).map(|(a, b)| a - radial * b).collect();
        let norm = tangent.iter().map(|x| x * x).sum::<f64>().sqrt();
        if !norm.is_finite() || norm == 0.0 {
            break;
        }
        let mut moved = false;
        while step > 1e-14 {
            let cand: Vec<f64> = u
                .iter()
                .zip(&tangent)
                .map(|(a, t)| a + step * t / norm)
                .collect();
            let cn = cand.iter().map(|x| x * x).sum::<f64>().sqrt();
            let cand: Vec<f64> = cand.into_iter().map(|x| x / cn).collect();
            let cv = psi.eval(&at(&cand));
            if cv > value {
                u = cand;
                value = cv;
                step *= 2.0;
                moved = true;
                break;
            }
            step *= 0.5;
        }
        if !moved {
            break;
        }
    }
    u
}

fn sphere_points(m: usize) -> Vec<Vec<f64>> {
    match m {
        0 => Vec::new(),
        1 => vec![vec![1.0], vec![-1.0]],
        2 => (0..20000)
            .map(|k| {
                let a = std::f64::consts::TAU * k as f64 / 20000.0;
                vec![a.cos(), a.sin()]
            })
            .collect(),
        _ => {
            // Deterministic quasi-random directions (normalised Halton-like lattice).
            let n = 40000;
            (0..n)
                .map(|k| {
                    let v: Vec<f64> = (0..m)
                        .map(|i| {
                            let golden = (1.0 + (i as f64 + 2.0).sqrt()).fract();
                            let t = ((k as f64 + 0.5) * golden).fract();
                            2.0 * t - 1.0
                        })
                        .collect();
                    let norm = v.iter().map(|x| x * x).sum::<f64>().sqrt().max(1e-12);
                    v.into_iter().map(|x| x / norm).collect()
                })
                .collect()
        }
    }
}
