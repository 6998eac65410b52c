//! `gaitmap-master status URL`: asks a running master's archive service how its run is going.

use anyhow::{Context, Result};
use gaitmap_proto as pb;

/// Prints the run's progress as one JSON object.
pub fn status(url: &str, access: &pb::ClientAccess) -> Result<()> {
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .context("cannot start the network runtime")?;
    let info = runtime.block_on(async {
        let mut client = access.archive_client(url).await?;
        let info = client
            .info(pb::InfoRequest {})
            .await
            .map_err(|s| match s.code() {
                tonic::Code::Unimplemented => anyhow::anyhow!(
                    "the master at {url} serves no map (an evaluation backend?): its log shows \
                     its workers and batches"
                ),
                _ => anyhow::anyhow!("the master refused: {}", s.message()),
            })?;
        anyhow::Ok(info.into_inner())
    })?;
    let status = serde_json::json!({
        "evaluations": info.evaluations,
        "generation": info.generation,
        "niches": info.niches,
        "elites": info.elites,
        "coverage": info.elites as f64 / info.niches.max(1) as f64,
        "max_performance": info.max_performance,
        "finished": info.finished,
    });
    println!("{}", serde_json::to_string_pretty(&status)?);
    Ok(())
}
