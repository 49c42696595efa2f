//! Command-line arguments.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};

/// Reach-avoid controller synthesis for control-affine systems.
#[derive(Debug, Parser)]
#[command(name = "rasp", version)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Parse and validate a model; print a summary or the errors.
    Check(CheckArgs),
}

/// Arguments of `rasp check`.
#[derive(Debug, Args)]
pub struct CheckArgs {
    /// The model file (`.rasp`).
    pub file: PathBuf,
    /// Print one JSON object on stdout instead of the summary.
    #[arg(long)]
    pub json: bool,
}
