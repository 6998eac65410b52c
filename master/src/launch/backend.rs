//! `gaitmap-master backend`: the master as an evaluation backend for outside optimizers. It
//! builds no map: the batch service takes genomes, the coordinator leases them to remote
//! workers (`gaitmap-worker --master ...`) with the same chunks, leases, re-dispatch and token
//! as a map's run, and each batch's walks go back to its caller, until a stop signal.

use crate::batch_queue::{BatchQueue, OutsideBatches};
use crate::coordinator::Coordinator;
use crate::dispatch::CHUNK_SIZE;
use crate::net::auth::Access;
use crate::net::batches::BatchService;
use crate::net::evaluation::EvaluationService;
use crate::net::server;
use anyhow::Result;
use gaitmap_common::hexapod::genome::GENOME_LEN;
use gaitmap_common::sim::fingerprint;
use std::net::SocketAddr;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;
use std::time::Duration;

/// Serves the batch and evaluation services on `listen` until `stop` is raised; a lease
/// lasts `lease_time` without a heartbeat.
pub fn serve(
    listen: SocketAddr,
    access: Access,
    lease_time: Duration,
    stop: &AtomicBool,
) -> Result<()> {
    let coordinator = Arc::new(Coordinator::new(
        GENOME_LEN,
        Arc::new(OutsideBatches::default()),
        CHUNK_SIZE,
        lease_time,
        fingerprint::this_build()?,
    ));
    let queue = BatchQueue::start(coordinator.clone());
    let services = server::Services::new(access.token.clone())
        .evaluation(EvaluationService {
            coordinator: coordinator.clone(),
        })
        .batches(BatchService { queue });
    let server = server::spawn(listen, services, access)?;
    println!(
        "evaluation backend on {listen}: start workers with `gaitmap-worker --master http://{listen}`, \
         send batches with gaitmap.Cluster; stop with Ctrl-C"
    );
    server::wait_for_stop(stop);
    coordinator.finish();
    // Workers still polling hear that the backend is going before the server does.
    server.shutdown_after(Duration::from_secs(1));
    Ok(())
}
