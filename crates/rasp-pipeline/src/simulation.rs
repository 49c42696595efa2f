//! The closed-loop simulation of a run: its settings from the model, the
//! Monte Carlo counts, and the plots as files in memory.

use crate::closed_loop::Loop;
use crate::deployment;
use crate::error::PipelineError;
use crate::law::prepare;
use crate::observer::{Observer, Stage, stage};
use crate::synthesis::Run;
use num_traits::ToPrimitive;
use rasp_backstep::{Design, backstep};
use rasp_poly::Q;
use rasp_sim::{
    ClosedLoop, FigureFile, PlotError, PlotOptions, Samples, SimConfig, SliceCertificate, Summary,
    certificate_files, output_plane_files, simulate, simulate_from, slices_files,
};
use serde_json::json;

/// Seed of the default simulation.
pub const DEFAULT_SEED: u64 = 1;
/// Samples of the simulation `rasp synth` runs (the model's `samples`, else this).
pub const SYNTH_SAMPLES: usize = 100;

/// How far, in half-widths of the initial box (at least one unit), a state
/// outside the chains may move from the box's centre in simulation before
/// its dynamics count as unbounded.
pub const INTERNAL_BLOWUP: f64 = 100.0;

/// The internal dynamics are unbounded in simulation: a state outside the
/// chains went [`INTERNAL_BLOWUP`] half-widths from its initial box.
pub(crate) fn internal_blowup(
    run: &Run,
    cfg: &SimConfig,
    summary: &rasp_sim::Summary,
) -> Option<String> {
    outside_chains(run, summary)
        .into_iter()
        .find_map(|(k, name, (lo, hi))| {
            let (a, b) = cfg.bounds[k];
            let (c, w) = ((a + b) / 2.0, ((b - a) / 2.0).max(1.0));
            let far = (lo - c).abs().max((hi - c).abs());
            (far > INTERNAL_BLOWUP * w || !far.is_finite()).then(|| {
                format!(
                    "the internal dynamics are unbounded in simulation: {name} reached [{lo:.4e}, {hi:.4e}] from the box [{a}, {b}], more than {INTERNAL_BLOWUP} half-widths away"
                )
            })
        })
}

fn sim_error(e: impl std::fmt::Display) -> PipelineError {
    PipelineError::Simulation(e.to_string())
}

/// The simulation's count of trajectories whose inputs left the limits.
pub fn limit_violations(sim: &serde_json::Value) -> u64 {
    sim["limit_violations"].as_u64().unwrap_or(0)
}

/// Whether every trajectory reached the target, with no safe-set exit, no
/// singular stop, no non-finite state, no time-out and the certificate intact.
pub fn clean(summary: &Summary) -> bool {
    summary.all_reached() && summary.left_safe_set == 0
}

/// The simulation counts in one line.
pub fn summary_line(s: &Summary) -> String {
    format!(
        "{} trajectories (seed {}): {} reached the target, {} left the safe set, {} singular, {} non-finite, {} timed out, {} stalled or out of steps, {} certificate violations; max |u| {:.3e}",
        s.samples,
        s.seed,
        s.reached,
        s.left_safe_set,
        s.singular,
        s.non_finite,
        s.timed_out,
        s.stalled + s.step_limit,
        s.certificate_violations,
        s.max_abs_u
    )
}

/// Simulation settings from the model (box, horizon, samples) with
/// `samples` first and `default_samples` as fallback; `None` without a
/// `simulate { box }`. No progress bar (`progress` is false).
pub fn sim_config(
    run: &Run,
    samples: Option<usize>,
    seed: u64,
    default_samples: usize,
) -> Option<SimConfig> {
    let sim = &run.loaded.model.synthesis.simulation;
    let bounds: Vec<(f64, f64)> = sim
        .initial_box
        .as_ref()?
        .iter()
        .map(|(l, h)| (l.to_f64().unwrap_or(0.0), h.to_f64().unwrap_or(0.0)))
        .collect();
    let mut cfg = SimConfig::new(bounds);
    cfg.samples = samples
        .or(sim.samples.map(|s| s as usize))
        .unwrap_or(default_samples);
    cfg.seed = seed;
    if let Some(h) = &sim.horizon {
        cfg.horizon = h.to_f64().unwrap_or(cfg.horizon);
    }
    // Rejection sampling into C_Psi can accept very few box points (C_Psi is
    // thin in the velocity directions); the acceptance rate is reported.
    cfg.max_attempts = cfg
        .samples
        .saturating_mul(20_000)
        .clamp(100_000, 20_000_000);
    Some(cfg)
}

/// What one simulation produced: its counts, their JSON (the report's
/// `"simulation"` entry) and the plots' files when they were asked for.
pub struct Simulated {
    /// The counts.
    pub summary: Summary,
    /// The counts as JSON, with the plots' names and the limit violations.
    pub json: serde_json::Value,
    /// The plots' SVG and PNG files (empty without `plots`).
    pub plots: Vec<FigureFile>,
}

/// Simulates, and plots when `plots` is set.
/// Initial states, when given, are used as they are (the certified level
/// set's); the trajectories whose inputs leave the model's limits are counted.
pub fn simulate_and_plot(
    run: &Run,
    closed: &Loop,
    cfg: &SimConfig,
    plots: bool,
    initial: Option<Vec<Vec<f64>>>,
) -> Result<Simulated, PipelineError> {
    let from_level = initial.is_some();
    let result = match initial {
        Some(states) => {
            let attempts = states.len();
            simulate_from(closed, cfg, Samples { states, attempts }).map_err(sim_error)?
        }
        None => simulate(closed, cfg).map_err(sim_error)?,
    };
    let mut summary = serde_json::to_value(&result.summary).map_err(sim_error)?;
    if from_level {
        summary["initial_states"] =
            json!("sampled uniformly from the certified level set S_c outside the target");
    }
    if let Some(h) = cfg.period {
        summary["period"] = json!(h);
    }
    if let Some(d) = &cfg.disturbance {
        summary["disturbance"] = json!(d);
    }
    let limits = &run.loaded.model.input_limits;
    if limits.iter().any(Option::is_some) {
        let outside = |t: &rasp_sim::Trajectory| {
            t.input_range.iter().zip(limits).any(|(r, l)| {
                l.as_ref().is_some_and(|(lo, hi)| {
                    r.0 < lo.to_f64().unwrap_or(f64::NAN) || r.1 > hi.to_f64().unwrap_or(f64::NAN)
                })
            })
        };
        summary["limit_violations"] =
            json!(result.trajectories.iter().filter(|t| outside(t)).count());
    }
    if !plots {
        return Ok(Simulated {
            summary: result.summary,
            json: summary,
            plots: Vec::new(),
        });
    }
    let m = closed.ny();
    let region = &run.synthesis.region;
    let opts = PlotOptions {
        system_name: Some(run.loaded.model.name.clone()),
        window: (m == 2).then(|| [(region.lo[0], region.hi[0]), (region.lo[1], region.hi[1])]),
        ..PlotOptions::default()
    };
    let mut plots = Vec::new();
    let mut problems = Vec::new();
    // A plot that cannot be drawn (no accepted sample, say) is reported, not
    // fatal: the controller and its certificate do not depend on it.
    let mut keep = |r: Result<Vec<FigureFile>, String>| match r {
        Ok(p) => plots.extend(p),
        Err(e) => problems.push(e),
    };
    if m == 2 {
        keep(output_plane_files(closed, &result, &opts).map_err(|e| e.to_string()));
        keep(slices(run, closed, &opts).map_err(|e| e.to_string()));
    }
    keep(certificate_files(&result, &opts).map_err(|e| e.to_string()));
    summary["plots"] = json!(plots.iter().map(|p| p.name.clone()).collect::<Vec<_>>());
    if !problems.is_empty() {
        summary["plot_problems"] = json!(problems);
    }
    Ok(Simulated {
        summary: result.summary,
        json: summary,
        plots,
    })
}

/// What `rasp simulate` asks for beyond the model's `simulate` block.
#[derive(Clone, Debug)]
pub struct SimulateOptions {
    /// Trajectories (default `None`: the model's `samples`, else 1000).
    pub samples: Option<usize>,
    /// Seed of the sampler (default 1).
    pub seed: u64,
    /// Sampled-data control: `u` held over each period (default `None`:
    /// continuous).
    pub period: Option<f64>,
    /// How to drive the model's disturbances (default `None`: not at all).
    pub disturbance: Option<rasp_sim::DisturbanceMode>,
    /// Time each random disturbance value is held (default 0.1).
    pub disturbance_hold: f64,
    /// Prove a level set and start there even without limits or
    /// disturbances (default `false`).
    pub deploy: bool,
    /// Boxes per decision of the level search (default `None`).
    pub decision_boxes: Option<usize>,
    /// Draw the plots (default `false`).
    pub plots: bool,
    /// Let the simulator draw its progress bar on stderr (default `false`).
    pub progress: bool,
}

impl Default for SimulateOptions {
    fn default() -> SimulateOptions {
        SimulateOptions {
            samples: None,
            seed: DEFAULT_SEED,
            period: None,
            disturbance: None,
            disturbance_hold: 0.1,
            deploy: false,
            decision_boxes: None,
            plots: false,
            progress: false,
        }
    }
}

/// Simulates the controller of a synthesised run as `rasp simulate`
/// does: checked in floating point, from the certified level set when
/// the model has limits or disturbances (or `deploy` asks), held over a
/// period and disturbed when asked. `None` in the second place: there is
/// no controller to simulate (the run says why).
pub fn simulate_run(
    mut run: Run,
    opts: &SimulateOptions,
    observer: &mut dyn Observer,
) -> Result<(Run, Option<Simulated>), PipelineError> {
    let Some(mut cfg) = sim_config(&run, opts.samples, opts.seed, 1000) else {
        return Err(PipelineError::NoSimulationBox);
    };
    cfg.progress = opts.progress;
    let Some(closed) = stage(observer, Stage::FloatCheck, || {
        prepare(&mut run, Some(&cfg))
    }) else {
        return Ok((run, None));
    };
    // With declared input limits (or `--deploy`) the trajectories start in
    // the certified level set S_c, where the bounds are proven.
    let initial = deployment::wanted(&run, opts.deploy)
        .then(|| {
            stage(observer, Stage::Deployment, || {
                let n = deployment::SAMPLED_STATES;
                deployment::analyse(&mut run, &closed, Some(&cfg), n, opts.decision_boxes)
            })
        })
        .flatten()
        .map(|d| d.initial_states(cfg.samples));
    cfg.period = opts.period;
    if let Some(mode) = opts.disturbance {
        let bounds = crate::disturbance::simulated_box(&run).map_err(PipelineError::Disturbance)?;
        cfg.disturbance = Some(rasp_sim::DisturbanceDrive {
            mode,
            bounds,
            hold: opts.disturbance_hold,
        });
        // Under a certified bound the certificate keeps half its rate.
        cfg.rate_share = 0.5;
    }
    let simulated = stage(observer, Stage::Simulation, || {
        simulate_and_plot(&run, &closed, &cfg, opts.plots, initial)
    })?;
    Ok((run, Some(simulated)))
}

/// The simulation's counts as `rasp simulate` prints them: `json` is the
/// report of the simulation of `run` whose counts are `summary`.
pub fn simulation_text(run: &Run, json: &serde_json::Value, summary: &Summary) -> String {
    use std::fmt::Write as _;
    let mut out = String::new();
    let get = |k: &str| json.get(k).map(|v| v.to_string()).unwrap_or_default();
    let _ = writeln!(
        out,
        "{}: {} trajectories (seed {}, acceptance rate {})",
        run.loaded.path,
        get("samples"),
        get("seed"),
        get("acceptance_rate")
    );
    for k in [
        "reached",
        "left_safe_set",
        "singular",
        "timed_out",
        "non_finite",
        "step_limit",
        "stalled",
        "certificate_violations",
        "min_psi_margin",
        "max_abs_u",
        "limit_violations",
        "mean_time_to_target",
        "period",
        "disturbance",
    ] {
        let _ = writeln!(out, "  {k:<24} {}", get(k));
    }
    for (_, name, (lo, hi)) in outside_chains(run, summary) {
        let _ = writeln!(
            out,
            "  range of {name} (outside the chains) [{lo:.6e}, {hi:.6e}]"
        );
    }
    out
}

/// The range along the trajectories of each state outside the chains, with
/// the state's index: the internal dynamics the certificate says nothing
/// about.
pub(crate) fn outside_chains(run: &Run, summary: &Summary) -> Vec<(usize, String, (f64, f64))> {
    let a = &run.synthesis.analysis.system;
    let outside: Vec<&String> = a
        .warnings
        .iter()
        .flat_map(|w| match w {
            rasp_cas::CasWarning::InternalDynamics { outside, .. } => outside.iter().collect(),
            _ => Vec::new(),
        })
        .collect();
    run.loaded
        .model
        .states
        .iter()
        .zip(summary.state_ranges.iter().copied())
        .enumerate()
        .filter(|(_, (s, _))| outside.contains(&&s.name))
        .map(|(k, (s, range))| (k, s.name.clone(), range))
        .collect()
}

/// A certificate on states, shareable across the plotting threads.
type CertificateFn<'a> = dyn Fn(&[f64]) -> f64 + Sync + 'a;

/// `C_Psi` on the slice where every non-output coordinate is zero, for several `mu`.
fn slices(run: &Run, closed: &Loop, opts: &PlotOptions) -> Result<Vec<FigureFile>, PlotError> {
    let s = &run.synthesis;
    let (Some(design), Some(map)) = (s.design.as_ref(), SliceMap::new(run, closed)) else {
        return Ok(Vec::new());
    };
    let mut certs = Vec::new();
    for factor in ["1/4", "1", "4", "16"] {
        let f = rasp_poly::q_parse(factor).expect("factor");
        let d = Design {
            mu: design
                .mu
                .iter()
                .map(|l| l.iter().map(|m| m * &f).collect())
                .collect(),
            ..design.clone()
        };
        let Ok(b) = backstep(&d) else { continue };
        let mu0 =
            d.mu.iter()
                .flatten()
                .next()
                .cloned()
                .unwrap_or_else(|| Q::from_integer(1.into()));
        certs.push((mu0.to_f64().unwrap_or(f64::NAN), b.certificate));
    }
    let law = closed.law();
    let fns: Vec<Box<CertificateFn<'_>>> = certs
        .iter()
        .map(|(_, c)| {
            let c = c.clone();
            Box::new(move |x: &[f64]| {
                let mut eta = vec![0.0; law.neta()];
                law.eta(x, &mut eta);
                c.eval_f64(&eta)
            }) as Box<CertificateFn<'_>>
        })
        .collect();
    let list: Vec<SliceCertificate> = certs
        .iter()
        .zip(&fns)
        .map(|((mu, _), f)| SliceCertificate {
            mu: *mu,
            certificate: f.as_ref(),
        })
        .collect();
    let slice = |y: &[f64], x: &mut [f64]| map.state_at(closed, y, x);
    slices_files(closed, &slice, &list, opts)
}

/// Maps a point of the output plane to the state with the same outputs and
/// every other coordinate zero (by Newton on the output map, started from
/// the sampling box's centre, when the outputs are not states themselves).
struct SliceMap {
    coords: Vec<usize>,
    start: Vec<f64>,
}

impl SliceMap {
    fn new(run: &Run, closed: &Loop) -> Option<SliceMap> {
        let a = &run.synthesis.analysis.system;
        let cas = &run.synthesis.cas;
        let coords: Vec<usize> = (0..a.states.len())
            .filter(|&k| a.h.iter().any(|&h| cas.depends_on(h, &[a.states[k]])))
            .collect();
        if coords.len() != closed.ny() {
            return None;
        }
        let bx = run.loaded.model.synthesis.simulation.initial_box.as_ref()?;
        let start = coords
            .iter()
            .map(|&k| 0.5 * (bx[k].0.to_f64().unwrap_or(0.0) + bx[k].1.to_f64().unwrap_or(0.0)))
            .collect();
        Some(SliceMap { coords, start })
    }

    fn state_at(&self, closed: &Loop, y: &[f64], x: &mut [f64]) {
        x.iter_mut().for_each(|v| *v = 0.0);
        let m = self.coords.len();
        let mut q = self.start.clone();
        let mut out = vec![0.0; m];
        let eval = |q: &[f64], x: &mut [f64], out: &mut [f64]| {
            for (k, &c) in self.coords.iter().enumerate() {
                x[c] = q[k];
            }
            closed.outputs(x, out);
        };
        for _ in 0..30 {
            eval(&q, x, &mut out);
            let r: Vec<f64> = out.iter().zip(y).map(|(o, t)| o - t).collect();
            if r.iter().map(|v| v * v).sum::<f64>().sqrt() < 1e-12 {
                return;
            }
            let mut jac = nalgebra::DMatrix::zeros(m, m);
            for j in 0..m {
                let mut qp = q.clone();
                let h = 1e-7 * (1.0 + q[j].abs());
                qp[j] += h;
                let mut op = vec![0.0; m];
                eval(&qp, x, &mut op);
                for i in 0..m {
                    jac[(i, j)] = (op[i] - out[i]) / h;
                }
            }
            let Some(step) = jac.lu().solve(&nalgebra::DVector::from_vec(r)) else {
                break;
            };
            for j in 0..m {
                q[j] -= step[j];
            }
        }
        eval(&q, x, &mut out);
        if out.iter().zip(y).any(|(o, t)| (o - t).abs() > 1e-8) {
            // Unreachable output: mark the point as outside every set.
            x.iter_mut().for_each(|v| *v = f64::NAN);
        }
    }
}
