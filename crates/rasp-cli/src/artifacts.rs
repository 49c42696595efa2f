//! What `rasp synth` produces beyond the reports: the controller, checked in
//! floating point, its sources, the closed-loop simulation and plots.

use crate::cli::SynthArgs;
use crate::closed_loop::{Loop, control_law};
use crate::float_check;
use crate::output::Outputs;
use crate::synth::Run;
use num_traits::ToPrimitive;
use rasp_backstep::{Design, backstep};
use rasp_codegen::{Certification, Lang, LoweredLaw, sources};
use rasp_poly::Q;
use rasp_sim::{
    ClosedLoop, PlotOptions, Samples, SimConfig, SliceCertificate, Summary, plot_certificate,
    plot_output_plane, plot_slices, simulate, simulate_from,
};
use serde_json::json;

/// Seed of the default simulation.
pub const DEFAULT_SEED: u64 = 1;
/// Samples of the simulation `rasp synth` runs (the model's `samples`, else this).
pub const SYNTH_SAMPLES: usize = 100;

fn io(e: impl std::fmt::Display) -> std::io::Error {
    std::io::Error::other(e.to_string())
}

/// Withdraws the certificate of a run: the proof holds, but the controller
/// does not work as certified (or adds the finding to the reason of a run
/// that was never certified).
pub fn revoke(run: &mut Run, why: String) {
    let s = &mut run.synthesis;
    let reason = match (&s.reason, s.certified) {
        (Some(r), false) => format!("{r}; also, {why}"),
        _ => why,
    };
    s.certified = false;
    s.reason = Some(reason.clone());
    run.report["certified"] = json!(false);
    run.report["reason"] = json!(reason);
    run.report["coverage"] = serde_json::Value::Null;
}

/// How far, in half-widths of the initial box (at least one unit), a state
/// outside the chains may move from the box's centre in simulation before
/// its dynamics count as unbounded.
pub const INTERNAL_BLOWUP: f64 = 100.0;

/// The internal dynamics are unbounded in simulation: a state outside the
/// chains went [`INTERNAL_BLOWUP`] half-widths from its initial box.
fn internal_blowup(run: &Run, cfg: &SimConfig, summary: &rasp_sim::Summary) -> Option<String> {
    let internal = run.synthesis.internal.as_ref()?;
    let states = &run.loaded.model.states;
    states
        .iter()
        .zip(&summary.state_ranges)
        .zip(&cfg.bounds)
        .filter(|((s, _), _)| internal.states.contains(&s.name))
        .find_map(|((s, &(lo, hi)), &(a, b))| {
            let (c, w) = ((a + b) / 2.0, ((b - a) / 2.0).max(1.0));
            let far = (lo - c).abs().max((hi - c).abs());
            (far > INTERNAL_BLOWUP * w || !far.is_finite()).then(|| {
                format!(
                    "the internal dynamics are unbounded in simulation: {} reached [{lo:.4e}, {hi:.4e}] from the box [{a}, {b}], more than {INTERNAL_BLOWUP} half-widths away",
                    s.name
                )
            })
        })
}

/// Lowers the law of a run, if it has one.
pub fn lowered(run: &Run) -> Result<Option<LoweredLaw>, rasp_codegen::CodegenError> {
    control_law(&run.synthesis, &run.loaded.model.name, &run.loaded.path)
        .map(|law| LoweredLaw::new(&law))
        .transpose()
}

/// The run's controller as a closed loop, checked in floating point at
/// sampled states when the model has a simulation box; `None` without a
/// controller or when it cannot be lowered (the run is then revoked).
pub fn prepare(run: &mut Run, cfg: Option<&SimConfig>) -> Option<Loop> {
    let law = match lowered(run) {
        Ok(Some(l)) => l,
        Ok(None) => return None,
        Err(e) => {
            revoke(run, format!("code generation failed: {e}"));
            return None;
        }
    };
    let closed = match Loop::new(&mut run.synthesis, law) {
        Ok(c) => c,
        Err(e) => {
            revoke(run, format!("the closed loop cannot be lowered: {e}"));
            return None;
        }
    };
    if let Some(cfg) = cfg {
        let fc = float_check::check(&closed, cfg);
        run.report["floating_point_check"] = json!(fc);
        if let Some(why) = fc.problem() {
            revoke(run, why);
        }
    }
    Some(closed)
}

/// The lowered law, its header stating the run's final verdict.
pub fn final_law(run: &Run, closed: &Loop) -> LoweredLaw {
    let mut law = closed.law().clone();
    if !run.synthesis.certified {
        law.set_certification(Certification::NotCertified {
            reason: run.synthesis.reason.clone().unwrap_or_default(),
        });
    }
    law
}

/// Writes the C and Rust sources of the law into `outputs`.
pub fn write_sources(
    law: &LoweredLaw,
    outputs: &Outputs,
    langs: &[Lang],
) -> std::io::Result<Vec<String>> {
    let mut names = Vec::new();
    for &lang in langs {
        for (name, text) in sources(law, lang) {
            outputs.write(&name, text)?;
            names.push(name);
        }
    }
    Ok(names)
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

/// Simulation settings from the model (box, horizon, samples) with `samples` as fallback.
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
    cfg.progress = std::io::IsTerminal::is_terminal(&std::io::stderr());
    Some(cfg)
}

/// Simulates, and plots into `outputs` when given.
/// Initial states, when given, are used as they are (the certified level
/// set's); the trajectories whose inputs leave the model's limits are counted.
pub fn simulate_and_plot(
    run: &Run,
    closed: &Loop,
    cfg: &SimConfig,
    outputs: Option<&Outputs>,
    initial: Option<Vec<Vec<f64>>>,
) -> std::io::Result<(Summary, serde_json::Value)> {
    let from_level = initial.is_some();
    let result = match initial {
        Some(states) => {
            let attempts = states.len();
            simulate_from(closed, cfg, Samples { states, attempts }).map_err(io)?
        }
        None => simulate(closed, cfg).map_err(io)?,
    };
    let mut summary = serde_json::to_value(&result.summary).map_err(io)?;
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
    let Some(outputs) = outputs else {
        return Ok((result.summary, summary));
    };
    let m = closed.ny();
    let region = &run.synthesis.region;
    let opts = PlotOptions {
        system_name: Some(run.loaded.model.name.clone()),
        window: (m == 2).then(|| [(region.lo[0], region.hi[0]), (region.lo[1], region.hi[1])]),
        ..PlotOptions::default()
    };
    let dir = outputs.dir();
    let mut plots = Vec::new();
    let mut problems = Vec::new();
    // A plot that cannot be drawn (no accepted sample, say) is reported, not
    // fatal: the controller and its certificate do not depend on it.
    let mut keep = |r: Result<Vec<std::path::PathBuf>, String>| match r {
        Ok(p) => plots.extend(p),
        Err(e) => problems.push(e),
    };
    if m == 2 {
        keep(plot_output_plane(closed, &result, &opts, dir).map_err(|e| e.to_string()));
        keep(slices(run, closed, &opts, dir).map_err(|e| e.to_string()));
    }
    keep(plot_certificate(&result, &opts, dir).map_err(|e| e.to_string()));
    summary["plots"] = json!(
        plots
            .iter()
            .filter_map(|p| p.file_name().and_then(|n| n.to_str()).map(String::from))
            .collect::<Vec<_>>()
    );
    if !problems.is_empty() {
        summary["plot_problems"] = json!(problems);
    }
    Ok((result.summary, summary))
}

/// A certificate on states, shareable across the plotting threads.
type CertificateFn<'a> = dyn Fn(&[f64]) -> f64 + Sync + 'a;

/// `C_Psi` on the slice where every non-output coordinate is zero, for several `mu`.
fn slices(
    run: &Run,
    closed: &Loop,
    opts: &PlotOptions,
    dir: &std::path::Path,
) -> std::io::Result<Vec<std::path::PathBuf>> {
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
    plot_slices(closed, &slice, &list, opts, dir).map_err(io)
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

/// Checks the controller in floating point, simulates it and writes its
/// sources and plots into `outputs`, adding their summaries to the report;
/// a failed check or an unclean simulation revokes the certificate before
/// the sources are written, so their headers tell the truth.
pub fn write_artifacts(run: &mut Run, outputs: &Outputs, args: &SynthArgs) -> std::io::Result<()> {
    let cfg = sim_config(run, args.samples, DEFAULT_SEED, SYNTH_SAMPLES);
    let Some(closed) = prepare(run, cfg.as_ref()) else {
        return Ok(());
    };
    let deployed = crate::deployment::wanted(run, args.deploy)
        .then(|| {
            let n = args
                .deploy_samples
                .unwrap_or(crate::deployment::SAMPLED_STATES);
            crate::deployment::analyse(run, &closed, cfg.as_ref(), n, args.decision_boxes)
        })
        .flatten();
    let cfg_all = cfg.clone();
    if let Some(cfg) = cfg.filter(|_| !args.no_simulate) {
        let initial = deployed.as_ref().map(|d| d.initial_states(cfg.samples));
        let (summary, json) = simulate_and_plot(run, &closed, &cfg, Some(outputs), initial)?;
        run.report["simulation"] = json;
        // No drawn state in the certified set is no evidence either way; the
        // report says so, and the proof stands.
        if summary.samples == 0 {
            run.report["simulation_note"] =
                json!("no initial state of the simulation box was drawn inside the certified set");
        } else if !clean(&summary) {
            revoke(
                run,
                format!(
                    "the closed-loop simulation is not clean: {}",
                    summary_line(&summary)
                ),
            );
        }
        if let Some(why) = internal_blowup(run, &cfg, &summary) {
            revoke(run, why);
        }
        if limit_violations(&run.report["simulation"]) > 0 && run.synthesis.certified {
            revoke(
                run,
                "a simulated input left its declared limits from the certified level set".into(),
            );
        }
        // Only from a level set: in all of C_Psi the inputs are unbounded
        // near the singular set, and so is the rate a held input needs.
        if let Some(d) = deployed
            .as_ref()
            .filter(|_| run.synthesis.certified && clean(&summary))
        {
            let initial = d.initial_states(cfg.samples);
            run.report["sampled_data"] = crate::period::search(&closed, &cfg, &summary, &initial);
        }
        run.simulation = Some(summary);
    }
    let (mut law, single) =
        crate::emit::law_in(run, &closed, cfg_all.as_ref(), args.precision).map_err(io)?;
    if let Some(d) = deployed.filter(|_| run.synthesis.certified) {
        law.set_deployment(Some(
            d.for_code(crate::disturbance::code_notes(&run.report)),
        ));
    }
    if let Some(single) = single {
        run.report["single_precision"] = json!(single);
    }
    let files = write_sources(&law, outputs, &[Lang::C, Lang::Rust])?;
    run.report["generated"] = json!(files);
    run.report["ssa_instructions"] = json!(law.control_program().op_count());
    Ok(())
}
