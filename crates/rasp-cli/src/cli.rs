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
    /// Synthesise a certified reach-avoid controller into a directory.
    Synth(SynthArgs),
}

/// Arguments of `rasp synth`.
#[derive(Debug, Args)]
pub struct SynthArgs {
    /// The model file (`.rasp`).
    pub file: PathBuf,
    /// Output directory (default `out/<model name>`); replaced only when the run succeeds.
    #[arg(short, long)]
    pub out: Option<PathBuf>,
    /// Also print `report.json` on stdout.
    #[arg(long)]
    pub json: bool,
    /// When nothing certifies, still write a controller from the paper's form, marked NOT certified.
    #[arg(long)]
    pub allow_uncertified: bool,
    /// Solve the paper's form (minimise delta) instead of the certifiable margin form; never certifies.
    #[arg(long)]
    pub paper_form: bool,
    /// Use the paper's backstepping gains kappa = lambda/2 instead of the measured default.
    #[arg(long)]
    pub paper_kappa: bool,
    /// Trajectories of the closed-loop check (default: the model's `samples`, else 200).
    #[arg(long)]
    pub samples: Option<usize>,
    /// Skip the closed-loop simulation and its plots.
    #[arg(long)]
    pub no_simulate: bool,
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
