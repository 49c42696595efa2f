//! `rasp emit` and `rasp simulate`: the synthesis followed by one stage.

use crate::cli::{EmitArgs, EmitLang, PrecisionArg, SimulateArgs, SynthArgs};
use crate::load::{EXIT_OK, EXIT_UNCERTIFIED, EXIT_USAGE};
use crate::output::{Outputs, check_target};
use crate::synth::run_pipeline;
use rasp_codegen::{Lang, Precision, sources};
use rasp_pipeline::closed_loop::control_law;
use rasp_pipeline::law::{final_law, law_in, prepare};
use rasp_pipeline::simulation::{
    Simulated, clean, limit_violations, sim_config, simulate_and_plot, summary_line,
};
use rasp_pipeline::{DEFAULT_SEED, Run, deployment};
use std::path::Path;
use std::process::ExitCode;

pub(crate) fn synth_args(file: &Path, allow_uncertified: bool) -> SynthArgs {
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
        deploy_samples: None,
        decision_boxes: None,
        precision: PrecisionArg::Double,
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
        EmitLang::C => Some(Lang::C),
        EmitLang::Rust => Some(Lang::Rust),
        EmitLang::Casadi => None,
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
    let result = (|| -> Result<Vec<String>, String> {
        let outputs = Outputs::new(&args.out).map_err(|e| e.to_string())?;
        let cannot = |e: std::io::Error| format!("cannot write {}: {e}", args.out.display());
        let files = match lang {
            Some(lang) => {
                let precision = match args.precision {
                    PrecisionArg::Double => Precision::Double,
                    PrecisionArg::Single => Precision::Single,
                };
                let (law, single) = law_in(&run, &closed, cfg.as_ref(), precision)?;
                if let Some(s) = single {
                    println!("{}", s.line());
                }
                let mut names = Vec::new();
                for (name, text) in sources(&law, lang) {
                    outputs.write(&name, text).map_err(cannot)?;
                    names.push(name);
                }
                names
            }
            None => {
                let law = control_law(&run.synthesis, &run.loaded.model.name, &run.loaded.path)
                    .ok_or("the run has no control law")?;
                let mut law = law;
                law.certified = final_law(&run, &closed).info().certified.clone();
                let bounds = cfg.as_ref().map(|c| c.bounds.as_slice());
                let name = format!("{}_casadi.py", law.ident());
                let text = rasp_codegen::emit_casadi(&law, bounds);
                outputs.write(&name, text).map_err(cannot)?;
                vec![name]
            }
        };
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
    let Some(mut cfg) = sim_config(&run, args.samples, args.seed, 1000).map(|mut c| {
        c.progress = std::io::IsTerminal::is_terminal(&std::io::stderr());
        c
    }) else {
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
    // With declared input limits (or `--deploy`) the trajectories start in
    // the certified level set S_c, where the bounds are proven.
    let initial = deployment::wanted(&run, args.deploy)
        .then(|| {
            let n = deployment::SAMPLED_STATES;
            deployment::analyse(&mut run, &closed, Some(&cfg), n, args.decision_boxes)
        })
        .flatten()
        .map(|d| d.initial_states(cfg.samples));
    cfg.period = args.period;
    if let Some(mode) = args.disturbance {
        let bounds = match rasp_pipeline::disturbance::simulated_box(&run) {
            Ok(b) => b,
            Err(e) => {
                eprintln!("rasp: {}: {e}", run.loaded.path);
                return ExitCode::from(EXIT_USAGE);
            }
        };
        cfg.disturbance = Some(rasp_sim::DisturbanceDrive {
            mode: match mode {
                crate::cli::DisturbanceArg::Worst => rasp_sim::DisturbanceMode::Worst,
                crate::cli::DisturbanceArg::Random => rasp_sim::DisturbanceMode::Random,
            },
            bounds,
            hold: args.disturbance_hold,
        });
        // Under a certified bound the certificate keeps half its rate.
        cfg.rate_share = 0.5;
    }
    let result = (|| -> Result<_, String> {
        // Plots only with -o, collected so that a failed run writes nothing.
        let outputs = args
            .out
            .as_deref()
            .map(Outputs::new)
            .transpose()
            .map_err(|e| e.to_string())?;
        let Simulated {
            summary,
            json,
            plots,
        } = simulate_and_plot(&run, &closed, &cfg, outputs.is_some(), initial)
            .map_err(|e| e.to_string())?;
        let ok = run.synthesis.certified && clean(&summary) && limit_violations(&json) == 0;
        if let Some(outputs) = outputs.filter(|_| ok || args.allow_uncertified) {
            for p in plots {
                outputs.write(&p.name, p.bytes).map_err(|e| e.to_string())?;
            }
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
            "limit_violations",
            "mean_time_to_target",
            "period",
            "disturbance",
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
fn outside_chains(run: &Run, summary: &rasp_sim::Summary) -> Vec<(String, (f64, f64))> {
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
fn no_controller(run: &Run) {
    eprintln!(
        "NOT CERTIFIED: {}",
        run.synthesis.reason.as_deref().unwrap_or("no controller")
    );
}
