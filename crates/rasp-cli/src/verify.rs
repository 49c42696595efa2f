//! `rasp verify MODEL DIR`: re-checks a synthesis directory against its
//! model. The libraries re-derive the certificates and the backstepping and
//! regenerate the C and Rust, compared byte for byte with the directory's.

use crate::load::{EXIT_INVALID, EXIT_OK, EXIT_UNCERTIFIED, EXIT_USAGE, load, print_diagnostics};
use clap::Args;
use rasp_pipeline::verify::add_folder_checks;
use rasp_synth::verify::{Files, VerifyError, verify};
use std::path::{Path, PathBuf};
use std::process::ExitCode;

/// Arguments of `rasp verify`.
#[derive(Debug, Args)]
pub struct VerifyArgs {
    /// The model file (`.rasp`) the directory was synthesised from.
    pub model: PathBuf,
    /// The directory `rasp synth` wrote (`certificate.json`, `k1.json`, the generated code).
    pub dir: PathBuf,
    /// Print every check and its result as one JSON object.
    #[arg(long)]
    pub json: bool,
}

fn read(dir: &Path, name: &str) -> Result<String, u8> {
    std::fs::read_to_string(dir.join(name)).map_err(|e| {
        eprintln!("rasp: cannot read {}: {e}", dir.join(name).display());
        EXIT_USAGE
    })
}

/// Runs `rasp verify`.
pub fn run(args: &VerifyArgs) -> ExitCode {
    ExitCode::from(match verify_dir(args) {
        Ok(code) | Err(code) => code,
    })
}

fn verify_dir(args: &VerifyArgs) -> Result<u8, u8> {
    let loaded = load(&args.model)?;
    let certificate = read(&args.dir, "certificate.json")?;
    let k1 = read(&args.dir, "k1.json")?;
    let files = Files {
        certificate: &certificate,
        k1: &k1,
    };
    let mut v = match verify(&loaded.model, &files) {
        Ok(v) => v,
        Err(VerifyError::Cas(errors)) => {
            print_diagnostics(
                &rasp_cas::error_diagnostics(&errors),
                &loaded.source,
                &loaded.path,
            );
            return Err(EXIT_INVALID);
        }
    };
    if let Some(r) = &v.rebuilt {
        let read = |file: &str| std::fs::read(args.dir.join(file));
        add_folder_checks(&mut v.checks, r, &loaded.model, &loaded.source, &read);
    }
    // A run that stopped early has not rebuilt the law: that alone is a failure.
    let valid = v.rebuilt.is_some() && v.first_failure().is_none();
    if args.json {
        let out = serde_json::json!({ "valid": valid, "checks": v.checks });
        println!("{}", serde_json::to_string_pretty(&out).unwrap_or_default());
    } else if valid {
        println!(
            "VALID: {} checks passed; {} is certified for {}",
            v.checks.len(),
            args.dir.display(),
            loaded.path
        );
    } else {
        println!(
            "INVALID: {}",
            v.first_failure()
                .unwrap_or("verification stopped before the law was rebuilt")
        );
    }
    Ok(if valid { EXIT_OK } else { EXIT_UNCERTIFIED })
}
