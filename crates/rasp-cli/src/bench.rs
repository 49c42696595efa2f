//! `rasp bench`: stage times of the synthesis per model, and the kappa
//! sweep that chose the default backstepping gain. Figures are medians over
//! repeated runs in one process; nothing here is asserted.

use crate::cli::BenchArgs;
use crate::load::{EXIT_OK, load};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rasp_cas::Id;
use rasp_codegen::LoweredLaw;
use rasp_codegen::timing::{time_generated, time_interpreter};
use rasp_dsl::Gains;
use rasp_pipeline::closed_loop::Loop;
use rasp_pipeline::law::lowered;
use rasp_pipeline::simulation::sim_config;
use rasp_pipeline::{DEFAULT_SEED, Run, Silent, synthesise};
use rasp_synth::SynthConfig;
use rasp_synth::Synthesis;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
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

/// The median (the upper one of an even count); NaN of nothing.
pub(crate) fn median(mut v: Vec<f64>) -> f64 {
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

/// Runs `rasp bench`.
pub fn run(args: &BenchArgs) -> ExitCode {
    let files: Vec<PathBuf> = if args.files.is_empty() {
        CERTIFIED_EXAMPLES.iter().map(PathBuf::from).collect()
    } else {
        args.files.clone()
    };
    if args.kappa_sweep {
        return kappa_sweep(&files, args.samples);
    }
    if args.codegen {
        return codegen(&files);
    }
    if args.sim {
        return sim_speed(&files, args.samples);
    }
    if args.deploy {
        return crate::bench_deploy::run(&args.files, args.runs);
    }
    println!(
        "| model | parse | CAS | obstruction | guide | SOS set-up | SOS solve | certification | backstepping | controller | total | certified |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|---|");
    for file in &files {
        let mut rows: Vec<[f64; 10]> = Vec::new();
        let mut certified = false;
        let mut name = String::new();
        for _ in 0..args.runs.max(1) {
            let t = Instant::now();
            let Ok(loaded) = load(file) else {
                return ExitCode::from(crate::load::EXIT_INVALID);
            };
            let parse = t.elapsed();
            name = loaded.model.name.clone();
            let Ok(run) = synthesise(loaded, &SynthConfig::default(), &mut Silent) else {
                eprintln!("{}: synthesis failed", file.display());
                return ExitCode::from(crate::load::EXIT_INTERNAL);
            };
            let total = t.elapsed();
            let s = &run.synthesis;
            let x = &s.times;
            rows.push([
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
            ]);
            certified = s.certified;
        }
        let cols: Vec<String> = (0..10)
            .map(|k| format!("{:.1}", median(rows.iter().map(|r| r[k]).collect())))
            .collect();
        println!(
            "| {name} | {} | {} |",
            cols.join(" | "),
            if certified { "yes" } else { "no" }
        );
    }
    println!(
        "\nmilliseconds, median of {} runs each, one process",
        args.runs.max(1)
    );
    ExitCode::from(EXIT_OK)
}

/// For each model and each candidate kappa: simulate and report time to target and peak |u|.
fn kappa_sweep(files: &[PathBuf], samples: usize) -> ExitCode {
    println!(
        "| model | kappa | certified | reached | mean time to target | max time to target | max abs u |"
    );
    println!("|---|---|---|---|---|---|---|");
    for file in files {
        let Ok(loaded) = load(file) else {
            return ExitCode::from(crate::load::EXIT_INVALID);
        };
        for kappa in ["paper", "0", "-1/2", "-1", "-2", "-5"] {
            let mut model = loaded.model.clone();
            let cfg = if kappa == "paper" {
                SynthConfig {
                    paper_kappa: true,
                    ..SynthConfig::default()
                }
            } else {
                model.synthesis.kappa =
                    Some(Gains::Uniform(rasp_poly::q_parse(kappa).expect("kappa")));
                SynthConfig::default()
            };
            let loaded = rasp_pipeline::Model {
                model,
                ..loaded.clone()
            };
            let Ok(mut run) = synthesise(loaded, &cfg, &mut Silent) else {
                continue;
            };
            let (Ok(Some(law)), Some(mut sim)) =
                (lowered(&run), sim_config(&run, Some(samples), 1, samples))
            else {
                continue;
            };
            sim.progress = false;
            let certified = run.synthesis.certified;
            let Ok(closed) = Loop::new(&mut run.synthesis, law) else {
                continue;
            };
            let Ok(r) = rasp_sim::simulate(&closed, &sim) else {
                continue;
            };
            let f = |v: Option<f64>| v.map(|x| format!("{x:.3}")).unwrap_or_else(|| "-".into());
            println!(
                "| {} | {kappa} | {} | {}/{} | {} | {} | {:.3e} |",
                run.loaded.model.name,
                if certified { "yes" } else { "no" },
                r.summary.reached,
                r.summary.samples,
                f(r.summary.mean_time_to_target),
                f(r.summary.max_time_to_target),
                r.summary.max_abs_u
            );
        }
    }
    ExitCode::from(EXIT_OK)
}

/// Loads and synthesises `file` with the default settings: `Err` ends the
/// bench (the model is invalid), `Ok(None)` skips the model (the synthesis
/// failed, said on standard error).
pub(crate) fn synthesised(file: &Path) -> Result<Option<Run>, ExitCode> {
    let Ok(loaded) = load(file) else {
        return Err(ExitCode::from(crate::load::EXIT_INVALID));
    };
    let Ok(run) = synthesise(loaded, &SynthConfig::default(), &mut Silent) else {
        eprintln!("{}: synthesis failed", file.display());
        return Ok(None);
    };
    Ok(Some(run))
}

/// For each model: synthesise, then time `samples` closed-loop trajectories
/// on one thread and on the global pool, from the same seeded initial states.
/// The sampling (rejection into `C_Psi`) is timed on its own and left out of
/// the rates, since its cost depends on the acceptance rate, not the loop.
fn sim_speed(files: &[PathBuf], samples: usize) -> ExitCode {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    println!(
        "| model | trajectories | steps per trajectory | sampling s | interpreted, 1 thread traj/s | interpreted, {threads} threads | native, 1 thread | native, {threads} threads | native / interpreted ({threads} threads) |"
    );
    println!("|---|---:|---:|---:|---:|---:|---:|---:|---:|");
    for file in files {
        let mut run = match synthesised(file) {
            Ok(Some(run)) => run,
            Ok(None) => continue,
            Err(code) => return code,
        };
        let name = run.loaded.model.name.clone();
        let (Ok(Some(law)), Some(mut sim)) = (
            lowered(&run),
            sim_config(&run, Some(samples), DEFAULT_SEED, samples),
        ) else {
            eprintln!("{name}: no controller or no `simulate {{ box }}`");
            continue;
        };
        sim.progress = false;
        let closed = match Loop::new(&mut run.synthesis, law) {
            Ok(c) => c,
            Err(e) => {
                eprintln!("{name}: {e}");
                continue;
            }
        };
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
            eprintln!("{name}: simulation failed");
            continue;
        };
        println!(
            "| {name} | {n} | {steps:.0} | {sampling:.2} | {i1:.0} | {ia:.0} | {n1:.0} | {na:.0} | {:.2} |",
            na / ia
        );
    }
    println!(
        "\nbest of three runs each, the same seeded initial states in every column; the rates leave out the sampling; native: the law, dynamics, outputs and certificate rate compiled by Cranelift (the default), interpreted: their flat operation lists"
    );
    ExitCode::from(EXIT_OK)
}

/// States the generated controllers are timed at.
const CODEGEN_STATES: usize = 512;
/// Of those, the states the (much slower) CAS evaluator is timed at.
const CAS_STATES: usize = 128;

/// For each model: synthesise, lower the law, and time it as generated C,
/// generated Rust, interpreter and CAS `eval_f64` at states from the model's
/// `simulate { box }`.
fn codegen(files: &[PathBuf]) -> ExitCode {
    let tmp = match tempfile::tempdir() {
        Ok(t) => t,
        Err(e) => {
            eprintln!("rasp: cannot create a temporary directory: {e}");
            return ExitCode::from(crate::load::EXIT_INTERNAL);
        }
    };
    println!(
        "| model | SSA instructions | C -O2 ns/eval | Rust -O ns/eval | interpreter ns/eval | CAS eval_f64 ns/eval | max rel. diff CAS vs interpreter | status ok |"
    );
    println!("|---|---:|---:|---:|---:|---:|---:|---:|");
    for file in files {
        let run = match synthesised(file) {
            Ok(Some(run)) => run,
            Ok(None) => continue,
            Err(code) => return code,
        };
        let name = run.loaded.model.name.clone();
        let law = match lowered(&run) {
            Ok(Some(law)) => law,
            Ok(None) => {
                eprintln!("{name}: the synthesis produced no controller");
                continue;
            }
            Err(e) => {
                eprintln!("{name}: {e}");
                continue;
            }
        };
        let Some(states) = box_states(&run, CODEGEN_STATES) else {
            eprintln!("{name}: the model has no `simulate {{ box }}` to sample states from");
            continue;
        };
        let dir = tmp.path().join(&name);
        let na = |e: String| {
            eprintln!("{name}: {e}");
            "-".to_string()
        };
        let (c_ns, rs_ns) = match time_generated(&law, &states, &dir) {
            Ok((c, r)) => (format!("{c:.1}"), format!("{r:.1}")),
            Err(e) => {
                let s = na(e.to_string());
                (s.clone(), s)
            }
        };
        let it_ns = time_interpreter(&law, &states)
            .map(|t| format!("{t:.1}"))
            .unwrap_or_else(|e| na(e.to_string()));
        let (cas_ns, diff) = match time_cas(
            &run.synthesis,
            &law,
            &states[..CAS_STATES.min(states.len())],
        ) {
            Some((t, d)) => (format!("{t:.0}"), format!("{d:.1e}")),
            None => ("-".into(), "-".into()),
        };
        // A state the law rejects (singular A(x)) exits early, so the share of
        // ok states says what the timings measure.
        let mut u = vec![0.0; law.nu()];
        let ok = states
            .iter()
            .filter(|x| law.control(x, &mut u) == rasp_codegen::Status::Ok)
            .count();
        println!(
            "| {name} | {} | {c_ns} | {rs_ns} | {it_ns} | {cas_ns} | {diff} | {ok}/{} |",
            law.control_program().op_count(),
            states.len()
        );
    }
    println!(
        "\nbest of several trials over {CODEGEN_STATES} seeded states from each model's box \
         ({CAS_STATES} for the CAS evaluator); C with -std=c99 -Wall -Wextra -Wpedantic -Werror -O2"
    );
    ExitCode::from(EXIT_OK)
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
