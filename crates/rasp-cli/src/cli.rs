//! Command-line arguments.

use std::path::PathBuf;

use clap::{Args, Parser, Subcommand};
use rasp_dsl::limits::{self, IntRange};

/// The output rule, printed by `--help`.
const OUTPUT_RULE: &str = "Output files (-o DIR): rasp only creates or replaces the files it writes \
itself, by name (report.json, certificate.json, NAME_controller.c, the plots, ...), each through a \
temporary file renamed into place; it never deletes or moves anything else. A run that does not \
succeed changes nothing in DIR (with --allow-uncertified, an uncertified result counts as success \
and is marked NOT certified). -o must name a directory or a path that does not exist yet.";

/// Parses an integer option within the same bounds as the model language.
fn int_in(text: &str, range: IntRange, subject: &str) -> Result<usize, String> {
    match text.trim().parse::<i64>() {
        Ok(n) if range.contains(n) => Ok(n as usize),
        _ => Err(range.message(subject, text)),
    }
}

fn samples(text: &str) -> Result<usize, String> {
    int_in(text, limits::SAMPLES, "--samples")
}

fn decision_boxes(text: &str) -> Result<usize, String> {
    int_in(text, limits::DECISION_BOXES, "--decision-boxes")
}

/// A positive, finite time.
fn positive_time(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(v) if v > 0.0 && v.is_finite() => Ok(v),
        _ => Err(format!(
            "expected a positive number of time units, got `{text}`"
        )),
    }
}

fn runs(text: &str) -> Result<usize, String> {
    int_in(text, limits::BENCH_RUNS, "--runs")
}

/// Reach-avoid controller synthesis for control-affine systems.
#[derive(Debug, Parser)]
#[command(name = "rasp", version, after_help = OUTPUT_RULE)]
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
    /// Synthesise and write the controller as standalone C or Rust source.
    Emit(EmitArgs),
    /// Synthesise and simulate the closed loop from sampled initial states.
    Simulate(SimulateArgs),
    /// Time each synthesis stage on models (a benchmark, printed as a markdown table).
    Bench(BenchArgs),
    /// Re-check a synthesis directory against its model, trusting nothing it can recompute.
    Verify(crate::verify::VerifyArgs),
}

/// Arguments of `rasp synth`.
#[derive(Debug, Default, Args)]
pub struct SynthArgs {
    /// The model file (`.rasp`).
    pub file: PathBuf,
    /// Output directory (default `out/<model name>`); its files are written only when the run succeeds.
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
    /// Trajectories of the closed-loop check (default: the model's `samples`, else 100).
    #[arg(long, value_parser = samples)]
    pub samples: Option<usize>,
    /// Skip the closed-loop simulation and its plots.
    #[arg(long)]
    pub no_simulate: bool,
    /// When psi cannot guide, search for a certified guide automatically
    /// (settings from the model's `search { degree = .. iterations = .. }`).
    #[arg(long)]
    pub search_guide: bool,
    /// Prove input bounds and clearance from the singular set on a level set
    /// of Psi (always done when the model declares input limits).
    #[arg(long)]
    pub deploy: bool,
    /// States of the certified level set at which the generated law is
    /// checked against the proven input bounds (default 100,000).
    #[arg(long, value_parser = samples)]
    pub deploy_samples: Option<usize>,
    /// Boxes each decision of the level search may evaluate (default
    /// 200,000 with input limits, 30,000 without); more can prove a lower
    /// level, keeping more of C_Psi, at their cost in time.
    #[arg(long, value_parser = decision_boxes)]
    pub decision_boxes: Option<usize>,
    /// Floating-point type of the generated C and Rust.
    #[arg(long, value_enum, default_value_t = PrecisionArg::Double)]
    pub precision: PrecisionArg,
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

/// Target language of `rasp emit`.
#[derive(Debug, Clone, Copy, clap::ValueEnum)]
pub enum EmitLang {
    /// C99: `NAME_controller.h` and `NAME_controller.c`.
    C,
    /// Rust: `NAME_controller.rs`.
    Rust,
    /// Python: `NAME_casadi.py`, the same law built in CasADi SX.
    Casadi,
}

/// Floating-point type of the generated C and Rust.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, clap::ValueEnum)]
pub enum PrecisionArg {
    /// `double` and `f64`.
    #[default]
    Double,
    /// `float` and `f32`, constants rounded once from the exact rationals.
    Single,
}

/// Arguments of `rasp emit`.
#[derive(Debug, Args)]
pub struct EmitArgs {
    /// The model file (`.rasp`).
    pub file: PathBuf,
    /// Language of the generated source.
    #[arg(long, value_enum)]
    pub lang: EmitLang,
    /// Output directory; the sources are written only when the run succeeds.
    #[arg(short, long)]
    pub out: PathBuf,
    /// When nothing certifies, still emit a controller from the paper's form, marked NOT certified.
    #[arg(long)]
    pub allow_uncertified: bool,
    /// Floating-point type of the generated C and Rust.
    #[arg(long, value_enum, default_value_t = PrecisionArg::Double)]
    pub precision: PrecisionArg,
    /// Emit without the deployment that input limits or disturbances call for (no level, no status 3).
    #[arg(long)]
    pub ignore_limits: bool,
}

/// Arguments of `rasp simulate`.
#[derive(Debug, Args)]
pub struct SimulateArgs {
    /// The model file (`.rasp`).
    pub file: PathBuf,
    /// Number of sampled initial states (default: the model's `samples`, else 1000).
    #[arg(long, value_parser = samples)]
    pub samples: Option<usize>,
    /// Seed of the sampler.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Directory for the plots and `simulation.json` (none written without
    /// it); the synthesis files there are left alone.
    #[arg(short, long)]
    pub out: Option<PathBuf>,
    /// Print the summary as one JSON object.
    #[arg(long)]
    pub json: bool,
    /// Simulate the paper's (uncertified) controller when nothing certifies.
    #[arg(long)]
    pub allow_uncertified: bool,
    /// Sampled-data control: compute `u` every H time units and hold it in
    /// between (zero-order hold).
    #[arg(long, value_name = "H", value_parser = positive_time)]
    pub period: Option<f64>,
    /// Drive the model's disturbances within their box: `worst` takes at
    /// every state the sign that decreases Psi most, `random` draws uniform
    /// values held for `--disturbance-hold` (seeded). The box is the
    /// declared one, else the tolerance rasp proves.
    #[arg(long, value_enum)]
    pub disturbance: Option<DisturbanceArg>,
    /// Time each random disturbance value is held.
    #[arg(long, value_name = "T", default_value_t = 0.1, value_parser = positive_time)]
    pub disturbance_hold: f64,
    /// Prove a level set of Psi as `synth --deploy` does and start the
    /// trajectories there (always so when the model declares input limits
    /// or disturbances).
    #[arg(long)]
    pub deploy: bool,
    /// Boxes each decision of the level search may evaluate, as for
    /// `synth --decision-boxes`.
    #[arg(long, value_parser = decision_boxes)]
    pub decision_boxes: Option<usize>,
}

/// How `rasp simulate --disturbance` drives the disturbances.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum DisturbanceArg {
    /// The sign that decreases Psi most, at every state.
    Worst,
    /// Uniform in the box, piecewise constant, seeded.
    Random,
}

/// Arguments of `rasp bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Model files (default: every certified shipped example).
    pub files: Vec<PathBuf>,
    /// Runs per file; the table shows medians.
    #[arg(long, default_value_t = 5, value_parser = runs)]
    pub runs: usize,
    /// Instead of timing, compare backstepping gains kappa by simulation
    /// (time to target and peak |u|), the measurement behind the default.
    #[arg(long)]
    pub kappa_sweep: bool,
    /// Trajectories per kappa in the sweep.
    #[arg(long, default_value_t = 200, value_parser = samples)]
    pub samples: usize,
    /// Instead of stage times, time the generated controllers: ns per
    /// control-law evaluation of the emitted C (-O2) and Rust (-O), the
    /// interpreter and the CAS's f64 evaluator, at states from the model's box
    /// (needs `cc` and `rustc` on the PATH).
    #[arg(long, conflicts_with = "kappa_sweep")]
    pub codegen: bool,
    /// Instead of stage times, time the closed-loop simulation: trajectories
    /// per second on one thread and on every core, `--samples` trajectories each.
    #[arg(long, conflicts_with_all = ["kappa_sweep", "codegen"])]
    pub sim: bool,
    /// Instead of stage times, time the deployment analysis (the bound
    /// problem, the level search and the sampling of `S_c`) on one thread
    /// and on every core (default: every shipped example with a certified
    /// level).
    #[arg(long, conflicts_with_all = ["kappa_sweep", "codegen", "sim"])]
    pub deploy: bool,
}
