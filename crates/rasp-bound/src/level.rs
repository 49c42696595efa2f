//! The level `c` of the certificate: the smallest at which the declared
//! input limits hold and `A(x)` is nonsingular on `S_c \ Xr`, found by
//! bisection with proofs, and what is proven there.

use num_bigint::BigInt;
use num_traits::{One, ToPrimitive};
use rasp_poly::Q;
use std::ops::Div;

use crate::branch::{Bounds, Open, SearchOptions, Verdict};
use crate::error::BoundError;
use crate::interval::Interval;
use crate::problem::Problem;
use crate::region::Region;

/// Boxes each decision whether the inputs are bounded may evaluate (no
/// limits declared): a lower level that needs more boxes to be proven
/// bounded at all gets far looser bounds (the arm: 1.5e7 at c = 14.9
/// against 4.5e4 at 15.7), so the search stops where it is quick.
pub const DECISION_BUDGET: usize = 30_000;

/// Boxes each decision whether declared limits hold may evaluate: as many
/// as a bound search, so that a level whose bounds that search proves
/// within the limits is also decided (the racetrack with `mu = 1/10000`:
/// 77/5 instead of 268/5).
pub const LIMITS_DECISION_BUDGET: usize = 200_000;

/// Most boxes of the chosen level's final bounds, spent while an input's
/// bound is above 1.4 times its largest value seen (see
/// [`SearchOptions::extended`]).
pub const EXTENDED_BUDGET: usize = 1_600_000;

/// Boxes per decision of the level search: `boxes` when given, else the
/// default with or without limits.
pub fn decision_boxes(has_limits: bool, boxes: Option<usize>) -> usize {
    boxes.unwrap_or(if has_limits {
        LIMITS_DECISION_BUDGET
    } else {
        DECISION_BUDGET
    })
}

/// Bisection steps on the level.
const BISECTIONS: usize = 10;

/// Highest level tried, as a share of the largest value of `psi`.
pub(crate) const TOP: f64 = 0.99;

/// Lowest level a geometric bisection tries, as a share of the largest
/// value of `psi`: the lowest that ten halvings of `[0, TOP]` reach.
const LOWEST: f64 = TOP / 1024.0;

/// Relative width of the bracket at which the bisection stops: the level
/// is rounded up to three digits anyway, and each step near the threshold
/// is the dearest (the guided racetrack's last three took 3.8 of its 9.7 s
/// for a level 0.1% lower).
const LEVEL_RTOL: f64 = 0.01;

/// What one step of [`bisect`] learns of a level.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(crate) enum Found {
    /// It fails (or is not decided).
    Fails,
    /// It fails, and so does every level up to this one (a state breaking
    /// a limit lies in all their level sets).
    FailsUpTo(f64),
    /// It holds on a nonempty level set.
    Holds,
    /// It holds vacuously: the level set is empty.
    Empty,
}

/// Narrows `[lo, hi]`, where `hi` holds and `lo` does not, by at most
/// `steps` bisections of a monotone predicate, until it is narrower than
/// [`LEVEL_RTOL`] of an `hi` whose level set is nonempty; the narrowed
/// interval. With `geometric = Some(f)` each step tries the geometric mean
/// of `hi` and `max(lo, f)` instead of the midpoint.
pub(crate) fn bisect(
    (mut lo, mut hi): (f64, f64),
    steps: usize,
    geometric: Option<f64>,
    mut holds: impl FnMut(f64) -> Result<Found, BoundError>,
) -> Result<(f64, f64), BoundError> {
    let mut nonempty = false;
    for _ in 0..steps {
        if nonempty && hi - lo <= LEVEL_RTOL * hi {
            break;
        }
        let mid = match geometric {
            Some(f) => (lo.max(f) * hi).sqrt(),
            None => 0.5 * (lo + hi),
        };
        match holds(mid)? {
            Found::Fails => lo = mid,
            Found::FailsUpTo(t) => lo = t.max(mid).min(hi),
            found => {
                hi = mid;
                nonempty = found == Found::Holds;
            }
        }
    }
    Ok((lo, hi))
}

/// A certified level and what is proven on it.
#[derive(Clone, Debug)]
pub struct Level {
    /// The level `c` (exact).
    pub level: Q,
    /// The enclosure of `S_c \ Xr`.
    pub region: Region,
    /// Proven bounds and sampled extremes.
    pub bounds: Bounds,
    /// Proven bound of the time to reach the target from `S_c`.
    pub reach_time_bound: f64,
    /// `None` when the limits hold; else by how much the highest level
    /// tried misses them.
    pub miss: Option<Miss>,
    /// The highest level below this one at which the search found a state
    /// where the law breaks a limit or meets the singular set; `None` when
    /// every level below that it tried was only left open.
    pub refuted: Option<Refuted>,
}

/// By how much the input limits are missed at a level.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Miss {
    /// The largest proven bound over its limit, `max_i |u_i|_proven / limit_i`
    /// (an upper bound of the true factor on `S_c`).
    pub proven: f64,
    /// `max |u_i| / limit_i` at a state of `S_c` the search found (a lower
    /// bound of the true factor: no proof can succeed at this level), when
    /// it found one.
    pub at_state: Option<f64>,
}

/// Evidence (doubles, not a proof) that no level up to `psi` can be
/// certified for this law: a state of `S_level`, found by the decision at
/// `level`, where an input breaks its limit or `A(x)` is singular; it lies
/// in every level set up to its own `Psi`.
/// Beside the certified level it brackets the best one this law allows.
#[derive(Clone, Debug)]
pub struct Refuted {
    /// The level (exact).
    pub level: Q,
    /// The state.
    pub state: Vec<f64>,
    /// `max_i |u_i| / |limit_i|` there; infinite where `A` is singular.
    pub ratio: f64,
    /// `Psi` at the state (doubles): the evidence refutes every level up
    /// to it, which may lie above `level`.
    pub psi: f64,
}

impl Problem {
    /// Largest value of `psi` on its positive set outside the target
    /// (proven upper bound).
    pub(crate) fn psi_top(&self) -> Result<f64, BoundError> {
        let tiny = Q::new(BigInt::one(), BigInt::from(10u64.pow(12)));
        self.psi_max(&tiny)
    }

    /// The level to certify: the smallest found by bisection at which the
    /// limits hold (without limits: at which the inputs are bounded), and
    /// `A(x)` is proven nonsingular.
    pub fn choose_level(&self, limits: &[Option<(Q, Q)>]) -> Result<Level, BoundError> {
        self.choose_level_with(limits, None)
    }

    /// [`Problem::choose_level`] with `boxes` per decision instead of
    /// [`LIMITS_DECISION_BUDGET`] (with limits) or [`DECISION_BUDGET`]
    /// (without): more boxes can prove a lower level, at their cost in time.
    pub fn choose_level_with(
        &self,
        limits: &[Option<(Q, Q)>],
        boxes: Option<usize>,
    ) -> Result<Level, BoundError> {
        self.choose_level_above(limits, boxes, None)
    }

    /// [`Problem::choose_level_with`] knowing `refuted_psi`, the `Psi` of a
    /// state where the law breaks a limit (evidence, in doubles): every
    /// level up to it fails, so the bisection starts above it and spends no
    /// decision there. Only the bracket moves and the level chosen is
    /// proven as before; the bisection then probes other levels, which may
    /// end lower or higher (arm2-reach: 849/100 against 187/20, since its
    /// decision at 931/100, resumed from the boxes left open at 621/100,
    /// ran out of budget where 238/25 from scratch and 897/100 from the
    /// boxes of 421/50 hold).
    pub fn choose_level_above(
        &self,
        limits: &[Option<(Q, Q)>],
        boxes: Option<usize>,
        refuted_psi: Option<f64>,
    ) -> Result<Level, BoundError> {
        let lim: Vec<Option<Interval>> = limits
            .iter()
            .map(|l| {
                l.as_ref().map(|(lo, hi)| {
                    // Inner enclosure: a proof against it holds for the exact limits.
                    let (a, b) = (Interval::from_q(lo), Interval::from_q(hi));
                    Interval::new(a.hi, b.lo)
                })
            })
            .collect();
        let top = self.psi_top()?;
        let has_limits = lim.iter().any(|l| l.is_some());
        let budget = decision_boxes(has_limits, boxes);
        // An empty level set holds every limit, vacuously; one that cannot
        // be confined (it reaches the singular set of the chain map) fails.
        type Decided = (Found, Verdict, Option<Open>);
        let decide = |t: f64, from: Option<&Open>| -> Result<Decided, BoundError> {
            let c = round_up(t * top);
            match self.region(&c) {
                Ok(r) => {
                    let (v, left) = self.decide_from(&r, &lim, budget, from);
                    let found = match v {
                        Verdict::Holds => Found::Holds,
                        Verdict::Fails { psi, .. } => Found::FailsUpTo(psi / top),
                        Verdict::Unknown => Found::Fails,
                    };
                    Ok((found, v, left))
                }
                Err(BoundError::EmptyLevel) => Ok((Found::Empty, Verdict::Holds, None)),
                Err(BoundError::NotSolvable { .. }) => Ok((Found::Fails, Verdict::Unknown, None)),
                Err(e) => Err(e),
            }
        };
        let holds = |t: f64| Ok::<_, BoundError>(decide(t, None)?.1);
        let first = holds(TOP)?;
        if first != Verdict::Holds {
            return self.missed(TOP * top, first, &lim, has_limits);
        }
        // Every level tried lies above the last one left open, whose open
        // boxes it resumes (limits only: without them a lower level proven
        // with more boxes gets far looser bounds, as above).
        let mut open: Option<Open> = None;
        let mut refuted: Option<Refuted> = None;
        // A hint at or above the top contradicts the decision just proven
        // there; the proof stands and the hint is dropped.
        let floor = refuted_psi
            .map(|p| p / top)
            .filter(|t| t.is_finite() && *t > 0.0 && *t < TOP)
            .unwrap_or(0.0);
        // With limits and nothing known below, the level may lie orders of
        // magnitude under the top, where ten halvings of the bracket stop
        // within 20% of it and geometric steps within 1% (dubins-deploy:
        // 351/1000 against 277/500 in the same time; its six decisions
        // from 0.495 down had each held from scratch, 37 s of its 52).
        let geometric = (has_limits && floor == 0.0).then_some(LOWEST);
        let (lo, hi) = bisect((floor, TOP), BISECTIONS, geometric, |t| {
            let (found, v, left) = decide(t, open.as_ref())?;
            // The bisection only climbs above a refuted level, so the last
            // witness found is the highest.
            if let Verdict::Fails { state, ratio, psi } = v {
                let level = round_up(t * top);
                refuted = Some(Refuted {
                    level,
                    state,
                    ratio,
                    psi,
                });
            }
            // Where nothing new is left open, the boxes of the level below stay.
            if has_limits && left.is_some() {
                open = left;
            }
            Ok(found)
        })?;
        // The bounds are worth more boxes where they are loose (the arm:
        // 2.65 times the sampled maximum at 200,000 boxes, 1.39 at 1.19
        // million; dubins-deploy: 2.8 times, 1.40 at 280,000).
        let opt = SearchOptions {
            extended: EXTENDED_BUDGET,
            ..SearchOptions::default()
        };
        let mut l = match self.level_with(&round_up(hi * top), opt) {
            Ok(l) => l,
            // Only empty levels hold: every nonempty one tried fails.
            Err(BoundError::EmptyLevel) => {
                return self.missed(lo * top, holds(lo)?, &lim, has_limits);
            }
            Err(e) => return Err(e),
        };
        l.refuted = refuted;
        // The decision at this level proved every input within its limit,
        // so the limit is itself a proven bound where the search's is looser.
        for (r, lim) in l.bounds.input_range.iter_mut().zip(&lim) {
            if let Some(lim) = lim {
                *r = r.meet(*lim).unwrap_or(*lim);
            }
        }
        Ok(l)
    }

    /// The level `c` where the limits failed, with the factor they miss by;
    /// without limits, the error that no level is clear of the singular set.
    fn missed(
        &self,
        c: f64,
        verdict: Verdict,
        lim: &[Option<Interval>],
        has_limits: bool,
    ) -> Result<Level, BoundError> {
        if !has_limits {
            return Err(BoundError::NoClearLevel);
        }
        let mut l = self.level_at(&round_up(c))?;
        l.miss = Some(Miss {
            proven: miss_of(&l.bounds, lim),
            at_state: match verdict {
                Verdict::Fails { ratio, .. } => Some(ratio),
                _ => None,
            },
        });
        Ok(l)
    }

    /// What is proven on `S_c` for a given level `c`.
    pub fn level_at(&self, c: &Q) -> Result<Level, BoundError> {
        self.level_with(c, SearchOptions::default())
    }

    /// [`Problem::level_at`] with the final search's options.
    fn level_with(&self, c: &Q, opt: SearchOptions) -> Result<Level, BoundError> {
        let region = self.region(c)?;
        let bounds = self.bounds(&region, opt);
        let lambda = Interval::from_q(&self.lambda);
        let t = Interval::point(region.psi_max)
            .div(region.level)
            .log()
            .div(lambda);
        Ok(Level {
            level: c.clone(),
            reach_time_bound: t.hi.max(0.0),
            region,
            bounds,
            miss: None,
            refuted: None,
        })
    }
}

/// The factor by which proven bounds exceed the limits.
fn miss_of(b: &Bounds, lim: &[Option<Interval>]) -> f64 {
    b.input_range
        .iter()
        .zip(lim)
        .filter_map(|(u, l)| l.map(|l| (u.hi / l.hi).max(u.lo / l.lo)))
        .fold(0.0, f64::max)
}

/// `x > 0` rounded up to three significant digits, exactly.
pub fn round_up(x: f64) -> Q {
    let e = x.log10().floor() as i32 - 2;
    let scale = |k: i32| -> Q {
        let p = Q::from_integer(BigInt::from(10u32).pow(k.unsigned_abs()));
        if k >= 0 { p } else { p.recip() }
    };
    let m = (x / 10f64.powi(e)).ceil();
    let m = Q::from_integer(BigInt::from(m.to_i64().unwrap_or(1)));
    m * scale(e)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Levels above `top` are empty, those in `[from, top]` hold.
    fn band(from: f64, top: f64) -> impl Fn(f64) -> Result<Found, BoundError> {
        move |t| {
            Ok(if t > top {
                Found::Empty
            } else if t >= from {
                Found::Holds
            } else {
                Found::Fails
            })
        }
    }

    /// A level 0.005 of the top: geometric steps find it within 1% in ten
    /// decisions, halving steps only within 20%.
    #[test]
    fn a_geometric_bisection_finds_a_low_level_in_ten_steps() {
        let (_, hi) = bisect((0.0, 0.99), 10, Some(LOWEST), band(0.005, 0.6)).unwrap();
        assert!((0.005..=0.00505).contains(&hi), "{hi}");
        let (_, halved) = bisect((0.0, 0.99), 10, None, band(0.005, 0.6)).unwrap();
        assert!(halved > 0.00505, "{halved}");
    }

    /// Levels above 0.6 are empty, those in `[0.3, 0.6]` hold: the bracket
    /// narrows to one percent, and only about a level that holds on a
    /// nonempty set (an empty one has no bounds to report).
    #[test]
    fn the_bisection_stops_at_one_percent_of_a_nonempty_level() {
        let (lo, hi) = bisect((0.0, 0.99), 30, None, band(0.3, 0.6)).unwrap();
        assert!(lo < 0.3 && (0.3..=0.6).contains(&hi), "{lo} {hi}");
        assert!(hi - lo <= LEVEL_RTOL * hi, "{lo} {hi}");
        // Empty down to just above the threshold: the bracket is narrow
        // long before a nonempty level is found, and the search goes on.
        let thin = band(0.3, 0.301);
        let (_, hi) = bisect((0.0, 0.99), 30, None, &thin).unwrap();
        assert_eq!(thin(hi).unwrap(), Found::Holds, "{hi}");
    }

    /// Levels in `[0.3, 0.6]` hold, and every failure below carries a
    /// witness whose `Psi` is just below the threshold: the bracket's lower end
    /// is the witness's level, tighter than bisection alone finds in as
    /// many steps, with the same threshold; and a witness never lifts it
    /// above a level that holds.
    #[test]
    fn a_witness_lifts_the_bracket_to_its_own_level() {
        let calls = std::cell::Cell::new(0);
        let witnessed = |t: f64| {
            calls.set(calls.get() + 1);
            Ok(match band(0.3, 0.6)(t)? {
                Found::Fails => Found::FailsUpTo(0.29999),
                found => found,
            })
        };
        let (lo, hi) = bisect((0.0, 0.99), 30, None, witnessed).unwrap();
        assert!(
            (0.29999..0.3).contains(&lo) && (0.3..=0.6).contains(&hi),
            "{lo} {hi}"
        );
        let with_witness = calls.get();
        calls.set(0);
        let plain = |t| {
            calls.set(calls.get() + 1);
            band(0.3, 0.6)(t)
        };
        let (plain_lo, _) = bisect((0.0, 0.99), 30, None, plain).unwrap();
        assert!(
            plain_lo < lo && with_witness <= calls.get(),
            "{plain_lo} {lo}"
        );
        // Contradictory evidence, a witness above a level that holds, stops
        // at that level instead of passing it.
        let (lo, hi) = bisect((0.0, 0.99), 30, None, |t| {
            Ok(if t >= 0.5 {
                Found::Holds
            } else {
                Found::FailsUpTo(0.9)
            })
        })
        .unwrap();
        assert!(lo <= hi && hi >= 0.5, "{lo} {hi}");
    }

    #[test]
    fn levels_round_up_to_three_digits() {
        assert_eq!(round_up(0.012345), Q::new(124.into(), 10000.into()));
        assert_eq!(round_up(3.0), Q::from_integer(3.into()));
        assert_eq!(round_up(1234.5), Q::from_integer(1240.into()));
    }
}
