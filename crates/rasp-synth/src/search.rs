//! Automatic guide sets: grow a polynomial `psi_g` from a small ball in the
//! target until `{psi_g > 0}` covers as much of the safe set as the
//! guidance condition allows (method spec, section 3, "the guide set").
//!
//! The joint problem is bilinear (`s_c psi_g`, `grad psi_g . k1`,
//! `s0 psi_g`), so it alternates two SDPs in scaled coordinates: with the
//! guide fixed, the multipliers `k1, s0` (guidance) and `s_c` (containment)
//! with the largest margins; with those fixed, a new guide that keeps a share
//! of both margins and maximises `sum_i min(psi_g(z_i), cap)` over sample
//! points `z_i` of the safe set. Containment is its own normalisation: with
//! `s_c` fixed, `psi_g <= (psi - eps) / s_c`, so the guide cannot blow up.
//! Every iterate stays strictly feasible, so each is certifiable; the best
//! one is rounded to small rationals and re-checked exactly with the very
//! functions the pipeline runs ([`check_guide`], [`solve_k1`]).

mod start;
mod steps;

use crate::guide::{GuideCheck, check_guide, coverage};
use crate::k1::{K1Options, K1Problem, K1Result, K1Verdict, solve_k1};
use crate::obstruction::{OutputBox, find_obstructions};
use crate::pipeline::{COVERAGE_SAMPLES, COVERAGE_SEED};
use crate::scaling::{Scaling, normalise};
use num_traits::ToPrimitive;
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
    /// Containment margin `eps` in units of the normalised scaled `psi`.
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
    pub phi: Poly,
    pub domain: Vec<Poly>,
}

fn scaled_sets(p: &GuideSearchProblem) -> Scaled {
    Scaled {
        psi: normalise(&p.scaling.to_scaled(&p.psi)).0,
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
    let st = StepSettings {
        lambda: opts.lambda,
        eps: opts.eps,
        k_bound: opts.k_bound,
        margin_cap: opts.margin_cap,
        form: opts.sdp_form,
    };
    let Some((ball, centre)) = start::start_ball(&sets, opts.eps, (deg.guide / 2).max(1)) else {
        return Ok(failed(
            problem,
            t_start,
            "no point of the target lies in the safe set",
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

    // Each guide is divided by its largest coefficient (conditioning); the
    // guide step keeps the value at the centre, so that its objective
    // cannot improve by shrinking the guide towards zero.
    let mut g = normalise(&ball).0;
    // Candidates, best coverage first at the end: (coverage, round, guide).
    let mut kept: Vec<(f64, u32, Poly)> = vec![(cover(&g), 0, g.clone())];
    let mut iterations = Vec::new();
    let mut stalled = 0;
    for round in 1..=opts.iterations {
        let t0 = Instant::now();
        let Some(mult) = steps::multipliers(&g, &sets, &deg, &st)? else {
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
        let Some((next, objective)) = steps::guide_step(&sets, &deg, &st, &step)? else {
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
        if opts.progress {
            eprintln!(
                "search {round:>3}: coverage {:.4}  margins {:.2e} / {:.2e}  objective {:.4e}  {:.0} ms",
                record.coverage,
                record.guidance_margin,
                record.containment_margin,
                record.objective,
                record.time.as_secs_f64() * 1e3
            );
        }
        iterations.push(record);
        let best = kept.iter().map(|k| k.0).fold(f64::NEG_INFINITY, f64::max);
        if c > best + opts.min_growth {
            stalled = 0;
        } else {
            stalled += 1;
        }
        kept.push((c, round, g.clone()));
        if stalled >= opts.patience {
            break;
        }
    }

    // The last round's guide was never re-solved for its own multipliers:
    // try candidates best first, and keep the first that certifies exactly.
    kept.sort_by(|a, b| b.0.total_cmp(&a.0).then(b.1.cmp(&a.1)));
    for (_, round, gz) in &kept {
        for guide in rounded_candidates(gz, &problem.scaling) {
            let check = check_guide(
                &problem.psi,
                &guide,
                &problem.phi,
                &problem.domain,
                &problem.scaling,
                (&problem.region.lo, &problem.region.hi),
            )?;
            if !check.ok() {
                continue;
            }
            let k1 = solve_k1(&k1_problem(problem, &guide), &k1_options(problem, opts))?;
            if !matches!(k1.verdict, K1Verdict::Certified(_)) {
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
                start: problem.scaling_point(&centre),
                iterations,
                chosen: *round,
                failure: None,
                time: t_start.elapsed(),
            });
        }
    }
    let mut out = failed(problem, t_start, "no iterate certified after rounding");
    out.start = problem.scaling_point(&centre);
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
