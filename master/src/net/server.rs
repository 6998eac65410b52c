//! Runs the gRPC services on a tokio runtime of their own, beside the synchronous run loop.

use crate::net::archive::ArchiveService;
use crate::net::auth::{Access, RequireToken};
use crate::net::evaluation::EvaluationService;
use crate::net::source::MapSource;
use anyhow::{Context, Result};
use gaitmap_proto::archive_server::ArchiveServer;
use gaitmap_proto::evaluation_server::EvaluationServer;
use std::net::SocketAddr;
use std::time::Duration;
use tokio::sync::oneshot;

/// A running server; dropping it without [`Server::shutdown_after`] stops it at once.
pub struct Server {
    stop: Option<oneshot::Sender<()>>,
    thread: Option<std::thread::JoinHandle<()>>,
}

/// Starts serving on `addr` (binding before returning, so a taken port is reported here): the
/// archive service always, the evaluation service when `evaluation` is given.
pub fn spawn(
    addr: SocketAddr,
    evaluation: Option<EvaluationService>,
    access: Access,
    map: MapSource,
    config: String,
) -> Result<Server> {
    crate::net::limits::raise_open_file_limit();
    let token = access.token;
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
    let service = evaluation.map(|e| {
        let service = EvaluationServer::new(e)
            .max_decoding_message_size(gaitmap_proto::MAX_EVALUATION_MESSAGE_BYTES);
        tonic::service::interceptor::InterceptedService::new(service, RequireToken(token.clone()))
    });
    let archive = tonic::service::interceptor::InterceptedService::new(
        ArchiveServer::new(ArchiveService { map, config }),
        RequireToken(token),
    );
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
                .add_optional_service(service)
                .add_service(archive)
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
