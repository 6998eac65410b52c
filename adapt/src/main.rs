//! gaitmap-adapt: the operator's and researcher's client. It runs M-BOA adaptation sessions
//! against a map (simulated, or with a person measuring the real robot), and prints and
//! evaluates single gaits in simulation, intact or damaged.

use clap::Parser;
use gaitmap_adapt::cli::gait::InfeasibleGait;
use gaitmap_adapt::cli::Cli;
use std::process::ExitCode;

fn main() -> ExitCode {
    let result = Cli::parse().command.execute();
    // An infeasible gait is not malformed input: it has its own exit status.
    gaitmap_cli::exit_status(result, |err| err.is::<InfeasibleGait>().then_some(3))
}
