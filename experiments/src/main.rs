//! gaitmap-experiments: the paper's experiments as commands over an experiment directory.

use clap::Parser;
use gaitmap_experiments::cli::Cli;
use std::process::ExitCode;

fn main() -> ExitCode {
    let cli = Cli::parse();
    gaitmap_cli::exit_status(cli.command.execute(), |_| None)
}
