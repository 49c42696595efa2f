//! States drawn uniformly from a level set `S_c \ Xr`: rejection within the
//! boxes a bound search kept, after refining the largest of those that may
//! cross the boundary of `S_c` until a fair share of draws land inside.

use std::cmp::Ordering;
use std::collections::BinaryHeap;

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

use crate::branch::{Bounds, Work, split_dim};
use crate::interval::Interval;
use crate::problem::Problem;
use crate::region::{Region, halves};

/// Random streams that sample a level set in parallel.
const SAMPLE_STREAMS: usize = 64;

/// Share of draws in `S_c \ Xr` below which the cover is refined: the
/// deployable racetrack's thin tube about `v = |k1(y)|` takes 0.15% (23 s
/// for 28,000 states of 100,000 asked), where refining pays many times
/// over; the guided arm's 4.5% rose to 5.2% for 2.2 s more.
const REFINE_BELOW: f64 = 0.01;

/// Share of draws in `S_c \ Xr` at which a refinement stops.
const ACCEPTANCE: f64 = 0.25;

/// Draws that estimate the share of a cover.
const PILOT_DRAWS: usize = 4096;

/// Most boxes the refinement evaluates.
const REFINE_BUDGET: usize = 2_000_000;

/// What proving a box outside `S_c` costs, in draws of a state (measured
/// on the racetrack: 33 us against 1.3 us): the refinement goes on while
/// the draws it would save cost more than the boxes it has evaluated.
const BOX_IN_DRAWS: usize = 25;

/// Boxes that may cross the boundary, split per round, as a share of them.
const ROUND_SHARE: usize = 8;

/// A box of the cover, ordered by volume.
struct Piece {
    vol: f64,
    b: Vec<Interval>,
}

impl PartialEq for Piece {
    fn eq(&self, o: &Self) -> bool {
        self.cmp(o) == Ordering::Equal
    }
}
impl Eq for Piece {}
impl PartialOrd for Piece {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Piece {
    fn cmp(&self, o: &Self) -> Ordering {
        self.vol.total_cmp(&o.vol)
    }
}

fn volume(b: &[Interval]) -> f64 {
    b.iter().map(|i| i.width().max(0.0)).product()
}

/// Boxes with their cumulative volumes, to draw from uniformly.
struct Cover<'a> {
    boxes: Vec<&'a [Interval]>,
    cum: Vec<f64>,
}

impl<'a> Cover<'a> {
    fn new(boxes: impl Iterator<Item = &'a [Interval]>) -> Cover<'a> {
        let boxes: Vec<&[Interval]> = boxes.collect();
        let ones = vec![1.0; boxes.len()];
        Cover::weighted(boxes, &ones)
    }

    /// The boxes drawn from in proportion to their volume times `weight`.
    fn weighted(boxes: Vec<&'a [Interval]>, weight: &[f64]) -> Cover<'a> {
        let mut acc = 0.0;
        let cum = boxes
            .iter()
            .zip(weight)
            .map(|(b, w)| {
                acc += volume(b) * w;
                acc
            })
            .collect();
        Cover { boxes, cum }
    }

    fn total(&self) -> f64 {
        self.cum.last().copied().unwrap_or(0.0)
    }

    /// Whether there is no volume to draw from.
    fn is_empty(&self) -> bool {
        !(self.total() > 0.0 && self.total().is_finite())
    }

    /// A point drawn uniformly from the union of the boxes.
    fn draw(&self, rng: &mut ChaCha8Rng) -> Vec<f64> {
        self.draw_in(rng).1
    }

    /// A box drawn by its share of the total and a point drawn uniformly
    /// from it.
    fn draw_in(&self, rng: &mut ChaCha8Rng) -> (usize, Vec<f64>) {
        let t = rng.r#gen::<f64>() * self.total();
        let k = self.cum.partition_point(|&c| c < t).min(self.cum.len() - 1);
        let x = self.boxes[k]
            .iter()
            .map(|i| i.lo + rng.r#gen::<f64>() * i.width())
            .collect();
        (k, x)
    }
}

impl Problem {
    /// `n` states drawn uniformly from `S_c \ Xr` (rejection within the
    /// boxes the search kept, refined where few draws land inside; their
    /// coordinates map to the states with Jacobian one), seeded. Over a
    /// velocity (`crate::polar`) a draw is kept with probability inverse to
    /// its speed, the Jacobian of the velocity in the heading and the
    /// speed, and lies on either branch with probability one half.
    pub fn sample(&self, r: &Region, bounds: &Bounds, n: usize, seed: u64) -> Vec<Vec<f64>> {
        let leaves = Cover::new(bounds.leaves.iter().map(|b| b.as_slice()));
        match self.refined_cover(r, &bounds.leaves, &leaves, n, seed) {
            Some(boxes) => self.draw(r, &Cover::new(boxes.iter().map(|b| b.as_slice())), n, seed),
            None => self.draw(r, &leaves, n, seed),
        }
    }

    /// [`Problem::sample`] without refining: rejection within the boxes the
    /// search kept as they are, the reference its draws are checked against.
    pub fn sample_unrefined(
        &self,
        r: &Region,
        bounds: &Bounds,
        n: usize,
        seed: u64,
    ) -> Vec<Vec<f64>> {
        let leaves = Cover::new(bounds.leaves.iter().map(|b| b.as_slice()));
        self.draw(r, &leaves, n, seed)
    }

    /// `n` states of `S_c \ Xr` drawn uniformly by rejection within the
    /// disjoint boxes of `cover`, which cover it.
    fn draw(&self, r: &Region, cover: &Cover, n: usize, seed: u64) -> Vec<Vec<f64>> {
        if cover.is_empty() {
            return Vec::new();
        }
        // Over a velocity the states' density is the search coordinates'
        // over |s|: a box is drawn by its volume over a floor of |s| on it,
        // and a point kept with probability floor / |s|.
        let floors: Option<Vec<f64>> = self.polar.as_ref().map(|p| {
            cover
                .boxes
                .par_iter()
                .map_init(Work::default, |w, b| self.speed_floor(b, p, w))
                .collect()
        });
        let reweighted;
        let cover = match &floors {
            Some(f) => {
                let inverse: Vec<f64> = f.iter().map(|s| 1.0 / s).collect();
                reweighted = Cover::weighted(cover.boxes.clone(), &inverse);
                &reweighted
            }
            None => cover,
        };
        // Independent streams of one seed, each drawing its share, so the
        // states do not depend on the number of threads.
        let per = n.div_ceil(SAMPLE_STREAMS);
        let streams: Vec<Vec<Vec<f64>>> = (0..SAMPLE_STREAMS as u64)
            .into_par_iter()
            .map_init(Work::default, |w, stream| {
                let mut rng = ChaCha8Rng::seed_from_u64(seed);
                rng.set_stream(stream);
                let mut out = Vec::with_capacity(per);
                let mut tries = 0usize;
                while out.len() < per && tries < 200 * per.max(1) {
                    tries += 1;
                    let (k, x) = cover.draw_in(&mut rng);
                    if self.at_point(&x, r, w).is_some() {
                        let mut state = w.fout[self.x_at()..self.x_at() + self.nx].to_vec();
                        if let (Some(p), Some(f)) = (&self.polar, &floors) {
                            if rng.r#gen::<f64>() * state[p.speed].abs() > f[k] {
                                continue;
                            }
                            if rng.r#gen::<bool>() {
                                p.mirror(&mut state);
                            }
                        }
                        out.push(state);
                    }
                }
                out
            })
            .collect();
        let mut out: Vec<Vec<f64>> = streams.into_iter().flatten().collect();
        out.truncate(n);
        out
    }

    /// A lower bound of the speed `|s| = |w|` over a box of the search
    /// coordinates, at least a millionth of its upper bound (a box whose
    /// speed reaches zero is drawn as if it stayed that far off it).
    fn speed_floor(&self, b: &[Interval], p: &crate::polar::Polar, w: &mut Work) -> f64 {
        self.tape.eval(b, &mut w.regs, &mut w.out);
        let s = w.out[self.x_at() + p.speed];
        s.lo.max(1e-6 * s.hi).max(f64::MIN_POSITIVE)
    }

    /// The leaves (drawn from by `leaves_cover`), with the largest of those
    /// that may cross the boundary of `S_c \ Xr` split (and the halves
    /// proven to miss it dropped), when a pilot draw lands inside less than
    /// [`REFINE_BELOW`] of the time (`None` otherwise), until it does at
    /// least [`ACCEPTANCE`] of the time, or the boxes evaluated cost as much
    /// as the draws `n` states would take at the pilot's rate. The halves
    /// cover what their box held of `S_c \ Xr` and are disjoint, so
    /// rejection within them still draws uniformly.
    fn refined_cover(
        &self,
        r: &Region,
        leaves: &[Vec<Interval>],
        leaves_cover: &Cover,
        n: usize,
        seed: u64,
    ) -> Option<Vec<Vec<Interval>>> {
        let mut rng = ChaCha8Rng::seed_from_u64(seed ^ 0x5eed_c0de);
        let mut w = Work::default();
        let mut rate = self.pilot(leaves_cover, r, &mut rng, &mut w)?;
        if rate >= REFINE_BELOW {
            return None;
        }
        let widths = self.split_widths(r);
        let mut inside: Vec<Vec<Interval>> = Vec::new();
        let mut open: BinaryHeap<Piece> = leaves
            .iter()
            .map(|b| Piece {
                vol: volume(b),
                b: b.clone(),
            })
            .collect();
        let mut spent = 0;
        while rate < ACCEPTANCE
            && spent < REFINE_BUDGET
            && ((spent * BOX_IN_DRAWS) as f64) < n as f64 / rate
            && !open.is_empty()
        {
            let take = (open.len() / ROUND_SHARE).max(64).min(open.len());
            let halves: Vec<Vec<Interval>> = (0..take)
                .filter_map(|_| open.pop())
                .flat_map(|p| {
                    let k = split_dim(&p.b, &widths);
                    halves(p.b, k)
                })
                .collect();
            spent += halves.len();
            let placed: Vec<Option<(bool, Vec<Interval>)>> = halves
                .into_par_iter()
                .map_init(Work::default, |w, mut b| {
                    self.place(&mut b, r, w).map(|crossing| (crossing, b))
                })
                .collect();
            for (crossing, b) in placed.into_iter().flatten() {
                if crossing {
                    open.push(Piece { vol: volume(&b), b });
                } else {
                    inside.push(b);
                }
            }
            let cover = Cover::new(
                inside
                    .iter()
                    .map(|b| b.as_slice())
                    .chain(open.iter().map(|p| p.b.as_slice())),
            );
            match self.pilot(&cover, r, &mut rng, &mut w) {
                Some(next) => rate = next,
                None => break,
            }
        }
        inside.extend(open.into_vec().into_iter().map(|p| p.b));
        Some(inside)
    }

    /// The share of [`PILOT_DRAWS`] draws from `cover` that land in `S_c \
    /// Xr` (at least one, so that it can divide); `None` for an empty cover.
    fn pilot(&self, cover: &Cover, r: &Region, rng: &mut ChaCha8Rng, w: &mut Work) -> Option<f64> {
        if cover.is_empty() {
            return None;
        }
        let hits = (0..PILOT_DRAWS)
            .filter(|_| {
                let x = cover.draw(rng);
                self.inside_at(&x, r, w)
            })
            .count();
        Some(hits.max(1) as f64 / PILOT_DRAWS as f64)
    }

    /// Where the box lies against `S_c \ Xr`: `None` when it provably misses
    /// it, else whether it may cross its boundary (the box contracted).
    fn place(&self, b: &mut [Interval], r: &Region, w: &mut Work) -> Option<bool> {
        if !self.contract_natural(b, r, w) || !self.refine(b, r, w) {
            return None;
        }
        let out = &w.out;
        let psi = out[self.psi_at()];
        let phi = out[self.phi_at()];
        let domain = &out[self.domain_at()..self.x_at()];
        let within = psi.lo >= r.level.hi && phi.lo >= 0.0 && domain.iter().all(|d| d.lo >= 0.0);
        Some(!within)
    }
}
