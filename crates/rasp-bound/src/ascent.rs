//! Local ascent from the best states the bound searches have seen, in
//! doubles, within `S_c \ Xr`: box midpoints only approach a peak as fast
//! as the boxes shrink, and a compass search climbs the peak next to the
//! best of them. It runs once per objective after the searches, which the
//! values seen steer, so it changes no bound; it only shows the gap beside
//! each bound as it is (the guided racetrack's turn rate: 327 seen against
//! 307 from the midpoints alone, and 314 at a million sampled states). It
//! proves nothing: its states are sampled values, as the midpoints are.

use crate::branch::Work;
use crate::problem::Problem;
use crate::region::Region;

/// Point evaluations per ascent (a few milliseconds for the arm).
const ASCENT_EVALS: usize = 1024;

/// First step of the compass search (its `share`), as a share of each
/// side of the region's box.
const FIRST_STEP: f64 = 1.0 / 256.0;

/// The longest step, as a share of each side.
const LONGEST_STEP: f64 = 0.25;

/// The step, as a share of each side, at which an ascent stops.
const LAST_STEP: f64 = 1e-7;

/// Compass search for a larger `f` from `z` with steps of `share` times
/// `widths`, doubled when a step gains and halved when none does, until
/// the step falls below
/// [`LAST_STEP`] or [`ASCENT_EVALS`] points were evaluated (`f` is `None`
/// outside the feasible set).
fn climb(z: &[f64], widths: &[f64], mut f: impl FnMut(&[f64]) -> Option<f64>) {
    let mut z = z.to_vec();
    let Some(mut top) = f(&z) else {
        return;
    };
    let mut share = FIRST_STEP;
    let mut evals = 1;
    while evals < ASCENT_EVALS && share >= LAST_STEP {
        let mut moved = false;
        'sides: for (j, wj) in widths.iter().enumerate() {
            for sign in [1.0, -1.0] {
                let mut c = z.clone();
                c[j] += sign * share * wj;
                evals += 1;
                if let Some(v) = f(&c)
                    && v > top
                {
                    (z, top, moved) = (c, v, true);
                    break 'sides;
                }
            }
        }
        // A step that gains is tried twice as long next (up to a quarter
        // of a side), one that does not half as long.
        share = if moved {
            (2.0 * share).min(LONGEST_STEP)
        } else {
            0.5 * share
        };
    }
}

/// The bound searches' objectives from `u` (`None`: `A` singular) and
/// `|det A|` at a state: `u_i` and `-u_i` per input, then `-|det A|`.
pub(crate) fn objectives(u: Option<&[f64]>, det: f64, nu: usize) -> Vec<f64> {
    let mut v = vec![f64::NEG_INFINITY; 2 * nu + 1];
    for (i, x) in u.into_iter().flatten().enumerate() {
        v[2 * i] = *x;
        v[2 * i + 1] = -x;
    }
    v[2 * nu] = -det;
    v
}

impl Problem {
    /// Climbs objective `k` of the bound searches from `z`, raising `best`
    /// by every objective's value at each point of `S_c \ Xr` on the way.
    pub(crate) fn ascend(&self, k: usize, z: &[f64], r: &Region, w: &mut Work, best: &mut [f64]) {
        let widths = widths(r);
        climb(z, &widths, |c| {
            let (u, det) = self.at_point(c, r, w)?;
            let v = objectives(u.as_deref(), det, self.nu);
            for (b, x) in best.iter_mut().zip(&v) {
                *b = b.max(*x);
            }
            Some(v[k])
        });
    }
}

/// The sides of the region's box, the scale of the compass steps.
fn widths(r: &Region) -> Vec<f64> {
    r.z.iter().map(|i| i.width()).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// From a corner of its feasible square the climb reaches the peak of
    /// a concave function inside it, and never evaluates it outside as a
    /// value (infeasible points are refused, not climbed through).
    #[test]
    fn the_climb_reaches_an_interior_peak_from_a_corner() {
        let mut best = f64::NEG_INFINITY;
        let mut outside = 0;
        climb(&[0.0, 1.0], &[1.0, 1.0], |z| {
            if z.iter().any(|x| !(0.0..=1.0).contains(x)) {
                outside += 1;
                return None;
            }
            let v = -(z[0] - 0.3).powi(2) - (z[1] - 0.55).powi(2);
            best = best.max(v);
            Some(v)
        });
        assert!(best > -1e-4, "the peak 0 was approached only to {best}");
        assert!(outside > 0, "the corner's infeasible sides were tried");
    }
}
