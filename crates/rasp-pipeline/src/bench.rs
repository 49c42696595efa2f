//! The measurements behind `rasp bench`, as values: stage times of the
//! synthesis, the kappa sweep that chose the default backstepping gain,
//! the speed of the simulation and of the generated controllers, and the
//! time of the deployment analysis. Each runs the same entry points as
//! `rasp synth`; nothing here is asserted or printed.

use crate::closed_loop::Loop;
use crate::deployment::{self, DeployTimes};
use crate::law::{lowered, prepare};
use crate::model::Model;
use crate::observer::Silent;
use crate::simulation::{DEFAULT_SEED, SYNTH_SAMPLES, sim_config};
use crate::synthesis::{Run, synthesise};
use num_traits::ToPrimitive;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rasp_cas::Id;
use rasp_codegen::LoweredLaw;
use rasp_codegen::timing::{time_generated, time_interpreter};
use rasp_dsl::Gains;
use rasp_synth::{SynthConfig, Synthesis};
use std::path::Path;
use std::time::{Duration, Instant};

/// The shipped examples that certify.
pub const CERTIFIED_EXAMPLES: [&str; 6] = [
    "examples/poly4.rasp",
    "examples/arm2-guided.rasp",
    "examples/arm2-searched.rasp",
    "examples/dubins-guided.rasp",
    "examples/mixed13.rasp",
    "examples/pointmass3.rasp",
];

/// The shipped examples with a certified level (poly4 and arm2-searched
/// have none: their analysis ends in a second or two with that answer).
pub const DEPLOYED_EXAMPLES: [&str; 6] = [
    "examples/mixed13.rasp",
    "examples/pointmass3.rasp",
    "examples/arm2-guided.rasp",
    "examples/arm2-reach.rasp",
    "examples/dubins-guided.rasp",
    "examples/dubins-deploy.rasp",
];

/// The median (the upper one of an even count); NaN of nothing.
pub fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    if v.is_empty() {
        f64::NAN
    } else {
        v[v.len() / 2]
    }
}

fn ms(d: Duration) -> f64 {
    d.as_secs_f64() * 1e3
}

/// The header of the stage-times table.
pub const STAGE_HEADER: &str = "| model | parse | CAS | obstruction | guide | SOS set-up | SOS solve | certification | backstepping | controller | total | certified |\n|---|---|---|---|---|---|---|---|---|---|---|---|";

/// The row of the stage-times table: the median of each column of `rows`.
pub fn stage_row(name: &str, rows: &[[f64; 10]], certified: bool) -> String {
    let cols: Vec<String> = (0..10)
        .map(|k| format!("{:.1}", median(rows.iter().map(|r| r[k]).collect())))
        .collect();
    format!(
        "| {name} | {} | {} |",
        cols.join(" | "),
        if certified { "yes" } else { "no" }
    )
}

/// The stage times of one synthesis in milliseconds: parse, CAS,
/// obstruction, guide, SOS set-up, SOS solve, certification,
/// backstepping, controller, and `total`.
pub fn stage_times(parse: Duration, run: &Run, total: Duration) -> [f64; 10] {
    let x = &run.synthesis.times;
    [
        ms(parse),
        ms(x.cas),
        ms(x.obstruction),
        ms(x.guide),
        ms(x.sos_setup),
        ms(x.sos_solve),
        ms(x.certification),
        ms(x.backstepping),
        ms(x.controller),
        ms(total),
    ]
}

/// The gains the kappa sweep tries: the paper's `lambda/2`, then uniform values.
pub const KAPPAS: [&str; 6] = ["paper", "0", "-1/2", "-1", "-2", "-5"];

/// One kappa of the sweep: whether it certifies and how its closed loop runs.
pub struct KappaRow {
    /// The gain, one of [`KAPPAS`].
    pub kappa: &'static str,
    /// Whether the synthesis certified.
    pub certified: bool,
    /// The simulation's counts.
    pub summary: rasp_sim::Summary,
}

/// The header of the kappa-sweep table.
pub const KAPPA_HEADER: &str = "| model | kappa | certified | reached | mean time to target | max time to target | max abs u |\n|---|---|---|---|---|---|---|";

impl KappaRow {
    /// The row of the kappa-sweep table.
    pub fn row(&self, model: &str) -> String {
        let f = |v: Option<f64>| v.map(|x| format!("{x:.3}")).unwrap_or_else(|| "-".into());
        let s = &self.summary;
        format!(
            "| {model} | {} | {} | {}/{} | {} | {} | {:.3e} |",
            self.kappa,
            if self.certified { "yes" } else { "no" },
            s.reached,
            s.samples,
            f(s.mean_time_to_target),
            f(s.max_time_to_target),
            s.max_abs_u
        )
    }
}

/// For each candidate kappa: synthesise and simulate `samples`
/// trajectories; kappas whose synthesis or simulation fails are left out.
pub fn kappa_sweep(loaded: &Model, samples: usize) -> Vec<KappaRow> {
    let mut rows = Vec::new();
    for kappa in KAPPAS {
        let mut model = loaded.model.clone();
        let cfg = if kappa == "paper" {
            SynthConfig {
                paper_kappa: true,
                ..SynthConfig::default()
            }
        } else {
            model.synthesis.kappa = Some(Gains::Uniform(rasp_poly::q_parse(kappa).expect("kappa")));
            SynthConfig::default()
        };
        let loaded = Model {
            model,
            ..loaded.clone()
        };
        let Ok(mut run) = synthesise(loaded, &cfg, &mut Silent) else {
            continue;
        };
        let Some(mut sim) = sim_config(&run, Some(samples), 1, samples) else {
            continue;
        };
        sim.progress = false;
        let certified = run.synthesis.certified;
        let Some(closed) = prepare(&mut run, None) else {
            continue;
        };
        let Ok(r) = rasp_sim::simulate(&closed, &sim) else {
            continue;
        };
        rows.push(KappaRow {
            kappa,
            certified,
            summary: r.summary,
        });
    }
    rows
}

/// Trajectories per second of one closed loop, interpreted and native.
pub struct SimSpeed {
    /// Trajectories simulated per run.
    pub trajectories: usize,
    /// Steps per trajectory (accepted and rejected).
    pub steps: f64,
    /// Seconds to draw the initial states (left out of the rates).
    pub sampling: f64,
    /// Interpreted, on one thread.
    pub interpreted_one: f64,
    /// Interpreted, on every core.
    pub interpreted_all: f64,
    /// Native code, on one thread.
    pub native_one: f64,
    /// Native code, on every core.
    pub native_all: f64,
}

/// The header of the simulation-speed table, with `threads` cores.
pub fn sim_header(threads: usize) -> String {
    format!(
        "| model | trajectories | steps per trajectory | sampling s | interpreted, 1 thread traj/s | interpreted, {threads} threads | native, 1 thread | native, {threads} threads | native / interpreted ({threads} threads) |\n|---|---:|---:|---:|---:|---:|---:|---:|---:|"
    )
}

/// What the simulation-speed table says under its rows.
pub const SIM_FOOTER: &str = "best of three runs each, the same seeded initial states in every column; the rates leave out the sampling; native: the law, dynamics, outputs and certificate rate compiled by Cranelift (the default), interpreted: their flat operation lists";

impl SimSpeed {
    /// The row of the simulation-speed table.
    pub fn row(&self, name: &str) -> String {
        format!(
            "| {name} | {} | {:.0} | {:.2} | {:.0} | {:.0} | {:.0} | {:.0} | {:.2} |",
            self.trajectories,
            self.steps,
            self.sampling,
            self.interpreted_one,
            self.interpreted_all,
            self.native_one,
            self.native_all,
            self.native_all / self.interpreted_all
        )
    }
}

/// Times `samples` closed-loop trajectories on one thread and on the
/// global pool, from the same seeded initial states, best of three.
/// The sampling (rejection into `C_Psi`) is timed on its own and left out of
/// the rates, since its cost depends on the acceptance rate, not the loop.
pub fn sim_speed(run: &mut Run, samples: usize) -> Result<SimSpeed, String> {
    let Some(mut sim) = sim_config(run, Some(samples), DEFAULT_SEED, samples) else {
        return Err("no controller or no `simulate { box }`".into());
    };
    if !matches!(lowered(run), Ok(Some(_))) {
        return Err("no controller or no `simulate { box }`".into());
    }
    sim.progress = false;
    let closed = prepare(run, None).ok_or("the closed loop cannot be lowered")?;
    let interpreted = closed.without_native();
    let t = Instant::now();
    let drawn = rasp_sim::sample_initial_states(
        &closed,
        &sim.bounds,
        sim.samples,
        sim.seed,
        sim.max_attempts,
    );
    let sampling = t.elapsed().as_secs_f64();
    let n = drawn.states.len();
    // Best of three, so that a cold cache or a busy core does not decide the ratio.
    let mut steps = 0.0;
    let mut rate = |closed: &Loop, threads: Option<usize>| -> Option<f64> {
        sim.threads = threads;
        let mut best = f64::INFINITY;
        for _ in 0..3 {
            let t = Instant::now();
            let r = rasp_sim::simulate_from(closed, &sim, drawn.clone()).ok()?;
            best = best.min(t.elapsed().as_secs_f64());
            let total: usize = r
                .trajectories
                .iter()
                .map(|t| t.steps + t.rejected_steps)
                .sum();
            steps = total as f64 / n.max(1) as f64;
        }
        Some(n as f64 / best.max(1e-9))
    };
    let (Some(i1), Some(ia), Some(n1), Some(na)) = (
        rate(&interpreted, Some(1)),
        rate(&interpreted, None),
        rate(&closed, Some(1)),
        rate(&closed, None),
    ) else {
        return Err("simulation failed".into());
    };
    Ok(SimSpeed {
        trajectories: n,
        steps,
        sampling,
        interpreted_one: i1,
        interpreted_all: ia,
        native_one: n1,
        native_all: na,
    })
}

/// States the generated controllers are timed at.
pub const CODEGEN_STATES: usize = 512;
/// Of those, the states the (much slower) CAS evaluator is timed at.
pub const CAS_STATES: usize = 128;

/// ns per evaluation of one law by each of its evaluators.
pub struct CodegenTiming {
    /// SSA instructions of the control program.
    pub ops: usize,
    /// The generated C (-O2) and Rust (-O), or why they could not be timed.
    pub generated: Result<(f64, f64), String>,
    /// The interpreter, or why it could not be timed.
    pub interpreter: Result<f64, String>,
    /// The CAS's `eval_f64` and its largest relative difference from the
    /// lowered law, when the synthesis has a controller.
    pub cas: Option<(f64, f64)>,
    /// States where the law returned status 0 (a state the law rejects
    /// exits early, so the share says what the timings measure).
    pub ok: usize,
    /// States timed.
    pub states: usize,
}

/// The header of the code-speed table.
pub const CODEGEN_HEADER: &str = "| model | SSA instructions | C -O2 ns/eval | Rust -O ns/eval | interpreter ns/eval | CAS eval_f64 ns/eval | max rel. diff CAS vs interpreter | status ok |\n|---|---:|---:|---:|---:|---:|---:|---:|";

impl CodegenTiming {
    /// The row of the code-speed table; a column that could not be
    /// measured is `-`, and why is told to `problem`.
    pub fn row(&self, name: &str, problem: &mut dyn FnMut(&str)) -> String {
        let (c_ns, rs_ns) = match &self.generated {
            Ok((c, r)) => (format!("{c:.1}"), format!("{r:.1}")),
            Err(e) => {
                problem(e);
                ("-".to_string(), "-".to_string())
            }
        };
        let it_ns = match &self.interpreter {
            Ok(t) => format!("{t:.1}"),
            Err(e) => {
                problem(e);
                "-".to_string()
            }
        };
        let (cas_ns, diff) = self.cas.map_or(("-".into(), "-".into()), |(t, d)| {
            (format!("{t:.0}"), format!("{d:.1e}"))
        });
        format!(
            "| {name} | {} | {c_ns} | {rs_ns} | {it_ns} | {cas_ns} | {diff} | {}/{} |",
            self.ops, self.ok, self.states
        )
    }
}

/// Lowers the law of `run` and times it as generated C, generated Rust,
/// interpreter and CAS `eval_f64` at states from the model's
/// `simulate { box }`; the generated code is compiled in `dir`.
pub fn codegen_timing(run: &Run, dir: &Path) -> Result<CodegenTiming, String> {
    let law = match lowered(run) {
        Ok(Some(law)) => law,
        Ok(None) => return Err("the synthesis produced no controller".into()),
        Err(e) => return Err(e.to_string()),
    };
    let Some(states) = box_states(run, CODEGEN_STATES) else {
        return Err("the model has no `simulate { box }` to sample states from".into());
    };
    let generated = time_generated(&law, &states, dir).map_err(|e| e.to_string());
    let interpreter = time_interpreter(&law, &states).map_err(|e| e.to_string());
    let cas = time_cas(
        &run.synthesis,
        &law,
        &states[..CAS_STATES.min(states.len())],
    );
    let mut u = vec![0.0; law.nu()];
    let ok = states
        .iter()
        .filter(|x| law.control(x, &mut u) == rasp_codegen::Status::Ok)
        .count();
    Ok(CodegenTiming {
        ops: law.control_program().op_count(),
        generated,
        interpreter,
        cas,
        ok,
        states: states.len(),
    })
}

/// `n` states drawn uniformly (seeded) from the model's `simulate { box }`.
fn box_states(run: &Run, n: usize) -> Option<Vec<Vec<f64>>> {
    let bounds = sim_config(run, None, DEFAULT_SEED, n)?.bounds;
    let mut rng = ChaCha8Rng::seed_from_u64(DEFAULT_SEED);
    Some(
        (0..n)
            .map(|_| {
                bounds
                    .iter()
                    .map(|&(lo, hi)| // gen_range panics on an empty or overflowing range.
                        if lo < hi && (hi - lo).is_finite() {
                            rng.gen_range(lo..=hi)
                        } else {
                            lo
                        })
                    .collect()
            })
            .collect(),
    )
}

/// ns per evaluation of the controller's `u(x)` CAS expressions through
/// `Cas::eval_f64` (best of three passes), and the largest relative
/// difference from the lowered law where both are finite.
fn time_cas(s: &Synthesis, law: &LoweredLaw, states: &[Vec<f64>]) -> Option<(f64, f64)> {
    let u_ids: &[Id] = &s.controller.as_ref()?.u;
    let symbols = &s.analysis.system.states;
    let point =
        |x: &[f64]| -> Vec<(Id, f64)> { symbols.iter().copied().zip(x.iter().copied()).collect() };
    let mut best = f64::INFINITY;
    let mut sink = 0.0;
    for _ in 0..3 {
        let t = Instant::now();
        for x in states {
            let u = s.cas.eval_f64(u_ids, &point(std::hint::black_box(x)));
            sink += u.first().copied().unwrap_or(0.0);
        }
        best = best.min(t.elapsed().as_nanos() as f64 / states.len().max(1) as f64);
    }
    std::hint::black_box(sink);
    let mut diff: f64 = 0.0;
    let mut u = vec![0.0; law.nu()];
    for x in states {
        let cas_u = s.cas.eval_f64(u_ids, &point(x));
        if law.control(x, &mut u) != rasp_codegen::Status::Ok {
            continue;
        }
        for (a, b) in cas_u.iter().zip(&u) {
            if a.is_finite() {
                diff = diff.max((a - b).abs() / a.abs().max(1.0));
            }
        }
    }
    Some((best, diff))
}

/// The header of the deployment-time table, with `cores` cores.
pub fn deploy_header(cores: usize) -> String {
    format!(
        "| model | level `c` | bound problem s | level search s, 1 thread | level search s, {cores} threads | sampling s, 1 thread | sampling s, {cores} threads | total s, 1 thread | total s, {cores} threads | 1 thread / {cores} threads |\n|---|---|---:|---:|---:|---:|---:|---:|---:|---:|"
    )
}

/// The row of the deployment-time table: the medians of the analyses on
/// one thread (`one`) and on every core (`all`), and the level certified.
pub fn deploy_row(file: &str, level: f64, one: &[DeployTimes], all: &[DeployTimes]) -> String {
    let m = |v: &[DeployTimes], f: fn(&DeployTimes) -> f64| median(v.iter().map(f).collect());
    let total = |p: &DeployTimes| p.problem + p.level + p.sampling;
    let (t1, ta) = (m(one, total), m(all, total));
    format!(
        "| {file} | {level:.3e} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {t1:.2} | {ta:.2} | {:.2} |",
        m(all, |p| p.problem),
        m(one, |p| p.level),
        m(all, |p| p.level),
        m(one, |p| p.sampling),
        m(all, |p| p.sampling),
        t1 / ta
    )
}

/// One deployment analysis of the synthesised `run` on `threads` threads,
/// exactly as `rasp synth` runs it: its parts' times and the level it
/// certified, or why there is none. The closed loop and the simulation
/// box are built first, as `synth` builds them (not timed, like the
/// synthesis).
pub fn deploy_timing(run: &mut Run, threads: usize) -> Result<(DeployTimes, f64), String> {
    let cfg = sim_config(run, None, DEFAULT_SEED, SYNTH_SAMPLES);
    let closed = prepare(run, cfg.as_ref()).ok_or("no controller")?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| e.to_string())?;
    let n = deployment::SAMPLED_STATES;
    match pool.install(|| deployment::analyse(run, &closed, cfg.as_ref(), n, None)) {
        Some(d) => Ok((d.times, d.level.level.to_f64().unwrap_or(f64::NAN))),
        None => Err(run.report["deployment"]["error"]
            .as_str()
            .or(run.synthesis.reason.as_deref())
            .unwrap_or("no level certified")
            .to_string()),
    }
}
