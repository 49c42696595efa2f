//! `rasp bench --deploy`: the time of the deployment analysis per model
//! (issue 13's bound computation), on one thread and on every core in the
//! same process, so the figure comes with its own baseline.

use std::path::PathBuf;
use std::process::ExitCode;
use std::time::Instant;

use num_traits::ToPrimitive;
use rasp_bound::Problem;

use crate::bench::{median, synthesised};
use crate::load::EXIT_OK;
use rasp_pipeline::deployment::{SAMPLE_SEED, SAMPLED_STATES, before_level, limits_f64};
use rasp_pipeline::law::prepare;
use rasp_pipeline::simulation::sim_config;
use rasp_pipeline::{DEFAULT_SEED, Run, SYNTH_SAMPLES};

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

/// Seconds of the three parts of one analysis.
struct Parts {
    problem: f64,
    level: f64,
    sampling: f64,
}

/// One analysis of the synthesised `run` on `threads` threads: its parts'
/// times and the level it certified; `None` (said why) without one.
fn analyse(run: &mut Run, threads: usize) -> Option<(Parts, f64)> {
    let name = run.loaded.model.name.clone();
    let limits = run.loaded.model.input_limits.clone();
    // The closed loop and the simulation box, as `synth` builds them
    // before its analysis (not timed, like the synthesis).
    let cfg = sim_config(run, None, DEFAULT_SEED, SYNTH_SAMPLES);
    let closed = prepare(run, cfg.as_ref())?;
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .ok()?;
    pool.install(|| {
        let t = Instant::now();
        let say = |e: &dyn std::fmt::Display| eprintln!("{name}: {e}");
        let problem: Problem = rasp_synth::deploy::bound_problem(&mut run.synthesis)?
            .map_err(|e| say(&e))
            .ok()?;
        let built = t.elapsed().as_secs_f64();
        let t = Instant::now();
        // The refuting state the level search starts above, found as in
        // `synth` (with limits and a simulation box).
        let hint =
            before_level(&closed, cfg.as_ref(), &limits_f64(&limits)).and_then(|c| c.hint_psi());
        let level = problem
            .choose_level_above(&limits, None, hint)
            .map_err(|e| say(&e))
            .ok()?;
        let searched = t.elapsed().as_secs_f64();
        let t = Instant::now();
        let states = problem.sample(&level.region, &level.bounds, SAMPLED_STATES, SAMPLE_SEED);
        let sampled = t.elapsed().as_secs_f64();
        if states.is_empty() {
            say(&"no state of S_c was sampled");
            return None;
        }
        let parts = Parts {
            problem: built,
            level: searched,
            sampling: sampled,
        };
        Some((parts, level.level.to_f64().unwrap_or(f64::NAN)))
    })
}

/// Runs `rasp bench --deploy` over `files` (default: every shipped example
/// with a certified level), `runs` times each.
pub fn run(files: &[PathBuf], runs: usize) -> ExitCode {
    let files: Vec<PathBuf> = if files.is_empty() {
        DEPLOYED_EXAMPLES.iter().map(PathBuf::from).collect()
    } else {
        files.to_vec()
    };
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    println!(
        "| model | level `c` | bound problem s | level search s, 1 thread | level search s, {cores} threads | sampling s, 1 thread | sampling s, {cores} threads | total s, 1 thread | total s, {cores} threads | 1 thread / {cores} threads |"
    );
    println!("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|");
    for file in &files {
        let mut run = match synthesised(file) {
            Ok(Some(run)) if run.synthesis.certified => run,
            Ok(_) => {
                println!("| {} | not certified | | | | | | | | |", file.display());
                continue;
            }
            Err(code) => return code,
        };
        let (mut one, mut all, mut level) = (Vec::new(), Vec::new(), f64::NAN);
        for _ in 0..runs.max(1) {
            for (threads, into) in [(1, &mut one), (cores, &mut all)] {
                if let Some((p, c)) = analyse(&mut run, threads) {
                    level = c;
                    into.push(p);
                }
            }
        }
        if one.is_empty() || all.is_empty() {
            println!("| {} | none | | | | | | | | |", file.display());
            continue;
        }
        let m = |v: &[Parts], f: fn(&Parts) -> f64| median(v.iter().map(f).collect());
        let total = |p: &Parts| p.problem + p.level + p.sampling;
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
        "\nseconds, median of {} runs each, one process; the synthesis is done once per model and not timed, nor is the coverage of C_Psi; level search: with limits the states of C_Psi drawn and the refuting state searched from them, then the bisection's decisions and the final bound search; sampling: {SAMPLED_STATES} states of S_c",
        runs.max(1)
    );
    ExitCode::from(EXIT_OK)
}
