//! `rasp synth`: from a model file to a certified controller in a directory.

use crate::cli::SynthArgs;
use crate::load::{
    EXIT_INTERNAL, EXIT_OK, EXIT_UNCERTIFIED, EXIT_USAGE, cas_diagnostics, load, print_diagnostics,
};
use crate::output::Staged;
use rasp_synth::k1::K1Form;
use rasp_synth::pipeline::{SynthError, Synthesis};
use rasp_synth::report::{certificate_json, k1_json, report_json, report_md};
use rasp_synth::{SynthConfig, synthesize};
use serde_json::Value;
use std::path::PathBuf;
use std::process::ExitCode;

/// A finished synthesis with its report, ready to be written or extended.
pub struct Run {
    /// The loaded model.
    pub loaded: crate::load::Loaded,
    /// Everything the pipeline produced.
    pub synthesis: Synthesis,
    /// `report.json`, to which later stages add keys.
    pub report: Value,
}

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
        ..SynthConfig::default()
    }
}

/// Loads and synthesises; prints errors and returns the exit status on failure.
pub fn run_pipeline(args: &SynthArgs) -> Result<Run, u8> {
    let loaded = load(&args.file)?;
    let synthesis = match synthesize(&loaded.model, &config(args)) {
        Ok(s) => s,
        Err(SynthError::Cas(errors)) => {
            print_diagnostics(&cas_diagnostics(&errors), &loaded.source, &loaded.path);
            return Err(crate::load::EXIT_INVALID);
        }
        Err(SynthError::Settings(msg)) => {
            eprintln!("{}: {msg}", loaded.path);
            return Err(crate::load::EXIT_INVALID);
        }
        Err(e) => {
            eprintln!("rasp: internal error: {e}");
            eprintln!(
                "rasp: this is a bug in rasp, not in the model; please report it with the model file"
            );
            return Err(EXIT_INTERNAL);
        }
    };
    let report = report_json(
        &synthesis,
        &loaded.model.name,
        &loaded.path,
        loaded.parse_time,
    );
    Ok(Run {
        loaded,
        synthesis,
        report,
    })
}

/// The output directory: `-o DIR`, else `out/<model>`.
pub fn out_dir(args: &SynthArgs, model: &str) -> PathBuf {
    args.out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out").join(model))
}

/// Writes the JSON and Markdown files of a run into the staging directory.
pub fn write_reports(run: &mut Run, staged: &Staged) -> std::io::Result<()> {
    if let Some(k1) = k1_json(&run.synthesis) {
        staged.write("k1.json", pretty(&k1))?;
    }
    let cert = certificate_json(&mut run.synthesis, &run.loaded.model, &run.loaded.path);
    staged.write("certificate.json", pretty(&cert))?;
    staged.write("report.json", pretty(&run.report))?;
    staged.write("report.md", report_md(&run.report))?;
    Ok(())
}

fn pretty(v: &Value) -> String {
    let mut s = serde_json::to_string_pretty(v).unwrap_or_else(|_| "null".into());
    s.push('\n');
    s
}

/// A few lines for the terminal.
pub fn summary(run: &Run, dir: &std::path::Path) -> String {
    let s = &run.synthesis;
    let mut out = String::new();
    let gamma: Vec<String> = s
        .analysis
        .system
        .gamma
        .iter()
        .map(|g| g.to_string())
        .collect();
    out.push_str(&format!(
        "{}: relative degree {{{}}}, det A = {}\n",
        run.loaded.path,
        gamma.join(", "),
        s.analysis.system.det_a_text
    ));
    for w in &s.analysis.system.warnings {
        out.push_str(&format!("warning: {w}\n"));
    }
    if let Some(k1) = &s.k1 {
        let detail = &run.report["sos"];
        let margin = k1
            .stats
            .margin
            .map(|m| format!(", margin {m:.3e}"))
            .unwrap_or_default();
        let bases: Vec<String> = k1
            .stats
            .basis_sizes
            .iter()
            .map(|(name, n)| format!("{name} {n}"))
            .collect();
        out.push_str(&format!(
            "step one: {} (lambda = {}{margin}; Gram matrix sides: {})\n",
            detail["status"].as_str().unwrap_or(""),
            rasp_poly::q_to_string(&k1.lambda),
            bases.join(", ")
        ));
    }
    if let Some(c) = s.coverage.filter(|_| s.guide.is_some()) {
        out.push_str(&format!(
            "guide {} covers {:.1}% of the safe set\n",
            s.guiding_name,
            100.0 * c
        ));
    }
    if s.backstep.is_some() {
        out.push_str("step two: backstepping done; certificate identity checked exactly\n");
    }
    if s.certified {
        out.push_str("CERTIFIED: exact rational certificate\n");
    } else {
        out.push_str(&format!(
            "NOT CERTIFIED: {}\n",
            s.reason.as_deref().unwrap_or("unknown reason")
        ));
    }
    out.push_str(&format!("wrote {}\n", dir.display()));
    out
}

/// Runs `rasp synth`.
pub fn run(args: &SynthArgs) -> ExitCode {
    let mut run = match run_pipeline(args) {
        Ok(r) => r,
        Err(code) => return ExitCode::from(code),
    };
    let dir = out_dir(args, &run.loaded.model.name);
    let written = (|| -> std::io::Result<PathBuf> {
        let staged = Staged::new(&dir)?;
        crate::artifacts::write_artifacts(&mut run, &staged, args)?;
        write_reports(&mut run, &staged)?;
        staged.commit()
    })();
    let dir = match written {
        Ok(d) => d,
        Err(e) => {
            eprintln!("rasp: cannot write {}: {e}", dir.display());
            return ExitCode::from(EXIT_USAGE);
        }
    };
    if args.json {
        println!("{}", pretty(&run.report).trim_end());
    } else {
        print!("{}", summary(&run, &dir));
    }
    ExitCode::from(if run.synthesis.certified {
        EXIT_OK
    } else {
        EXIT_UNCERTIFIED
    })
}
