//! `rasp emit` and `rasp simulate`: the synthesis followed by one stage.

use crate::artifacts::{lowered, sim_config, simulate_and_plot, write_sources};
use crate::cli::{EmitArgs, EmitLang, SimulateArgs, SynthArgs};
use crate::load::{EXIT_OK, EXIT_UNCERTIFIED, EXIT_USAGE};
use crate::output::Staged;
use crate::synth::run_pipeline;
use rasp_codegen::Lang;
use std::process::ExitCode;

fn synth_args(file: &std::path::Path, allow_uncertified: bool) -> SynthArgs {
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
    }
}

/// Runs `rasp emit`.
pub fn run(args: &EmitArgs) -> ExitCode {
    let run = match run_pipeline(&synth_args(&args.file, args.allow_uncertified)) {
        Ok(r) => r,
        Err(code) => return ExitCode::from(code),
    };
    let lang = match args.lang {
        EmitLang::C => Lang::C,
        EmitLang::Rust => Lang::Rust,
    };
    let result = (|| -> std::io::Result<Option<Vec<String>>> {
        let Some(law) = lowered(&run)? else {
            return Ok(None);
        };
        let staged = Staged::new(&args.out)?;
        let files = write_sources(&law, &staged, &[lang])?;
        staged.commit()?;
        Ok(Some(files))
    })();
    match result {
        Ok(Some(files)) => {
            let mark = if run.synthesis.certified {
                "certified"
            } else {
                "NOT CERTIFIED"
            };
            println!(
                "wrote {} ({mark}) to {}",
                files.join(", "),
                args.out.display()
            );
            ExitCode::from(if run.synthesis.certified {
                EXIT_OK
            } else {
                EXIT_UNCERTIFIED
            })
        }
        Ok(None) => {
            no_controller(&run);
            eprintln!(
                "nothing written (use --allow-uncertified for the paper's controller, marked as not certified)"
            );
            ExitCode::from(EXIT_UNCERTIFIED)
        }
        Err(e) => {
            eprintln!("rasp: cannot write {}: {e}", args.out.display());
            ExitCode::from(EXIT_USAGE)
        }
    }
}

/// Runs `rasp simulate`.
pub fn simulate(args: &SimulateArgs) -> ExitCode {
    let mut run = match run_pipeline(&synth_args(&args.file, args.allow_uncertified)) {
        Ok(r) => r,
        Err(code) => return ExitCode::from(code),
    };
    let result = (|| -> std::io::Result<Option<serde_json::Value>> {
        let Some(law) = lowered(&run)? else {
            return Ok(None);
        };
        let Some(cfg) = sim_config(&run, args.samples, args.seed, 1000) else {
            return Err(std::io::Error::other(
                "the model has no `simulate { box ... }` to sample initial states from",
            ));
        };
        // Plots only with -o, staged so that a failed run leaves nothing behind.
        let staged = args.out.as_deref().map(Staged::new).transpose()?;
        let summary = simulate_and_plot(&mut run, law, &cfg, staged.as_ref())?;
        if let Some(staged) = staged {
            staged.write(
                "simulation.json",
                serde_json::to_string_pretty(&summary).unwrap_or_default(),
            )?;
            staged.commit()?;
        }
        Ok(Some(summary))
    })();
    match result {
        Ok(Some(summary)) => {
            if args.json {
                println!(
                    "{}",
                    serde_json::to_string_pretty(&summary).unwrap_or_default()
                );
            } else {
                let get = |k: &str| summary.get(k).map(|v| v.to_string()).unwrap_or_default();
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
                    "certificate_violations",
                    "min_psi_margin",
                    "max_abs_u",
                    "mean_time_to_target",
                ] {
                    println!("  {k:<24} {}", get(k));
                }
                if let Some(dir) = &args.out {
                    println!("wrote plots to {}", dir.display());
                }
            }
            let clean = summary["left_safe_set"] == 0 && summary["certificate_violations"] == 0;
            ExitCode::from(if run.synthesis.certified && clean {
                EXIT_OK
            } else {
                EXIT_UNCERTIFIED
            })
        }
        Ok(None) => {
            no_controller(&run);
            ExitCode::from(EXIT_UNCERTIFIED)
        }
        Err(e) => {
            eprintln!("rasp: {e}");
            ExitCode::from(EXIT_USAGE)
        }
    }
}

/// Says why there is no controller to emit or simulate.
fn no_controller(run: &crate::synth::Run) {
    eprintln!(
        "NOT CERTIFIED: {}",
        run.synthesis.reason.as_deref().unwrap_or("no controller")
    );
}
