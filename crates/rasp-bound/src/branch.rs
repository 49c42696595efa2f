//! Branch and bound over the state box of a level set: proven bounds of
//! each input and of `|det A(x)|` on `S_c \ Xr`, and decisions whether
//! declared limits hold there.

use std::cmp::Ordering;
use std::collections::BinaryHeap;
use std::ops::{Add, Mul, Sub};

use rayon::prelude::*;

use crate::interval::Interval;
use crate::penalty::{MeanValue, penalised_upper};
use crate::problem::Problem;
use crate::region::{Contraction, Region, halves, widest};
use crate::solve::{solve, solve_f64};
use crate::tape::CentredWork;

/// Options of a search.
#[derive(Clone, Copy, Debug)]
pub struct SearchOptions {
    /// Most boxes evaluated.
    pub budget: usize,
    /// Relative gap at which an objective counts as settled.
    pub rtol: f64,
    /// Most boxes evaluated in all, past `budget`, while a box still bounds
    /// some `|u_i|` above `1 + goal` times its largest value seen (no
    /// extension when at most `budget`).
    pub extended: usize,
    /// The relative excess of a bound over the values seen that `extended`
    /// works against.
    pub goal: f64,
}

impl Default for SearchOptions {
    fn default() -> Self {
        SearchOptions {
            budget: 200_000,
            rtol: 0.02,
            extended: 200_000,
            goal: 0.4,
        }
    }
}

/// Proven bounds on a level set beside the extremes found at sampled states.
#[derive(Clone, Debug)]
pub struct Bounds {
    /// Per input: proven `[min u_i, max u_i]`.
    pub input_range: Vec<Interval>,
    /// Per input: `[min, max]` of `u_i` at the feasible states evaluated
    /// (zero when there were none).
    pub input_sampled: Vec<Interval>,
    /// Proven lower bound of `|det A(x)|` (zero when not proven positive).
    pub det_lower: f64,
    /// Smallest `|det A(x)|` at the feasible states evaluated.
    pub det_sampled: f64,
    /// Boxes evaluated.
    pub boxes: usize,
    /// Whether every objective reached its tolerance within the budget.
    pub settled: bool,
    /// Boxes that may meet the level set (for sampling it, and to start
    /// later searches from).
    pub(crate) leaves: Vec<Vec<Interval>>,
}

impl Bounds {
    /// Proven bound of `|u_i|`.
    pub fn abs_bound(&self, i: usize) -> f64 {
        self.input_range[i].mag()
    }

    /// Largest `|u_i|` at the feasible states evaluated.
    pub fn abs_sampled(&self, i: usize) -> f64 {
        self.input_sampled[i].mag()
    }
}

/// Outcome of a decision whether limits hold on a level set.
#[derive(Clone, Debug, PartialEq)]
pub enum Verdict {
    /// Proven: every input within its limits and `A(x)` nonsingular.
    Holds,
    /// A state of the level set where a limit fails (or `A` is singular),
    /// with the largest ratio `|u_i| / limit` found.
    Fails {
        /// The state (over a velocity, limits that are not symmetric may
        /// break at its mirror instead: `crate::polar`).
        state: Vec<f64>,
        /// `max_i |u_i| / |limit_i|` at that state (infinite when singular).
        ratio: f64,
        /// `Psi` at that state (doubles): every level set up to it holds
        /// the state, so the evidence refutes those levels too.
        psi: f64,
    },
    /// Neither proven nor refuted within the budget.
    Unknown,
}

/// One evaluated box.
struct Evaluated {
    b: Vec<Interval>,
    /// Objective upper bounds: `u_i`, `-u_i` per input, then `-|det A|`.
    upper: Vec<f64>,
    /// Per function (each input, then `det A`): its smear per side.
    smear: Vec<f64>,
    key: f64,
}

impl PartialEq for Evaluated {
    fn eq(&self, o: &Self) -> bool {
        self.key == o.key
    }
}
impl Eq for Evaluated {}
impl PartialOrd for Evaluated {
    fn partial_cmp(&self, o: &Self) -> Option<Ordering> {
        Some(self.cmp(o))
    }
}
impl Ord for Evaluated {
    fn cmp(&self, o: &Self) -> Ordering {
        self.key.total_cmp(&o.key)
    }
}

/// Scratch buffers of the evaluations.
#[derive(Default)]
pub(crate) struct Work {
    pub(crate) contraction: Contraction,
    pub(crate) regs: Vec<Interval>,
    centred: CentredWork,
    pub(crate) out: Vec<Interval>,
    fregs: Vec<f64>,
    pub(crate) fout: Vec<f64>,
}

/// Boxes evaluated together in parallel by the searches.
const BATCH: usize = 32;

/// What one search of [`Problem::bounds`] proved.
struct Search {
    /// Per objective: the largest upper bound of the boxes it closed.
    closed: Vec<f64>,
    /// The boxes it closed, which cover `S_c \ Xr`.
    leaves: Vec<Evaluated>,
    boxes: usize,
    settled: bool,
}

/// One box evaluated by [`Problem::bounds`].
struct Child {
    b: Vec<Interval>,
    upper: Vec<f64>,
    smear: Vec<f64>,
    point: Option<(Option<Vec<f64>>, f64)>,
}

/// What [`Problem::decide`] does after one box.
enum Step {
    Done,
    Fails(Verdict),
    /// The halves, and the sign of `det A` at the box's midpoint with that
    /// midpoint, when it lies in `S_c \ Xr`.
    Split(Vec<Interval>, Vec<Interval>, Option<Witness>),
}

/// A point of the search coordinates in `S_c \ Xr` and the sign of
/// `det A` there (`true`: positive).
type Witness = (bool, Vec<f64>);

/// The boxes a decision left open when its budget ran out, in search
/// order.
#[derive(Clone, Debug)]
pub struct Open(Vec<Vec<Interval>>);

/// Points at which a segment between two witnesses is checked to lie in
/// `S_c \ Xr`.
const SEGMENT_POINTS: usize = 16;

/// Interval facts about one box.
struct BoxFacts {
    u: Option<Vec<Interval>>,
    det: Interval,
}

impl BoxFacts {
    /// The facts from enclosures of `u` then `det A` (`u` unknown where
    /// `det A` may vanish).
    fn of_u_det(vals: &[Interval]) -> BoxFacts {
        let (u, det) = (&vals[..vals.len() - 1], vals[vals.len() - 1]);
        let u = (!det.contains_zero()).then(|| u.to_vec());
        BoxFacts { u, det }
    }
}

impl Problem {
    /// Encloses the tape's outputs over a box in `w.out`; false when the
    /// box provably misses `S_c \ Xr`.
    pub(crate) fn enclose(&self, b: &[Interval], r: &Region, w: &mut Work) -> bool {
        self.enclose_natural(b, r, w) && self.refine(b, r, w)
    }

    /// The natural enclosure of the tape's outputs over a box in `w.out`
    /// (its registers in `w.regs`); false when it proves the box misses
    /// `S_c \ Xr`. Five times cheaper than [`Problem::refine`], and often
    /// enough.
    fn enclose_natural(&self, b: &[Interval], r: &Region, w: &mut Work) -> bool {
        self.tape_for(r).eval(b, &mut w.regs, &mut w.out);
        !self.outside(&w.out, &r.eta, r.level)
    }

    /// Contracts a box to `S_c` ([`Problem::contract`]) and encloses the
    /// tape over what is left as [`Problem::enclose_natural`] does; false
    /// when either proves it misses `S_c \ Xr`.
    pub(crate) fn contract_natural(&self, b: &mut [Interval], r: &Region, w: &mut Work) -> bool {
        // Over the states the contraction starts from the natural
        // enclosure of the box: where it leaves the box as it was, that
        // enclosure is the one wanted.
        let before = (!self.errors_coords && !self.solved.is_empty()).then(|| b.to_vec());
        if !self.contract(b, r, &mut w.contraction) {
            return false;
        }
        if before.is_some_and(|before| *b == before[..]) {
            std::mem::swap(&mut w.regs, &mut w.contraction.regs);
            std::mem::swap(&mut w.out, &mut w.contraction.out);
            return !self.outside(&w.out, &r.eta, r.level);
        }
        self.enclose_natural(b, r, w)
    }

    /// Tightens the natural enclosure that [`Problem::enclose_natural`]
    /// left in `w` by the mean-value forms; false when they prove the box
    /// misses `S_c \ Xr`.
    pub(crate) fn refine(&self, b: &[Interval], r: &Region, w: &mut Work) -> bool {
        self.tape_for(r)
            .eval_centred_after(b, &w.regs, &mut w.centred, &mut w.out);
        if self.outside(&w.out, &r.eta, r.level) {
            return false;
        }
        // A box across the boundary of S_c: the bound of Psi about its
        // best centre may still prove it outside, and where the
        // derivatives' form does not, the slopes' may. Measured at 200,000
        // boxes of the guided arm's final search: 6,299 / 1,390 against
        // 6,519 / 1,435 for 6% more time, and the search stops at 1.4
        // times in 946,138 boxes against 1,083,220. The inputs' slopes
        // (in `refined_facts`) are not taken: they tightened pointmass3's
        // bounds in 100,000 boxes from 29.0 / 28.5 / 37.1 to 25.5 / 24.7 /
        // 35.3 in 1.5-1.6 times the time, which more boxes match, and
        // added nothing to the arm's beyond those of Psi, in 1.65 times
        // the time (15.1 s against 9.2 s).
        if w.out[self.psi_at()].lo < r.level.lo {
            let tape = self.tape_for(r);
            let psi = self.psi_at();
            let hi = tape.corner(&self.tape, b, &mut w.centred, psi, true, Some(r.level.lo));
            if hi < r.level.lo {
                return false;
            }
            let p = &mut w.out[self.psi_at()];
            *p = Interval::new(p.lo, p.hi.min(hi));
        }
        true
    }

    /// Evaluates the tape at a point in `w.fout`; false outside `S_c \ Xr`.
    pub(crate) fn inside_at(&self, x: &[f64], r: &Region, w: &mut Work) -> bool {
        // Values at points are the same on either tape; the plain one is
        // cheaper (the arm's sampling took 7.5 s on the other, 3.2 s here).
        self.tape.eval_f64(x, &mut w.fregs, &mut w.fout);
        let o = &w.fout;
        o[self.psi_at()] >= r.level.hi
            && o[self.phi_at()] >= 0.0
            && o[self.domain_at()..self.x_at()].iter().all(|d| *d >= 0.0)
    }

    /// Interval facts about a box whose natural enclosure
    /// ([`Problem::contract_natural`]) is in `w`, tightened by the
    /// mean-value forms; `None` when they prove it misses `S_c \ Xr`.
    /// Each `(k, enough)` of `corners` asks for input objective `k` (`u_i` at
    /// `k = 2i`, `-u_i` at `2i + 1`) to be bounded about its best centre as well
    /// ([`crate::tape::Tape::corner`]) when its bound is above `enough`.
    fn refined_facts(
        &self,
        b: &[Interval],
        r: &Region,
        w: &mut Work,
        corners: &[(usize, f64)],
    ) -> Option<BoxFacts> {
        if !self.refine(b, r, w) {
            return None;
        }
        let m = self.nu;
        if let Some(at) = self.u_at() {
            // u, then det A, narrowed to the box's part of S_c.
            let mut vals = w.out[at..=at + m].to_vec();
            if !self.narrow_on_level(b, r, w, at, &mut vals) {
                return None;
            }
            // About the best centre for each objective that needs it. Its
            // bound holds over the whole box, so one disjoint from the bound
            // on the box's part of S_c proves that part empty.
            for &(k, enough) in corners {
                let (i, upper) = (k / 2, k % 2 == 0);
                let v = &mut vals[i];
                if (if upper { v.hi } else { -v.lo }) <= enough {
                    continue;
                }
                let tape = self.tape_for(r);
                let c = tape.corner(&self.tape, b, &mut w.centred, at + i, upper, None);
                let side = if upper {
                    Interval::new(f64::NEG_INFINITY, c)
                } else {
                    Interval::new(c, f64::INFINITY)
                };
                *v = v.meet(side)?;
            }
            return Some(BoxFacts::of_u_det(&vals));
        }
        Some(self.plain_facts(w))
    }

    /// The facts that the enclosure in `w.out` gives as it stands.
    fn plain_facts(&self, w: &Work) -> BoxFacts {
        let m = self.nu;
        if let Some(at) = self.u_at() {
            return BoxFacts::of_u_det(&w.out[at..=at + m]);
        }
        let a = &w.out[self.a_at()..self.a_at() + m * m];
        let rhs = &w.out[self.rhs_at()..self.rhs_at() + m];
        let det = det_interval(a, m);
        let u = if det.contains_zero() {
            None
        } else {
            solve(a, rhs, m).map(|s| s.0)
        };
        BoxFacts { u, det }
    }

    /// Narrows the enclosures `vals` of the tape's outputs from `first` on
    /// over the box `b` to what they can be on `b ∩ S_c` (`crate::penalty`),
    /// from the mean-value data `enclose` left in `w`; false when that
    /// proves the two disjoint.
    fn narrow_on_level(
        &self,
        b: &[Interval],
        r: &Region,
        w: &mut Work,
        first: usize,
        vals: &mut [Interval],
    ) -> bool {
        // Only a box that straddles the boundary of S_c gains: inside it
        // the multiplier can only add.
        if w.out[self.psi_at()].lo >= r.level.hi {
            return true;
        }
        let tape = self.tape_for(r);
        let value = tape.mean_value(&w.centred, self.psi_at()).value;
        // Psi's slopes about the midpoint stand in for its derivatives
        // (`f(x) - f(m) = S(x) (x - m)` is all the form needs), and are
        // usually narrower: the guided arm's final search at 79/5 stops at 1.4
        // times in 655,062 boxes against 946,138 (3,583 / 742 against
        // 3,628 / 751; at 200,000 boxes 5,559 / 1,194 against 6,299 /
        // 1,390).
        let grad = if tape.slopes_at_mid(&mut w.centred, self.psi_at()) {
            tape.slopes_of(&w.centred, self.psi_at())
        } else {
            tape.mean_value(&w.centred, self.psi_at()).grad
        };
        // On S_c, Psi - c >= Psi - c.lo >= 0.
        let h = MeanValue {
            value: value.sub(Interval::point(r.level.lo)),
            grad,
        };
        for (i, v) in vals.iter_mut().enumerate() {
            let g = tape.mean_value(&w.centred, first + i);
            let hi = v.hi.min(penalised_upper(g, 1.0, h, b));
            let lo = v.lo.max(-penalised_upper(g, -1.0, h, b));
            if lo > hi {
                return false;
            }
            *v = Interval::new(lo, hi);
        }
        true
    }

    /// `u` and `det A` at a state of `S_c \ Xr`; `None` elsewhere (doubles).
    pub(crate) fn at_point(
        &self,
        x: &[f64],
        r: &Region,
        w: &mut Work,
    ) -> Option<(Option<Vec<f64>>, f64)> {
        if !self.inside_at(x, r, w) {
            return None;
        }
        let o = &w.fout;
        let m = self.nu;
        let a = &o[self.a_at()..self.a_at() + m * m];
        let rhs = &o[self.rhs_at()..self.rhs_at() + m];
        match solve_f64(a, rhs, m) {
            Some((u, det)) => Some((Some(u), det.abs())),
            None => Some((None, 0.0)),
        }
    }

    /// One box of a search: narrowed, with its objective upper bounds and
    /// the values at its midpoint; `None` when it misses `S_c \ Xr`.
    fn evaluate(
        &self,
        mut b: Vec<Interval>,
        r: &Region,
        w: &mut Work,
        corners: &[(usize, f64)],
    ) -> Option<Child> {
        if !self.contract_natural(&mut b, r, w) {
            return None;
        }
        let mid: Vec<f64> = b.iter().map(|i| i.mid()).collect();
        let f = self.refined_facts(&b, r, w, corners)?;
        let point = self.at_point(&mid, r, w);
        let upper = self.uppers(&f);
        let smear = self.smears(&b, r, w);
        Some(Child {
            b,
            upper,
            smear,
            point,
        })
    }

    /// The objectives' upper bounds from a box's facts: `u_i` and `-u_i`
    /// per input, then `-|det A|`.
    fn uppers(&self, f: &BoxFacts) -> Vec<f64> {
        let m = self.nu;
        let mut upper = vec![f64::INFINITY; 2 * m + 1];
        if let Some(u) = &f.u {
            for (i, v) in u.iter().enumerate() {
                upper[2 * i] = v.hi;
                upper[2 * i + 1] = -v.lo;
            }
        }
        upper[2 * m] = -f.det.mig();
        upper
    }

    /// The smears `max |df/dz_j| * width_j` of each input and of `det A`
    /// over the box `enclose` last saw (empty without them in the tape):
    /// how much each side can move the function, for choosing splits.
    fn smears(&self, b: &[Interval], r: &Region, w: &Work) -> Vec<f64> {
        let Some(at) = self.u_at() else {
            return Vec::new();
        };
        (0..=self.nu)
            .flat_map(|i| {
                let g = self.tape_for(r).mean_value(&w.centred, at + i).grad;
                g.iter().zip(b).map(|(g, x)| g.mag() * x.width())
            })
            .collect()
    }

    /// Proven bounds of the inputs and of `|det A|` over `S_c \ Xr`.
    ///
    /// Over the outputs and the errors, one search per function (`det A`
    /// first, which mostly settles at once, then each input for both its
    /// signs), each with an equal share of what is left of the budget: the
    /// inputs peak at different places of the boundary of `S_c`, and a
    /// shared search keeps open every box that any of them needs
    /// (pointmass3 in 200,000 boxes: 30.9 / 30.2 / 38.4 against 64.0 /
    /// 57.7 / 83.7). Over the states one search serves all: near the
    /// singular set every input is large at once, and splitting the budget
    /// loosens them (the arm: 32,818 / 9,003 against 22,025 / 5,378; the
    /// unicycle of `tests/systems`: 0.759 against 0.506).
    pub fn bounds(&self, r: &Region, opt: SearchOptions) -> Bounds {
        let m = self.nu;
        let nobj = 2 * m + 1;
        let mut best = vec![f64::NEG_INFINITY; nobj];
        // Where each best value was seen (a box's midpoint).
        let mut best_at: Vec<Option<Vec<f64>>> = vec![None; nobj];
        let groups: Vec<Vec<usize>> = if self.errors_coords {
            std::iter::once(vec![2 * m])
                .chain((0..m).map(|i| vec![2 * i, 2 * i + 1]))
                .collect()
        } else {
            vec![(0..nobj).collect()]
        };
        let mut closed = vec![f64::NEG_INFINITY; nobj];
        let (mut start, mut boxes, mut settled) = (Vec::new(), 0, true);
        // Boxes spent within the shares, and past them: what a search leaves
        // of either goes to the searches after it (the deployable racetrack
        // at 277/500: its clearance settles early, and its turn rate comes
        // within 1.4 times its largest value seen in 707,000 boxes in all,
        // where an equal share of the extension stopped it at 1.58).
        let (mut within, mut past) = (0, 0);
        let extension = opt.extended.saturating_sub(opt.budget);
        for (g, group) in groups.iter().enumerate() {
            let share = (opt.budget - within.min(opt.budget)) / (groups.len() - g);
            let extra = (extension - past.min(extension)) / (groups.len() - g);
            let o = SearchOptions {
                budget: share,
                extended: share + extra,
                ..opt
            };
            // Each search starts from the boxes the one before closed, with
            // their enclosures of every objective (pointmass3: 30.9 / 29.3 /
            // 36.8 against 30.9 / 30.2 / 38.4 from the whole box each time).
            let found = self.search(
                r,
                o,
                group,
                std::mem::take(&mut start),
                &mut best,
                &mut best_at,
            );
            for &k in group {
                closed[k] = found.closed[k];
            }
            start = found.leaves;
            boxes += found.boxes;
            within += found.boxes.min(share);
            past += found.boxes.saturating_sub(share);
            settled &= found.settled;
        }
        // After the searches, which the values seen steer, so that the
        // ascents change no bound (crate::ascent).
        let mut w = Work::default();
        for (k, z) in best_at.into_iter().enumerate() {
            if let Some(z) = z {
                self.ascend(k, &z, r, &mut w, &mut best);
            }
        }
        let leaves = start.into_iter().map(|e| e.b).collect();
        let input_range = (0..m)
            .map(|i| self.both_branches(i, Interval::new(-closed[2 * i + 1], closed[2 * i])))
            .collect();
        let input_sampled = (0..m)
            .map(|i| self.both_branches(i, seen_range(best[2 * i], best[2 * i + 1])))
            .collect();
        Bounds {
            input_range,
            input_sampled,
            det_lower: (-closed[2 * m]).max(0.0),
            det_sampled: -best[2 * m],
            boxes,
            settled,
            leaves,
        }
    }

    /// The widths the searches measure sides against: the region's, so
    /// that each side is split alike; over a velocity, where the errors'
    /// sides start some twenty times narrower than the outputs' and the
    /// law moves little across them, plain widths (the deployable
    /// racetrack at c = 7.93: proven in 4.6 s, against a budget of 200,000
    /// boxes spent in 8.9 s splitting by relative width).
    pub(crate) fn split_widths(&self, r: &Region) -> Vec<f64> {
        if self.polar.is_some() {
            vec![1.0; r.z.len()]
        } else {
            r.z.iter().map(|i| i.width()).collect()
        }
    }

    /// One best-first search for the objectives `group` (of `u_i`, `-u_i`
    /// per input, then `-|det A|`) from the boxes `start` (which cover
    /// `S_c \ Xr`; the whole box when empty): for one function in the order
    /// of its upper bound, else of the largest relative gap to the best
    /// values seen, which it raises.
    fn search(
        &self,
        r: &Region,
        opt: SearchOptions,
        group: &[usize],
        start: Vec<Evaluated>,
        best: &mut [f64],
        best_at: &mut [Option<Vec<f64>>],
    ) -> Search {
        let m = self.nu;
        let nobj = 2 * m + 1;
        let mut closed = vec![f64::NEG_INFINITY; nobj];
        let mut leaves = Vec::new();
        let widths = self.split_widths(r);
        let min_side = if self.errors_coords {
            SMEAR_MIN_SIDE_ERRORS
        } else {
            SMEAR_MIN_SIDE_STATES
        };
        let mut heap = BinaryHeap::new();
        let mut boxes = 0;
        // One function's objectives share a scale, and a key that does not
        // go stale as the best values rise orders them best; across
        // functions the relative gap (when the box is queued) has to do.
        let one_function = group.iter().all(|&k| k / 2 == group[0] / 2);
        let key_of = |upper: &[f64], best: &[f64]| {
            if one_function {
                group
                    .iter()
                    .map(|&k| upper[k])
                    .fold(f64::NEG_INFINITY, f64::max)
            } else {
                gap(upper, best, group)
            }
        };
        // Whether the box bounds some |u_i| of the group above the goal.
        let short = |e: &Evaluated, best: &[f64]| {
            group.iter().filter(|&&k| k < 2 * m).any(|&k| {
                let seen = best[k & !1].max(best[k | 1]);
                seen > 0.0 && e.upper[k] > (1.0 + opt.goal) * seen
            })
        };
        let merge = |c: Child,
                     best: &mut [f64],
                     best_at: &mut [Option<Vec<f64>>],
                     heap: &mut BinaryHeap<Evaluated>| {
            if let Some((u, det)) = c.point {
                let seen = crate::ascent::objectives(u.as_deref(), det, m);
                for (k, v) in seen.into_iter().enumerate() {
                    if v > best[k] {
                        best[k] = v;
                        best_at[k] = Some(c.b.iter().map(|i| i.mid()).collect());
                    }
                }
            }
            heap.push(Evaluated {
                key: key_of(&c.upper, best),
                upper: c.upper,
                smear: c.smear,
                b: c.b,
            });
        };
        if start.is_empty()
            && let Some(c) = self.evaluate(r.z.clone(), r, &mut Work::default(), &[])
        {
            merge(c, best, best_at, &mut heap);
        }
        for e in start {
            let key = key_of(&e.upper, best);
            heap.push(Evaluated { key, ..e });
        }
        let mut settled = true;
        let mut batch = Vec::with_capacity(2 * BATCH);
        while !heap.is_empty() {
            // The most open boxes, split in order; their halves are then
            // evaluated in parallel and merged in that same order, so the
            // search does not depend on the number of threads.
            batch.clear();
            while batch.len() < 2 * BATCH {
                let Some(e) = heap.pop() else { break };
                let open = group.iter().any(|&k| !done(e.upper[k], best[k], opt.rtol));
                let spent = boxes >= opt.budget && !(boxes < opt.extended && short(&e, best));
                if !open || spent {
                    settled &= !open;
                    for (c, u) in closed.iter_mut().zip(&e.upper) {
                        *c = c.max(*u);
                    }
                    leaves.push(e);
                    continue;
                }
                boxes += 2;
                // The function of the objective furthest from settled.
                let f = group[argmax(group.iter().map(|&k| rel_gap(e.upper[k], best[k])))] / 2;
                let k = smear_side(&e.b, smears_of(&e.smear, f, e.b.len()), &widths, min_side);
                batch.extend(halves(e.b, k));
            }
            // The inputs' objectives of this search still open at the best
            // values so far.
            let corners: Vec<(usize, f64)> = group
                .iter()
                .filter(|&&k| k < 2 * m)
                .map(|&k| (k, enough(best[k], opt.rtol)))
                .collect();
            let children: Vec<Option<Child>> = batch
                .par_drain(..)
                .map_init(Work::default, |w, b| self.evaluate(b, r, w, &corners))
                .collect();
            for c in children.into_iter().flatten() {
                merge(c, best, best_at, &mut heap);
            }
        }
        Search {
            closed,
            leaves,
            boxes,
            settled,
        }
    }

    /// What a decision learns from one box: nothing more to do, a state
    /// where a limit fails, or the box's halves to search.
    fn decide_box(
        &self,
        (mut b, parent): (Vec<Interval>, Option<Witness>),
        r: &Region,
        limits: &[Option<Interval>],
        corners: &[(usize, f64)],
        widths: &[f64],
        w: &mut Work,
    ) -> Step {
        if !self.contract_natural(&mut b, r, w) {
            return Step::Done;
        }
        // Where the natural enclosure proves the limits, the mean-value
        // forms are not needed (31% of the boxes of a decision of
        // dubins-deploy at 351/1000; 0.5% of arm2-reach's at 849/100). In
        // the bound searches no box of the shipped examples had natural
        // bounds all below the values seen.
        if within(&self.plain_facts(w), limits) {
            return Step::Done;
        }
        let Some(f) = self.refined_facts(&b, r, w, corners) else {
            return Step::Done;
        };
        if within(&f, limits) {
            return Step::Done;
        }
        let mid: Vec<f64> = b.iter().map(|i| i.mid()).collect();
        let point = self.at_point(&mid, r, w);
        if let Some(p) = &self.polar
            && f.det.contains_zero()
        {
            let at_mid = w.fout.clone();
            if let Some(v) = self.stopped(&mid, p, r, w) {
                return Step::Fails(v);
            }
            w.fout = at_mid;
        }
        let mut sign = None;
        if let Some((u, _)) = point {
            let ratio = match u {
                None => f64::INFINITY,
                Some(u) => ratio(&u, limits),
            };
            let psi = w.fout[self.psi_at()];
            let state = |w: &Work| w.fout[self.x_at()..self.x_at() + self.nx].to_vec();
            if ratio > 1.0 {
                let state = state(w);
                return Step::Fails(Verdict::Fails { state, ratio, psi });
            }
            let det = self.u_at().map_or(f64::NAN, |at| w.fout[at + self.nu]);
            if det != 0.0 && det.is_finite() {
                let positive = det > 0.0;
                if let Some((p, from)) = &parent
                    && *p != positive
                {
                    // Read before the segment's points overwrite `w.fout`.
                    let state = state(w);
                    if self.segment_inside(from, &mid, r, w) {
                        let ratio = f64::INFINITY;
                        return Step::Fails(Verdict::Fails { state, ratio, psi });
                    }
                }
                sign = Some((positive, mid));
            }
        }
        // Widest first: smear splits here cost the racetrack's deployment
        // most of its level set (level 487/10 against 143/10).
        let k = split_dim(&b, widths);
        let [lo, hi] = halves(b, k);
        // A midpoint outside S_c hands down the nearest ancestor's.
        Step::Split(lo, hi, sign.or(parent))
    }

    /// Over a velocity, the state at `z`'s outputs and lower levels with
    /// the velocity `w = 0` (its errors moved by `-w`), when it lies in
    /// `S_c \ Xr`: a failure, `A` singular there. On the branch `s >= 0`
    /// `det A` keeps one sign, so the sign test above never sees the
    /// singular set; this finds it directly (doubles: evidence, not proof).
    /// Reads the tape's outputs at `z` from `w.fout`, and overwrites them.
    fn stopped(
        &self,
        z: &[f64],
        p: &crate::polar::Polar,
        r: &Region,
        w: &mut Work,
    ) -> Option<Verdict> {
        let mut at = z.to_vec();
        for j in [p.cos_row, p.sin_row] {
            at[self.z_of[j]] -= w.fout[j];
        }
        if !self.inside_at(&at, r, w) {
            return None;
        }
        Some(Verdict::Fails {
            state: w.fout[self.x_at()..self.x_at() + self.nx].to_vec(),
            ratio: f64::INFINITY,
            psi: w.fout[self.psi_at()],
        })
    }

    /// Whether the segment from `a` to `b` (search coordinates) lies in
    /// `S_c \ Xr` at [`SEGMENT_POINTS`] points (doubles: evidence, not proof).
    fn segment_inside(&self, a: &[f64], b: &[f64], r: &Region, w: &mut Work) -> bool {
        (1..SEGMENT_POINTS).all(|k| {
            let t = k as f64 / SEGMENT_POINTS as f64;
            let x: Vec<f64> = a.iter().zip(b).map(|(p, q)| p + t * (q - p)).collect();
            self.inside_at(&x, r, w)
        })
    }

    /// Whether every input stays within its limit (`None`: only bounded)
    /// and `A(x)` is nonsingular on `S_c \ Xr`.
    ///
    /// A box's midpoint in `S_c \ Xr` where `det A` has the sign opposite
    /// to the nearest ancestor box's midpoint in `S_c \ Xr`, joined to it
    /// by a segment that stays in `S_c \ Xr`, is a failure (ratio
    /// infinite): `det A` vanishes on that segment. Without it a level that
    /// meets the singular set was searched to the end of the budget, since
    /// an exactly singular midpoint never comes (the guided racetrack: two
    /// of its six open decisions, 0.9 s each, now end in 10 ms). Signs
    /// alone would not do: the deployable racetrack's `S_c` has a forward
    /// and a backward piece, `v > 0` and `v < 0`, and is nonsingular. Only
    /// a proven `Holds` certifies, so evidence suffices to refuse.
    pub fn decide(&self, r: &Region, limits: &[Option<Interval>], budget: usize) -> Verdict {
        self.decide_from(r, limits, budget, None).0
    }

    /// [`Problem::decide`] from the boxes a decision at a lower level left
    /// open (`None`: from the region's box), and the boxes this one leaves
    /// open when its budget runs out (`None` when it decides).
    ///
    /// A box closed at a level `c'` is closed at every `c > c'`, since
    /// `S_c ⊂ S_c'`: it misses `S_c'`, or the limits hold on all of it
    /// within `S_c'`. So the open boxes of `c'`, cut to this region's box,
    /// cover `S_c \ Xr`, and a bisection that climbs from an open
    /// decision spends its budget only where the lower one had not proven
    /// anything yet.
    pub fn decide_from(
        &self,
        r: &Region,
        limits: &[Option<Interval>],
        budget: usize,
        from: Option<&Open>,
    ) -> (Verdict, Option<Open>) {
        let limits = &self.on_both_branches(limits);
        let widths = self.split_widths(r);
        let corners = corners_of(limits);
        let mut stack: Vec<(Vec<Interval>, Option<Witness>)> = match from {
            None => vec![(r.z.clone(), None)],
            // Witnesses of the lower level need not lie in this one.
            Some(open) => open
                .0
                .iter()
                .filter_map(|b| {
                    let cut: Option<Vec<Interval>> =
                        b.iter().zip(&r.z).map(|(b, z)| b.meet(*z)).collect();
                    cut.map(|b| (b, None))
                })
                .collect(),
        };
        let mut spent = 0;
        while !stack.is_empty() {
            // The top of the depth-first stack, decided in parallel; the
            // first failure in stack order wins, so the verdict does not
            // depend on the number of threads.
            let take = BATCH.min(stack.len());
            if spent + take > budget {
                let boxes = stack.into_iter().map(|(b, _)| b).collect();
                return (Verdict::Unknown, Some(Open(boxes)));
            }
            spent += take;
            let batch: Vec<(Vec<Interval>, Option<Witness>)> =
                stack.drain(stack.len() - take..).rev().collect();
            let steps: Vec<Step> = batch
                .into_par_iter()
                .map_init(Work::default, |w, b| {
                    self.decide_box(b, r, limits, &corners, &widths, w)
                })
                .collect();
            let mut halves = Vec::new();
            for s in steps {
                match s {
                    Step::Done => {}
                    Step::Fails(v) => return (v, None),
                    Step::Split(lo, hi, sign) => halves.push((lo, hi, sign)),
                }
            }
            // Pushed so that the first box's lower half is searched first.
            for (lo, hi, sign) in halves.into_iter().rev() {
                stack.push((hi, sign.clone()));
                stack.push((lo, sign));
            }
        }
        (Verdict::Holds, None)
    }
}

/// `max_i |u_i| / |limit_i|` on the side `u_i` lies.
pub(crate) fn ratio(u: &[f64], limits: &[Option<Interval>]) -> f64 {
    u.iter()
        .zip(limits)
        .filter_map(|(v, l)| {
            l.map(|l| {
                let side = if *v >= 0.0 { l.hi } else { l.lo };
                if side == 0.0 { f64::INFINITY } else { v / side }
            })
        })
        .fold(0.0, f64::max)
}

/// The range of an input seen at the searches' midpoints from the largest
/// values of `u` and of `-u`; zero when none was seen (no midpoint in `S_c`
/// with `A(x)` solvable), which must not read as an unbounded input.
fn seen_range(max_u: f64, max_neg_u: f64) -> Interval {
    if max_u > f64::NEG_INFINITY {
        Interval::new(-max_neg_u, max_u)
    } else {
        Interval::point(0.0)
    }
}

/// Whether an objective's upper bound counts as settled at `best`.
fn done(upper: f64, best: f64, rtol: f64) -> bool {
    upper <= enough(best, rtol)
}

/// Whether a box's facts prove every input within its limit (`None`:
/// only bounded) and `A` nonsingular.
fn within(f: &BoxFacts, limits: &[Option<Interval>]) -> bool {
    f.u.as_ref().is_some_and(|u| {
        u.iter().zip(limits).all(|(v, l)| match l {
            Some(l) => l.lo <= v.lo && v.hi <= l.hi,
            None => v.is_bounded(),
        })
    })
}

/// The largest upper bound of an objective that counts as settled at `best`.
fn enough(best: f64, rtol: f64) -> f64 {
    best + rtol * best.abs() + 1e-12
}

/// The objectives a decision bounds about their best centres: both signs
/// of each input with a limit, each enough within it.
fn corners_of(limits: &[Option<Interval>]) -> Vec<(usize, f64)> {
    limits
        .iter()
        .enumerate()
        .filter_map(|(i, l)| l.map(|l| [(2 * i, l.hi), (2 * i + 1, -l.lo)]))
        .flatten()
        .collect()
}

/// Largest relative gap of the objectives `group` (the search order).
fn gap(upper: &[f64], best: &[f64], group: &[usize]) -> f64 {
    group
        .iter()
        .map(|&k| rel_gap(upper[k], best[k]))
        .fold(f64::NEG_INFINITY, f64::max)
}

/// How far an upper bound is above the best value seen, relatively.
fn rel_gap(upper: f64, best: f64) -> f64 {
    if !upper.is_finite() {
        f64::MAX
    } else if !best.is_finite() {
        f64::MAX / 2.0
    } else {
        (upper - best) / (best.abs() + 1e-9)
    }
}

/// Sides narrower than this share of the widest (relative to the starting
/// box) are not split by smear, over the outputs and the errors: a side
/// whose smear stays largest while the others stay wide starves them (the
/// mixed13 search settles in 37,000 boxes with it, 82,000 at 1/2).
const SMEAR_MIN_SIDE_ERRORS: f64 = 0.1;

/// [`SMEAR_MIN_SIDE_ERRORS`] over the states, where angles and contracted
/// solved states make smears mislead more often (in 200,000 boxes, the
/// unicycle of `tests/systems` proves 0.506 at 1/2 and 0.644 at 1/10
/// where 0.403 is sampled; the guided racetrack settles in 68,000 boxes
/// at 1/2, 91,000 at 7/10 and 153,000 by width alone, but dubins-deploy's
/// clearance is 0.044 at 1/2 against 0.058 by width alone).
const SMEAR_MIN_SIDE_STATES: f64 = 0.5;

/// Index of the largest score (the first of equals; 0 when empty).
fn argmax(scores: impl Iterator<Item = f64>) -> usize {
    scores
        .enumerate()
        .fold(
            (0, f64::NEG_INFINITY),
            |a, (k, g)| if g > a.1 { (k, g) } else { a },
        )
        .0
}

/// The side to split for a function with smears `smear` over the box: the
/// largest smear (Kearfott's rule) among the sides not much narrower than
/// the widest (`min_side` of it), else the widest.
fn smear_side(b: &[Interval], smear: Option<&[f64]>, widths: &[f64], min_side: f64) -> usize {
    let Some(s) = smear else {
        return split_dim(b, widths);
    };
    let rel: Vec<f64> = b
        .iter()
        .zip(widths)
        .map(|(i, w)| relative_width(*i, *w))
        .collect();
    let widest = rel.iter().copied().fold(0.0, f64::max);
    let (j, top) = s
        .iter()
        .enumerate()
        .filter(|&(j, _)| rel[j] >= min_side * widest)
        .fold((0, 0.0), |a, (j, &v)| if v > a.1 { (j, v) } else { a });
    if top > 0.0 && top.is_finite() {
        j
    } else {
        split_dim(b, widths)
    }
}

/// The smears of function `f` (input `f`, or `det A` at `f = m`).
fn smears_of(smear: &[f64], f: usize, n: usize) -> Option<&[f64]> {
    smear.get(f * n..f * n + n)
}

/// The width of a side relative to its width `w` in the starting box (0
/// for a side that started as a point).
fn relative_width(i: Interval, w: f64) -> f64 {
    if w > 0.0 { i.width() / w } else { 0.0 }
}

/// The side to split: the widest relative to the starting box.
pub(crate) fn split_dim(b: &[Interval], widths: &[f64]) -> usize {
    let rel: Vec<Interval> = b
        .iter()
        .zip(widths)
        .map(|(i, w)| Interval::new(0.0, relative_width(*i, *w)))
        .collect();
    widest(&rel).0
}

/// The determinant of an interval matrix by cofactors (up to 3 by 3), else
/// by elimination.
fn det_interval(a: &[Interval], n: usize) -> Interval {
    let e = |i: usize, j: usize| a[i * n + j];
    match n {
        0 => Interval::point(1.0),
        1 => e(0, 0),
        2 => e(0, 0).mul(e(1, 1)).sub(e(0, 1).mul(e(1, 0))),
        3 => {
            let minor = |i0, j0, i1, j1| e(i0, j0).mul(e(i1, j1)).sub(e(i0, j1).mul(e(i1, j0)));
            e(0, 0)
                .mul(minor(1, 1, 2, 2))
                .sub(e(0, 1).mul(minor(1, 0, 2, 2)))
                .add(e(0, 2).mul(minor(1, 0, 2, 1)))
        }
        _ => {
            let zero = vec![Interval::point(0.0); n];
            solve(a, &zero, n).map_or(Interval::ENTIRE, |s| s.1)
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_input_never_seen_has_a_sampled_range_of_zero_not_the_whole_line() {
        let none = seen_range(f64::NEG_INFINITY, f64::NEG_INFINITY);
        assert_eq!(none, Interval::point(0.0));
        assert_eq!(none.mag(), 0.0);
        assert_eq!(seen_range(2.0, 3.0), Interval::new(-3.0, 2.0));
        assert_eq!(seen_range(-1.0, 2.0), Interval::new(-2.0, -1.0));
    }
}
