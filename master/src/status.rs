//! `gaitmap-master status URL`: asks a running master's archive service how its run is going.

use anyhow::{Context, Result};
use gaitmap_common::token::Token;
use gaitmap_proto as pb;

/// Prints the run's progress as one JSON object.
pub fn status(url: &str, token: Option<Token>, ca: Option<Vec<u8>>) -> Result<()> {
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .context("cannot start the network runtime")?;
    let info = runtime.block_on(async {
        let channel = pb::endpoint(url, ca)
            .map_err(anyhow::Error::msg)?
            .connect()
            .await
            .with_context(|| format!("cannot reach the master at {url}"))?;
        let mut request = tonic::Request::new(pb::InfoRequest {});
        if let Some(token) = &token {
            request.metadata_mut().insert(
                "authorization",
                token
                    .header()
                    .parse()
                    .context("the token is not a valid header value")?,
            );
        }
        let mut client = pb::archive_client::ArchiveClient::new(channel);
        let info = client
            .info(request)
            .await
            .map_err(|s| anyhow::anyhow!("the master refused: {}", s.message()))?;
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
