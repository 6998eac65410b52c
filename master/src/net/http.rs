//! The HTTP endpoints beside the gRPC services: the live map page at `/` (the project's own
//! HTML and script, embedded in the binary), `/metrics` in the Prometheus text format, and the
//! JSON the page reads: `/status` (evaluations, rate, ETA, archive, workers, last checkpoint),
//! `/map.json` (the filled niches and their performances, the centroids on request),
//! `/elite/N`, `/progress.json` (this session's curves) and `/archive.dat` (the map in the
//! reference text format). Read-only. When the master has a token, every endpoint but the page
//! itself wants it as a bearer token, as the gRPC services do.

use crate::coordinator::Coordinator;
use crate::net::source::MapToServe;
use crate::work::MapOffspring;
use anyhow::{Context, Result};
use gaitmap_proto::token::Token;
use gaitmap_rundir::config::Scheduling;
use http_body_util::Full;
use hyper::body::Bytes;
use hyper::{Request, Response, StatusCode};
use std::convert::Infallible;
use std::fmt::Write as _;
use std::net::SocketAddr;
use std::sync::Arc;
use std::time::Instant;

/// The live map page: markup, style and script in one file, so it works offline.
const PAGE: &str = include_str!("page.html");

/// Most points of the progress curves one request returns.
const PROGRESS_POINTS: usize = 2000;

/// What the endpoints report from.
#[derive(Clone)]
pub struct Sources {
    /// The map being built or served.
    pub map: MapToServe,
    /// The run building it; none when a finished map is served.
    pub run: Option<RunSources>,
    /// The token every request for data must carry, if the master has one.
    pub token: Option<Token>,
}

/// What a run adds to its map: workers, pace and settings.
#[derive(Clone)]
pub struct RunSources {
    /// The workers and their leases.
    pub coordinator: Arc<Coordinator<MapOffspring>>,
    /// Evaluations already done when this session started (a resumed run).
    pub evaluations_at_start: u64,
    /// When this session started.
    pub started: Instant,
    /// Evaluations the whole run makes.
    pub total_evaluations: u64,
    /// How generations are scheduled.
    pub scheduling: Scheduling,
    /// Seconds of walking per evaluation, when performances are metres (the hexapod).
    pub duration: Option<f64>,
}

impl Sources {
    /// The numbers the page and `/metrics` show.
    pub fn status(&self) -> serde_json::Value {
        let p = self.map.read();
        let stats = p.archive().stats();
        let run = self.run.as_ref();
        let served = self.map.served();
        // This session's pace and what is left at it (a run's map only).
        let (rate, eta) = run
            .zip(p.evaluations())
            .map_or((None, None), |(run, done)| {
                let elapsed = run.started.elapsed().as_secs_f64();
                let rate = (done - run.evaluations_at_start) as f64 / elapsed.max(1e-9);
                let remaining = run.total_evaluations.saturating_sub(done) as f64;
                (
                    Some(rate),
                    (rate > 0.0 && !p.finished()).then(|| remaining / rate),
                )
            });
        let workers = run.map(|r| r.coordinator.workers()).unwrap_or_default();
        let best = p.archive().filled().iter().copied().max_by(|&a, &b| {
            let perf = |n: u32| p.archive().performance(n as usize).unwrap_or(f64::MIN);
            perf(a).total_cmp(&perf(b))
        });
        serde_json::json!({
            "evaluations": p.evaluations(),
            "total_evaluations": run.map(|r| r.total_evaluations),
            "generation": p.generation(),
            "evaluations_per_second": rate,
            "eta_seconds": eta,
            "niches": p.archive().niches(),
            "elites": stats.size,
            "max_performance": if stats.size > 0 { Some(stats.max) } else { None },
            "mean_performance": if stats.size > 0 { Some(stats.mean) } else { None },
            "qd_score": stats.qd_score,
            "best_niche": best,
            "workers": workers.len(),
            "worker_list": workers,
            "rejected_results": run.map_or(0, |r| r.coordinator.rejected()),
            "scheduling": run.map(|r| r.scheduling),
            "duration_s": run.and_then(|r| r.duration).or(served.and_then(|s| s.duration)),
            "map_file": served.map(|s| s.file.display().to_string()),
            "centroid_file": served.and_then(|s| s.centroids.as_ref()).map(|c| c.display().to_string()),
            "last_checkpoint": self.map.last_checkpoint(),
            "finished": p.finished(),
        })
    }

    /// The filled niches (ascending) with their performances, and the centroids if asked for.
    fn map_json(&self, centroids: bool) -> String {
        let p = self.map.read();
        let archive = p.archive();
        let mut filled: Vec<u32> = archive.filled().to_vec();
        filled.sort_unstable();
        let mut out = format!(
            "{{\"niches\":{},\"dim\":{},\"evaluations\":{},\"filled\":[",
            archive.niches(),
            archive.centroids().dim,
            p.evaluations()
                .map_or("null".to_string(), |e| e.to_string())
        );
        join(&mut out, filled.iter(), |out, n| {
            let _ = write!(out, "{n}");
        });
        out.push_str("],\"performance\":[");
        join(&mut out, filled.iter(), |out, &n| {
            let _ = write!(out, "{}", archive.performance(n as usize).unwrap_or(0.0));
        });
        out.push(']');
        if centroids {
            out.push_str(",\"centroids\":[");
            let all = (0..archive.niches()).flat_map(|i| archive.centroids().centroid(i));
            join(&mut out, all, |out, v| {
                let _ = write!(out, "{v:.4}");
            });
            out.push(']');
        }
        out.push('}');
        out
    }

    /// One niche's elite, or None when it is empty or does not exist.
    fn elite_json(&self, niche: usize) -> Option<String> {
        let p = self.map.read();
        let archive = p.archive();
        let elite = (niche < archive.niches())
            .then(|| archive.elite(niche))
            .flatten()?;
        Some(
            serde_json::json!({
                "niche": niche,
                "performance": elite.performance,
                "centroid": archive.centroids().centroid(niche),
                "descriptor": elite.descriptor,
                "genome": elite.genome,
            })
            .to_string(),
        )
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

/// Writes `items` separated by commas.
fn join<T>(out: &mut String, items: impl Iterator<Item = T>, mut each: impl FnMut(&mut String, T)) {
    for (i, item) in items.enumerate() {
        if i > 0 {
            out.push(',');
        }
        each(out, item);
    }
}

/// Whether the request carries the master's token (or the master has none).
fn authorised(sources: &Sources, request: &Request<hyper::body::Incoming>) -> bool {
    let Some(token) = &sources.token else {
        return true;
    };
    request
        .headers()
        .get("authorization")
        .and_then(|v| v.to_str().ok())
        .is_some_and(|v| token.accepts(v))
}

async fn respond(
    sources: Arc<Sources>,
    request: Request<hyper::body::Incoming>,
) -> Result<Response<Full<Bytes>>, Infallible> {
    let path = request.uri().path().to_string();
    let query = request.uri().query().unwrap_or_default().to_string();
    const JSON: &str = "application/json";
    let (status, kind, body) = if path == "/" || path == "/index.html" {
        (StatusCode::OK, "text/html; charset=utf-8", PAGE.to_string())
    } else if !authorised(&sources, &request) {
        (
            StatusCode::UNAUTHORIZED,
            "text/plain",
            "missing or wrong token: send the master's token as `Authorization: Bearer TOKEN`\n"
                .to_string(),
        )
    } else {
        match path.as_str() {
            "/metrics" => (
                StatusCode::OK,
                "text/plain; version=0.0.4",
                sources.metrics(),
            ),
            "/status" => (StatusCode::OK, JSON, sources.status().to_string() + "\n"),
            "/map.json" => (
                StatusCode::OK,
                JSON,
                sources.map_json(query.split('&').any(|q| q == "centroids=1")),
            ),
            "/progress.json" => (
                StatusCode::OK,
                JSON,
                serde_json::to_string(&sources.map.progress(PROGRESS_POINTS))
                    .unwrap_or_else(|_| "[]".into()),
            ),
            "/archive.dat" => (
                StatusCode::OK,
                "text/plain; charset=utf-8",
                sources.map.read().archive().to_text(),
            ),
            elite if elite.starts_with("/elite/") => {
                match elite["/elite/".len()..]
                    .parse::<usize>()
                    .ok()
                    .and_then(|n| sources.elite_json(n))
                {
                    Some(json) => (StatusCode::OK, JSON, json),
                    None => (
                        StatusCode::NOT_FOUND,
                        "text/plain",
                        "no such elite: /elite/N takes a filled niche's number\n".to_string(),
                    ),
                }
            }
            _ => (
                StatusCode::NOT_FOUND,
                "text/plain",
                "try /, /metrics, /status, /map.json, /progress.json, /elite/N or /archive.dat\n"
                    .to_string(),
            ),
        }
    };
    let mut response = Response::builder()
        .status(status)
        .header("content-type", kind)
        .header("cache-control", "no-store");
    if path == "/archive.dat" && status == StatusCode::OK {
        response = response.header(
            "content-disposition",
            "attachment; filename=\"archive.dat\"",
        );
    }
    Ok(response
        .body(Full::new(Bytes::from(body)))
        .expect("a static response is valid"))
}

/// Serves the endpoints on `addr` from a thread of its own until the process exits; returns
/// the address bound (port 0 asks the system for a free one).
pub fn spawn(addr: SocketAddr, sources: Sources) -> Result<SocketAddr> {
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .context("cannot start the HTTP runtime")?;
    let listener = runtime
        .block_on(tokio::net::TcpListener::bind(addr))
        .with_context(|| format!("cannot serve HTTP on {addr}: is the port taken?"))?;
    let addr = listener
        .local_addr()
        .context("cannot read the HTTP address bound")?;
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
    tracing::info!(%addr, "serving the map page, /metrics and /status over HTTP");
    Ok(addr)
}
