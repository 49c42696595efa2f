//! What `rasp synth` produces beyond the reports: controller sources,
//! simulation summary and plots (filled in as those stages land).

use crate::cli::SynthArgs;
use crate::output::Staged;
use crate::synth::Run;

/// Writes generated sources and simulation results into the staging directory,
/// adding their summaries to the report.
pub fn write_artifacts(_run: &mut Run, _staged: &Staged, _args: &SynthArgs) -> std::io::Result<()> {
    Ok(())
}
