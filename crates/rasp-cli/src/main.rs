//! The `rasp` command line.

mod bench;
mod check;
mod cli;
mod emit;
mod load;
mod output;
mod spinner;
mod synth;
mod verify;

use std::process::ExitCode;

use clap::Parser;

fn main() -> ExitCode {
    // clap exits with status 2 on usage errors and 0 for --help/--version.
    let cli = cli::Cli::parse();
    output::install_signal_cleanup();
    match cli.command {
        cli::Command::Check(args) => check::run(&args),
        cli::Command::Synth(args) => synth::run(&args),
        cli::Command::Emit(args) => emit::run(&args),
        cli::Command::Simulate(args) => emit::simulate(&args),
        cli::Command::Bench(args) => bench::run(&args),
        cli::Command::Verify(args) => verify::run(&args),
    }
}
