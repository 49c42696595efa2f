//! `rasp bench`: stage times of the synthesis per model, the kappa sweep
//! that chose the default backstepping gain, and the speed of the
//! simulation, the generated controllers and the deployment analysis,
//! measured by the library's entry points and printed as markdown tables.
//! Figures are medians over repeated runs in one process; nothing here is
//! asserted.

use crate::cli::BenchArgs;
use crate::load::{EXIT_INTERNAL, EXIT_INVALID, EXIT_OK, load};
use rasp_pipeline::bench::{
    CAS_STATES, CODEGEN_STATES, codegen_timing, deploy_timing, kappa_sweep, median, sim_speed,
    stage_times,
};
use rasp_pipeline::deployment::{DeployTimes, SAMPLED_STATES};
use rasp_pipeline::{Run, Silent, synthesise};
use rasp_synth::SynthConfig;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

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

/// Runs `rasp bench`.
pub fn run(args: &BenchArgs) -> ExitCode {
    let given = |default: &[&str]| -> Vec<PathBuf> {
        if args.files.is_empty() {
            default.iter().map(PathBuf::from).collect()
        } else {
            args.files.clone()
        }
    };
    let files = given(&CERTIFIED_EXAMPLES);
    if args.kappa_sweep {
        return kappa(&files, args.samples);
    }
    if args.codegen {
        return codegen(&files);
    }
    if args.sim {
        return sim(&files, args.samples);
    }
    if args.deploy {
        return deploy(&given(&DEPLOYED_EXAMPLES), args.runs);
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
                return ExitCode::from(EXIT_INVALID);
            };
            let parse = t.elapsed();
            name = loaded.model.name.clone();
            let Ok(run) = synthesise(loaded, &SynthConfig::default(), &mut Silent) else {
                eprintln!("{}: synthesis failed", file.display());
                return ExitCode::from(EXIT_INTERNAL);
            };
            rows.push(stage_times(parse, &run, t.elapsed()));
            certified = run.synthesis.certified;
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

/// For each model and each candidate kappa: time to target and peak |u|.
fn kappa(files: &[PathBuf], samples: usize) -> ExitCode {
    println!(
        "| model | kappa | certified | reached | mean time to target | max time to target | max abs u |"
    );
    println!("|---|---|---|---|---|---|---|");
    for file in files {
        let Ok(loaded) = load(file) else {
            return ExitCode::from(EXIT_INVALID);
        };
        for row in kappa_sweep(&loaded, samples) {
            let f = |v: Option<f64>| v.map(|x| format!("{x:.3}")).unwrap_or_else(|| "-".into());
            let s = &row.summary;
            println!(
                "| {} | {} | {} | {}/{} | {} | {} | {:.3e} |",
                loaded.model.name,
                row.kappa,
                if row.certified { "yes" } else { "no" },
                s.reached,
                s.samples,
                f(s.mean_time_to_target),
                f(s.max_time_to_target),
                s.max_abs_u
            );
        }
    }
    ExitCode::from(EXIT_OK)
}

/// Loads and synthesises `file` with the default settings: `Err` ends the
/// bench (the model is invalid), `Ok(None)` skips the model (the synthesis
/// failed, said on standard error).
fn synthesised(file: &Path) -> Result<Option<Run>, ExitCode> {
    let Ok(loaded) = load(file) else {
        return Err(ExitCode::from(EXIT_INVALID));
    };
    let Ok(run) = synthesise(loaded, &SynthConfig::default(), &mut Silent) else {
        eprintln!("{}: synthesis failed", file.display());
        return Ok(None);
    };
    Ok(Some(run))
}

/// Trajectories per second, interpreted and native, on one thread and all.
fn sim(files: &[PathBuf], samples: usize) -> ExitCode {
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
        match sim_speed(&mut run, samples) {
            Ok(s) => println!(
                "| {name} | {} | {:.0} | {:.2} | {:.0} | {:.0} | {:.0} | {:.0} | {:.2} |",
                s.trajectories,
                s.steps,
                s.sampling,
                s.interpreted_one,
                s.interpreted_all,
                s.native_one,
                s.native_all,
                s.native_all / s.interpreted_all
            ),
            Err(e) => eprintln!("{name}: {e}"),
        }
    }
    println!(
        "\nbest of three runs each, the same seeded initial states in every column; the rates leave out the sampling; native: the law, dynamics, outputs and certificate rate compiled by Cranelift (the default), interpreted: their flat operation lists"
    );
    ExitCode::from(EXIT_OK)
}

/// ns per evaluation of the emitted C and Rust, the interpreter and the CAS.
fn codegen(files: &[PathBuf]) -> ExitCode {
    let tmp = match tempfile::tempdir() {
        Ok(t) => t,
        Err(e) => {
            eprintln!("rasp: cannot create a temporary directory: {e}");
            return ExitCode::from(EXIT_INTERNAL);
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
        let t = match codegen_timing(&run, &tmp.path().join(&name)) {
            Ok(t) => t,
            Err(e) => {
                eprintln!("{name}: {e}");
                continue;
            }
        };
        let na = |e: &String| {
            eprintln!("{name}: {e}");
            "-".to_string()
        };
        let (c_ns, rs_ns) = match &t.generated {
            Ok((c, r)) => (format!("{c:.1}"), format!("{r:.1}")),
            Err(e) => (na(e), "-".to_string()),
        };
        let it_ns = t
            .interpreter
            .as_ref()
            .map_or_else(na, |t| format!("{t:.1}"));
        let (cas_ns, diff) = t.cas.map_or(("-".into(), "-".into()), |(t, d)| {
            (format!("{t:.0}"), format!("{d:.1e}"))
        });
        println!(
            "| {name} | {} | {c_ns} | {rs_ns} | {it_ns} | {cas_ns} | {diff} | {}/{} |",
            t.ops, t.ok, t.states
        );
    }
    println!(
        "\nbest of several trials over {CODEGEN_STATES} seeded states from each model's box \
         ({CAS_STATES} for the CAS evaluator); C with -std=c99 -Wall -Wextra -Wpedantic -Werror -O2"
    );
    ExitCode::from(EXIT_OK)
}

/// The deployment analysis per model, on one thread and on every core in
/// the same process, so the figure comes with its own baseline.
fn deploy(files: &[PathBuf], runs: usize) -> ExitCode {
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    println!(
        "| model | level `c` | bound problem s | level search s, 1 thread | level search s, {cores} threads | sampling s, 1 thread | sampling s, {cores} threads | total s, 1 thread | total s, {cores} threads | 1 thread / {cores} threads |"
    );
    println!("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|");
    for file in files {
        let mut run = match synthesised(file) {
            Ok(Some(run)) if run.synthesis.certified => run,
            Ok(_) => {
                println!("| {} | not certified | | | | | | | | |", file.display());
                continue;
            }
            Err(code) => return code,
        };
        let name = run.loaded.model.name.clone();
        let (mut one, mut all, mut level) = (Vec::new(), Vec::new(), f64::NAN);
        for _ in 0..runs.max(1) {
            for (threads, into) in [(1, &mut one), (cores, &mut all)] {
                match deploy_timing(&mut run, threads) {
                    Ok((p, c)) => {
                        level = c;
                        into.push(p);
                    }
                    Err(e) => eprintln!("{name}: {e}"),
                }
            }
        }
        if one.is_empty() || all.is_empty() {
            println!("| {} | none | | | | | | | | |", file.display());
            continue;
        }
        let m = |v: &[DeployTimes], f: fn(&DeployTimes) -> f64| median(v.iter().map(f).collect());
        let total = |p: &DeployTimes| p.problem + p.level + p.sampling;
        let (t1, ta) = (m(&one, total), m(&all, total));
        println!(
            "| {} | {level:.3e} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} | {t1:.2} | {ta:.2} | {:.2} |",
            file.display(),
            m(&all, |p| p.problem),
            m(&one, |p| p.level),
            m(&all, |p| p.level),
            m(&one, |p| p.sampling),
            m(&all, |p| p.sampling),
            t1 / ta
        );
    }
    println!(
        "\nseconds, median of {} runs each, one process; the synthesis is done once per model and not timed, nor are the coverage of C_Psi and the disturbance tolerance, though the analysis computes them as `synth` does; level search: with limits the states of C_Psi drawn and the refuting state searched from them, then the bisection's decisions and the final bound search; sampling: {SAMPLED_STATES} states of S_c",
        runs.max(1)
    );
    ExitCode::from(EXIT_OK)
}
