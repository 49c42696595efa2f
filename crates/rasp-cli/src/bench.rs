//! `rasp bench`: stage times of the synthesis per model, and the kappa
//! sweep that chose the default backstepping gain. Figures are medians over
//! repeated runs in one process; nothing here is asserted.

use crate::artifacts::{lowered, sim_config};
use crate::cli::BenchArgs;
use crate::closed_loop::Loop;
use crate::load::{EXIT_OK, load};
use rasp_dsl::Gains;
use rasp_synth::{SynthConfig, synthesize};
use std::path::PathBuf;
use std::process::ExitCode;
use std::time::{Duration, Instant};

/// The shipped examples that certify.
pub const CERTIFIED_EXAMPLES: [&str; 4] = [
    "examples/poly4.rasp",
    "examples/arm2-guided.rasp",
    "examples/mixed13.rasp",
    "examples/pointmass3.rasp",
];

fn median(mut v: Vec<f64>) -> f64 {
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
            let Ok(s) = synthesize(&loaded.model, &SynthConfig::default()) else {
                eprintln!("{}: synthesis failed", file.display());
                return ExitCode::from(crate::load::EXIT_INTERNAL);
            };
            let total = t.elapsed();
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
            name = loaded.model.name.clone();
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
            let Ok(s) = synthesize(&model, &cfg) else {
                continue;
            };
            let mut run = crate::synth::Run {
                loaded: crate::load::Loaded {
                    model,
                    ..clone_loaded(&loaded)
                },
                report: serde_json::Value::Null,
                synthesis: s,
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

fn clone_loaded(l: &crate::load::Loaded) -> crate::load::Loaded {
    crate::load::Loaded {
        path: l.path.clone(),
        source: l.source.clone(),
        model: l.model.clone(),
        parse_time: l.parse_time,
    }
}
