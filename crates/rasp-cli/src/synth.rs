//! `rasp synth`: from a model file to a certified controller in a directory.

use crate::cli::{PrecisionArg, SynthArgs};
use crate::load::{EXIT_INTERNAL, EXIT_OK, EXIT_UNCERTIFIED, EXIT_USAGE, load_as, report_invalid};
use crate::output::{Outputs, usable};
use rasp_codegen::Precision;
use rasp_pipeline::synthesis::pretty;
use rasp_pipeline::{Options, PipelineError, Run, Silent, deliver, synthesise};
use rasp_sos::SosError;
use rasp_synth::SynthConfig;
use rasp_synth::k1::K1Form;
use rasp_synth::pipeline::SynthError;
use std::path::PathBuf;
use std::process::ExitCode;

/// The configuration the flags ask for.
pub fn config(args: &SynthArgs) -> SynthConfig {
    SynthConfig {
        form: if args.paper_form {
            K1Form::Paper
        } else {
            K1Form::Margin
        },
        allow_uncertified: args.allow_uncertified,
        paper_kappa: args.paper_kappa,
        search_guide: args.search_guide,
        progress: args.search_guide && crate::load::stderr_color(),
        sdp_progress: crate::spinner::sdp_spinner(),
        ..SynthConfig::default()
    }
}

/// The options of every stage that the flags ask for.
pub fn options(args: &SynthArgs) -> Options {
    Options {
        synthesis: config(args),
        samples: args.samples,
        simulate: !args.no_simulate,
        deploy: args.deploy,
        deploy_samples: args
            .deploy_samples
            .unwrap_or(rasp_pipeline::deployment::SAMPLED_STATES),
        decision_boxes: args.decision_boxes,
        precision: match args.precision {
            PrecisionArg::Double => Precision::Double,
            PrecisionArg::Single => Precision::Single,
        },
        sim_progress: std::io::IsTerminal::is_terminal(&std::io::stderr()),
    }
}

/// Loads and synthesises; prints errors and returns the exit status on failure.
pub fn run_pipeline(args: &SynthArgs) -> Result<Run, u8> {
    let loaded = load_as(&args.file, args.json)?;
    let (path, source) = (loaded.path.clone(), loaded.source.clone());
    synthesise(loaded, &config(args), &mut Silent).map_err(|e| failed(e, &path, &source, args))
}

/// Prints why the pipeline stopped; the exit status.
fn failed(e: PipelineError, path: &str, source: &str, args: &SynthArgs) -> u8 {
    match e {
        PipelineError::Invalid(d) => {
            report_invalid(&d, source, path, args.json);
            crate::load::EXIT_INVALID
        }
        PipelineError::Synthesis(SynthError::Cas(errors)) => {
            let d = rasp_cas::error_diagnostics(&errors);
            report_invalid(&d, source, path, args.json);
            crate::load::EXIT_INVALID
        }
        PipelineError::Synthesis(SynthError::Settings(msg)) => {
            eprintln!("{path}: {msg}");
            crate::load::EXIT_INVALID
        }
        PipelineError::Synthesis(SynthError::Solver {
            stage,
            error: error @ SosError::TooLarge { .. },
        }) => {
            eprintln!(
                "NOT CERTIFIED: {path}: {stage} was not attempted: {error} (rasp's documented limit); lower k1_degree or multiplier_degree in the model's synthesis block, or give fewer outputs"
            );
            EXIT_UNCERTIFIED
        }
        PipelineError::Synthesis(SynthError::Solver { stage, error }) => {
            eprintln!("rasp: {path}: in {stage}, {error}");
            eprintln!(
                "rasp: the numerical solver could not handle this program; lower k1_degree or multiplier_degree, or rescale the model's sets so that their coefficients are of similar size"
            );
            EXIT_INTERNAL
        }
        PipelineError::Synthesis(e) => {
            eprintln!("rasp: internal error: {e}");
            eprintln!(
                "rasp: this is a bug in rasp, not in the model; please report it with the model file"
            );
            EXIT_INTERNAL
        }
        e => {
            eprintln!("rasp: {path}: {e}");
            EXIT_USAGE
        }
    }
}

/// The output directory: `-o DIR`, else `out/<model>`.
pub fn out_dir(args: &SynthArgs, model: &str) -> PathBuf {
    args.out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out").join(model))
}

/// Runs `rasp synth`.
pub fn run(args: &SynthArgs) -> ExitCode {
    // A bad -o is a usage error found before any solving, touching nothing.
    if let Err(code) = usable(args.out.as_deref()) {
        return code;
    }
    let run = match run_pipeline(args) {
        Ok(r) => r,
        Err(code) => return ExitCode::from(code),
    };
    let dir = out_dir(args, &run.loaded.model.name);
    let written = (|| -> Result<_, String> {
        let outputs = Outputs::new(&dir).map_err(|e| e.to_string())?;
        let cannot = |e: &dyn std::fmt::Display| format!("cannot write {}: {e}", dir.display());
        let outcome = deliver(run, &options(args), &mut Silent).map_err(|e| cannot(&e))?;
        for f in &outcome.artifacts.files {
            outputs
                .write(&f.name, &f.contents)
                .map_err(|e| cannot(&e))?;
        }
        if !outcome.keep(args.allow_uncertified) {
            return Ok((outcome, None));
        }
        outputs.commit().map_err(|e| e.to_string())?;
        Ok((outcome, Some(dir.clone())))
    })();
    let (outcome, written) = match written {
        Ok(d) => d,
        Err(e) => {
            eprintln!("rasp: {e}");
            return ExitCode::from(EXIT_USAGE);
        }
    };
    let run = &outcome.run;
    if args.json {
        println!("{}", pretty(&run.report).trim_end());
    } else {
        let color = std::io::IsTerminal::is_terminal(&std::io::stdout())
            && std::env::var_os("NO_COLOR").is_none();
        print!("{}", rasp_pipeline::summary::summary(run, color));
        match written {
            Some(d) => println!("wrote {}", d.display()),
            None => println!(
                "nothing written (a run that does not certify changes no file; --allow-uncertified writes the paper's controller marked NOT certified)"
            ),
        }
    }
    ExitCode::from(if run.synthesis.certified {
        EXIT_OK
    } else {
        EXIT_UNCERTIFIED
    })
}
