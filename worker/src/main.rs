//! gaitmap-worker: joins a master, keeps a few chunks in hand, evaluates them on N threads (one
//! simulation at a time per thread), returns the results, and heartbeats its leases. It holds no
//! state that matters: kill it at any time and its chunks go to another worker. On SIGTERM or
//! Ctrl-C it hands its unfinished chunks back and exits. It reconnects with back-off when the
//! master is away.

use anyhow::{Context, Result};
use clap::Parser;
use gaitmap_common::engine::Evaluator;
use gaitmap_common::sim::{SimSettings, Simulator};
use gaitmap_common::tasks::Task;
use gaitmap_proto as pb;
use pb::evaluation_client::EvaluationClient;
use std::sync::Arc;
use std::time::Duration;
use tokio::sync::{mpsc, Mutex};
use tonic::transport::Channel;

#[derive(Parser)]
#[command(
    name = "gaitmap-worker",
    version,
    about = "Evaluate genomes for a gaitmap master"
)]
#[command(after_help = "Example:\n  gaitmap-worker --master http://127.0.0.1:50051 --threads 2")]
struct Cli {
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

type Client =
    EvaluationClient<tonic::service::interceptor::InterceptedService<Channel, pb::BearerToken>>;

fn main() -> std::process::ExitCode {
    tracing_subscriber::fmt()
        .with_env_filter(
            tracing_subscriber::EnvFilter::try_from_default_env().unwrap_or_else(|_| "info".into()),
        )
        .with_ansi(std::io::IsTerminal::is_terminal(&std::io::stderr()))
        .with_writer(std::io::stderr)
        .init();
    let cli = Cli::parse();
    let runtime = match tokio::runtime::Builder::new_multi_thread()
        .enable_all()
        .build()
    {
        Ok(r) => r,
        Err(e) => {
            eprintln!("error: cannot start the runtime: {e}");
            return std::process::ExitCode::FAILURE;
        }
    };
    match runtime.block_on(run(cli)) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}

/// Connects, retrying with exponential back-off up to `give_up`.
async fn connect(url: &str, access: &pb::ClientAccess, give_up: Duration) -> Result<Client> {
    let endpoint = access.endpoint(url).map_err(anyhow::Error::msg)?;
    let start = tokio::time::Instant::now();
    let mut delay = Duration::from_millis(100);
    loop {
        match endpoint.connect().await {
            Ok(channel) => {
                return Ok(
                    EvaluationClient::with_interceptor(channel, access.token.clone())
                        .max_decoding_message_size(4 * 1024 * 1024),
                )
            }
            Err(e) if start.elapsed() < give_up => {
                tracing::warn!(error = %e, retry_in = ?delay, "master not reachable");
                tokio::time::sleep(delay).await;
                delay = (delay * 2).min(Duration::from_secs(5));
            }
            Err(e) => return Err(e).with_context(|| format!("cannot reach the master at {url}")),
        }
    }
}

async fn run(cli: Cli) -> Result<()> {
    let threads = cli
        .threads
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .max(1);
    let name = cli
        .name
        .clone()
        .unwrap_or_else(|| format!("worker-{}", std::process::id()));
    let give_up = Duration::from_secs(cli.give_up_after);
    let fingerprint = tokio::task::spawn_blocking(|| {
        Simulator::new(SimSettings::default()).map(|s| s.fingerprint().to_string())
    })
    .await??;

    let access = pb::ClientAccess::load(cli.token_file.as_deref(), cli.tls_ca.as_deref())
        .map_err(anyhow::Error::msg)?;
    let mut client: Client = connect(&cli.master, &access, give_up).await?;
    let join = client
        .join(pb::JoinRequest {
            name: name.clone(),
            threads: threads as u32,
            fingerprint,
        })
        .await
        .map_err(|s| anyhow::anyhow!("the master refused this worker: {}", s.message()))?
        .into_inner();
    let task: Task = join.task.parse().map_err(anyhow::Error::msg)?;
    let evaluator: Arc<dyn Evaluator + Send> = Arc::from(task.evaluator(join.duration_s, 1)?);
    let worker_id = join.worker_id;
    tracing::info!(worker_id, task = task.name(), threads, "joined the master");

    let (to_evaluate, chunks) = mpsc::channel::<pb::Chunk>(threads * 2);
    let chunks = Arc::new(Mutex::new(chunks));
    let (done_tx, mut done_rx) = mpsc::channel::<()>(1);

    // Evaluators: each takes a chunk, evaluates it on a blocking thread, submits it.
    let mut evaluators = Vec::new();
    for _ in 0..threads {
        let (chunks, client, evaluator) = (chunks.clone(), client.clone(), evaluator.clone());
        evaluators.push(tokio::spawn(async move {
            loop {
                let Some(chunk) = chunks.lock().await.recv().await else { break };
                let e = evaluator.clone();
                let genomes = chunk.genomes.clone();
                let results = tokio::task::spawn_blocking(move || e.evaluate(&genomes)).await?;
                let reply = client
                    .clone()
                    .submit(pb::SubmitRequest {
                        worker_id,
                        generation: chunk.generation,
                        index: chunk.index,
                        performance: results.performance,
                        descriptors: results.descriptors,
                    })
                    .await;
                if let Err(status) = reply {
                    tracing::warn!(error = %status.message(), "a submission failed; the chunk's lease will expire and it will be re-sent");
                }
            }
            anyhow::Ok(())
        }));
    }

    // An open Attach stream tells the master at once if this process dies; re-opened after a
    // broken connection, it ends for good when the run is over.
    let attach = {
        let client = client.clone();
        tokio::spawn(async move {
            loop {
                if let Ok(reply) = client.clone().attach(pb::AttachRequest { worker_id }).await {
                    let mut events = reply.into_inner();
                    let run_over = loop {
                        match events.message().await {
                            Ok(Some(_)) => continue,
                            Ok(None) => break true,
                            Err(_) => break false,
                        }
                    };
                    if run_over {
                        return;
                    }
                }
                tokio::time::sleep(Duration::from_secs(1)).await;
            }
        })
    };

    // Heartbeats keep leases alive while long chunks run.
    let heartbeat = {
        let client = client.clone();
        let period = Duration::from_secs_f64((join.lease_s / 3.0).max(0.5));
        tokio::spawn(async move {
            loop {
                tokio::time::sleep(period).await;
                let _ = client
                    .clone()
                    .heartbeat(pb::HeartbeatRequest { worker_id })
                    .await;
            }
        })
    };

    // The fetcher keeps the channel full: a few chunks in hand so no thread waits.
    let fetcher = {
        let client = client.clone();
        tokio::spawn(async move {
            let mut failing_since: Option<tokio::time::Instant> = None;
            loop {
                // Wait for room in the buffer, then ask for as many chunks as fit.
                let Ok(permit) = to_evaluate.reserve().await else {
                    return anyhow::Ok(());
                };
                let free = to_evaluate.capacity() + 1;
                drop(permit);
                let reply = client
                    .clone()
                    .lease(pb::LeaseRequest {
                        worker_id,
                        max_chunks: free.min(64) as u32,
                    })
                    .await;
                match reply {
                    Ok(reply) => {
                        failing_since = None;
                        let reply = reply.into_inner();
                        if reply.finished {
                            break;
                        }
                        if reply.chunks.is_empty() {
                            tokio::time::sleep(Duration::from_secs_f64(
                                reply.retry_after_s.clamp(0.01, 5.0),
                            ))
                            .await;
                        }
                        for chunk in reply.chunks {
                            if to_evaluate.send(chunk).await.is_err() {
                                return anyhow::Ok(());
                            }
                        }
                    }
                    Err(status) if status.code() == tonic::Code::NotFound => {
                        anyhow::bail!(
                            "the master no longer knows this worker: {}",
                            status.message()
                        )
                    }
                    Err(status) => {
                        let since = *failing_since.get_or_insert_with(tokio::time::Instant::now);
                        if since.elapsed() > give_up {
                            anyhow::bail!(
                                "lost the master for {} s: {}",
                                give_up.as_secs(),
                                status.message()
                            );
                        }
                        tracing::warn!(error = %status.message(), "lease failed; retrying");
                        tokio::time::sleep(Duration::from_millis(500)).await;
                    }
                }
            }
            let _ = done_tx.send(()).await;
            anyhow::Ok(())
        })
    };

    tokio::select! {
        _ = shutdown_signal() => {
            tracing::info!("stopping: handing unfinished chunks back");
            fetcher.abort();
            for e in &evaluators {
                e.abort();
            }
            let released = client.clone().leave(pb::LeaveRequest { worker_id }).await.map(|r| r.into_inner().released_chunks);
            tracing::info!(released = ?released.ok(), "left the master");
        }
        _ = done_rx.recv() => {
            // The run is over: finish what is in hand, then leave.
            for e in evaluators {
                let _ = tokio::time::timeout(Duration::from_secs(1), e).await;
            }
            let _ = client.clone().leave(pb::LeaveRequest { worker_id }).await;
            tracing::info!("the run is finished");
        }
    }
    heartbeat.abort();
    attach.abort();
    Ok(())
}

async fn shutdown_signal() {
    let ctrl_c = tokio::signal::ctrl_c();
    #[cfg(unix)]
    {
        let mut term =
            match tokio::signal::unix::signal(tokio::signal::unix::SignalKind::terminate()) {
                Ok(term) => term,
                Err(_) => return ctrl_c.await.unwrap_or(()),
            };
        tokio::select! {
            _ = ctrl_c => {}
            _ = term.recv() => {}
        }
    }
    #[cfg(not(unix))]
    {
        let _ = ctrl_c.await;
    }
}
