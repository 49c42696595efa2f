//! `rasp check`: parse and validate a model, report a summary or the errors.

use std::io::IsTerminal;
use std::process::ExitCode;

use rasp_pipeline::check::{check, not_utf8, render_valid};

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
        Err(e) => {
            // A file that is not UTF-8 text is an invalid model.
            let report = not_utf8(&path, e.as_bytes(), e.utf8_error().valid_up_to());
            if args.json {
                if let Ok(text) = serde_json::to_string_pretty(&report) {
                    println!("{text}");
                }
            } else {
                let err = &report.errors[0];
                eprintln!("{path}:{}:{}: {}", err.line, err.column, err.message);
                eprintln!("{path}: 1 error");
            }
            return ExitCode::from(EXIT_INVALID);
        }
    };
    let (report, result) = check(&path, &source);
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
            Ok(warnings) => {
                let color =
                    std::io::stdout().is_terminal() && std::env::var_os("NO_COLOR").is_none();
                print!("{}", render_valid(&report, warnings, &source, color));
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
