//! One worker session: join the master, keep about half a second of work in hand (at least two
//! chunks per thread), evaluate it on N threads (one simulation at a time per thread), return
//! the results of every chunk finished meanwhile in one call, and heartbeat the leases. It
//! holds no state that matters: kill it at any time and its chunks go to another worker. On
//! SIGTERM or Ctrl-C it hands its unfinished chunks back and leaves. It reconnects with
//! back-off when the master is away.

use crate::walk::walk_chunk;
use anyhow::{Context, Result};
use gaitmap_common::qd::engine::Evaluator;
use gaitmap_common::qd::evaluators::Task;
use gaitmap_common::sim::fingerprint;
use gaitmap_common::sim::walk::Walkers;
use gaitmap_proto as pb;
use pb::evaluation_client::EvaluationClient;
use std::sync::atomic::{AtomicU64, AtomicUsize, Ordering};
use std::sync::Arc;
use std::time::Duration;
use tokio::sync::{mpsc, Notify};
use tonic::transport::Channel;

/// Where to work and how: what the command line decides.
#[derive(Clone, Debug)]
pub struct Settings {
    /// The master's address (http:// or https://).
    pub master: String,
    /// Evaluation threads.
    pub threads: usize,
    /// The name the master's logs show.
    pub name: String,
    /// The master's bearer token and the CA of its TLS certificate.
    pub access: pb::ClientAccess,
    /// How long the master may be unreachable before the worker gives up.
    pub give_up: Duration,
}

type Client =
    EvaluationClient<tonic::service::interceptor::InterceptedService<Channel, pb::BearerToken>>;

/// Connects, retrying with exponential back-off up to `give_up`.
async fn connect(url: &str, access: &pb::ClientAccess, give_up: Duration) -> Result<Client> {
    let endpoint = access.endpoint(url)?;
    let start = tokio::time::Instant::now();
    let mut delay = Duration::from_millis(100);
    loop {
        match endpoint.connect().await {
            Ok(channel) => {
                return Ok(
                    EvaluationClient::with_interceptor(channel, access.token.clone())
                        .max_decoding_message_size(gaitmap_proto::MAX_EVALUATION_MESSAGE_BYTES),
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

/// Joins the master and works for it until the run is over or a stop signal comes.
pub async fn run(settings: Settings) -> Result<()> {
    let Settings {
        master,
        threads,
        name,
        access,
        give_up,
    } = settings;
    let fingerprint = tokio::task::spawn_blocking(fingerprint::this_build).await??;

    let mut client: Client = connect(&master, &access, give_up).await?;
    let join = client
        .join(pb::JoinRequest {
            name: name.clone(),
            threads: threads as u32,
            fingerprint,
            protocol: pb::PROTOCOL_VERSION,
        })
        .await
        .map_err(|s| anyhow::anyhow!("the master refused this worker: {}", s.message()))?
        .into_inner();
    // A master without a map (`backend`) names no task: its chunks are outside batches, each
    // walked as it says, and no map evaluator is built.
    let evaluator: Option<Arc<dyn Evaluator + Send>> = match join.task.as_str() {
        "" => None,
        name => {
            let task: Task = name.parse()?;
            Some(Arc::from(task.evaluator(join.duration_s, 1)?))
        }
    };
    let worker_id = join.worker_id;
    let task = if join.task.is_empty() {
        "outside batches"
    } else {
        join.task.as_str()
    };
    tracing::info!(worker_id, task, threads, "joined the master");

    let (done_tx, mut done_rx) = mpsc::channel::<()>(1);
    let in_hand = Arc::new(InHand::default());
    let (to_evaluate, chunks) = std::sync::mpsc::channel::<pb::Chunk>();
    let (finished_chunks, results) = mpsc::unbounded_channel::<pb::ChunkResults>();
    let evaluators = spawn_evaluators(threads, evaluator, chunks, finished_chunks);
    let submitter = tokio::spawn(submit_results(
        client.clone(),
        worker_id,
        results,
        in_hand.clone(),
    ));

    let attach = tokio::spawn(stay_attached(client.clone(), worker_id));
    let heartbeat = tokio::spawn(heartbeats(
        client.clone(),
        worker_id,
        Duration::from_secs_f64((join.lease_s / 3.0).max(0.5)),
    ));

    let fetcher = tokio::spawn(fetch_chunks(
        client.clone(),
        worker_id,
        threads,
        to_evaluate,
        in_hand.clone(),
        give_up,
        done_tx,
    ));

    tokio::select! {
        _ = gaitmap_cli::stop_signal() => {
            tracing::info!("stopping: handing unfinished chunks back");
            fetcher.abort();
            submitter.abort();
            let released = client.clone().leave(pb::LeaveRequest { worker_id }).await.map(|r| r.into_inner().released_chunks);
            tracing::info!(released = ?released.ok(), "left the master");
        }
        _ = done_rx.recv() => {
            // The run is over: the evaluators finish what is in hand (the chunk channel is
            // closed), the last results go out, then the worker leaves.
            let _ = tokio::time::timeout(Duration::from_secs(1), async {
                let _ = tokio::task::spawn_blocking(move || evaluators.into_iter().for_each(|e| { let _ = e.join(); })).await;
                let _ = submitter.await;
            })
            .await;
            let _ = client.clone().leave(pb::LeaveRequest { worker_id }).await;
            tracing::info!("the run is finished");
        }
    }
    heartbeat.abort();
    attach.abort();
    Ok(())
}

/// Chunks leased but not yet submitted, and the worker's recent pace, so that the fetcher asks
/// for as many chunks as keep every thread busy until the next lease comes back.
#[derive(Default)]
struct InHand {
    chunks: AtomicUsize,
    /// Chunks submitted so far.
    submitted: AtomicU64,
    /// Signalled whenever results go out (room for more chunks).
    room: Notify,
}

/// Seconds of work a worker keeps in hand: enough to hide a lease's round trip many times over.
const SECONDS_IN_HAND: f64 = 0.5;

/// The most chunks a worker holds at once (the master's limit per lease).
const MAX_IN_HAND: usize = gaitmap_proto::MAX_CHUNKS_PER_CALL as usize;

/// Chunks per second over the last few tenths of a second (an exponential moving average), so
/// a worker that waited for the first generation, or whose chunks got cheaper, adapts at once.
struct Pace {
    since: tokio::time::Instant,
    submitted: u64,
    per_second: f64,
}

impl Pace {
    fn new(submitted: u64) -> Pace {
        Pace {
            since: tokio::time::Instant::now(),
            submitted,
            per_second: 0.0,
        }
    }

    /// Folds in the count of chunks submitted so far; returns the pace.
    fn update(&mut self, submitted: u64) -> f64 {
        let elapsed = self.since.elapsed().as_secs_f64();
        if elapsed >= 0.05 {
            let recent = (submitted - self.submitted) as f64 / elapsed;
            // The pace is a high-water mark that decays: idle moments between generations do
            // not shrink the next lease.
            self.per_second = recent.max(self.per_second * 0.9);
            self.since = tokio::time::Instant::now();
            self.submitted = submitted;
        }
        self.per_second
    }
}

/// A chunk's results: a map's with the run's evaluator, an outside batch's walked with its
/// settings. A chunk that cannot be evaluated (settings the master should have refused, or a
/// map's chunk from a master that named no map task) comes back empty: the master refuses
/// that, issues the chunk again, and drops a worker that keeps failing.
fn evaluate(
    chunk: pb::Chunk,
    evaluator: Option<&(dyn Evaluator + Send)>,
    walkers: &Walkers,
) -> pb::ChunkResults {
    let empty = || pb::ChunkResults {
        generation: chunk.generation,
        index: chunk.index,
        ..Default::default()
    };
    match (&chunk.walk, evaluator) {
        (Some(walk), _) => walk_chunk(walkers, &chunk, walk).unwrap_or_else(|why| {
            tracing::error!(%why, "cannot walk a chunk of a batch");
            empty()
        }),
        (None, Some(evaluator)) => {
            let r = evaluator.evaluate(&chunk.genomes);
            pb::ChunkResults {
                performance: r.performance,
                descriptors: r.descriptors,
                ..empty()
            }
        }
        (None, None) => {
            tracing::error!("a map's chunk from a master that named no map task");
            empty()
        }
    }
}

/// Evaluation threads: each takes the next chunk, evaluates it and passes the results on.
fn spawn_evaluators(
    threads: usize,
    evaluator: Option<Arc<dyn Evaluator + Send>>,
    chunks: std::sync::mpsc::Receiver<pb::Chunk>,
    results: mpsc::UnboundedSender<pb::ChunkResults>,
) -> Vec<std::thread::JoinHandle<()>> {
    let chunks = Arc::new(std::sync::Mutex::new(chunks));
    let walkers = Arc::new(Walkers::default());
    (0..threads)
        .map(|i| {
            let (chunks, results, evaluator) = (chunks.clone(), results.clone(), evaluator.clone());
            let walkers = walkers.clone();
            std::thread::Builder::new()
                .name(format!("evaluator-{i}"))
                .spawn(move || loop {
                    let next = chunks.lock().unwrap_or_else(|p| p.into_inner()).recv();
                    let Ok(chunk) = next else { return };
                    let out = evaluate(chunk, evaluator.as_deref(), &walkers);
                    if results.send(out).is_err() {
                        return;
                    }
                })
                .expect("the system can start a thread")
        })
        .collect()
}

/// Sends results back, as many chunks per call as have finished while the last call was out.
async fn submit_results(
    mut client: Client,
    worker_id: u64,
    mut results: mpsc::UnboundedReceiver<pb::ChunkResults>,
    in_hand: Arc<InHand>,
) {
    while let Some(first) = results.recv().await {
        let mut chunks = vec![first];
        while chunks.len() < MAX_IN_HAND {
            match results.try_recv() {
                Ok(more) => chunks.push(more),
                Err(_) => break,
            }
        }
        let n = chunks.len();
        match client.submit(pb::SubmitRequest { worker_id, chunks }).await {
            Ok(reply) => {
                for outcome in reply.into_inner().outcomes {
                    if outcome.outcome == pb::chunk_outcome::Outcome::Rejected as i32 {
                        tracing::warn!(reason = outcome.reason, "the master rejected a result");
                    }
                }
            }
            Err(status) => tracing::warn!(
                error = %status.message(),
                chunks = n,
                "a submission failed; the chunks' leases will expire and they will be re-sent"
            ),
        }
        in_hand.chunks.fetch_sub(n, Ordering::SeqCst);
        in_hand.submitted.fetch_add(n as u64, Ordering::SeqCst);
        in_hand.room.notify_one();
    }
}

/// Leases chunks whenever fewer are in hand than the worker's pace calls for, until the run is
/// over (then signals `done`).
async fn fetch_chunks(
    mut client: Client,
    worker_id: u64,
    threads: usize,
    to_evaluate: std::sync::mpsc::Sender<pb::Chunk>,
    in_hand: Arc<InHand>,
    give_up: Duration,
    done: mpsc::Sender<()>,
) -> Result<()> {
    let mut pace = Pace::new(in_hand.submitted.load(Ordering::SeqCst));
    let mut failing_since: Option<tokio::time::Instant> = None;
    loop {
        // How many chunks cover SECONDS_IN_HAND at the recent pace.
        let per_second = pace.update(in_hand.submitted.load(Ordering::SeqCst));
        let wanted = ((per_second * SECONDS_IN_HAND) as usize).clamp(2 * threads, MAX_IN_HAND);
        let held = in_hand.chunks.load(Ordering::SeqCst);
        tracing::debug!(held, wanted, "chunks in hand");
        if held >= wanted {
            let _ = tokio::time::timeout(Duration::from_millis(100), in_hand.room.notified()).await;
            continue;
        }
        let reply = client
            .lease(pb::LeaseRequest {
                worker_id,
                max_chunks: (wanted - held) as u32,
            })
            .await;
        match reply {
            Ok(reply) => {
                failing_since = None;
                let reply = reply.into_inner();
                tracing::debug!(
                    leased = reply.chunks.len(),
                    finished = reply.finished,
                    "lease"
                );
                if reply.finished {
                    break;
                }
                if reply.chunks.is_empty() {
                    tokio::time::sleep(Duration::from_secs_f64(
                        reply.retry_after_s.clamp(0.01, 5.0),
                    ))
                    .await;
                }
                in_hand
                    .chunks
                    .fetch_add(reply.chunks.len(), Ordering::SeqCst);
                for chunk in reply.chunks {
                    if to_evaluate.send(chunk).is_err() {
                        return Ok(());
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
    let _ = done.send(()).await;
    Ok(())
}

/// Keeps an Attach stream open: it tells the master at once if this process dies. Re-opened
/// after a broken connection; returns when the master ends it (the run is over).
async fn stay_attached(client: Client, worker_id: u64) {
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
}

/// Heartbeats every `period`, so leases stay alive while long chunks run.
async fn heartbeats(client: Client, worker_id: u64, period: Duration) {
    loop {
        tokio::time::sleep(period).await;
        let _ = client
            .clone()
            .heartbeat(pb::HeartbeatRequest { worker_id })
            .await;
    }
}
