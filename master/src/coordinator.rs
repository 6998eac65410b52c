//! The coordinator: the one dispatch path every worker goes through, in-process threads and
//! remote gRPC workers alike. The run loop queues bred generations, waits until the oldest one
//! is entirely back, and inserts its results in genome order; workers lease chunks and submit
//! results concurrently. Because insertion waits for whole generations, in the order they were
//! bred, the archive is a pure function of seed and config, whoever evaluated what. What the
//! chunks are, and what becomes of their results as they arrive, is the coordinator's
//! [`Work`]: a map's offspring placed in their niches, or an outside batch's walks kept as they
//! are. Here and in `dispatch`, a "generation" is the unit that goes out and comes back whole,
//! numbered in order: a map's batch of offspring, or one outside batch (the wire's
//! `Chunk.generation` numbers both).

use crate::dispatch::{ChunkId, Dispatcher, Lease, Submission, Taken};
use crate::work::{MapOffspring, Work};
use gaitmap_proto::PROTOCOL_VERSION;
use std::collections::HashMap;
use std::sync::{Arc, Condvar, Mutex, MutexGuard};
use std::time::{Duration, Instant};

/// A worker the coordinator knows.
#[derive(Clone, Debug)]
pub struct WorkerRecord {
    /// The name it joined with, for logs.
    pub name: String,
    /// Its evaluation threads.
    pub threads: u32,
    /// Genomes it returned so far.
    pub evaluated: u64,
    /// False from the moment its Attach stream drops until it attaches again: a lease asked for
    /// before the drop (a long poll of a process that died) must not take chunks.
    pub attached: bool,
    /// When it joined.
    pub joined: Instant,
}

/// A worker as the status page shows it.
#[derive(Clone, Debug, serde::Serialize)]
pub struct WorkerStatus {
    /// Its id.
    pub id: u64,
    /// The name it joined with.
    pub name: String,
    /// Its evaluation threads.
    pub threads: u32,
    /// Genomes it returned.
    pub evaluated: u64,
    /// Genomes per second since it joined.
    pub evaluations_per_second: f64,
    /// Chunks it holds now.
    pub leased_chunks: usize,
    /// Whether its Attach stream is open (always true for in-process workers).
    pub attached: bool,
}

/// Why a worker cannot join.
#[derive(Debug, PartialEq, Eq)]
pub enum JoinRefusal {
    /// It speaks another version of the evaluation calls (0: a worker from before versioning).
    Protocol {
        /// This master's version.
        expected: u32,
        /// The worker's.
        got: u32,
    },
    /// It simulates with another build (another physics output).
    Fingerprint {
        /// This master's simulator fingerprint.
        expected: String,
        /// The worker's.
        got: String,
    },
}

impl std::fmt::Display for JoinRefusal {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            JoinRefusal::Protocol { expected, got } => write!(
                f,
                "the worker speaks dispatch protocol {} and this master protocol {expected}: \
                 run a worker from the master's gaitmap version",
                (*got).max(1)
            ),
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

struct State<R> {
    dispatcher: Dispatcher<R>,
    workers: HashMap<u64, WorkerRecord>,
    next_worker: u64,
    finished: bool,
    rejected: u64,
}

/// Shared by the run loop (or the batch queue), local worker threads and the gRPC service.
pub struct Coordinator<W: Work> {
    state: Mutex<State<W::Kept>>,
    /// Signalled when a generation completes, new work appears, or the run finishes.
    changed: Condvar,
    /// The same signal for asynchronous waiters (long-polling leases wait on it without holding
    /// a thread each, which a thousand workers would otherwise need).
    epoch: tokio::sync::watch::Sender<u64>,
    /// What the chunks are and what becomes of their results.
    work: Arc<W>,
    /// The fingerprint every worker must report.
    pub fingerprint: String,
    /// How long a lease lasts without a heartbeat.
    pub lease_time: Duration,
}

impl<W: Work> Coordinator<W> {
    /// A coordinator of `work` on genomes of `genome_len` genes, in chunks of `chunk_size`, for
    /// workers whose fingerprint must equal `fingerprint`.
    pub fn new(
        genome_len: usize,
        work: Arc<W>,
        chunk_size: usize,
        lease_time: Duration,
        fingerprint: String,
    ) -> Coordinator<W> {
        Coordinator {
            state: Mutex::new(State {
                dispatcher: Dispatcher::new(genome_len, chunk_size, lease_time),
                workers: HashMap::new(),
                next_worker: 1,
                finished: false,
                rejected: 0,
            }),
            changed: Condvar::new(),
            epoch: tokio::sync::watch::Sender::new(0),
            work,
            fingerprint,
            lease_time,
        }
    }

    /// What the chunks are.
    pub fn work(&self) -> &W {
        &self.work
    }

    fn lock(&self) -> MutexGuard<'_, State<W::Kept>> {
        // A panic while holding the lock would be a bug; the state stays usable for shutdown.
        self.state
            .lock()
            .unwrap_or_else(|poisoned| poisoned.into_inner())
    }

    /// Registers a worker, checking its protocol version and fingerprint.
    pub fn join(
        &self,
        name: &str,
        threads: u32,
        protocol: u32,
        fingerprint: &str,
    ) -> Result<u64, JoinRefusal> {
        if protocol != PROTOCOL_VERSION {
            return Err(JoinRefusal::Protocol {
                expected: PROTOCOL_VERSION,
                got: protocol,
            });
        }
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
                attached: true,
                evaluated: 0,
                joined: Instant::now(),
            },
        );
        tracing::info!(worker = id, name, threads, "worker joined");
        Ok(id)
    }

    /// Whether `worker` is registered (and not dropped).
    pub fn knows(&self, worker: u64) -> bool {
        self.lock().workers.contains_key(&worker)
    }

    /// Up to `max` chunks for `worker`, never more than its fair share (see [`fair_share`]),
    /// and whether the run is over.
    pub fn lease(&self, worker: u64, max: usize) -> (Vec<Lease>, bool) {
        let mut s = self.lock();
        let finished = s.finished;
        if !s.workers.get(&worker).is_some_and(|w| w.attached) {
            return (Vec::new(), finished);
        }
        let now = Instant::now();
        let d = &s.dispatcher;
        // Only attached workers share the work: a killed one's chunks are not its to wait for.
        let attached = s.workers.values().filter(|w| w.attached).count();
        let share = fair_share(d.outstanding(), d.held_by(worker, now), attached);
        (s.dispatcher.lease(worker, max.min(share), now), finished)
    }

    /// Wakes everybody waiting for a change.
    fn announce(&self) {
        self.changed.notify_all();
        self.epoch.send_modify(|e| *e += 1);
    }

    /// A receiver that sees every change from now on, for asynchronous waiting.
    pub fn changes(&self) -> tokio::sync::watch::Receiver<u64> {
        self.epoch.subscribe()
    }

    /// Waits (at most `timeout`) for something to change: new work or the end of the run.
    pub fn wait_for_change(&self, timeout: Duration) {
        let s = self.lock();
        let _ = self.changed.wait_timeout(s, timeout);
    }

    /// Takes several chunks' results under one lock; a worker that keeps sending malformed ones
    /// is dropped. Outcomes come in the order of `chunks`. The work takes the results first, on
    /// the caller's thread (a local worker's, a gRPC call's), so the lock and the run loop
    /// never wait for it (a map's niches are found there).
    pub fn submit(
        &self,
        worker: u64,
        chunks: impl IntoIterator<Item = (ChunkId, W::Returned)>,
    ) -> Vec<Submission> {
        let located: Vec<(ChunkId, Taken<W::Kept>)> = chunks
            .into_iter()
            .map(|(chunk, results)| (chunk, self.work.take(results)))
            .collect();
        let mut s = self.lock();
        let mut wake = false;
        let outcomes = located
            .into_iter()
            .map(|(chunk, results)| {
                let outcome = self.submit_one(&mut s, worker, chunk, results);
                wake |= matches!(
                    outcome,
                    Submission::Accepted {
                        generation_complete: true,
                        ..
                    } | Submission::Rejected(_)
                );
                outcome
            })
            .collect();
        if wake {
            self.announce();
        }
        outcomes
    }

    fn submit_one(
        &self,
        s: &mut State<W::Kept>,
        worker: u64,
        chunk: ChunkId,
        results: Taken<W::Kept>,
    ) -> Submission {
        let outcome = s.dispatcher.submit(worker, chunk, results);
        match &outcome {
            Submission::Accepted { genomes, .. } => {
                if let Some(w) = s.workers.get_mut(&worker) {
                    w.evaluated += *genomes as u64;
                }
            }
            Submission::Rejected(why) => {
                s.rejected += 1;
                tracing::warn!(
                    worker,
                    generation = chunk.generation,
                    chunk = chunk.index,
                    %why,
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
        let mut s = self.lock();
        if let Some(w) = s.workers.get_mut(&worker) {
            w.attached = false;
        }
        let released = s.dispatcher.release(worker);
        drop(s);
        if released > 0 {
            tracing::info!(
                worker,
                released,
                "worker disconnected; its chunks are re-dispatched"
            );
            self.announce();
        }
        released
    }

    /// `worker`'s Attach stream is open (again): it may lease.
    pub fn attached(&self, worker: u64) {
        if let Some(w) = self.lock().workers.get_mut(&worker) {
            w.attached = true;
        }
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
        self.announce();
        released
    }

    /// Registered workers.
    pub fn worker_count(&self) -> usize {
        self.lock().workers.len()
    }

    /// Every registered worker, by id.
    pub fn workers(&self) -> Vec<WorkerStatus> {
        let s = self.lock();
        let now = Instant::now();
        let mut workers: Vec<WorkerStatus> = s
            .workers
            .iter()
            .map(|(&id, w)| WorkerStatus {
                id,
                name: w.name.clone(),
                threads: w.threads,
                evaluated: w.evaluated,
                evaluations_per_second: w.evaluated as f64
                    / now.duration_since(w.joined).as_secs_f64().max(1e-3),
                leased_chunks: s.dispatcher.held_by(id, now),
                attached: w.attached,
            })
            .collect();
        workers.sort_by_key(|w| w.id);
        workers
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
        self.announce();
    }

    /// Queues generation `generation`'s genomes for the workers, after any already in flight.
    pub fn dispatch(&self, generation: u64, genomes: Vec<f64>) {
        self.lock().dispatcher.start(generation, genomes);
        self.announce();
    }

    /// Generations dispatched and not yet taken back.
    pub fn in_flight(&self) -> usize {
        self.lock().dispatcher.generations().len()
    }

    /// The genomes of the generations in flight, oldest first.
    pub fn genomes_in_flight(&self) -> Vec<Vec<f64>> {
        self.lock().dispatcher.genomes_in_flight()
    }

    /// Waits for the oldest generation in flight to complete and returns its number, its
    /// genomes and their results, both in genome order; None when `stop` is raised first.
    /// `stop` is asked without the coordinator's lock, so it may ask the coordinator.
    pub fn next_complete(&self, stop: &dyn Fn() -> bool) -> Option<(u64, Vec<f64>, W::Kept)> {
        loop {
            let complete = self.lock().dispatcher.take_complete();
            if let Some((generation, genomes, chunks)) = complete {
                let mut results = W::Kept::default();
                for chunk in chunks {
                    W::append(&mut results, chunk);
                }
                return Some((generation, genomes, results));
            }
            if stop() {
                return None;
            }
            let s = self.lock();
            // Completed while `stop` was asked: no signal is coming for it.
            if !s.dispatcher.oldest_is_complete() {
                let _ = self.changed.wait_timeout(s, Duration::from_millis(200));
            }
        }
    }
}

/// The most chunks a worker holding `held` may lease when `outstanding` chunks are not yet back
/// and `workers` are registered: what brings it up to an even split of the outstanding ones, at
/// least one. A fast worker gets more by coming back sooner; when work is scarce (the end of a
/// generation, a thousand workers) nobody hoards it.
pub fn fair_share(outstanding: usize, held: usize, workers: usize) -> usize {
    outstanding
        .div_ceil(workers.max(1))
        .saturating_sub(held)
        .max(1)
}

/// A worker inside the master process: leases chunks through the coordinator like a remote one.
pub fn local_worker(
    coordinator: &Coordinator<MapOffspring>,
    evaluator: &(dyn gaitmap_common::qd::engine::Evaluator + Send),
    name: &str,
) {
    let id = coordinator
        .join(name, 1, PROTOCOL_VERSION, &coordinator.fingerprint)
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
            coordinator.submit(id, [(lease.chunk, results)]);
        }
    }
    coordinator.leave(id);
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::work::MapTask;
    use gaitmap_common::qd::cvt::Centroids;
    use gaitmap_common::qd::engine::Results;
    use gaitmap_common::qd::evaluators::Task;

    /// A coordinator of 2-gene genomes over 4 niches on a line, at 0.125, 0.375, 0.625, 0.875.
    fn coordinator() -> Coordinator<MapOffspring> {
        let centroids = Centroids::new(vec![0.125, 0.375, 0.625, 0.875], 1);
        let task = MapTask {
            task: Task::Rastrigin,
            duration: 5.0,
        };
        Coordinator::new(
            2,
            Arc::new(MapOffspring::new(Arc::new(centroids), task)),
            10,
            Duration::from_secs(30),
            "this build".into(),
        )
    }

    #[test]
    fn workers_of_another_protocol_or_build_are_refused() {
        let c = coordinator();
        assert_eq!(
            c.join("old", 1, 0, "this build"),
            Err(JoinRefusal::Protocol {
                expected: PROTOCOL_VERSION,
                got: 0
            })
        );
        assert!(JoinRefusal::Protocol {
            expected: 2,
            got: 0
        }
        .to_string()
        .contains("protocol 1 and this master protocol 2"));
        assert!(matches!(
            c.join("other", 1, PROTOCOL_VERSION, "other build"),
            Err(JoinRefusal::Fingerprint { .. })
        ));
        assert_eq!(c.join("good", 1, PROTOCOL_VERSION, "this build"), Ok(1));
        assert_eq!(c.worker_count(), 1);
    }

    #[test]
    fn fair_shares_split_what_is_outstanding() {
        // Two workers and a generation of 239 chunks: 120 each, whoever asks first.
        assert_eq!(fair_share(239, 0, 2), 120);
        assert_eq!(fair_share(239, 120, 2), 1);
        // A thousand workers and two generations in flight: one chunk each.
        assert_eq!(fair_share(478, 0, 1000), 1);
        // A worker alone takes everything; nobody is ever refused a first chunk.
        assert_eq!(fair_share(239, 0, 1), 239);
        assert_eq!(fair_share(0, 0, 3), 1);
    }

    #[test]
    fn leases_follow_the_fair_share() {
        let c = coordinator();
        let (a, b) = (
            c.join("a", 1, PROTOCOL_VERSION, "this build").unwrap(),
            c.join("b", 1, PROTOCOL_VERSION, "this build").unwrap(),
        );
        c.dispatch(0, vec![0.5; 100 * 2]); // 10 chunks
        assert_eq!(c.lease(a, 100).0.len(), 5);
        assert_eq!(c.lease(a, 100).0.len(), 1, "a already holds its share");
        assert_eq!(c.lease(b, 100).0.len(), 4, "the rest");
    }

    #[test]
    fn a_disconnected_worker_no_longer_shrinks_the_others_share() {
        let c = coordinator();
        let (a, b) = (
            c.join("a", 1, PROTOCOL_VERSION, "this build").unwrap(),
            c.join("b", 1, PROTOCOL_VERSION, "this build").unwrap(),
        );
        c.dispatch(0, vec![0.5; 100 * 2]); // 10 chunks
        assert_eq!(c.lease(b, 100).0.len(), 5);
        assert_eq!(c.disconnected(b), 5);
        assert_eq!(
            c.lease(a, 100).0.len(),
            10,
            "all of it, b's chunks included"
        );
    }

    #[test]
    fn a_worker_whose_connection_dropped_leases_nothing_until_it_attaches_again() {
        let c = coordinator();
        let a = c.join("a", 1, PROTOCOL_VERSION, "this build").unwrap();
        c.dispatch(0, vec![0.5; 20 * 2]);
        assert_eq!(c.lease(a, 1).0.len(), 1);
        assert_eq!(c.disconnected(a), 1);
        // The long poll of the dead process wakes up and asks again: nothing.
        assert!(c.lease(a, 2).0.is_empty());
        c.attached(a);
        assert_eq!(c.lease(a, 2).0.len(), 2);
    }

    #[test]
    fn one_call_submits_several_chunks_with_an_outcome_each() {
        let c = coordinator();
        let a = c.join("a", 1, PROTOCOL_VERSION, "this build").unwrap();
        c.dispatch(0, vec![0.5; 20 * 2]);
        let leases = c.lease(a, 2).0;
        let good = |n: usize| Results {
            performance: vec![1.0; n],
            descriptors: vec![0.5; n],
        };
        let outcomes = c.submit(
            a,
            [
                (leases[0].chunk, good(10)),
                (leases[1].chunk, good(9)),
                (leases[1].chunk, good(10)),
                (leases[0].chunk, good(10)),
            ],
        );
        assert!(
            matches!(outcomes[1], Submission::Rejected(_)),
            "{outcomes:?}"
        );
        assert_eq!(
            outcomes[2],
            Submission::Accepted {
                genomes: 10,
                generation_complete: true
            }
        );
        assert_eq!(outcomes[3], Submission::Late);
        assert_eq!(c.rejected(), 1);
        let (_, genomes, results) = c.next_complete(&|| false).unwrap();
        assert_eq!(
            genomes,
            vec![0.5; 20 * 2],
            "the generation's genomes come back with it"
        );
        assert_eq!(results.results.performance.len(), 20);
    }

    #[test]
    fn submitted_results_come_back_in_the_niches_of_their_descriptors() {
        let c = coordinator();
        let a = c.join("a", 1, PROTOCOL_VERSION, "this build").unwrap();
        c.dispatch(0, vec![0.5; 20 * 2]);
        let leases = c.lease(a, 2).0;
        let descriptors: Vec<f64> = (0..20).map(|i| (i as f64 + 0.5) / 20.0).collect();
        for (lease, part) in leases.iter().zip(descriptors.chunks(10)).rev() {
            let results = Results {
                performance: vec![1.0; 10],
                descriptors: part.to_vec(),
            };
            c.submit(a, [(lease.chunk, results)]);
        }
        let (_, _, located) = c.next_complete(&|| false).unwrap();
        let expected: Vec<u32> = descriptors.iter().map(|d| (d * 4.0) as u32).collect();
        assert_eq!(located.niches, expected);
        assert_eq!(located.results.descriptors, descriptors);
    }
}
