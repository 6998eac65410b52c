//! gaitmap-worker: a stateless evaluation worker. It joins a master, leases chunks of genomes,
//! evaluates them on its cores and sends the results back, until the run is over.

mod session;

use clap::Parser;
use std::process::ExitCode;

fn main() -> ExitCode {
    gaitmap_cli::init_logging(false);
    let options = session::Options::parse();
    let result = tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
        .map_err(|e| anyhow::anyhow!("cannot start the runtime: {e}"))
        .and_then(|runtime| runtime.block_on(session::run(options)));
    gaitmap_cli::exit_status(result, |_| None)
}
