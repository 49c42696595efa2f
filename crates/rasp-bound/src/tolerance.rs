//! Certified tolerance of bounded disturbances on a level set.
//!
//! Along `xdot = f + g u(x) + sum_k p_k w_k`, `dPsi/dt = D Psi + sum_k
//! L_{p_k} Psi(x) w_k`, and the exact identity gives `D Psi = lambda Psi +
//! margin` with `margin >= 0`. So for `|w_k| <= s d_k`, `dPsi/dt >= lambda
//! Psi / 2` holds wherever `s sum_k d_k |L_{p_k} Psi| <= D Psi - lambda Psi
//! / 2`. The largest such `s` over `S_c \ Xr` is the infimum of a ratio; a
//! best-first branch and bound proves a lower bound of it, and the least
//! ratio at the states it evaluates bounds it from above.

use std::cmp::Ordering;
use std::collections::BinaryHeap;
use std::ops::{Add, Div, Mul};

use rasp_poly::Q;

use crate::branch::{SearchOptions, Work, split_dim};
use crate::error::BoundError;
use crate::interval::Interval;
use crate::level::{Found, Level, TOP, bisect, round_up};
use crate::problem::Problem;
use crate::region::{Region, halves};

/// Bisection steps on the level when raising it for declared disturbances.
const BISECTIONS: usize = 8;

/// A proven scale of a disturbance box beside the least one sampled.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tolerance {
    /// Proven: every `|w_k| <= proven d_k` keeps `dPsi/dt >= lambda Psi / 2`
    /// on `S_c \ Xr` (infinite when no state of it feels the disturbance).
    pub proven: f64,
    /// The least ratio found at evaluated states: no larger scale is
    /// provable (a double, proves nothing).
    pub sampled: f64,
    /// Boxes evaluated.
    pub boxes: usize,
    /// Whether the gap closed to the tolerance within the budget.
    pub settled: bool,
}

/// An open box and the lower bound of the ratio on it.
struct Open {
    lower: f64,
    /// Its widest side relative to the start: among equal lower bounds
    /// (typically zero, where the enclosure is still too loose), the
    /// largest box is split first.
    size: f64,
    b: Vec<Interval>,
}

impl PartialEq for Open {
    fn eq(&self, o: &Self) -> bool {
        self.cmp(o) == Ordering::Equal
    }
}
impl Eq for Open {}
impl PartialOrd for Open {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Open {
    // Reversed: the heap pops the least lower bound first.
    fn cmp(&self, o: &Self) -> Ordering {
        o.lower
            .total_cmp(&self.lower)
            .then(self.size.total_cmp(&o.size))
    }
}

impl Problem {
    /// `sum_k d_k |L_{p_k} Psi|` enclosed from above, from enclosures of
    /// the tape's disturbance outputs.
    fn felt(&self, lp: &[Interval], d: &[f64]) -> f64 {
        lp.iter()
            .zip(d)
            .filter(|(_, dk)| **dk > 0.0)
            .fold(Interval::point(0.0), |acc, (l, dk)| {
                acc.add(Interval::point(*dk).mul(Interval::point(l.mag())))
            })
            .hi
    }

    /// Lower bound of the ratio over a box, `half_lambda` enclosing
    /// `lambda / 2`; `None` when the box misses `S_c \ Xr`.
    fn ratio_lower(
        &self,
        b: &[Interval],
        r: &Region,
        (d, half_lambda): (&[f64], Interval),
        w: &mut Work,
    ) -> Option<f64> {
        if !self.enclose(b, r, w) {
            return None;
        }
        let at = self.dist_at();
        // The certificate itself proves D Psi - lambda Psi >= 0 on C_Psi
        // minus the target (step one's exact SOS certificate and kappa <=
        // lambda/2), so the excess is at least lambda Psi / 2 >= lambda c /
        // 2 there: a floor the interval enclosure of the excess, loose on
        // high-degree laws, may not see.
        let psi = w.out[self.psi_at()].lo.max(r.level.lo);
        let floor = half_lambda.mul(Interval::point(psi)).lo;
        let excess = w.out[at].lo.max(floor);
        let felt = self.felt(&w.out[at + 1..at + 1 + self.nd], d);
        Some(if felt == 0.0 {
            f64::INFINITY
        } else if excess <= 0.0 {
            0.0
        } else {
            Interval::point(excess).div(Interval::point(felt)).lo
        })
    }

    /// The ratio at a state of `S_c \ Xr` (doubles); `None` elsewhere.
    fn ratio_at(&self, x: &[f64], r: &Region, d: &[f64], w: &mut Work) -> Option<f64> {
        if !self.inside_at(x, r, w) {
            return None;
        }
        let at = self.dist_at();
        let o = &w.fout;
        let felt: f64 = (0..self.nd).map(|k| d[k] * o[at + 1 + k].abs()).sum();
        Some(if felt > 0.0 {
            o[at] / felt
        } else {
            f64::INFINITY
        })
    }

    /// The largest proven scale `s` of the box `|w_k| <= s d_k` on `S_c \
    /// Xr` of a level: with `d` a unit vector, the tolerance of one
    /// disturbance alone. The search starts from the boxes the level's
    /// bound search kept. Meant for a certified synthesis: the bound leans
    /// on its exact certificate (`D Psi >= lambda Psi` on `C_Psi` minus
    /// the target).
    pub fn tolerance(&self, l: &Level, d: &[f64], opt: SearchOptions) -> Tolerance {
        self.tolerance_from(&l.region, &l.bounds.leaves, d, opt)
    }

    /// The same on a region alone, starting from its whole box.
    pub fn tolerance_on(&self, r: &Region, d: &[f64], opt: SearchOptions) -> Tolerance {
        self.tolerance_from(r, std::slice::from_ref(&r.z), d, opt)
    }

    fn tolerance_from(
        &self,
        r: &Region,
        start: &[Vec<Interval>],
        d: &[f64],
        opt: SearchOptions,
    ) -> Tolerance {
        assert!(self.nd > 0, "the model has no disturbance");
        let mut w = Work::default();
        let widths: Vec<f64> = r.z.iter().map(|i| i.width()).collect();
        let mut heap = BinaryHeap::new();
        let mut best = f64::INFINITY;
        let mut boxes = start.len();
        let half_lambda = Interval::from_q(&self.lambda).div(Interval::point(2.0));
        let mut offer =
            |p: &Problem, b: Vec<Interval>, heap: &mut BinaryHeap<Open>, best: &mut f64| {
                let Some(lower) = p.ratio_lower(&b, r, (d, half_lambda), &mut w) else {
                    return;
                };
                let mid: Vec<f64> = b.iter().map(|i| i.mid()).collect();
                if let Some(v) = p.ratio_at(&mid, r, d, &mut w) {
                    *best = best.min(v);
                }
                let size = b
                    .iter()
                    .zip(&widths)
                    .map(|(i, w)| if *w > 0.0 { i.width() / w } else { 0.0 })
                    .fold(0.0, f64::max);
                heap.push(Open { lower, size, b });
            };
        for b in start {
            offer(self, b.clone(), &mut heap, &mut best);
        }
        // Popped in order of the lower bound: the first that is close
        // enough to the best ratio found bounds every open box.
        while let Some(open) = heap.pop() {
            let close = open.lower >= best * (1.0 - opt.rtol) || open.lower == f64::INFINITY;
            if close || boxes >= opt.budget {
                return Tolerance {
                    proven: open.lower.min(best),
                    sampled: best,
                    boxes,
                    settled: close,
                };
            }
            let k = split_dim(&open.b, &widths);
            for c in halves(open.b, k) {
                boxes += 1;
                offer(self, c, &mut heap, &mut best);
            }
        }
        // Every box missed the level set: nothing to disturb.
        Tolerance {
            proven: f64::INFINITY,
            sampled: best,
            boxes,
            settled: true,
        }
    }

    /// The level to certify when disturbances with the bounds `d` are
    /// declared: `level` if the joint box holds there, else the lowest
    /// level above it found by bisection at which it does (with what is
    /// proven there); `Ok(None)` when no level up to the top holds it.
    pub fn raise_for(&self, level: Level, d: &[f64]) -> Result<Option<Level>, BoundError> {
        let found_at = |c: &Q| -> Result<Found, BoundError> {
            match self.region(c) {
                Ok(r) if self.tolerance_on(&r, d, SearchOptions::default()).proven >= 1.0 => {
                    Ok(Found::Holds)
                }
                Ok(_) | Err(BoundError::NotSolvable { .. }) => Ok(Found::Fails),
                Err(BoundError::EmptyLevel) => Ok(Found::Empty),
                Err(e) => Err(e),
            }
        };
        if self.tolerance(&level, d, SearchOptions::default()).proven >= 1.0 {
            return Ok(Some(level));
        }
        let top = self.psi_top()?;
        let from = num_traits::ToPrimitive::to_f64(&level.level).unwrap_or(0.0) / top;
        if from >= TOP || found_at(&round_up(TOP * top))? == Found::Fails {
            return Ok(None);
        }
        let (_, hi) = bisect((from, TOP), BISECTIONS, None, |t| {
            found_at(&round_up(t * top))
        })?;
        match self.level_at(&round_up(hi * top)) {
            Ok(mut l) => {
                // S_c shrinks as c grows: bounds proven on the lower level
                // still hold, and may be tighter than this search's.
                for (new, old) in l
                    .bounds
                    .input_range
                    .iter_mut()
                    .zip(&level.bounds.input_range)
                {
                    *new = new.meet(*old).unwrap_or(*old);
                }
                l.bounds.det_lower = l.bounds.det_lower.max(level.bounds.det_lower);
                Ok(Some(l))
            }
            Err(BoundError::EmptyLevel) => Ok(None),
            Err(e) => Err(e),
        }
    }
}
