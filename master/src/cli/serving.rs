//! The subcommands around a master on the network: `status` of a running one, `serve` a
//! finished map, and the evaluation `backend`.

use super::access::AccessArgs;
use crate::launch::map;
use crate::net::source::ServedMap;
use crate::net::status;
use anyhow::Result;
use clap::Args;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;

/// Flags of `serve`.
#[derive(Args)]
pub struct ServeArgs {
    /// The map: a binary archive, or an archive in the reference text format.
    map: PathBuf,
    /// The centroid file of a text map.
    #[arg(long)]
    centroids: Option<PathBuf>,
    /// Where to listen.
    #[arg(long, default_value = "127.0.0.1:50051")]
    listen: std::net::SocketAddr,
    /// Serve the map page, /metrics and /status over HTTP here too, e.g. 127.0.0.1:9090.
    #[arg(long)]
    http: Option<std::net::SocketAddr>,
    #[command(flatten)]
    access: AccessArgs,
}

/// Flags of `backend`.
#[derive(Args)]
pub struct BackendArgs {
    /// Where to listen for workers and clients.
    #[arg(long, default_value = "127.0.0.1:50051")]
    listen: std::net::SocketAddr,
    /// Seconds a leased chunk may go without a heartbeat before it is sent to another worker.
    #[arg(long, default_value_t = 60.0, value_parser = gaitmap_cli::positive_seconds)]
    lease_seconds: f64,
    #[command(flatten)]
    access: AccessArgs,
}

/// Flags of `status`.
#[derive(Args)]
pub struct StatusArgs {
    /// The master's address, e.g. http://127.0.0.1:50051.
    url: String,
    /// A file holding the master's token (default: GAITMAP_TOKEN).
    #[arg(long)]
    token_file: Option<PathBuf>,
    /// The PEM certificate of the CA that signed the master's TLS certificate (for https://).
    #[arg(long)]
    tls_ca: Option<PathBuf>,
}

pub(super) fn status(args: &StatusArgs) -> Result<()> {
    let access =
        gaitmap_proto::ClientAccess::load(args.token_file.as_deref(), args.tls_ca.as_deref())?;
    status::status(&args.url, &access)
}

pub(super) fn serve(args: &ServeArgs, stop: &AtomicBool) -> Result<()> {
    let access = args.access.load(Some(args.listen))?;
    let served = ServedMap::open(&args.map, args.centroids.as_deref())?;
    map::serve(served, args.listen, args.http, access, stop)
}

pub(super) fn backend(args: &BackendArgs, stop: &AtomicBool) -> Result<()> {
    let access = args.access.load(Some(args.listen))?;
    let lease_time = std::time::Duration::from_secs_f64(args.lease_seconds);
    crate::launch::backend::serve(args.listen, access, lease_time, stop)
}
