//! `rasp check`: parse and validate a model, report a summary or the errors.

use std::io::IsTerminal;
use std::process::ExitCode;

use rasp_dsl::{Diagnostics, line_col};
use rasp_pipeline::check::{CheckReport, ErrorReport, add_analysis, build_report, render_summary};

use crate::cli::CheckArgs;

/// Exit status of a valid model.
const EXIT_VALID: u8 = 0;
/// Exit status of an invalid model.
const EXIT_INVALID: u8 = 1;
/// Exit status of a usage or I/O error.
const EXIT_USAGE: u8 = 2;

/// Runs `rasp check` and returns the exit status.
pub fn run(args: &CheckArgs) -> ExitCode {
    let path = args.file.display().to_string();
    let bytes = match std::fs::read(&args.file) {
        Ok(b) => b,
        Err(e) => {
            eprintln!("rasp: cannot read {path}: {e}");
            return ExitCode::from(EXIT_USAGE);
        }
    };
    let source = match String::from_utf8(bytes) {
        Ok(s) => s,
        Err(e) => return not_utf8(args, &path, &e),
    };
    let result = rasp_dsl::parse_model(&source, &path);
    let mut report = build_report(&path, &source, &result);
    let mut warnings = Diagnostics::default();
    let result = match result {
        Ok(model) => match add_analysis(&mut report, &model, &source) {
            Ok(w) => {
                warnings = w;
                Ok(model)
            }
            Err(d) => Err(d),
        },
        Err(d) => Err(d),
    };
    if args.json {
        match serde_json::to_string_pretty(&report) {
            Ok(text) => println!("{text}"),
            Err(e) => {
                eprintln!("rasp: cannot write the report: {e}");
                return ExitCode::from(EXIT_USAGE);
            }
        }
    } else {
        match &result {
            Ok(_) => {
                print!("{}", render_summary(&report));
                if let Some(cas) = &report.cas {
                    for line in cas.to_string().lines() {
                        println!("  {line}");
                    }
                    // Warnings without a place in the source stay in the summary.
                    for w in &cas.warnings {
                        if !report.located_warnings.iter().any(|l| &l.message == w) {
                            println!("  warning: {w}");
                        }
                    }
                    let color =
                        std::io::stdout().is_terminal() && std::env::var_os("NO_COLOR").is_none();
                    print!("{}", warnings.render(&source, &path, color));
                }
            }
            Err(diagnostics) => {
                let color =
                    std::io::stderr().is_terminal() && std::env::var_os("NO_COLOR").is_none();
                eprint!("{}", diagnostics.render(&source, &path, color));
                let n = diagnostics.len();
                eprintln!("{path}: {n} error{}", if n == 1 { "" } else { "s" });
            }
        }
    }
    ExitCode::from(if result.is_ok() {
        EXIT_VALID
    } else {
        EXIT_INVALID
    })
}

/// A file that is not UTF-8 text is an invalid model, located at the first bad byte.
fn not_utf8(args: &CheckArgs, path: &str, e: &std::string::FromUtf8Error) -> ExitCode {
    let valid_up_to = e.utf8_error().valid_up_to();
    let prefix = String::from_utf8_lossy(&e.as_bytes()[..valid_up_to]).into_owned();
    let (line, column) = line_col(&prefix, prefix.len());
    let message = format!("the file is not UTF-8 text (invalid byte at offset {valid_up_to})");
    if args.json {
        let stem = std::path::Path::new(path)
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or("model")
            .to_string();
        let report = CheckReport::invalid(
            path,
            stem,
            vec![ErrorReport {
                line,
                column,
                end_line: line,
                end_column: column + 1,
                message,
                help: None,
            }],
        );
        if let Ok(text) = serde_json::to_string_pretty(&report) {
            println!("{text}");
        }
    } else {
        eprintln!("{path}:{line}:{column}: {message}");
        eprintln!("{path}: 1 error");
    }
    ExitCode::from(EXIT_INVALID)
}
