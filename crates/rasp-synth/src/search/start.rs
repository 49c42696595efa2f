//! Sample points of the safe set and the small starting ball in the target.

use super::Scaled;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rasp_poly::{Poly, Q, q_from_f64_rounded};

/// Whether a scaled point lies in the safe set, with margin `eps`, and the domain.
pub(crate) fn in_safe(sets: &Scaled, z: &[f64], eps: f64) -> bool {
    sets.psi.eval_f64(z) > eps && sets.domain.iter().all(|d| d.eval_f64(z) >= 0.0)
}

/// `count` seeded uniform points of the safe set inside `[-1, 1]^m` (fewer
/// when the set is very thin: at most `50 count` draws).
pub(crate) fn safe_samples(sets: &Scaled, count: usize, seed: u64) -> Vec<Vec<f64>> {
    let m = sets.psi.nvars();
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut out = Vec::with_capacity(count);
    for _ in 0..count.saturating_mul(50) {
        if out.len() >= count {
            break;
        }
        let z: Vec<f64> = (0..m).map(|_| rng.gen_range(-1.0..=1.0)).collect();
        if in_safe(sets, &z, 0.0) {
            out.push(z);
        }
    }
    out
}

/// The starting ball `r^(2j) - |z - c|^(2j)` (degree `2j`, so that its
/// leading form is negative definite like a grown guide's): `c` is the point of the target with
/// the largest `psi` on a grid, `r` half its distance to the nearest grid
/// point outside `C ∩ Xr` (or the domain). `None` if no grid point is in
/// the target and the safe set.
pub(crate) fn start_ball(sets: &Scaled, eps: f64, j: u32) -> Option<(Poly, Vec<f64>)> {
    let m = sets.psi.nvars();
    let per: usize = match m {
        1 => 4000,
        2 => 240,
        3 => 40,
        _ => 12,
    };
    let total = per.checked_pow(m as u32)?;
    let point = |k: usize| -> Vec<f64> {
        let mut rest = k;
        (0..m)
            .map(|_| {
                let j = rest % per;
                rest /= per;
                -1.0 + (2.0 * j as f64 + 1.0) / per as f64
            })
            .collect()
    };
    let inside = |z: &[f64]| in_safe(sets, z, eps) && sets.phi.eval_f64(z) < 0.0;
    let mut best: Option<(f64, Vec<f64>)> = None;
    let mut outside: Vec<Vec<f64>> = Vec::new();
    for k in 0..total {
        let z = point(k);
        if inside(&z) {
            let p = sets.psi.eval_f64(&z);
            if best.as_ref().is_none_or(|b| p > b.0) {
                best = Some((p, z));
            }
        } else {
            outside.push(z);
        }
    }
    let (_, c) = best?;
    let d2 = outside
        .iter()
        .map(|z| {
            z.iter()
                .zip(&c)
                .map(|(a, b)| (a - b) * (a - b))
                .sum::<f64>()
        })
        .fold(f64::INFINITY, f64::min);
    // The box's edge counts as outside too: the ball must stay in it.
    let edge = c
        .iter()
        .map(|v| 1.0 - v.abs())
        .fold(f64::INFINITY, f64::min);
    let r = 0.5 * d2.sqrt().min(edge);
    let r2 = q_from_f64_rounded(r * r, 1_000_000_000)?;
    let cq: Vec<Q> = c
        .iter()
        .map(|v| q_from_f64_rounded(*v, 1_000_000_000))
        .collect::<Option<_>>()?;
    let mut dist2 = Poly::zero(m);
    for (i, ci) in cq.iter().enumerate() {
        let d = Poly::var(m, i) - Poly::constant(m, ci.clone());
        dist2 += d.pow(2);
    }
    let ball = Poly::constant(m, num_traits::pow(r2, j as usize)) - dist2.pow(j);
    Some((ball, c))
}
