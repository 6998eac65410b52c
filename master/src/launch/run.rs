//! Launching a run: the generation loop of `run/` with the services of `net/` around its map
//! and coordinator (the live page and /metrics over HTTP, the evaluation and archive services
//! over gRPC for remote workers and clients), for as long as it runs.

use crate::net::auth::Access;
use crate::net::evaluation::EvaluationService;
use crate::net::source::MapToServe;
use crate::net::{http, server};
use crate::run::{Outcome, Prepared};
use anyhow::Result;
use gaitmap_rundir::config::Task;
use std::net::SocketAddr;
use std::sync::atomic::AtomicBool;
use std::time::{Duration, Instant};

/// The services a run offers on the network.
pub struct Services {
    /// Serve the evaluation and archive services here for remote workers and clients.
    pub listen: Option<SocketAddr>,
    /// Serve the live map page, /metrics and /status here.
    pub http: Option<SocketAddr>,
    /// The token and TLS identity remote workers and clients meet.
    pub access: Access,
}

/// Puts `services` around `run` and drives it to its end.
pub fn launch(run: Prepared, services: &Services, stop: &AtomicBool) -> Result<Outcome> {
    let config = &run.config;
    if let Some(addr) = services.http {
        let addr = http::spawn(
            addr,
            http::Sources {
                map: MapToServe::Run(run.map().clone()),
                run: Some(http::RunSources {
                    coordinator: run.coordinator().clone(),
                    evaluations_at_start: run.evaluations_at_start(),
                    started: Instant::now(),
                    total_evaluations: config.engine.total_evaluations(),
                    scheduling: config.scheduling,
                    duration: (config.task == Task::Hexapod).then_some(config.duration),
                }),
                token: services.access.token.clone(),
            },
        )?;
        println!("live map page: http://{addr}/ (while the run lasts)");
    }
    let server = match services.listen {
        Some(addr) => {
            let offered = server::Services::new(services.access.token.clone())
                .evaluation(EvaluationService {
                    coordinator: run.coordinator().clone(),
                })
                .archive(MapToServe::Run(run.map().clone()), config.to_toml());
            Some(server::spawn(addr, offered, services.access.clone())?)
        }
        None => None,
    };
    if server.is_some() {
        tracing::info!(listen = ?services.listen, "remote workers may join");
    }
    let coordinator = run.coordinator().clone();
    let outcome = run.drive(stop)?;
    if let (Some(server), Outcome::Finished(_)) = (server, &outcome) {
        // Workers still polling hear that the run is over before the server goes.
        server.shutdown_after(coordinator.lease_time.min(Duration::from_secs(2)));
    }
    Ok(outcome)
}
