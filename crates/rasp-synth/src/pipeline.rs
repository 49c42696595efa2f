//! From a validated model to a certified controller: analysis, the
//! obstruction check, an optional guide, step one, backstepping, and the
//! controller as CAS expressions.
//!
//! Exact throughout except inside the SDP solver (whose answers are rounded
//! and re-checked exactly) and the obstruction search (a diagnostic).

use crate::guide::{GuideCheck, check_guide, coverage};
use crate::k1::{K1Form, K1Options, K1Problem, K1Result, K1Verdict, solve_k1};
use crate::obstruction::{Obstructions, OutputBox, find_obstructions};
use crate::scaling::Scaling;
use crate::search::{GuideSearchOptions, GuideSearchProblem, GuideSearchResult, search_guide};
use num_traits::ToPrimitive;
use rasp_backstep::{BackstepError, Backstepping, Chains, Design, backstep};
use rasp_cas::{Analysis, Cas, CasError, Id};
use rasp_dsl::{Gains, Model};
use rasp_poly::{Poly, Q, q_parse};
use rasp_sos::{SdpForm, SosError};
use std::time::{Duration, Instant};

/// Default degree of `k1` when the model does not give one.
pub const DEFAULT_K1_DEGREE: u32 = 3;
/// Default `mu` when the model does not give one.
pub const DEFAULT_MU: &str = "1";
/// Default `kappa` when the model does not give one (chosen by measurement,
/// recorded in CHANGELOG.md; docs/tutorial.md shows its effect: it damps
/// the backstepping errors).
pub const DEFAULT_KAPPA: &str = "-1/2";
/// Seed of the Monte Carlo coverage estimate.
pub const COVERAGE_SEED: u64 = 20261213;
/// Samples of the Monte Carlo coverage estimate.
pub const COVERAGE_SAMPLES: usize = 200_000;

/// How to synthesise.
#[derive(Clone, Debug)]
pub struct SynthConfig {
    /// Which SOS program for `k1`.
    pub form: K1Form,
    /// Produce a (marked) controller from the paper's form when nothing certifies.
    pub allow_uncertified: bool,
    /// Use the paper's `kappa = lambda/2` instead of the default.
    pub paper_kappa: bool,
    /// SDP form handed to Clarabel.
    pub sdp_form: SdpForm,
    /// Search for a guide automatically when `psi` cannot guide.
    pub search_guide: bool,
    /// Print the guide search's progress on stderr.
    pub progress: bool,
    /// Told the size of step one's SDPs and the solver's iterations.
    pub sdp_progress: Option<rasp_sos::Progress>,
}

impl Default for SynthConfig {
    fn default() -> SynthConfig {
        SynthConfig {
            form: K1Form::Margin,
            allow_uncertified: false,
            paper_kappa: false,
            sdp_form: SdpForm::default(),
            search_guide: false,
            progress: false,
            sdp_progress: None,
        }
    }
}

/// Time spent in each stage.
#[derive(Clone, Debug, Default, serde::Serialize)]
pub struct StageTimes {
    /// Lowering and analysis in the CAS.
    pub cas: Duration,
    /// Critical points and unboundedness of the guiding function.
    pub obstruction: Duration,
    /// Certifying the guide (SDPs and exact checks).
    pub guide: Duration,
    /// Building the SDPs for `k1`.
    pub sos_setup: Duration,
    /// Clarabel, for `k1`.
    pub sos_solve: Duration,
    /// Rounding and exact checking of `k1`'s certificate.
    pub certification: Duration,
    /// Backstepping and the identity check.
    pub backstepping: Duration,
    /// Building the controller as CAS expressions.
    pub controller: Duration,
    /// Proving the conditions of the partial operations.
    pub domain: Duration,
}

/// Why synthesis could not run at all (as opposed to running and not certifying).
#[derive(Debug, thiserror::Error)]
pub enum SynthError {
    /// The CAS rejected the model.
    #[error("the model cannot be analysed")]
    Cas(Vec<CasError>),
    /// The SOS layer failed (a malformed program: a bug).
    #[error("SOS program: {0}")]
    Sos(#[from] SosError),
    /// An SDP of one stage could not be solved: too large to try, or the
    /// solver failed on it.
    #[error("{stage}: {error}")]
    Solver {
        /// Which stage.
        stage: &'static str,
        /// What went wrong, with the SDP's size.
        error: SosError,
    },
    /// Backstepping failed; an identity failure is a bug in rasp.
    #[error("backstepping: {0}")]
    Backstep(#[from] BackstepError),
    /// Settings that do not fit the model.
    #[error("{0}")]
    Settings(String),
}

/// The controller, as CAS expressions in the states.
#[derive(Clone, Debug)]
pub struct Controller {
    /// The certificate `Psi(x)`.
    pub certificate: Id,
    /// The chain coordinates, chain-major.
    pub eta: Vec<Id>,
    /// `v(eta(x))`.
    pub v: Vec<Id>,
    /// `u(x) = A(x)^{-1} (v(eta(x)) - alpha(x))`.
    pub u: Vec<Id>,
}

/// Everything a synthesis produced.
pub struct Synthesis {
    /// The expression arena all ids refer to.
    pub cas: Cas,
    /// Relative degree, `A`, `alpha` and the sets.
    pub analysis: Analysis,
    /// The function that guides: `psi`, or the model's guide.
    pub guiding: Poly,
    /// Name of the guiding function (`psi` or the guide's name).
    pub guiding_name: String,
    /// The guide's certification, when the model has one.
    pub guide: Option<GuideCheck>,
    /// Share of the safe set the guide covers (1 without a guide).
    pub coverage: Option<f64>,
    /// The obstruction search on the guiding function.
    pub obstructions: Obstructions,
    /// The automatic guide search, when it ran.
    pub search: Option<GuideSearchResult>,
    /// The obstructions of the safe set's own `psi`, which a guide works around
    /// (the same as `obstructions` when `psi` itself guides).
    pub psi_obstructions: Obstructions,
    /// The box in the outputs used for scaling and searches.
    pub region: OutputBox,
    /// The exact change of variables of the SOS programs.
    pub scaling: Scaling,
    /// Step one, when it ran.
    pub k1: Option<K1Result>,
    /// The backstepping design, when it ran.
    pub design: Option<Design>,
    /// Backstepping result, when it ran.
    pub backstep: Option<Backstepping>,
    /// The controller, when there is one.
    pub controller: Option<Controller>,
    /// The partial operations of the model and the law, each decided on
    /// the certified set (empty without a controller).
    pub domain: Vec<crate::domain::DomainCondition>,
    /// The internal dynamics, when the relative degrees sum to less than
    /// the number of states: what the certificate does not cover.
    pub internal: Option<crate::internal::InternalDynamics>,
    /// Exactly certified end to end.
    pub certified: bool,
    /// Why not certified.
    pub reason: Option<String>,
    /// Stage times.
    pub times: StageTimes,
}

pub(crate) fn gains(
    g: Option<&Gains>,
    default: &str,
    gamma: &[u32],
    what: &str,
) -> Result<Vec<Vec<Q>>, SynthError> {
    let default = q_parse(default).expect("default gain parses");
    match g {
        None => Ok(gamma
            .iter()
            .map(|&g| vec![default.clone(); g.saturating_sub(1) as usize])
            .collect()),
        Some(Gains::Uniform(v)) => Ok(gamma
            .iter()
            .map(|&g| vec![v.clone(); g.saturating_sub(1) as usize])
            .collect()),
        Some(Gains::PerChain(lists)) => {
            if lists.len() != gamma.len() {
                return Err(SynthError::Settings(format!(
                    "{what} gives {} chains, but the system has {} outputs",
                    lists.len(),
                    gamma.len()
                )));
            }
            for (i, (l, &g)) in lists.iter().zip(gamma).enumerate() {
                if l.len() != g.saturating_sub(1) as usize {
                    return Err(SynthError::Settings(format!(
                        "{what} for chain {} gives {} levels, but its relative degree {g} needs {}",
                        i + 1,
                        l.len(),
                        g.saturating_sub(1)
                    )));
                }
            }
            Ok(lists.clone())
        }
    }
}

/// The `k1` that backstepping uses and its rate: the certified ones times
/// the model's `k1_scale` `s`. For `s > 0` the same certificate proves
/// `grad psi . (s k1) >= (s lambda) psi` wherever it proves the unscaled
/// condition, so nothing is re-solved.
pub(crate) fn scaled_k1(model: &Model, lambda: &Q, k1: &[Poly]) -> (Q, Vec<Poly>) {
    match &model.synthesis.k1_scale {
        Some(s) => (lambda * s, k1.iter().map(|p| p.scale(s)).collect()),
        None => (lambda.clone(), k1.to_vec()),
    }
}

/// The backstepping gains `kappa`: the paper's `lambda/2`, or the model's
/// (default [`DEFAULT_KAPPA`], clipped to `lambda/2`).
pub(crate) fn kappa_of(
    model: &Model,
    gamma: &[u32],
    lambda: &Q,
    paper: bool,
) -> Result<Vec<Vec<Q>>, SynthError> {
    let half = lambda / Q::from_integer(2.into());
    if paper {
        return Ok(gamma
            .iter()
            .map(|&g| vec![half.clone(); g.saturating_sub(1) as usize])
            .collect());
    }
    let mut k = gains(
        model.synthesis.kappa.as_ref(),
        DEFAULT_KAPPA,
        gamma,
        "kappa",
    )?;
    // kappa above lambda/2 breaks the certificate; the model's value is
    // validated by the backstepping, a default is clipped to lambda/2.
    if model.synthesis.kappa.is_none() {
        for v in k.iter_mut().flatten() {
            if *v > half {
                *v = half.clone();
            }
        }
    }
    Ok(k)
}

/// The output box of the model, or a box around the target and the origin.
pub(crate) fn region_of(model: &Model, m: usize) -> (OutputBox, Vec<Q>, Vec<Q>) {
    match &model.synthesis.simulation.output_box {
        Some(b) if b.len() == m => {
            let lo: Vec<Q> = b.iter().map(|p| p.0.clone()).collect();
            let hi: Vec<Q> = b.iter().map(|p| p.1.clone()).collect();
            let f = |v: &[Q]| v.iter().map(|q| q.to_f64().unwrap_or(0.0)).collect();
            (
                OutputBox {
                    lo: f(&lo),
                    hi: f(&hi),
                },
                lo,
                hi,
            )
        }
        _ => {
            let lo = vec![Q::from_integer((-10).into()); m];
            let hi = vec![Q::from_integer(10.into()); m];
            (
                OutputBox {
                    lo: vec![-10.0; m],
                    hi: vec![10.0; m],
                },
                lo,
                hi,
            )
        }
    }
}

/// Runs the whole synthesis on a validated model.
pub fn synthesize(model: &Model, cfg: &SynthConfig) -> Result<Synthesis, SynthError> {
    let mut times = StageTimes::default();
    let t = Instant::now();
    let mut cas = Cas::new();
    let analysis = rasp_cas::analyse(model, &mut cas).map_err(SynthError::Cas)?;
    times.cas = t.elapsed();
    let m = analysis.outputs.len();
    let (region, lo, hi) = region_of(model, m);
    let scaling = Scaling::from_box(&lo, &hi);

    let (mut guiding, mut guiding_name) = match (&analysis.guide, &model.guide) {
        (Some(g), Some(gd)) => (g.clone(), gd.name.clone()),
        _ => (analysis.psi.clone(), model.safe.name.clone()),
    };
    let mut reason: Option<String> = None;
    let mut guide = None;
    let mut cover = Some(1.0);
    if let Some(g) = &analysis.guide {
        let check = check_guide(
            &analysis.psi,
            g,
            &analysis.phi,
            &analysis.domain,
            &scaling,
            (&region.lo, &region.hi),
        )
        .map_err(|error| SynthError::Solver {
            stage: "the guide containment check",
            error,
        })?;
        times.guide = check.time;
        if let Some(f) = check.failure() {
            reason = Some(f);
        }
        cover = coverage(
            &analysis.psi,
            g,
            &analysis.domain,
            (&region.lo, &region.hi),
            COVERAGE_SAMPLES,
            COVERAGE_SEED,
        );
        guide = Some(check);
    }

    let t = Instant::now();
    let mut obstructions = find_obstructions(&guiding, &analysis.phi, &analysis.domain, &region);
    times.obstruction = t.elapsed();
    // A target outside the safe set, not the critical point, is then the
    // cause, and no guide can repair it.
    let target_problem = analysis.system.warnings.iter().find(|w| {
        matches!(
            w,
            rasp_cas::CasWarning::TargetDisjoint { .. } | rasp_cas::CasWarning::EmptyTarget { .. }
        )
    });
    if obstructions.blocks() && reason.is_none() {
        reason = Some(match target_problem {
            Some(w) => w.to_string(),
            None => describe_obstruction(&obstructions, &guiding_name),
        });
    }

    // The automatic guide search, when asked for and psi cannot guide.
    let mut search = None;
    if cfg.search_guide && analysis.guide.is_none() && reason.is_some() && target_problem.is_none()
    {
        let t = Instant::now();
        let settings = model.synthesis.search.clone().unwrap_or_default();
        let defaults = GuideSearchOptions::default();
        let opts = GuideSearchOptions {
            degree: settings.degree.unwrap_or(defaults.degree),
            iterations: settings.iterations.unwrap_or(defaults.iterations),
            progress: cfg.progress,
            ..defaults
        };
        let problem = GuideSearchProblem {
            psi: analysis.psi.clone(),
            phi: analysis.phi.clone(),
            domain: analysis.domain.clone(),
            region: region.clone(),
            scaling: scaling.clone(),
            k1_degree: model.synthesis.k1_degree.unwrap_or(DEFAULT_K1_DEGREE),
            multiplier_degree: model.synthesis.multiplier_degree,
            lambda: model.synthesis.lambda.clone(),
        };
        let found = search_guide(&problem, &opts).map_err(|error| SynthError::Solver {
            stage: "the guide search",
            error,
        })?;
        times.guide = t.elapsed();
        if found.certified && !found.psi_guides {
            // The normal pipeline runs again on the found guide: its
            // containment and k1 are certified afresh below.
            let check = check_guide(
                &analysis.psi,
                &found.guide,
                &analysis.phi,
                &analysis.domain,
                &scaling,
                (&region.lo, &region.hi),
            )
            .map_err(|error| SynthError::Solver {
                stage: "the guide containment check",
                error,
            })?;
            reason = check.failure();
            cover = Some(found.coverage);
            guiding = found.guide.clone();
            guiding_name = "psi_g".into();
            guide = Some(check);
            obstructions = find_obstructions(&guiding, &analysis.phi, &analysis.domain, &region);
            if obstructions.blocks() && reason.is_none() {
                reason = Some(describe_obstruction(&obstructions, &guiding_name));
            }
        } else if let Some(r) = &mut reason {
            r.push_str(&format!(
                "; the guide search found no certified guide ({})",
                found.failure.as_deref().unwrap_or("no iterate certified")
            ));
        }
        search = Some(found);
    }

    let gamma = analysis.system.gamma.clone();
    let lambda_given = model.synthesis.lambda.clone();
    let problem = K1Problem {
        psi: guiding.clone(),
        phi: analysis.phi.clone(),
        domain: analysis.domain.clone(),
        scaling: scaling.clone(),
        k1_degree: model.synthesis.k1_degree.unwrap_or(DEFAULT_K1_DEGREE),
        multiplier_degree: model.synthesis.multiplier_degree,
    };
    let mut k1 = None;
    // No SDP runs when the obstruction already rules out every k1, unless the
    // user asks for the paper's (uncertified) controller.
    let blocked = reason.is_some();
    if !blocked || cfg.allow_uncertified {
        let form = if blocked { K1Form::Paper } else { cfg.form };
        let opts = K1Options {
            form,
            lambda: lambda_given.clone(),
            sdp_form: cfg.sdp_form,
            progress: cfg.sdp_progress.clone(),
            ..K1Options::default()
        };
        // Without a degree in the model, the lowest degree that certifies:
        // many decoupled outputs then stay small programs.
        let degrees: Vec<u32> = match model.synthesis.k1_degree {
            Some(d) => vec![d],
            None => (1..=DEFAULT_K1_DEGREE).collect(),
        };
        let mut problem = problem;
        for (i, &d) in degrees.iter().enumerate() {
            problem.k1_degree = d;
            let r = solve_k1(&problem, &opts).map_err(|error| SynthError::Solver {
                stage: "step one (the SOS program for k1)",
                error,
            })?;
            times.sos_setup += r.stats.setup;
            times.sos_solve += r.stats.solve;
            times.certification += r.stats.certify;
            let done = matches!(r.verdict, K1Verdict::Certified(_)) || i + 1 == degrees.len();
            k1 = Some(r);
            if done {
                break;
            }
        }
        reason = reason.or_else(|| k1.as_ref().and_then(|r| r.verdict.failure()));
    }

    let mut design = None;
    let mut bs = None;
    let mut controller = None;
    let usable = k1
        .as_ref()
        .is_some_and(|r| !matches!(r.verdict, K1Verdict::Infeasible { .. }));
    if usable && (reason.is_none() || cfg.allow_uncertified) {
        let r = k1.as_ref().expect("usable k1");
        let t = Instant::now();
        let (lambda, k1_used) = scaled_k1(model, &r.lambda, &r.k1);
        let mu = gains(model.synthesis.mu.as_ref(), DEFAULT_MU, &gamma, "mu")?;
        let kappa = kappa_of(model, &gamma, &lambda, cfg.paper_kappa)?;
        let d = Design {
            chains: Chains::new(&gamma.iter().map(|&g| g as usize).collect::<Vec<_>>()),
            psi: guiding.clone(),
            k1: k1_used,
            lambda,
            mu,
            kappa,
        };
        let b = backstep(&d)?;
        times.backstepping = t.elapsed();
        let t = Instant::now();
        controller = Some(build_controller(&mut cas, &analysis, &b));
        times.controller = t.elapsed();
        design = Some(d);
        bs = Some(b);
    }
    // With a guide, say what it works around: the obstructions of psi itself.
    let psi_obstructions = if guide.is_some() {
        let t = Instant::now();
        let o = find_obstructions(&analysis.psi, &analysis.phi, &analysis.domain, &region);
        times.obstruction += t.elapsed();
        o
    } else {
        obstructions.clone()
    };
    // The identity is formal: where a sqrt, log or division is undefined
    // on the certified set, it proves nothing there.
    let mut domain = Vec::new();
    if let Some(c) = &controller {
        let t = Instant::now();
        domain = crate::domain::check_domain(&mut cas, model, &analysis, &guiding, c.certificate);
        times.domain = t.elapsed();
        if reason.is_none() {
            reason =
                crate::domain::failure(&domain, &cas, &analysis.system.states, guide.is_some());
        }
    }
    let internal = crate::internal::internal_dynamics(&mut cas, &analysis, &guiding);
    let certified = reason.is_none()
        && k1
            .as_ref()
            .is_some_and(|r| matches!(r.verdict, K1Verdict::Certified(_)))
        && bs.is_some();
    if !certified && reason.is_none() {
        reason = Some("no controller was produced".into());
    }
    Ok(Synthesis {
        cas,
        analysis,
        guiding,
        guiding_name,
        guide,
        coverage: cover,
        obstructions,
        search,
        psi_obstructions,
        region,
        scaling,
        k1,
        design,
        backstep: bs,
        controller,
        domain,
        internal,
        certified,
        reason,
        times,
    })
}

/// `Psi(x)`, `v(eta(x))` and `u(x)` as expressions in the states.
pub(crate) fn build_controller(cas: &mut Cas, analysis: &Analysis, b: &Backstepping) -> Controller {
    let eta: Vec<Id> = analysis.system.eta.iter().flatten().copied().collect();
    let certificate = cas.from_poly(&b.certificate, &eta);
    let v: Vec<Id> = b.v.iter().map(|p| cas.from_poly(p, &eta)).collect();
    let rhs: Vec<Id> = v
        .iter()
        .zip(&analysis.system.alpha)
        .map(|(&vi, &ai)| cas.sub(vi, ai))
        .collect();
    // A is nonsingular as a matrix of expressions (the analysis checked
    // det A is not identically zero), so the symbolic solve exists.
    let u = cas
        .solve(&analysis.system.a, &rhs)
        .unwrap_or_else(|_| rhs.clone());
    Controller {
        certificate,
        eta,
        v,
        u,
    }
}

/// A sentence for the first obstruction found.
pub fn describe_obstruction(o: &Obstructions, name: &str) -> String {
    let fmt = |y: &[f64]| {
        y.iter()
            .map(|v| format!("{v:.4}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    if let Some(p) = o.critical_points.first() {
        let at = match &p.exact {
            Some(q) => format!("exactly ({})", q.join(", ")),
            None => format!("({})", fmt(&p.y)),
        };
        return format!(
            "{name} has a {} at y = {at} with {name} = {:.4} > 0 and phi = {:.4} >= 0, outside the target: there grad {name} = 0, so grad {name} . k1 >= lambda {name} fails for every k1 and lambda > 0. \
             Add a guide (`guide psi_g = ...`, a polynomial whose positive set lies inside the safe set, meets the target and has no critical point outside it), or search for one with --search-guide",
            p.kind, p.psi, p.phi
        );
    }
    if let Some(u) = &o.unbounded {
        return format!(
            "the safe set is unbounded within the domain (for example y = ({}) has {name} = {:.4e} > 0), so the exponential argument gives no reach guarantee; add a guide with a bounded positive set",
            fmt(&u.y),
            u.psi
        );
    }
    String::new()
}
