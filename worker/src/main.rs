//! gaitmap-worker: a stateless evaluation worker. It joins a master, leases chunks of genomes,
//! evaluates them on its cores and sends the results back, until the run is over.

use clap::Parser;
use gaitmap_worker::cli::Options;
use gaitmap_worker::session;
use std::process::ExitCode;

fn main() -> ExitCode {
    gaitmap_cli::init_logging(false);
    let result = Options::parse().settings().and_then(|settings| {
        tokio::runtime::Builder::new_multi_thread()
            .enable_all()
            .build()
            .map_err(|e| anyhow::anyhow!("cannot start the runtime: {e}"))
            .and_then(|runtime| runtime.block_on(session::run(settings)))
    });
    gaitmap_cli::exit_status(result, |_| None)
}
