//! `rasp bench`: stage times of the synthesis per model, the kappa sweep
//! that chose the default backstepping gain, and the speed of the
//! simulation, the generated controllers and the deployment analysis,
//! measured by the library's entry points and printed as markdown tables.
//! Figures are medians over repeated runs in one process; nothing here is
//! asserted.

use crate::cli::BenchArgs;
use crate::load::{EXIT_INTERNAL, EXIT_INVALID, EXIT_OK, load};
use rasp_pipeline::bench::{
    CAS_STATES, CERTIFIED_EXAMPLES, CODEGEN_HEADER, CODEGEN_STATES, DEPLOYED_EXAMPLES,
    KAPPA_HEADER, SIM_FOOTER, STAGE_HEADER, codegen_timing, deploy_header, deploy_row,
    deploy_timing, kappa_sweep, sim_header, sim_speed, stage_row, stage_times,
};
use rasp_pipeline::deployment::SAMPLED_STATES;
use rasp_pipeline::{Run, Silent, synthesise};
use rasp_synth::SynthConfig;
use std::path::{Path, PathBuf};
use std::process::ExitCode;
use std::time::Instant;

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
    println!("{STAGE_HEADER}");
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
        println!("{}", stage_row(&name, &rows, certified));
    }
    println!(
        "\nmilliseconds, median of {} runs each, one process",
        args.runs.max(1)
    );
    ExitCode::from(EXIT_OK)
}

/// For each model and each candidate kappa: time to target and peak |u|.
fn kappa(files: &[PathBuf], samples: usize) -> ExitCode {
    println!("{KAPPA_HEADER}");
    for file in files {
        let Ok(loaded) = load(file) else {
            return ExitCode::from(EXIT_INVALID);
        };
        for row in kappa_sweep(&loaded, samples) {
            println!("{}", row.row(&loaded.model.name));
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
    println!("{}", sim_header(threads));
    for file in files {
        let mut run = match synthesised(file) {
            Ok(Some(run)) => run,
            Ok(None) => continue,
            Err(code) => return code,
        };
        let name = run.loaded.model.name.clone();
        match sim_speed(&mut run, samples) {
            Ok(s) => println!("{}", s.row(&name)),
            Err(e) => eprintln!("{name}: {e}"),
        }
    }
    println!("\n{SIM_FOOTER}");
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
    println!("{CODEGEN_HEADER}");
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
        println!("{}", t.row(&name, &mut |e| eprintln!("{name}: {e}")));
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
    println!("{}", deploy_header(cores));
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
        let file = file.display().to_string();
        println!("{}", deploy_row(&file, level, &one, &all));
    }
    println!(
        "\nseconds, median of {} runs each, one process; the synthesis is done once per model and not timed, nor are the coverage of C_Psi and the disturbance tolerance, though the analysis computes them as `synth` does; level search: with limits the states of C_Psi drawn and the refuting state searched from them, then the bisection's decisions and the final bound search; sampling: {SAMPLED_STATES} states of S_c",
        runs.max(1)
    );
    ExitCode::from(EXIT_OK)
}
