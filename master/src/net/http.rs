//! The HTTP endpoints beside the gRPC services: `/metrics` in the Prometheus text format and
//! `/status` as JSON (evaluations, evaluations per second, archive size, best and mean
//! performance, workers, ETA). Read-only.

use crate::coordinator::Coordinator;
use crate::run::live::LiveMap;
use anyhow::{Context, Result};
use http_body_util::Full;
use hyper::body::Bytes;
use hyper::{Request, Response, StatusCode};
use std::convert::Infallible;
use std::net::SocketAddr;
use std::sync::Arc;
use std::time::Instant;

/// What the endpoints report from.
#[derive(Clone)]
pub struct Sources {
    /// The map being built.
    pub map: Arc<LiveMap>,
    /// The workers and their leases.
    pub coordinator: Arc<Coordinator>,
    /// Evaluations already done when this session started (a resumed run).
    pub evaluations_at_start: u64,
    /// When this session started.
    pub started: Instant,
    /// Evaluations the whole run makes.
    pub total_evaluations: u64,
}

impl Sources {
    /// The numbers both endpoints show.
    pub fn status(&self) -> serde_json::Value {
        let p = self.map.read();
        let stats = p.archive().stats();
        let elapsed = self.started.elapsed().as_secs_f64();
        let rate = (p.evaluations() - self.evaluations_at_start) as f64 / elapsed.max(1e-9);
        let remaining = self.total_evaluations.saturating_sub(p.evaluations()) as f64;
        serde_json::json!({
            "evaluations": p.evaluations(),
            "total_evaluations": self.total_evaluations,
            "generation": p.generation(),
            "evaluations_per_second": rate,
            "eta_seconds": if rate > 0.0 { Some(remaining / rate) } else { None },
            "niches": p.archive().niches(),
            "elites": stats.size,
            "max_performance": if stats.size > 0 { Some(stats.max) } else { None },
            "mean_performance": if stats.size > 0 { Some(stats.mean) } else { None },
            "qd_score": stats.qd_score,
            "workers": self.coordinator.worker_count(),
            "rejected_results": self.coordinator.rejected(),
            "finished": p.finished,
        })
    }

    /// The Prometheus text exposition.
    pub fn metrics(&self) -> String {
        let s = self.status();
        let number = |key: &str| s[key].as_f64().unwrap_or(f64::NAN);
        let metrics = [
            (
                "gaitmap_evaluations_total",
                "counter",
                "Evaluations inserted into the archive.",
                number("evaluations"),
            ),
            (
                "gaitmap_generation",
                "gauge",
                "Generations inserted.",
                number("generation"),
            ),
            (
                "gaitmap_evaluations_per_second",
                "gauge",
                "Evaluations per second in this session.",
                number("evaluations_per_second"),
            ),
            (
                "gaitmap_archive_niches",
                "gauge",
                "Niches of the CVT.",
                number("niches"),
            ),
            (
                "gaitmap_archive_elites",
                "gauge",
                "Filled niches.",
                number("elites"),
            ),
            (
                "gaitmap_archive_max_performance",
                "gauge",
                "Best performance in the archive (m per evaluation).",
                number("max_performance"),
            ),
            (
                "gaitmap_archive_mean_performance",
                "gauge",
                "Mean performance of the elites.",
                number("mean_performance"),
            ),
            (
                "gaitmap_archive_qd_score",
                "gauge",
                "Sum of the elites' performances.",
                number("qd_score"),
            ),
            (
                "gaitmap_workers",
                "gauge",
                "Registered workers (in-process ones included).",
                number("workers"),
            ),
            (
                "gaitmap_rejected_results_total",
                "counter",
                "Malformed results refused.",
                number("rejected_results"),
            ),
        ];
        let mut out = String::new();
        for (name, kind, help, value) in metrics {
            out.push_str(&format!(
                "# HELP {name} {help}\n# TYPE {name} {kind}\n{name} {value}\n"
            ));
        }
        out
    }
}

async fn respond(
    sources: Arc<Sources>,
    request: Request<hyper::body::Incoming>,
) -> Result<Response<Full<Bytes>>, Infallible> {
    let (status, kind, body) = match request.uri().path() {
        "/metrics" => (
            StatusCode::OK,
            "text/plain; version=0.0.4",
            sources.metrics(),
        ),
        "/status" => (
            StatusCode::OK,
            "application/json",
            sources.status().to_string() + "\n",
        ),
        _ => (
            StatusCode::NOT_FOUND,
            "text/plain",
            "try /metrics or /status\n".to_string(),
        ),
    };
    let response = Response::builder()
        .status(status)
        .header("content-type", kind)
        .body(Full::new(Bytes::from(body)))
        .expect("a static response is valid");
    Ok(response)
}

/// Serves the endpoints on `addr` from a thread of its own until the process exits.
pub fn spawn(addr: SocketAddr, sources: Sources) -> Result<()> {
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .context("cannot start the HTTP runtime")?;
    let listener = runtime
        .block_on(tokio::net::TcpListener::bind(addr))
        .with_context(|| format!("cannot serve HTTP on {addr}: is the port taken?"))?;
    let sources = Arc::new(sources);
    std::thread::spawn(move || {
        runtime.block_on(async move {
            loop {
                let Ok((stream, _)) = listener.accept().await else {
                    continue;
                };
                let sources = sources.clone();
                tokio::spawn(async move {
                    let service = hyper::service::service_fn(move |request| {
                        respond(sources.clone(), request)
                    });
                    let io = hyper_util::rt::TokioIo::new(stream);
                    if let Err(e) = hyper::server::conn::http1::Builder::new()
                        .serve_connection(io, service)
                        .await
                    {
                        tracing::debug!(error = %e, "HTTP connection ended with an error");
                    }
                });
            }
        });
    });
    tracing::info!(%addr, "serving /metrics and /status");
    Ok(())
}
