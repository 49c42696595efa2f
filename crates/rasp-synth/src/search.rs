//! Automatic guide sets: find a polynomial `psi_g` whose set `{psi_g > 0}`
//! lies in the safe set, meets the target, admits the guidance condition,
//! and covers as much of the safe set as possible (method spec, section 3,
//! "the guide set").
//!
//! The joint problem is bilinear (`grad psi_g . k1`, `s0 psi_g`, `s_c
//! psi_g`), so it alternates SDPs in scaled coordinates. Two families:
//!
//! - [`GuideFamily::Level`] (the default): `psi_g = psi - eps - h` with `h`
//!   SOS (or nonnegative on the domain), so containment holds with `s_c = 1`.
//!   It starts from a level `h = c` just above the obstructions' values of
//!   `psi`, so `{psi > c}` already avoids every critical point, then
//!   alternates the best-margin `k1, s0` for the current guide with a new
//!   `h` that keeps that guidance certificate and is as low as it can be,
//!   relative to `psi`, on sample points of the safe set. Where `h` must
//!   stay high is the cut (across the racetrack next to its saddle).
//! - [`GuideFamily::Ball`]: a free polynomial grown from a small ball in the
//!   target, alternating `(k1, s0, s_c)` with the guide (slow: its set can
//!   only grow where the previous `k1` already points at the target).
//!
//! Every iterate stays strictly feasible, so each is certifiable; the best
//! one is rounded to short rationals and re-checked exactly with the very
//! functions the pipeline runs ([`check_guide`], [`solve_k1`]).

mod level;
mod start;
mod steps;

use crate::guide::{GuideCheck, check_guide, coverage};
use crate::k1::{K1Options, K1Problem, K1Result, K1Verdict, solve_k1};
use crate::obstruction::{OutputBox, find_obstructions};
use crate::pipeline::{COVERAGE_SAMPLES, COVERAGE_SEED};
use crate::scaling::{Scaling, normalise};
use num_traits::{One, ToPrimitive};
use rasp_poly::{Poly, Q, q_from_f64_rounded};
use rasp_sos::{SdpForm, SosError};
use std::time::{Duration, Instant};
use steps::{Degrees, GuideStep, StepSettings};

/// Default degree of the guide.
pub const DEFAULT_GUIDE_DEGREE: u32 = 4;
/// Default number of alternation rounds.
pub const DEFAULT_ITERATIONS: u32 = 20;

/// The data of a guide search, in output coordinates.
#[derive(Clone, Debug)]
pub struct GuideSearchProblem {
    /// The safe set's `psi`.
    pub psi: Poly,
    /// The target's `phi`.
    pub phi: Poly,
    /// Domain facts `d_r(y) >= 0`.
    pub domain: Vec<Poly>,
    /// The output box: samples, coverage and the scaling live in it.
    pub region: OutputBox,
    /// The exact change of variables to the unit box (of `region`).
    pub scaling: Scaling,
    /// Degree of `k1`.
    pub k1_degree: u32,
    /// Degree of the multipliers of step one (`None`: natural).
    pub multiplier_degree: Option<u32>,
    /// The model's rate for the final certification (`None`: automatic).
    pub lambda: Option<Q>,
}

/// Settings of the guide search.
#[derive(Clone, Debug)]
pub struct GuideSearchOptions {
    /// Degree of `psi_g`.
    pub degree: u32,
    /// Maximum alternation rounds.
    pub iterations: u32,
    /// Rate used inside the search (scaled coordinates; the final check picks its own).
    pub lambda: f64,
    /// Containment margin `eps` in units of the normalised scaled `psi` (level
    /// family: of `psi`'s largest value in the target).
    pub eps: f64,
    /// Upper bound on the margins the multipliers step maximises (a larger
    /// one buys nothing and forces the next guide to keep a large margin).
    pub margin_cap: f64,
    /// Bound on the coefficients of the scaled `k1` in the multipliers step.
    pub k_bound: f64,
    /// Share of the multipliers step's margins the next guide must keep.
    pub keep: f64,
    /// Reward cap, as a share of the guide's value at the centre of the start ball.
    pub cap: f64,
    /// The guide step rewards the samples where the guide is positive and
    /// this share of all samples more, the least negative ones (the edge of
    /// the current set).
    pub frontier: f64,
    /// Sample points of the safe set in the guide step's objective.
    pub objective_samples: usize,
    /// Monte Carlo samples of the per-iteration coverage.
    pub coverage_samples: usize,
    /// Seed of every random choice of the search.
    pub seed: u64,
    /// Stop after this many rounds in a row without this much growth in coverage.
    pub min_growth: f64,
    /// Rounds without growth before stopping.
    pub patience: u32,
    /// Return `psi` itself when it has no obstruction and step one certifies on it.
    pub use_psi_if_it_guides: bool,
    /// SDP form handed to Clarabel.
    pub sdp_form: SdpForm,
    /// Print one line per round to stderr.
    pub progress: bool,
    /// Which family of guides to grow.
    pub family: GuideFamily,
    /// Level family: each sample's reward `min(g/psi, level_cap)`.
    pub level_cap: f64,
    /// Level family: the cut step weighs each sample by `1 / max(psi, psi_floor * top)`,
    /// `top` the largest `psi` in the target.
    pub psi_floor: f64,
    /// Level family: Gram margin of `h` (strictly SOS, so certifiable), in
    /// units of `psi`'s largest value in the target.
    pub h_margin: f64,
}

/// The family of guides the search grows.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum GuideFamily {
    /// `psi - eps - h` with `h >= 0`, started from a level of `psi` just
    /// above the obstructions' values (falls back to the ball when no level works).
    Level,
    /// A free polynomial of the given degree grown from a small ball in the target.
    Ball,
}

impl Default for GuideSearchOptions {
    fn default() -> GuideSearchOptions {
        GuideSearchOptions {
            degree: DEFAULT_GUIDE_DEGREE,
            iterations: DEFAULT_ITERATIONS,
            lambda: 0.01,
            eps: 1e-3,
            margin_cap: 1e-3,
            k_bound: 10.0,
            keep: 0.9,
            cap: 0.5,
            frontier: 1.0,
            objective_samples: 400,
            coverage_samples: 20_000,
            seed: COVERAGE_SEED,
            min_growth: 0.002,
            patience: 4,
            use_psi_if_it_guides: true,
            sdp_form: SdpForm::default(),
            progress: false,
            family: GuideFamily::Level,
            level_cap: 0.0,
            h_margin: 1e-4,
            psi_floor: 0.1,
        }
    }
}

/// The numbers of one alternation round.
#[derive(Clone, Debug, serde::Serialize)]
pub struct SearchIteration {
    /// Round number, from 1.
    pub iteration: u32,
    /// Monte Carlo share of the safe set where the new guide is positive.
    pub coverage: f64,
    /// Rate of the guidance condition in the search.
    pub lambda: f64,
    /// Margin of the guidance SDP with the previous guide.
    pub guidance_margin: f64,
    /// Margin of the containment SDP with the previous guide.
    pub containment_margin: f64,
    /// Value of the guide step's objective.
    pub objective: f64,
    /// Wall time of the round.
    pub time: Duration,
}

/// What a guide search found.
#[derive(Clone, Debug)]
pub struct GuideSearchResult {
    /// The guide in output coordinates, rounded to small rationals (`psi`
    /// itself when `psi_guides`).
    pub guide: Poly,
    /// `psi` has no obstruction and guides on its own: no guide is needed.
    pub psi_guides: bool,
    /// Share of the safe set the final guide covers (pipeline's Monte Carlo).
    pub coverage: f64,
    /// Seed of that Monte Carlo estimate.
    pub coverage_seed: u64,
    /// Exact containment and target check of the final guide (none when `psi_guides`).
    pub check: Option<GuideCheck>,
    /// Step one on the final guide, as the pipeline runs it.
    pub k1: Option<K1Result>,
    /// The final guide is certified: containment, target, and `k1`, exactly.
    pub certified: bool,
    /// Centre of the starting ball, in output coordinates.
    pub start: Vec<f64>,
    /// Every round's numbers.
    pub iterations: Vec<SearchIteration>,
    /// Round whose guide was kept (0: the starting ball).
    pub chosen: u32,
    /// Why no certified guide was found, if none was.
    pub failure: Option<String>,
    /// Total wall time.
    pub time: Duration,
}

/// The sets in scaled coordinates, each divided by its largest coefficient.
pub(crate) struct Scaled {
    pub psi: Poly,
    /// `psi`'s largest scaled coefficient: `psi` here is the scaled one over it.
    pub psi_factor: Q,
    pub phi: Poly,
    pub domain: Vec<Poly>,
}

fn scaled_sets(p: &GuideSearchProblem) -> Scaled {
    let (psi, psi_factor) = normalise(&p.scaling.to_scaled(&p.psi));
    Scaled {
        psi,
        psi_factor,
        phi: normalise(&p.scaling.to_scaled(&p.phi)).0,
        domain: p
            .domain
            .iter()
            .map(|d| normalise(&p.scaling.to_scaled(d)).0)
            .collect(),
    }
}

fn unit_box(m: usize) -> (Vec<f64>, Vec<f64>) {
    (vec![-1.0; m], vec![1.0; m])
}

fn to_f64(q: &Q) -> f64 {
    q.to_f64().unwrap_or(f64::NAN)
}

/// Searches for a certified guide (see the module documentation).
pub fn search_guide(
    problem: &GuideSearchProblem,
    opts: &GuideSearchOptions,
) -> Result<GuideSearchResult, SosError> {
    let t_start = Instant::now();
    let m = problem.psi.nvars();
    let sets = scaled_sets(problem);

    if opts.use_psi_if_it_guides
        && !find_obstructions(&problem.psi, &problem.phi, &problem.domain, &problem.region).blocks()
    {
        let k1 = solve_k1(
            &k1_problem(problem, &problem.psi),
            &k1_options(problem, opts),
        )?;
        if matches!(k1.verdict, K1Verdict::Certified(_)) {
            return Ok(GuideSearchResult {
                guide: problem.psi.clone(),
                psi_guides: true,
                coverage: 1.0,
                coverage_seed: COVERAGE_SEED,
                check: None,
                k1: Some(k1),
                certified: true,
                start: Vec::new(),
                iterations: Vec::new(),
                chosen: 0,
                failure: None,
                time: t_start.elapsed(),
            });
        }
    }

    let psi_degree = sets.psi.degree().unwrap_or(0);
    let deg = Degrees::new(
        opts.degree.max(2),
        problem.k1_degree,
        problem.multiplier_degree,
        psi_degree,
    );
    let st = step_settings(opts);
    let Some((ball, centre)) = start::start_ball(&sets, opts.eps, (deg.guide / 2).max(1)) else {
        return Ok(failed(
            problem,
            t_start,
            "no point of a grid over the output box lies in both the target and the safe set (a target smaller than the grid's spacing is missed: a plot box closer to the target refines it)",
        ));
    };
    let samples = start::safe_samples(&sets, opts.objective_samples, opts.seed);
    let (lo, hi) = unit_box(m);
    let cover = |g: &Poly| {
        coverage(
            &sets.psi,
            g,
            &sets.domain,
            (&lo, &hi),
            opts.coverage_samples,
            opts.seed,
        )
        .unwrap_or(0.0)
    };

    let level = if opts.family == GuideFamily::Level {
        grow_level(problem, &sets, opts, &centre, &cover)?
    } else {
        None
    };
    let (kept, iterations) = match level {
        Some(found) => found,
        None => grow_ball(&sets, &deg, &st, opts, &ball, &centre, &samples, &cover)?,
    };
    certify_best(problem, opts, kept, iterations, &centre, t_start)
}

/// A guide kept for the final exact check, in scaled coordinates.
enum Shape {
    /// A free polynomial (ball family).
    Free(Poly),
    /// `psi - eps - h` (level family): `eps + h` in the scaled coordinates
    /// and units of `psi` (the guide is `psi` minus it).
    Level(Poly),
}

/// Candidates: (coverage, round, guide).
type Kept = Vec<(f64, u32, Shape)>;

/// The level family (see [`level`]): `None` when no starting level admits
/// the guidance condition.
fn grow_level(
    problem: &GuideSearchProblem,
    sets: &Scaled,
    opts: &GuideSearchOptions,
    centre: &[f64],
    cover: &dyn Fn(&Poly) -> f64,
) -> Result<Option<(Kept, Vec<SearchIteration>)>, SosError> {
    let psi_degree = sets.psi.degree().unwrap_or(0);
    let h_degree = opts.degree.max(psi_degree).max(2).next_multiple_of(2);
    let deg = Degrees::new(
        h_degree,
        problem.k1_degree,
        problem.multiplier_degree,
        psi_degree,
    );
    let st = step_settings(opts);
    let m = sets.psi.nvars();
    let factor = to_f64(&sets.psi_factor);
    let crits = find_obstructions(&problem.psi, &problem.phi, &problem.domain, &problem.region)
        .critical_points;
    let obstruction = crits.iter().map(|c| c.psi / factor).fold(0.0f64, f64::max);
    let top = sets.psi.eval_f64(centre);
    // An obstruction above the target's level (a maximum of psi outside
    // the target) leaves no level set to start from: then start from psi
    // minus a bowl centred in the target, steep enough that the bowl
    // pushes every obstruction out of the guide's positive set.
    let bowl = top <= obstruction;
    if bowl && crits.is_empty() {
        return Ok(None);
    }
    // The obstructions in scaled coordinates, with psi in units of its
    // value at the target's centre.
    let obstacles: Vec<(f64, f64)> = crits
        .iter()
        .map(|c| {
            let d2: f64 =
                c.y.iter()
                    .enumerate()
                    .map(|(i, y)| {
                        let z = (y - to_f64(&problem.scaling.centre[i]))
                            / to_f64(&problem.scaling.half[i]);
                        (z - centre[i]) * (z - centre[i])
                    })
                    .sum();
            (c.psi / factor / top, d2)
        })
        .collect();
    // psi in units of its largest value in the target: normalised by its
    // largest coefficient, psi may be small all over the safe set, and the
    // margins (eps, the Gram margins) would then be out of proportion.
    let top_q = steps::q(top);
    let unit = Scaled {
        psi: sets.psi.scale(&(Q::one() / &top_q)),
        psi_factor: &sets.psi_factor * &top_q,
        phi: sets.phi.clone(),
        domain: sets.domain.clone(),
    };
    let sets = &unit;
    let obstruction = if bowl { 0.0 } else { obstruction / top };
    let eps = opts.eps;
    let lift = |h: &Poly| (h.clone() + Poly::constant(m, steps::q(eps))).scale(&sets.psi_factor);
    let samples: Vec<(Vec<f64>, f64)> =
        start::safe_samples(sets, opts.objective_samples, opts.seed)
            .into_iter()
            .map(|z| {
                let p = sets.psi.eval_f64(&z);
                (z, p)
            })
            .filter(|(_, p)| *p > 2.0 * eps)
            // The cut step divides by psi: a floor keeps its weights tame.
            .map(|(z, p)| (z, p.max(opts.psi_floor)))
            .collect();
    // The lowest level above the obstructions whose set the guidance
    // condition accepts: lower levels cover more from the start.
    let mut start = None;
    // Without a bowl one steepness (none); with one, steeper bowls move the
    // guide's peak closer to the target's centre.
    let steepness: &[f64] = if bowl {
        &[2.0, 8.0, 32.0, 128.0]
    } else {
        &[0.0]
    };
    let starts = [0.01, 0.03, 0.1, 0.25, 0.5]
        .into_iter()
        .flat_map(|f| steepness.iter().map(move |&k| (f, k)));
    for (f, k) in starts {
        let c = obstruction + f * (1.0 - obstruction);
        let mut h = Poly::constant(m, steps::q(c - eps));
        if bowl {
            // g = psi - c - B |z - centre|^2 is negative at every
            // obstruction once B exceeds (psi_i - c) / d_i^2; k times that.
            let b = obstacles
                .iter()
                .filter(|(_, d2)| *d2 > 0.0)
                .map(|(p, d2)| k * (p - c).max(0.0) / d2)
                .fold(0.0f64, f64::max);
            for (i, zc) in centre.iter().enumerate() {
                let d = Poly::var(m, i) - Poly::constant(m, steps::q(*zc));
                h += &(&(&d * &d) * &steps::q(b));
            }
        }
        let g = level::guide_of(sets, eps, &h);
        if let Some(gd) = steps::guidance(&g, sets, &deg, &st)? {
            start = Some((h, g, gd));
            break;
        }
    }
    let Some((mut h, mut g, mut gd)) = start else {
        return Ok(None);
    };
    let mut rounds = Rounds::new(cover(&g), Shape::Level(lift(&h)));
    for round in 1..=opts.iterations {
        let t0 = Instant::now();
        if round > 1 {
            match steps::guidance(&g, sets, &deg, &st)? {
                Some(next) => gd = next,
                None => break,
            }
        }
        let step = level::CutStep {
            guidance: &gd,
            keep: opts.keep,
            h_margin: opts.h_margin,
            samples: &samples,
            cap: opts.level_cap,
            coeff_bound: 100.0,
        };
        let Some((next, objective)) = level::cut_step(sets, &deg, &st, &step)? else {
            break;
        };
        h = next;
        g = level::guide_of(sets, eps, &h);
        let c = cover(&g);
        let record = SearchIteration {
            iteration: round,
            coverage: c,
            lambda: opts.lambda,
            guidance_margin: gd.margin,
            containment_margin: opts.h_margin,
            objective,
            time: t0.elapsed(),
        };
        if rounds.push(opts, record, Shape::Level(lift(&h))) {
            break;
        }
    }
    Ok(Some((rounds.kept, rounds.iterations)))
}

/// The settings both convex steps share.
fn step_settings(opts: &GuideSearchOptions) -> StepSettings {
    StepSettings {
        lambda: opts.lambda,
        eps: opts.eps,
        k_bound: opts.k_bound,
        margin_cap: opts.margin_cap,
        form: opts.sdp_form,
    }
}

/// Every round's numbers and candidate guide, and the count of rounds
/// without growth that ends the search.
struct Rounds {
    kept: Kept,
    iterations: Vec<SearchIteration>,
    stalled: u32,
}

impl Rounds {
    fn new(coverage: f64, start: Shape) -> Rounds {
        Rounds {
            kept: vec![(coverage, 0, start)],
            iterations: Vec::new(),
            stalled: 0,
        }
    }

    /// Records a round (printed when asked); true once the covered share has
    /// not grown for `opts.patience` rounds.
    fn push(&mut self, opts: &GuideSearchOptions, record: SearchIteration, shape: Shape) -> bool {
        progress(opts, &record);
        let (c, round) = (record.coverage, record.iteration);
        self.iterations.push(record);
        let best = self
            .kept
            .iter()
            .map(|k| k.0)
            .fold(f64::NEG_INFINITY, f64::max);
        if c > best + opts.min_growth {
            self.stalled = 0;
        } else {
            self.stalled += 1;
        }
        self.kept.push((c, round, shape));
        self.stalled >= opts.patience
    }
}

fn progress(opts: &GuideSearchOptions, record: &SearchIteration) {
    if opts.progress {
        eprintln!(
            "search {:>3}: coverage {:.4}  margins {:.2e} / {:.2e}  objective {:.4e}  {:.0} ms",
            record.iteration,
            record.coverage,
            record.guidance_margin,
            record.containment_margin,
            record.objective,
            record.time.as_secs_f64() * 1e3
        );
    }
}

/// The ball family: a free guide grown from the starting ball.
#[allow(clippy::too_many_arguments)]
fn grow_ball(
    sets: &Scaled,
    deg: &Degrees,
    st: &StepSettings,
    opts: &GuideSearchOptions,
    ball: &Poly,
    centre: &[f64],
    samples: &[Vec<f64>],
    cover: &dyn Fn(&Poly) -> f64,
) -> Result<(Kept, Vec<SearchIteration>), SosError> {
    let (deg, st) = (*deg, *st);
    let centre = centre.to_vec();
    // Each guide is divided by its largest coefficient (conditioning); the
    // guide step keeps the value at the centre, so that its objective
    // cannot improve by shrinking the guide towards zero.
    let mut g = normalise(ball).0;
    let mut rounds = Rounds::new(cover(&g), Shape::Free(g.clone()));
    for round in 1..=opts.iterations {
        let t0 = Instant::now();
        let Some(mult) = steps::multipliers(&g, sets, &deg, &st)? else {
            break;
        };
        // Only samples near the current set's edge: far ones, where the guide
        // is very negative, would otherwise dominate the objective.
        let mut ranked: Vec<(f64, &Vec<f64>)> =
            samples.iter().map(|z| (g.eval_f64(z), z)).collect();
        ranked.sort_by(|a, b| b.0.total_cmp(&a.0));
        let positive = ranked.iter().filter(|r| r.0 > 0.0).count();
        let take = (positive + (opts.frontier * samples.len() as f64) as usize).min(samples.len());
        let frontier: Vec<Vec<f64>> = ranked[..take].iter().map(|r| r.1.clone()).collect();
        let step = GuideStep {
            mult: &mult,
            keep: opts.keep,
            samples: &frontier,
            cap: opts.cap * g.eval_f64(&centre),
            anchor: (&centre, g.eval_f64(&centre)),
            coeff_bound: 100.0,
        };
        let Some((next, objective)) = steps::guide_step(sets, &deg, &st, &step)? else {
            break;
        };
        g = normalise(&next).0;
        let c = cover(&g);
        let record = SearchIteration {
            iteration: round,
            coverage: c,
            lambda: opts.lambda,
            guidance_margin: mult.guidance_margin,
            containment_margin: mult.containment_margin,
            objective,
            time: t0.elapsed(),
        };
        if rounds.push(opts, record, Shape::Free(g.clone())) {
            break;
        }
    }

    Ok((rounds.kept, rounds.iterations))
}

/// Tries the candidates best first and returns the first that certifies exactly.
fn certify_best(
    problem: &GuideSearchProblem,
    opts: &GuideSearchOptions,
    mut kept: Kept,
    iterations: Vec<SearchIteration>,
    centre: &[f64],
    t_start: Instant,
) -> Result<GuideSearchResult, SosError> {
    // The last round's guide was never re-solved for its own multipliers:
    // try candidates best first, and keep the first that certifies exactly.
    kept.sort_by(|a, b| b.0.total_cmp(&a.0).then(b.1.cmp(&a.1)));
    for (_, round, shape) in &kept {
        let candidates = match shape {
            Shape::Free(gz) => rounded_candidates(gz, &problem.scaling),
            Shape::Level(lz) => rounded_levels(problem, lz),
        };
        let count = candidates.len();
        for (i, guide) in candidates.into_iter().enumerate() {
            let tried = || format!("round {round}, rounding {} of {count}", i + 1);
            let check = check_guide(
                &problem.psi,
                &guide,
                &problem.phi,
                &problem.domain,
                &problem.scaling,
                (&problem.region.lo, &problem.region.hi),
            )?;
            if !check.ok() {
                if opts.progress {
                    let why = check.failure().unwrap_or_default();
                    eprintln!("{}: {why}", tried());
                }
                continue;
            }
            let k1 = solve_k1(&k1_problem(problem, &guide), &k1_options(problem, opts))?;
            if !matches!(k1.verdict, K1Verdict::Certified(_)) {
                if opts.progress {
                    let why = k1.verdict.failure().unwrap_or_default();
                    eprintln!("{}: {why}", tried());
                }
                continue;
            }
            let cov = coverage(
                &problem.psi,
                &guide,
                &problem.domain,
                (&problem.region.lo, &problem.region.hi),
                COVERAGE_SAMPLES,
                COVERAGE_SEED,
            )
            .unwrap_or(0.0);
            return Ok(GuideSearchResult {
                guide,
                psi_guides: false,
                coverage: cov,
                coverage_seed: COVERAGE_SEED,
                check: Some(check),
                k1: Some(k1),
                certified: true,
                start: problem.scaling_point(centre),
                iterations,
                chosen: *round,
                failure: None,
                time: t_start.elapsed(),
            });
        }
    }
    let why = if iterations.is_empty() {
        "no starting guide admitted a k1 (tried: levels of psi above its obstructions, or, when a maximum of psi lies outside the target, psi minus bowls centred in the target; then balls grown from inside the target)"
    } else {
        "no iterate certified after rounding"
    };
    let mut out = failed(problem, t_start, why);
    out.start = problem.scaling_point(centre);
    out.iterations = iterations;
    Ok(out)
}

impl GuideSearchProblem {
    fn scaling_point(&self, z: &[f64]) -> Vec<f64> {
        z.iter()
            .enumerate()
            .map(|(i, v)| to_f64(&self.scaling.centre[i]) + to_f64(&self.scaling.half[i]) * v)
            .collect()
    }
}

fn failed(problem: &GuideSearchProblem, t0: Instant, why: &str) -> GuideSearchResult {
    GuideSearchResult {
        guide: Poly::constant(problem.psi.nvars(), Q::from_integer((-1).into())),
        psi_guides: false,
        coverage: 0.0,
        coverage_seed: COVERAGE_SEED,
        check: None,
        k1: None,
        certified: false,
        start: Vec::new(),
        iterations: Vec::new(),
        chosen: 0,
        failure: Some(why.to_string()),
        time: t0.elapsed(),
    }
}

fn k1_problem(p: &GuideSearchProblem, guide: &Poly) -> K1Problem {
    K1Problem {
        psi: guide.clone(),
        phi: p.phi.clone(),
        domain: p.domain.clone(),
        scaling: p.scaling.clone(),
        k1_degree: p.k1_degree,
        multiplier_degree: p.multiplier_degree,
    }
}

fn k1_options(p: &GuideSearchProblem, opts: &GuideSearchOptions) -> K1Options {
    K1Options {
        lambda: p.lambda.clone(),
        sdp_form: opts.sdp_form,
        ..K1Options::default()
    }
}

/// The guide in output coordinates with few digits, coarsest first: the
/// output-coordinate coefficients rounded relative to the largest, then
/// (better conditioned, longer numbers) the scaled ones.
fn rounded_candidates(gz: &Poly, scaling: &Scaling) -> Vec<Poly> {
    let m = gz.nvars();
    let gy = scaling.from_scaled(gz);
    let top = to_f64(&gy.max_abs_coeff()).max(1e-300);
    let mut out = Vec::new();
    for digits in [2u32, 3, 4, 5] {
        let unit = 10f64.powi(digits as i32) / top;
        let terms: Option<Vec<(Vec<u32>, Q)>> = gy
            .terms()
            .map(|(e, c)| q_from_f64_rounded(to_f64(c) * unit, 1).map(|q| (e.to_vec(), q)))
            .collect();
        if let Some(t) = terms {
            out.push(Poly::from_terms(m, t));
        }
    }
    for den in [1_000u64, 100_000] {
        let terms: Option<Vec<(Vec<u32>, Q)>> = gz
            .terms()
            .map(|(e, c)| q_from_f64_rounded(to_f64(c), den).map(|q| (e.to_vec(), q)))
            .collect();
        if let Some(t) = terms {
            out.push(scaling.from_scaled(&Poly::from_terms(m, t)));
        }
    }
    out
}

/// `psi - H` in output coordinates, `H` the output-coordinate form of
/// `eps + h` rounded to few digits relative to its largest coefficient
/// (coarsest first), so that the guide reads as `psi` minus a short cut term.
fn rounded_levels(problem: &GuideSearchProblem, lz: &Poly) -> Vec<Poly> {
    let m = lz.nvars();
    let hy = problem.scaling.from_scaled(lz);
    let top = to_f64(&hy.max_abs_coeff()).max(1e-300);
    let mut out = Vec::new();
    for digits in [2i32, 3, 4, 5, 6] {
        // A power of ten, so that the rounded coefficients are short decimals.
        let e = digits - top.log10().ceil() as i32;
        let unit = 10f64.powi(e);
        let scale = decimal(e);
        let terms: Option<Vec<(Vec<u32>, Q)>> = hy
            .terms()
            .map(|(e, c)| q_from_f64_rounded(to_f64(c) * unit, 1).map(|q| (e.to_vec(), q)))
            .collect();
        if let Some(t) = terms {
            let h = Poly::from_terms(m, t).scale(&scale);
            out.push(problem.psi.clone() - h);
        }
    }
    // Rounded in scaled coordinates, where the terms are of one size: longer
    // numbers in the output coordinates, but a far smaller rounding error.
    let ztop = to_f64(&lz.max_abs_coeff()).max(1e-300);
    for digits in [4i32, 6, 8] {
        let e = digits - ztop.log10().ceil() as i32;
        let scale = decimal(e);
        let terms: Option<Vec<(Vec<u32>, Q)>> = lz
            .terms()
            .map(|(p, c)| q_from_f64_rounded(to_f64(c) * 10f64.powi(e), 1).map(|q| (p.to_vec(), q)))
            .collect();
        if let Some(t) = terms {
            let h = Poly::from_terms(m, t).scale(&scale);
            out.push(problem.psi.clone() - problem.scaling.from_scaled(&h));
        }
    }
    out
}

/// `10^-e`, exactly.
fn decimal(e: i32) -> Q {
    let ten = Q::from_integer(10.into());
    if e >= 0 {
        Q::one() / num_traits::pow(ten, e as usize)
    } else {
        num_traits::pow(ten, (-e) as usize)
    }
}
