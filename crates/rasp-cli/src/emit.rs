//! `rasp emit` and `rasp simulate`: the synthesis followed by one stage.

use crate::artifacts::{
    DEFAULT_SEED, clean, final_law, prepare, sim_config, simulate_and_plot, summary_line,
    write_sources,
};
use crate::cli::{EmitArgs, EmitLang, SimulateArgs, SynthArgs};
use crate::load::{EXIT_OK, EXIT_UNCERTIFIED, EXIT_USAGE};
use crate::output::{Outputs, check_target};
use crate::synth::run_pipeline;
use rasp_codegen::Lang;
use std::path::Path;
use std::process::ExitCode;

fn synth_args(file: &Path, allow_uncertified: bool) -> SynthArgs {
    SynthArgs {
        file: file.to_path_buf(),
        out: None,
        json: false,
        allow_uncertified,
        paper_form: false,
        paper_kappa: false,
        samples: None,
        no_simulate: true,
        search_guide: false,
        deploy: false,
    }
}

/// Checks `-o` before any work; prints the usage error.
fn usable(dir: Option<&Path>) -> Result<(), ExitCode> {
    match dir.map(check_target) {
        Some(Err(e)) => {
            eprintln!("rasp: {e}");
            Err(ExitCode::from(EXIT_USAGE))
        }
        _ => Ok(()),
    }
}

/// Runs `rasp emit`.
pub fn run(args: &EmitArgs) -> ExitCode {
    if let Err(code) = usable(Some(&args.out)) {
        return code;
    }
    let mut run = match run_pipeline(&synth_args(&args.file, args.allow_uncertified)) {
        Ok(r) => r,
        Err(code) => return ExitCode::from(code),
    };
    let lang = match args.lang {
        EmitLang::C => Lang::C,
        EmitLang::Rust => Lang::Rust,
    };
    let cfg = sim_config(&run, None, DEFAULT_SEED, 0);
    let Some(closed) = prepare(&mut run, cfg.as_ref()) else {
        no_controller(&run);
        eprintln!(
            "nothing written (use --allow-uncertified for the paper's controller, marked as not certified)"
        );
        return ExitCode::from(EXIT_UNCERTIFIED);
    };
    let certified = run.synthesis.certified;
    if !certified && !args.allow_uncertified {
        no_controller(&run);
        eprintln!("nothing written to {}", args.out.display());
        return ExitCode::from(EXIT_UNCERTIFIED);
    }
    let law = final_law(&run, &closed);
    let result = (|| -> Result<Vec<String>, String> {
        let outputs = Outputs::new(&args.out).map_err(|e| e.to_string())?;
        let files = write_sources(&law, &outputs, &[lang])
            .map_err(|e| format!("cannot write {}: {e}", args.out.display()))?;
        outputs.commit().map_err(|e| e.to_string())?;
        Ok(files)
    })();
    match result {
        Ok(files) => {
            let mark = if certified {
                "certified"
            } else {
                "NOT CERTIFIED"
            };
            println!(
                "wrote {} ({mark}) to {}",
                files.join(", "),
                args.out.display()
            );
            ExitCode::from(if certified { EXIT_OK } else { EXIT_UNCERTIFIED })
        }
        Err(e) => {
            eprintln!("rasp: {e}");
            ExitCode::from(EXIT_USAGE)
        }
    }
}

/// Runs `rasp simulate`.
pub fn simulate(args: &SimulateArgs) -> ExitCode {
    if let Err(code) = usable(args.out.as_deref()) {
        return code;
    }
    let mut run = match run_pipeline(&synth_args(&args.file, args.allow_uncertified)) {
        Ok(r) => r,
        Err(code) => return ExitCode::from(code),
    };
    let Some(cfg) = sim_config(&run, args.samples, args.seed, 1000) else {
        eprintln!(
            "rasp: {}: the model has no `simulate {{ box ... }}` to sample initial states from",
            run.loaded.path
        );
        return ExitCode::from(EXIT_USAGE);
    };
    let Some(closed) = prepare(&mut run, Some(&cfg)) else {
        no_controller(&run);
        return ExitCode::from(EXIT_UNCERTIFIED);
    };
    let result = (|| -> Result<_, String> {
        // Plots only with -o, collected so that a failed run writes nothing.
        let outputs = args
            .out
            .as_deref()
            .map(Outputs::new)
            .transpose()
            .map_err(|e| e.to_string())?;
        let (summary, json) =
            simulate_and_plot(&run, &closed, &cfg, outputs.as_ref()).map_err(|e| e.to_string())?;
        let ok = run.synthesis.certified && clean(&summary);
        if let Some(outputs) = outputs.filter(|_| ok || args.allow_uncertified) {
            outputs
                .write(
                    "simulation.json",
                    serde_json::to_string_pretty(&json).unwrap_or_default(),
                )
                .map_err(|e| e.to_string())?;
            outputs.commit().map_err(|e| e.to_string())?;
        }
        Ok((summary, json, ok))
    })();
    let (summary, json, ok) = match result {
        Ok(r) => r,
        Err(e) => {
            eprintln!("rasp: {e}");
            return ExitCode::from(EXIT_USAGE);
        }
    };
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&json).unwrap_or_default()
        );
    } else {
        let get = |k: &str| json.get(k).map(|v| v.to_string()).unwrap_or_default();
        println!(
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
            "mean_time_to_target",
        ] {
            println!("  {k:<24} {}", get(k));
        }
        for (name, (lo, hi)) in outside_chains(&run, &summary) {
            println!("  range of {name} (outside the chains) [{lo:.6e}, {hi:.6e}]");
        }
        if let Some(dir) = &args.out {
            if ok || args.allow_uncertified {
                println!("wrote plots and simulation.json to {}", dir.display());
            } else {
                println!("nothing written to {}", dir.display());
            }
        }
    }
    if !run.synthesis.certified {
        no_controller(&run);
    } else if !clean(&summary) {
        eprintln!("NOT CLEAN: {}", summary_line(&summary));
    }
    ExitCode::from(if ok { EXIT_OK } else { EXIT_UNCERTIFIED })
}

/// The range along the trajectories of each state outside the chains: the
/// internal dynamics the certificate says nothing about.
fn outside_chains(
    run: &crate::synth::Run,
    summary: &rasp_sim::Summary,
) -> Vec<(String, (f64, f64))> {
    let a = &run.synthesis.analysis.system;
    let outside: Vec<&String> = a
        .warnings
        .iter()
        .flat_map(|w| match w {
            rasp_cas::CasWarning::InternalDynamics { outside, .. } => outside.iter().collect(),
            _ => Vec::new(),
        })
        .collect();
    let names: Vec<String> = run
        .loaded
        .model
        .states
        .iter()
        .map(|s| s.name.clone())
        .collect();
    names
        .into_iter()
        .zip(summary.state_ranges.iter().copied())
        .filter(|(n, _)| outside.contains(&n))
        .collect()
}

/// Says why there is no controller to emit or simulate.
fn no_controller(run: &crate::synth::Run) {
    eprintln!(
        "NOT CERTIFIED: {}",
        run.synthesis.reason.as_deref().unwrap_or("no controller")
    );
}
