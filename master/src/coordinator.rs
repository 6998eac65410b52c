//! The coordinator: the one dispatch path every worker goes through, in-process threads and
//! remote gRPC workers alike. The run loop queues bred generations, waits until the oldest one
//! is entirely back, and inserts its results in genome order; workers lease chunks and submit
//! results concurrently. Because insertion waits for whole generations, in the order they were
//! bred, the archive is a pure function of seed and config, whoever evaluated what.

use gaitmap_common::dispatch::{ChunkId, Dispatcher, Lease, Submission};
use gaitmap_common::engine::Results;
use std::collections::HashMap;
use std::sync::{Condvar, Mutex, MutexGuard};
use std::time::{Duration, Instant};

/// A worker the coordinator knows.
#[derive(Clone, Debug)]
pub struct WorkerRecord {
    pub name: String,
    pub threads: u32,
    pub evaluated: u64,
}

/// Why a worker cannot join.
#[derive(Debug, PartialEq, Eq)]
pub enum JoinRefusal {
    Fingerprint { expected: String, got: String },
}

impl std::fmt::Display for JoinRefusal {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            JoinRefusal::Fingerprint { expected, got } => write!(
                f,
                "the worker's simulator fingerprint ({got}) differs from the run's ({expected}): \
                 build the worker from the same gaitmap version on a compatible platform"
            ),
        }
    }
}

/// A worker that sends this many malformed results is dropped.
pub const MAX_REJECTIONS: u32 = 5;

struct State {
    dispatcher: Dispatcher,
    workers: HashMap<u64, WorkerRecord>,
    next_worker: u64,
    finished: bool,
    rejected: u64,
}

/// Shared by the run loop, local worker threads and the gRPC service.
pub struct Coordinator {
    state: Mutex<State>,
    /// Signalled when a generation completes, new work appears, or the run finishes.
    changed: Condvar,
    /// The fingerprint every worker must report.
    pub fingerprint: String,
    pub lease_time: Duration,
}

impl Coordinator {
    /// A coordinator for genomes of `genome_len` genes, chunks of `chunk_size`, and workers whose
    /// fingerprint must equal `fingerprint`.
    pub fn new(
        genome_len: usize,
        descriptor_dim: usize,
        chunk_size: usize,
        lease_time: Duration,
        fingerprint: String,
    ) -> Coordinator {
        Coordinator {
            state: Mutex::new(State {
                dispatcher: Dispatcher::new(genome_len, descriptor_dim, chunk_size, lease_time),
                workers: HashMap::new(),
                next_worker: 1,
                finished: false,
                rejected: 0,
            }),
            changed: Condvar::new(),
            fingerprint,
            lease_time,
        }
    }

    fn lock(&self) -> MutexGuard<'_, State> {
        // A panic while holding the lock would be a bug; the state stays usable for shutdown.
        self.state
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
    }

    /// Registers a worker, checking its fingerprint.
    pub fn join(&self, name: &str, threads: u32, fingerprint: &str) -> Result<u64, JoinRefusal> {
        if fingerprint != self.fingerprint {
            return Err(JoinRefusal::Fingerprint {
                expected: self.fingerprint.clone(),
                got: fingerprint.to_string(),
            });
        }
        let mut s = self.lock();
        let id = s.next_worker;
        s.next_worker += 1;
        s.workers.insert(
            id,
            WorkerRecord {
                name: name.to_string(),
                threads,
                evaluated: 0,
            },
        );
        tracing::info!(worker = id, name, threads, "worker joined");
        Ok(id)
    }

    /// Whether `worker` is registered (and not dropped).
    pub fn knows(&self, worker: u64) -> bool {
        self.lock().workers.contains_key(&worker)
    }

    /// Up to `max` chunks for `worker`, and whether the run is over.
    pub fn lease(&self, worker: u64, max: usize) -> (Vec<Lease>, bool) {
        let mut s = self.lock();
        let finished = s.finished;
        (s.dispatcher.lease(worker, max, Instant::now()), finished)
    }

    /// Waits (at most `timeout`) for something to change: new work or the end of the run.
    pub fn wait_for_change(&self, timeout: Duration) {
        let s = self.lock();
        let _ = self.changed.wait_timeout(s, timeout);
    }

    /// Takes a chunk's results; a worker that keeps sending malformed ones is dropped.
    pub fn submit(&self, worker: u64, chunk: ChunkId, results: Results) -> Submission {
        let mut s = self.lock();
        let n = results.performance.len() as u64;
        let outcome = s.dispatcher.submit(worker, chunk, results);
        match &outcome {
            Submission::Accepted {
                generation_complete,
            } => {
                if let Some(w) = s.workers.get_mut(&worker) {
                    w.evaluated += n;
                }
                if *generation_complete {
                    self.changed.notify_all();
                }
            }
            Submission::Rejected(why) => {
                s.rejected += 1;
                tracing::warn!(
                    worker,
                    generation = chunk.generation,
                    chunk = chunk.index,
                    why,
                    "rejected malformed results"
                );
                if s.dispatcher.rejections(worker) >= MAX_REJECTIONS {
                    let released = s.dispatcher.release(worker);
                    s.workers.remove(&worker);
                    tracing::warn!(
                        worker,
                        released,
                        "dropped a worker that keeps sending malformed results"
                    );
                }
                self.changed.notify_all();
            }
            Submission::Late | Submission::Unknown => {}
        }
        outcome
    }

    /// Extends `worker`'s leases.
    pub fn heartbeat(&self, worker: u64) {
        let mut s = self.lock();
        s.dispatcher.renew(worker, Instant::now());
    }

    /// `worker`'s connection closed: its unfinished chunks go back to the pool at once rather
    /// than when their leases expire. It stays registered, so it may reconnect and go on.
    pub fn disconnected(&self, worker: u64) -> usize {
        let released = self.lock().dispatcher.release(worker);
        if released > 0 {
            tracing::info!(
                worker,
                released,
                "worker disconnected; its chunks are re-dispatched"
            );
            self.changed.notify_all();
        }
        released
    }

    /// `worker` leaves; its unfinished chunks go back to the pool.
    pub fn leave(&self, worker: u64) -> usize {
        let mut s = self.lock();
        let released = s.dispatcher.release(worker);
        if let Some(w) = s.workers.remove(&worker) {
            tracing::info!(
                worker,
                name = w.name,
                threads = w.threads,
                evaluated = w.evaluated,
                released,
                "worker left"
            );
        }
        self.changed.notify_all();
        released
    }

    /// Registered workers.
    pub fn worker_count(&self) -> usize {
        self.lock().workers.len()
    }

    /// Malformed submissions so far.
    pub fn rejected(&self) -> u64 {
        self.lock().rejected
    }

    /// Whether the run is over.
    pub fn is_finished(&self) -> bool {
        self.lock().finished
    }

    /// Marks the run over: workers are told to stop.
    pub fn finish(&self) {
        self.lock().finished = true;
        self.changed.notify_all();
    }

    /// Queues generation `generation`'s genomes for the workers, after any already in flight.
    pub fn dispatch(&self, generation: u64, genomes: Vec<f64>) {
        self.lock().dispatcher.start(generation, genomes);
        self.changed.notify_all();
    }

    /// Waits for the oldest generation in flight to complete and returns its results in genome
    /// order; None when `stop` is raised first.
    pub fn next_complete(&self, stop: &dyn Fn() -> bool) -> Option<Results> {
        loop {
            let mut s = self.lock();
            if let Some((_, _, results)) = s.dispatcher.take_complete() {
                return Some(results);
            }
            if stop() {
                return None;
            }
            let _ = self.changed.wait_timeout(s, Duration::from_millis(200));
        }
    }
}

/// A worker inside the master process: leases chunks through the coordinator like a remote one.
pub fn local_worker(
    coordinator: &Coordinator,
    evaluator: &(dyn gaitmap_common::engine::Evaluator + Send),
    name: &str,
) {
    let id = coordinator
        .join(name, 1, &coordinator.fingerprint)
        .expect("a local worker shares the master's build");
    loop {
        let (leases, finished) = coordinator.lease(id, 1);
        if finished {
            break;
        }
        if leases.is_empty() {
            coordinator.wait_for_change(Duration::from_millis(100));
            continue;
        }
        for lease in leases {
            let results = evaluator.evaluate(&lease.genomes);
            coordinator.submit(id, lease.chunk, results);
        }
    }
    coordinator.leave(id);
}
