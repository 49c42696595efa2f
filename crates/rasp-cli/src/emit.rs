//! `rasp emit` and `rasp simulate`: the synthesis followed by one stage.

use crate::cli::{DisturbanceArg, EmitArgs, EmitLang, PrecisionArg, SimulateArgs, SynthArgs};
use crate::load::{EXIT_OK, EXIT_UNCERTIFIED, EXIT_USAGE};
use crate::output::{Outputs, usable};
use crate::synth::run_pipeline;
use rasp_codegen::{Lang, Precision};
use rasp_pipeline::deployment::for_emit;
use rasp_pipeline::law::{Emitted, Target, emit, prepare};
use rasp_pipeline::simulation::{
    SimulateOptions, Simulated, clean, limit_violations, sim_config, simulate_run, simulation_text,
    summary_line,
};
use rasp_pipeline::{DEFAULT_SEED, PipelineError, Run, Silent};
use std::path::Path;
use std::process::ExitCode;

/// The synthesis `rasp emit` and `rasp simulate` start from: `synth`'s defaults.
fn synth_args(file: &Path, allow_uncertified: bool) -> SynthArgs {
    SynthArgs {
        file: file.to_path_buf(),
        allow_uncertified,
        no_simulate: true,
        ..SynthArgs::default()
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
    let precision = match args.precision {
        PrecisionArg::Double => Precision::Double,
        PrecisionArg::Single => Precision::Single,
    };
    let target = match args.lang {
        EmitLang::C => Target::Code(Lang::C, precision),
        EmitLang::Rust => Target::Code(Lang::Rust, precision),
        EmitLang::Casadi => Target::Casadi,
    };
    let cfg = sim_config(&run, None, DEFAULT_SEED, 0);
    let Some(closed) = prepare(&mut run, cfg.as_ref()) else {
        no_controller(&run);
        eprintln!(
            "nothing written (use --allow-uncertified for the paper's controller, marked as not certified)"
        );
        return ExitCode::from(EXIT_UNCERTIFIED);
    };
    let (deployed, ignored) = for_emit(&mut run, &closed, cfg.as_ref(), args.ignore_limits);
    if let Some(why) = ignored {
        eprintln!("rasp: --ignore-limits: {why}");
    }
    let certified = run.synthesis.certified;
    if !certified && !args.allow_uncertified {
        no_controller(&run);
        eprintln!("nothing written to {}", args.out.display());
        return ExitCode::from(EXIT_UNCERTIFIED);
    }
    let result = (|| -> Result<Vec<String>, String> {
        let outputs = Outputs::new(&args.out).map_err(|e| e.to_string())?;
        let cannot = |e: std::io::Error| format!("cannot write {}: {e}", args.out.display());
        let Emitted { files, single } = emit(&run, &closed, cfg.as_ref(), target, deployed)?;
        if let Some(s) = single {
            println!("{}", s.line());
        }
        for (name, text) in &files {
            outputs.write(name, text).map_err(cannot)?;
        }
        outputs.commit().map_err(|e| e.to_string())?;
        Ok(files.into_iter().map(|(name, _)| name).collect())
    })();
    match result {
        Ok(files) => {
            let mark = ["NOT CERTIFIED", "certified"][usize::from(certified)];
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
    let run = match run_pipeline(&synth_args(&args.file, args.allow_uncertified)) {
        Ok(r) => r,
        Err(code) => return ExitCode::from(code),
    };
    let path = run.loaded.path.clone();
    let opts = SimulateOptions {
        samples: args.samples,
        seed: args.seed,
        period: args.period,
        disturbance: args.disturbance.map(|d| match d {
            DisturbanceArg::Worst => rasp_sim::DisturbanceMode::Worst,
            DisturbanceArg::Random => rasp_sim::DisturbanceMode::Random,
        }),
        disturbance_hold: args.disturbance_hold,
        deploy: args.deploy,
        decision_boxes: args.decision_boxes,
        plots: args.out.is_some(),
        progress: std::io::IsTerminal::is_terminal(&std::io::stderr()),
    };
    let (run, simulated) = match simulate_run(run, &opts, &mut Silent) {
        Ok((run, Some(s))) => (run, s),
        Ok((run, None)) => {
            no_controller(&run);
            return ExitCode::from(EXIT_UNCERTIFIED);
        }
        Err(e @ (PipelineError::NoSimulationBox | PipelineError::Disturbance(_))) => {
            eprintln!("rasp: {path}: {e}");
            return ExitCode::from(EXIT_USAGE);
        }
        Err(e) => {
            eprintln!("rasp: {e}");
            return ExitCode::from(EXIT_USAGE);
        }
    };
    let Simulated {
        summary,
        json,
        plots,
    } = simulated;
    let ok = run.synthesis.certified && clean(&summary) && limit_violations(&json) == 0;
    // Plots only with -o, collected so that a failed run writes nothing.
    let written = (|| -> Result<(), String> {
        let Some(dir) = args.out.as_deref() else {
            return Ok(());
        };
        let outputs = Outputs::new(dir).map_err(|e| e.to_string())?;
        if !(ok || args.allow_uncertified) {
            return Ok(());
        }
        for p in plots {
            outputs.write(&p.name, p.bytes).map_err(|e| e.to_string())?;
        }
        let text = serde_json::to_string_pretty(&json).unwrap_or_default();
        outputs
            .write("simulation.json", text)
            .map_err(|e| e.to_string())?;
        outputs.commit().map_err(|e| e.to_string())?;
        Ok(())
    })();
    if let Err(e) = written {
        eprintln!("rasp: {e}");
        return ExitCode::from(EXIT_USAGE);
    }
    if args.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&json).unwrap_or_default()
        );
    } else {
        print!("{}", simulation_text(&run, &json, &summary));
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

/// Says why there is no controller to emit or simulate.
fn no_controller(run: &Run) {
    eprintln!(
        "NOT CERTIFIED: {}",
        run.synthesis.reason.as_deref().unwrap_or("no controller")
    );
}
