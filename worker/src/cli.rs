//! The command line of gaitmap-worker: its flags and the settings they make.

use crate::session::Settings;
use clap::Parser;
use gaitmap_proto as pb;
use std::time::Duration;

/// The command line of gaitmap-worker.
#[derive(Parser)]
#[command(
    name = "gaitmap-worker",
    version,
    about = "Evaluate genomes for a gaitmap master"
)]
#[command(after_help = "Example:\n  gaitmap-worker --master http://127.0.0.1:50051 --threads 2")]
pub struct Options {
    /// The master's address.
    #[arg(long)]
    master: String,
    /// Evaluation threads (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
    /// A name for the master's logs (default: worker-<process id>).
    #[arg(long)]
    name: Option<String>,
    /// A file holding the master's bearer token (default: the GAITMAP_TOKEN environment variable).
    #[arg(long)]
    token_file: Option<std::path::PathBuf>,
    /// The PEM certificate of the CA that signed the master's TLS certificate (for https://).
    #[arg(long)]
    tls_ca: Option<std::path::PathBuf>,
    /// Give up when the master cannot be reached for this many seconds.
    #[arg(long, default_value_t = 300)]
    give_up_after: u64,
}

impl Options {
    /// The settings these flags choose (reading the token and CA files they name).
    pub fn settings(self) -> anyhow::Result<Settings> {
        Ok(Settings {
            access: pb::ClientAccess::load(self.token_file.as_deref(), self.tls_ca.as_deref())?,
            threads: gaitmap_cli::threads(self.threads),
            name: self
                .name
                .unwrap_or_else(|| format!("worker-{}", std::process::id())),
            give_up: Duration::from_secs(self.give_up_after),
            master: self.master,
        })
    }
}
