//! `rasp synth`: from a model file to a certified controller in a directory.

use crate::cli::SynthArgs;
use crate::load::{
    EXIT_INTERNAL, EXIT_OK, EXIT_UNCERTIFIED, EXIT_USAGE, cas_diagnostics, load_as, report_invalid,
};
use crate::output::{Outputs, check_target};
use rasp_sos::SosError;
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
    /// The closed-loop simulation's counts, when one ran.
    pub simulation: Option<rasp_sim::Summary>,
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
        sdp_progress: crate::spinner::sdp_spinner(),
        ..SynthConfig::default()
    }
}

/// Loads and synthesises; prints errors and returns the exit status on failure.
pub fn run_pipeline(args: &SynthArgs) -> Result<Run, u8> {
    let loaded = load_as(&args.file, args.json)?;
    let synthesis = match synthesize(&loaded.model, &config(args)) {
        Ok(s) => s,
        Err(SynthError::Cas(errors)) => {
            let d = cas_diagnostics(&errors);
            report_invalid(&d, &loaded.source, &loaded.path, args.json);
            return Err(crate::load::EXIT_INVALID);
        }
        Err(SynthError::Settings(msg)) => {
            eprintln!("{}: {msg}", loaded.path);
            return Err(crate::load::EXIT_INVALID);
        }
        Err(SynthError::Solver {
            stage,
            error: error @ SosError::TooLarge { .. },
        }) => {
            eprintln!(
                "NOT CERTIFIED: {}: {stage} was not attempted: {error} (rasp's documented limit); lower k1_degree or multiplier_degree in the model's synthesis block, or give fewer outputs",
                loaded.path
            );
            return Err(EXIT_UNCERTIFIED);
        }
        Err(SynthError::Solver { stage, error }) => {
            eprintln!("rasp: {}: in {stage}, {error}", loaded.path);
            eprintln!(
                "rasp: the numerical solver could not handle this program; lower k1_degree or multiplier_degree, or rescale the model's sets so that their coefficients are of similar size"
            );
            return Err(EXIT_INTERNAL);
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
        simulation: None,
    })
}

/// The output directory: `-o DIR`, else `out/<model>`.
pub fn out_dir(args: &SynthArgs, model: &str) -> PathBuf {
    args.out
        .clone()
        .unwrap_or_else(|| PathBuf::from("out").join(model))
}

/// Adds the JSON and Markdown files of a run to `outputs`.
pub fn write_reports(run: &mut Run, outputs: &Outputs) -> std::io::Result<()> {
    if let Some(k1) = k1_json(&run.synthesis) {
        outputs.write("k1.json", pretty(&k1))?;
    }
    let cert = certificate_json(&mut run.synthesis, &run.loaded.model, &run.loaded.path);
    outputs.write("certificate.json", pretty(&cert))?;
    outputs.write("report.json", pretty(&run.report))?;
    outputs.write("report.md", report_md(&run.report))?;
    Ok(())
}

fn pretty(v: &Value) -> String {
    let mut s = serde_json::to_string_pretty(v).unwrap_or_else(|_| "null".into());
    s.push('\n');
    s
}

/// A few lines for the terminal; `dir` is where the files went, if anywhere.
pub fn summary(run: &Run, dir: Option<&std::path::Path>) -> String {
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
    // Warnings that know their expression point at it, as `rasp check` does.
    let warnings = &s.analysis.system.warnings;
    for w in warnings.iter().filter(|w| w.span().is_none()) {
        out.push_str(&format!("warning: {w}\n"));
    }
    let color = std::io::IsTerminal::is_terminal(&std::io::stdout())
        && std::env::var_os("NO_COLOR").is_none();
    out.push_str(&rasp_cas::warning_diagnostics(warnings).render(
        &run.loaded.source,
        &run.loaded.path,
        color,
    ));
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
    if let Some(fc) = run.report.get("floating_point_check") {
        out.push_str(&format!(
            "floating point: law and Psi evaluated at {} sampled states ({} in the certified set), {} non-finite\n",
            fc["candidates"],
            fc["certified_states"],
            fc["psi_non_finite"].as_u64().unwrap_or(0) + fc["control_non_finite"].as_u64().unwrap_or(0)
        ));
    }
    if let Some(d) = run.report.get("deployment") {
        out.push_str(&crate::deployment::summary_line(d));
    }
    if let Some(t) = run.report.get("disturbance_tolerance") {
        out.push_str(&crate::disturbance::summary_line(t));
    }
    if let Some(sim) = &run.simulation {
        let limits = if run.loaded.model.input_limits.iter().any(Option::is_some) {
            format!(
                "; {} trajectories broke an input limit",
                crate::artifacts::limit_violations(&run.report["simulation"])
            )
        } else {
            String::new()
        };
        // The proven reach time beside the simulated one, so that a bound
        // far above what trajectories take is visible.
        let proven = run.report["deployment"]["limits_met"] == serde_json::json!(true);
        let reach = match (
            sim.max_time_to_target,
            run.report["deployment"]["reach_time_bound"]
                .as_f64()
                .filter(|_| proven),
        ) {
            (Some(t), Some(b)) => {
                format!("; longest time to the target {t:.4e}, proven at most {b:.4e} from S_c")
            }
            (Some(t), None) => format!("; longest time to the target {t:.4e}"),
            _ => String::new(),
        };
        out.push_str(&format!(
            "simulation: {}{limits}{reach}\n",
            crate::artifacts::summary_line(sim)
        ));
    }
    if let Some(p) = run.report.get("sampled_data") {
        out.push_str(&match p["max_period_simulated"].as_f64() {
            Some(h) => format!(
                "sampled data: with u held over each period, all {} simulated trajectories stay safe and reach the target up to a period of {h:.4e} (simulated, not proven)\n",
                p["trajectories"]
            ),
            None => format!(
                "sampled data: already at a period of {:.4e} some simulated trajectory fails\n",
                p["first_failing_period"].as_f64().unwrap_or(f64::NAN)
            ),
        });
    }
    if s.certified {
        match &s.internal {
            Some(i) if !i.proven() => {
                out.push_str(&format!(
                    "CERTIFIED for the outputs only: exact rational certificate; {}{}\n",
                    i.sentence(),
                    simulated_ranges(run)
                ));
            }
            Some(i) => out.push_str(&format!(
                "CERTIFIED: exact rational certificate; {}\n",
                i.sentence()
            )),
            None => out.push_str("CERTIFIED: exact rational certificate\n"),
        }
    } else {
        out.push_str(&format!(
            "NOT CERTIFIED: {}\n",
            s.reason.as_deref().unwrap_or("unknown reason")
        ));
    }
    match dir {
        Some(d) => out.push_str(&format!("wrote {}\n", d.display())),
        None => out.push_str(
            "nothing written (a run that does not certify changes no file; --allow-uncertified writes the paper's controller marked NOT certified)\n",
        ),
    }
    out
}

/// `; in simulation theta stayed in [-5.4, 5.5]`: the range of each state
/// outside the chains, when a simulation ran.
fn simulated_ranges(run: &Run) -> String {
    let (Some(sim), Some(i)) = (&run.simulation, &run.synthesis.internal) else {
        return String::new();
    };
    let parts: Vec<String> = run
        .loaded
        .model
        .states
        .iter()
        .zip(&sim.state_ranges)
        .filter(|(s, _)| i.states.contains(&s.name))
        .map(|(s, (lo, hi))| format!("{} in [{lo:.4}, {hi:.4}]", s.name))
        .collect();
    if parts.is_empty() {
        String::new()
    } else {
        format!("; in simulation {}", parts.join(", "))
    }
}

/// Runs `rasp synth`.
pub fn run(args: &SynthArgs) -> ExitCode {
    // A bad -o is a usage error found before any solving, touching nothing.
    if let Some(dir) = &args.out
        && let Err(e) = check_target(dir)
    {
        eprintln!("rasp: {e}");
        return ExitCode::from(EXIT_USAGE);
    }
    let mut run = match run_pipeline(args) {
        Ok(r) => r,
        Err(code) => return ExitCode::from(code),
    };
    let dir = out_dir(args, &run.loaded.model.name);
    let written = (|| -> Result<Option<PathBuf>, String> {
        let outputs = Outputs::new(&dir).map_err(|e| e.to_string())?;
        crate::artifacts::write_artifacts(&mut run, &outputs, args)
            .map_err(|e| format!("cannot write {}: {e}", dir.display()))?;
        write_reports(&mut run, &outputs)
            .map_err(|e| format!("cannot write {}: {e}", dir.display()))?;
        let keep = run.synthesis.certified
            || (args.allow_uncertified && run.synthesis.controller.is_some());
        if !keep {
            return Ok(None);
        }
        outputs.commit().map_err(|e| e.to_string())?;
        Ok(Some(dir.clone()))
    })();
    let written = match written {
        Ok(d) => d,
        Err(e) => {
            eprintln!("rasp: {e}");
            return ExitCode::from(EXIT_USAGE);
        }
    };
    if args.json {
        println!("{}", pretty(&run.report).trim_end());
    } else {
        print!("{}", summary(&run, written.as_deref()));
    }
    ExitCode::from(if run.synthesis.certified {
        EXIT_OK
    } else {
        EXIT_UNCERTIFIED
    })
}
