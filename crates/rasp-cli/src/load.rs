//! Reading a model file: the one place the CLI turns a path into a `Model`
//! or into rendered diagnostics.

use rasp_dsl::Diagnostics;
use rasp_pipeline::{Model, PipelineError};
use std::io::IsTerminal;
use std::path::Path;
use std::time::Instant;

/// Exit status of a valid model / certified run.
pub const EXIT_OK: u8 = 0;
/// Exit status of an invalid model.
pub const EXIT_INVALID: u8 = 1;
/// Exit status of a usage or I/O error.
pub const EXIT_USAGE: u8 = 2;
/// Exit status of a run that completed without certifying anything.
pub const EXIT_UNCERTIFIED: u8 = 3;
/// Exit status of an internal failure (a bug in rasp, such as a failed identity check).
pub const EXIT_INTERNAL: u8 = 4;

/// Whether diagnostics on stderr should be coloured.
pub fn stderr_color() -> bool {
    std::io::stderr().is_terminal() && std::env::var_os("NO_COLOR").is_none()
}

/// Reads and parses `file`; on failure prints what went wrong and returns the exit status.
pub fn load(file: &Path) -> Result<Model, u8> {
    load_as(file, false)
}

/// [`load`], printing the errors of an invalid model as the JSON of
/// `rasp check --json` on stdout when `json` is set.
pub fn load_as(file: &Path, json: bool) -> Result<Model, u8> {
    let path = file.display().to_string();
    let t = Instant::now();
    let source = match std::fs::read(file) {
        Ok(bytes) => match String::from_utf8(bytes) {
            Ok(s) => s,
            Err(e) => {
                eprintln!(
                    "{path}: the file is not UTF-8 text (invalid byte at offset {})",
                    e.utf8_error().valid_up_to()
                );
                return Err(EXIT_INVALID);
            }
        },
        Err(e) => {
            eprintln!("rasp: cannot read {path}: {e}");
            return Err(EXIT_USAGE);
        }
    };
    match Model::parse(source.clone(), &path) {
        // The time to read the file counts as parsing.
        Ok(model) => Ok(Model {
            parse_time: t.elapsed(),
            ..model
        }),
        Err(PipelineError::Invalid(d)) => {
            report_invalid(&d, &source, &path, json);
            Err(EXIT_INVALID)
        }
        Err(e) => {
            eprintln!("{path}: {e}");
            Err(EXIT_INVALID)
        }
    }
}

/// The errors of an invalid model: rendered on stderr, or as the JSON of
/// `rasp check --json` on stdout.
pub fn report_invalid(d: &Diagnostics, source: &str, path: &str, json: bool) {
    if json {
        println!("{}", rasp_pipeline::check::invalid_json(path, source, d));
    } else {
        print_diagnostics(d, source, path);
    }
}

/// Prints diagnostics and a count line on stderr.
pub fn print_diagnostics(d: &Diagnostics, source: &str, path: &str) {
    eprint!("{}", d.render(source, path, stderr_color()));
    let n = d.len();
    eprintln!("{path}: {n} error{}", if n == 1 { "" } else { "s" });
}
