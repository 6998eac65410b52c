//! gaitmap-master: builds behaviour-performance maps. `run` builds one (in-process workers on
//! all cores, or remote gaitmap-worker processes over gRPC), `resume` continues an interrupted
//! run, `serve` and `status` face the network, `cvt` computes centroid files, `quality` and
//! `progress` turn maps and logs into CSV.

use clap::Parser;
use gaitmap_master::cli::Cli;
use std::process::ExitCode;
use std::sync::atomic::AtomicBool;

/// Raised by SIGTERM or SIGINT: a run writes a checkpoint and exits 0, `serve` stops.
static STOP: AtomicBool = AtomicBool::new(false);

fn main() -> ExitCode {
    let cli = Cli::parse();
    gaitmap_cli::init_logging(cli.json_logs);
    gaitmap_cli::raise_on_stop_signal(&STOP);
    gaitmap_cli::exit_status(cli.command.execute(&STOP), |_| None)
}
