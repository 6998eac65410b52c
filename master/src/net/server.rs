//! Runs the gRPC services on a tokio runtime of their own, beside the synchronous run loop (or
//! the batch queue): whichever of them a master offers, each behind the token check.

use crate::net::archive::ArchiveService;
use crate::net::auth::{Access, RequireToken};
use crate::net::batches::BatchService;
use crate::net::evaluation::EvaluationService;
use crate::net::source::MapToServe;
use crate::net::wire::SentResults;
use crate::work::Work;
use anyhow::{Context, Result};
use gaitmap_proto::archive_server::ArchiveServer;
use gaitmap_proto::batches_server::BatchesServer;
use gaitmap_proto::evaluation_server::EvaluationServer;
use gaitmap_proto::token::Token;
use std::net::SocketAddr;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Duration;
use tokio::sync::oneshot;
use tonic::service::interceptor::InterceptedService;
use tonic::service::Routes;

/// A running server; dropping it without [`Server::shutdown_after`] stops it at once.
pub struct Server {
    stop: Option<oneshot::Sender<()>>,
    thread: Option<std::thread::JoinHandle<()>>,
}

/// The services a master offers, each behind the token check.
pub struct Services {
    routes: Routes,
    token: Option<Token>,
}

impl Services {
    /// No service yet; every one added requires `token` (when there is one).
    pub fn new(token: Option<Token>) -> Services {
        Services {
            routes: Routes::default(),
            token,
        }
    }

    /// The evaluation service, for workers.
    pub fn evaluation<W>(mut self, service: EvaluationService<W>) -> Services
    where
        W: Work,
        W::Returned: From<SentResults>,
    {
        let server = EvaluationServer::new(service)
            .max_decoding_message_size(gaitmap_proto::MAX_EVALUATION_MESSAGE_BYTES);
        self.routes = self.routes.add_service(InterceptedService::new(
            server,
            RequireToken(self.token.clone()),
        ));
        self
    }

    /// The archive service over `map`, whose run has `config` (empty for a map file).
    pub fn archive(mut self, map: MapToServe, config: String) -> Services {
        let server = ArchiveServer::new(ArchiveService { map, config });
        self.routes = self.routes.add_service(InterceptedService::new(
            server,
            RequireToken(self.token.clone()),
        ));
        self
    }

    /// The batch service, for outside optimizers.
    pub fn batches(mut self, service: BatchService) -> Services {
        let server = BatchesServer::new(service)
            .max_decoding_message_size(gaitmap_proto::MAX_BATCH_MESSAGE_BYTES)
            .max_encoding_message_size(gaitmap_proto::MAX_BATCH_MESSAGE_BYTES);
        self.routes = self.routes.add_service(InterceptedService::new(
            server,
            RequireToken(self.token.clone()),
        ));
        self
    }
}

/// Returns once `stop` is raised (by the stop signals): how `serve` and `backend` keep their
/// services up, since neither has a run loop to drive.
pub fn wait_for_stop(stop: &AtomicBool) {
    while !stop.load(Ordering::SeqCst) {
        std::thread::sleep(Duration::from_millis(100));
    }
}

/// Starts serving `services` on `addr` (binding before returning, so a taken port is reported
/// here), with `access`'s TLS identity if it has one.
pub fn spawn(addr: SocketAddr, services: Services, access: Access) -> Result<Server> {
    crate::net::open_files::raise_open_file_limit();
    let mut builder = tonic::transport::Server::builder();
    if let Some(tls) = access.tls {
        let identity = tonic::transport::Identity::from_pem(tls.certificate, tls.key);
        builder = builder
            .tls_config(tonic::transport::ServerTlsConfig::new().identity(identity))
            .context("the TLS certificate or key is not usable")?;
    }
    let runtime = tokio::runtime::Builder::new_multi_thread()
        .worker_threads(2)
        .enable_all()
        .build()
        .context("cannot start the network runtime")?;
    let listener = runtime
        .block_on(tokio::net::TcpListener::bind(addr))
        .with_context(|| format!("cannot listen on {addr}: is another master running there?"))?;
    let (stop, stopped) = oneshot::channel::<()>();
    let routes = services.routes;
    let thread = std::thread::spawn(move || {
        runtime.block_on(async move {
            // Small request/response messages: without TCP_NODELAY, Nagle's algorithm and delayed
            // acknowledgements add tens of milliseconds to every call.
            let incoming = tokio_stream::StreamExt::map(
                tokio_stream::wrappers::TcpListenerStream::new(listener),
                |s| {
                    s.inspect(|s| {
                        let _ = s.set_nodelay(true);
                    })
                },
            );
            let result = builder
                .add_routes(routes)
                .serve_with_incoming_shutdown(incoming, async {
                    let _ = stopped.await;
                })
                .await;
            if let Err(e) = result {
                tracing::error!(error = %e, "the gRPC server stopped");
            }
        });
    });
    tracing::info!(%addr, "serving gRPC");
    Ok(Server {
        stop: Some(stop),
        thread: Some(thread),
    })
}

impl Server {
    /// Keeps answering for `grace` (so workers hear that the run finished), then stops.
    pub fn shutdown_after(mut self, grace: Duration) {
        std::thread::sleep(grace);
        self.stop_now();
    }

    fn stop_now(&mut self) {
        if let Some(stop) = self.stop.take() {
            let _ = stop.send(());
        }
        if let Some(thread) = self.thread.take() {
            let _ = thread.join();
        }
    }
}

impl Drop for Server {
    fn drop(&mut self) {
        self.stop_now();
    }
}
