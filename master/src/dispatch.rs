//! Dispatch of generations: each generation of genomes is cut into chunks (10 genomes each in
//! the paper's scheme) that workers lease, evaluate and return. Several generations may be in
//! flight at once (the pipelined schedule keeps two), and leases go oldest generation first. A
//! lease that expires or whose worker leaves sends its chunk to the next worker that asks;
//! results of a chunk that is already done, or of a chunk the dispatcher never issued, are
//! ignored; malformed results are refused and the chunk is issued again. Generations are handed
//! over complete, in the order they started, with results in genome order, so the archive never
//! depends on which worker did what, or when.
//!
//! What a chunk's results are is up to the caller (the coordinator's `work::Work`: a map's
//! located results, an outside batch's walks); the dispatcher counts them and keeps them. Time
//! is passed in by the caller, so the rules are tested without sleeping.

use crate::work::Malformed;
use std::collections::{HashMap, VecDeque};
use std::time::{Duration, Instant};

/// Genomes per chunk, the unit a worker leases (the paper's scheme: 10 genomes a request).
pub const CHUNK_SIZE: usize = 10;

/// Identifies a chunk across the whole run: generation and position in it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ChunkId {
    /// The generation.
    pub generation: u64,
    /// The chunk's position in it, from 0.
    pub index: u32,
}

/// A chunk handed to a worker.
#[derive(Clone, Debug, PartialEq)]
pub struct Lease {
    /// Which chunk.
    pub chunk: ChunkId,
    /// Flat genomes, `genome_len` values each.
    pub genomes: Vec<f64>,
}

/// What happened to a submitted result.
#[derive(Clone, Debug, PartialEq)]
pub enum Submission {
    /// Accepted; `generation_complete` when it was its generation's last chunk.
    Accepted {
        /// Genomes in the chunk.
        genomes: usize,
        /// Whether it was its generation's last chunk.
        generation_complete: bool,
    },
    /// The chunk was already done or belongs to a finished generation: ignored.
    Late,
    /// The dispatcher never issued this chunk.
    Unknown,
    /// The results are malformed; the chunk will be issued again.
    Rejected(Malformed),
}

/// A chunk's results as the coordinator's work took them: what to keep and how many genomes it
/// is for, or why the results are malformed.
pub type Taken<R> = Result<(R, usize), Malformed>;

#[derive(Clone, Debug)]
enum ChunkState {
    Pending,
    Leased { worker: u64, deadline: Instant },
    Done,
}

/// One generation in flight: its genomes, its chunks' states and the results so far.
#[derive(Debug)]
struct InFlight<R> {
    generation: u64,
    genomes: Vec<f64>,
    chunks: Vec<ChunkState>,
    results: Vec<Option<R>>,
    done: usize,
}

impl<R> InFlight<R> {
    fn is_complete(&self) -> bool {
        self.done == self.chunks.len()
    }
}

/// The generations in flight and who holds their chunks.
#[derive(Debug)]
pub struct Dispatcher<R> {
    genome_len: usize,
    chunk_size: usize,
    lease_time: Duration,
    /// Oldest first.
    in_flight: VecDeque<InFlight<R>>,
    /// Every generation up to this one was handed over.
    taken_up_to: Option<u64>,
    /// Rejected submissions per worker, for dropping a worker that keeps sending garbage.
    rejections: HashMap<u64, u32>,
}

impl<R> Dispatcher<R> {
    /// A dispatcher for genomes of `genome_len` genes in chunks of `chunk_size`.
    pub fn new(genome_len: usize, chunk_size: usize, lease_time: Duration) -> Dispatcher<R> {
        Dispatcher {
            genome_len,
            chunk_size: chunk_size.max(1),
            lease_time,
            in_flight: VecDeque::new(),
            taken_up_to: None,
            rejections: HashMap::new(),
        }
    }

    /// Starts dispatching generation `generation`, after those already in flight.
    pub fn start(&mut self, generation: u64, genomes: Vec<f64>) {
        let n = genomes.len() / self.genome_len;
        let chunks = n.div_ceil(self.chunk_size);
        self.in_flight.push_back(InFlight {
            generation,
            genomes,
            chunks: vec![ChunkState::Pending; chunks],
            results: std::iter::repeat_with(|| None).take(chunks).collect(),
            done: 0,
        });
    }

    /// The generations in flight, oldest first.
    pub fn generations(&self) -> Vec<u64> {
        self.in_flight.iter().map(|g| g.generation).collect()
    }

    /// The genomes of the generations in flight, oldest first (what a checkpoint keeps).
    pub fn genomes_in_flight(&self) -> Vec<Vec<f64>> {
        self.in_flight.iter().map(|g| g.genomes.clone()).collect()
    }

    /// Chunks not yet back (pending or leased), over every generation in flight.
    pub fn outstanding(&self) -> usize {
        self.in_flight.iter().map(|g| g.chunks.len() - g.done).sum()
    }

    /// Chunks `worker` holds under a lease that has not expired at `now`.
    pub fn held_by(&self, worker: u64, now: Instant) -> usize {
        self.in_flight
            .iter()
            .flat_map(|f| &f.chunks)
            .filter(|state| {
                matches!(state, ChunkState::Leased { worker: w, deadline } if *w == worker && *deadline > now)
            })
            .count()
    }

    /// Leases up to `max` chunks to `worker`, oldest generation first: pending chunks and ones
    /// whose lease expired.
    pub fn lease(&mut self, worker: u64, max: usize, now: Instant) -> Vec<Lease> {
        let mut leases = Vec::new();
        let (g, chunk_size, deadline) = (self.genome_len, self.chunk_size, now + self.lease_time);
        for flight in &mut self.in_flight {
            for (index, state) in flight.chunks.iter_mut().enumerate() {
                if leases.len() >= max {
                    return leases;
                }
                if is_leasable(state, now) {
                    *state = ChunkState::Leased { worker, deadline };
                    let start = index * chunk_size * g;
                    let end = ((index + 1) * chunk_size * g).min(flight.genomes.len());
                    leases.push(Lease {
                        chunk: ChunkId {
                            generation: flight.generation,
                            index: index as u32,
                        },
                        genomes: flight.genomes[start..end].to_vec(),
                    });
                }
            }
        }
        leases
    }

    fn leased_by(&mut self, worker: u64) -> impl Iterator<Item = &mut ChunkState> {
        self.in_flight
            .iter_mut()
            .flat_map(|g| g.chunks.iter_mut())
            .filter(move |s| matches!(s, ChunkState::Leased { worker: w, .. } if *w == worker))
    }

    /// Extends the leases `worker` holds (a heartbeat).
    pub fn renew(&mut self, worker: u64, now: Instant) {
        let deadline = now + self.lease_time;
        for state in self.leased_by(worker) {
            *state = ChunkState::Leased { worker, deadline };
        }
    }

    /// Returns `worker`'s unfinished chunks to the pool (it left, disconnected or was dropped).
    pub fn release(&mut self, worker: u64) -> usize {
        let mut released = 0;
        for state in self.leased_by(worker) {
            *state = ChunkState::Pending;
            released += 1;
        }
        released
    }

    /// Takes the results of a chunk from `worker`: kept when they are for as many genomes as
    /// the chunk has, refused (and the chunk issued again) when malformed or miscounted.
    pub fn submit(&mut self, worker: u64, chunk: ChunkId, taken: Taken<R>) -> Submission {
        let oldest = self.in_flight.front().map(|f| f.generation);
        if self.taken_up_to.is_some_and(|t| chunk.generation <= t)
            || oldest.is_some_and(|o| chunk.generation < o)
        {
            return Submission::Late;
        }
        let (g, chunk_size) = (self.genome_len, self.chunk_size);
        let Some(flight) = self
            .in_flight
            .iter_mut()
            .find(|f| f.generation == chunk.generation)
        else {
            return Submission::Unknown;
        };
        let index = chunk.index as usize;
        let Some(state) = flight.chunks.get(index) else {
            return Submission::Unknown;
        };
        if matches!(state, ChunkState::Done) {
            return Submission::Late;
        }
        let genomes =
            (((index + 1) * chunk_size).min(flight.genomes.len() / g)) - index * chunk_size;
        let counted = taken.and_then(|(results, count)| {
            if count == genomes {
                Ok(results)
            } else {
                Err(Malformed::Count {
                    expected: genomes,
                    got: count,
                })
            }
        });
        let results = match counted {
            Ok(results) => results,
            Err(why) => {
                if matches!(state, ChunkState::Leased { worker: w, .. } if *w == worker) {
                    flight.chunks[index] = ChunkState::Pending;
                }
                *self.rejections.entry(worker).or_default() += 1;
                return Submission::Rejected(why);
            }
        };
        flight.chunks[index] = ChunkState::Done;
        flight.results[index] = Some(results);
        flight.done += 1;
        Submission::Accepted {
            genomes,
            generation_complete: flight.is_complete(),
        }
    }

    /// How many malformed submissions `worker` has sent.
    pub fn rejections(&self, worker: u64) -> u32 {
        self.rejections.get(&worker).copied().unwrap_or(0)
    }

    /// Whether the oldest generation in flight is complete (ready for [`Dispatcher::take_complete`]).
    pub fn oldest_is_complete(&self) -> bool {
        self.in_flight.front().is_some_and(InFlight::is_complete)
    }

    /// The oldest generation's number, genomes and its chunks' results in genome order, once
    /// it is complete. Younger generations wait for it, so generations come out in the order
    /// they started.
    pub fn take_complete(&mut self) -> Option<(u64, Vec<f64>, Vec<R>)> {
        if !self.oldest_is_complete() {
            return None;
        }
        let flight = self.in_flight.pop_front()?;
        self.taken_up_to = Some(flight.generation);
        let results = flight.results.into_iter().flatten().collect();
        Some((flight.generation, flight.genomes, results))
    }
}

/// Whether a chunk in `state` may be leased at `now`.
fn is_leasable(state: &ChunkState, now: Instant) -> bool {
    match state {
        ChunkState::Pending => true,
        ChunkState::Leased { deadline, .. } => *deadline <= now,
        ChunkState::Done => false,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The results of a chunk of `n` genomes, every one with performance `value`, as the work
    /// took them (the dispatcher keeps anything; here each chunk's performances).
    fn results(n: usize, value: f64) -> Taken<Vec<f64>> {
        Ok((vec![value; n], n))
    }

    fn dispatcher() -> Dispatcher<Vec<f64>> {
        let mut d = Dispatcher::new(3, 10, Duration::from_secs(30));
        d.start(7, (0..25 * 3).map(|i| i as f64 / 100.0).collect());
        d
    }

    #[test]
    fn chunks_of_ten_with_a_short_last_one() {
        let mut d = dispatcher();
        let now = Instant::now();
        let leases = d.lease(1, 5, now);
        assert_eq!(leases.len(), 3);
        assert_eq!(
            leases
                .iter()
                .map(|l| l.genomes.len() / 3)
                .collect::<Vec<_>>(),
            vec![10, 10, 5]
        );
        assert_eq!(
            leases[2].chunk,
            ChunkId {
                generation: 7,
                index: 2
            }
        );
        assert!(d.lease(2, 5, now).is_empty(), "everything is leased");
    }

    #[test]
    fn results_come_back_in_genome_order_whatever_the_arrival_order() {
        let mut d = dispatcher();
        let now = Instant::now();
        let leases = d.lease(1, 3, now);
        for (lease, value) in leases.iter().rev().zip([3.0, 2.0, 1.0]) {
            let n = lease.genomes.len() / 3;
            let r = d.submit(1, lease.chunk, results(n, value));
            assert!(matches!(r, Submission::Accepted { .. }));
        }
        let (generation, genomes, chunks) = d.take_complete().unwrap();
        let performance = chunks.concat();
        assert_eq!((generation, genomes.len(), performance.len()), (7, 75, 25));
        assert_eq!(
            &performance[..11],
            &[1.0; 10].iter().chain(&[2.0]).copied().collect::<Vec<_>>()[..]
        );
        assert!(d.generations().is_empty());
    }

    #[test]
    fn held_by_counts_live_leases_only() {
        let mut d = dispatcher();
        let t = Instant::now();
        d.lease(1, 2, t);
        d.lease(2, 1, t);
        assert_eq!(
            (d.held_by(1, t), d.held_by(2, t), d.held_by(3, t)),
            (2, 1, 0)
        );
        assert_eq!(d.held_by(1, t + Duration::from_secs(31)), 0, "expired");
    }

    #[test]
    fn expired_and_released_leases_go_to_another_worker() {
        let mut d = dispatcher();
        let t0 = Instant::now();
        assert_eq!(d.lease(1, 1, t0).len(), 1);
        assert_eq!(d.lease(2, 1, t0)[0].chunk.index, 1);
        // Worker 1 goes quiet: after the lease time its chunk is offered again.
        let later = t0 + Duration::from_secs(31);
        d.renew(2, later - Duration::from_secs(2));
        let again = d.lease(3, 5, later);
        assert_eq!(
            again.iter().map(|l| l.chunk.index).collect::<Vec<_>>(),
            vec![0, 2]
        );
        // Worker 3 leaves: its chunks are pending again.
        assert_eq!(d.release(3), 2);
        assert_eq!(d.lease(4, 5, later).len(), 2);
    }

    #[test]
    fn late_duplicate_unknown_and_malformed_results() {
        let mut d = dispatcher();
        let now = Instant::now();
        let lease = d.lease(1, 1, now).remove(0);
        assert!(matches!(
            d.submit(1, lease.chunk, results(10, 1.0)),
            Submission::Accepted {
                genomes: 10,
                generation_complete: false
            }
        ));
        assert_eq!(
            d.submit(2, lease.chunk, results(10, 9.0)),
            Submission::Late,
            "a duplicate is ignored"
        );
        assert_eq!(
            d.submit(
                1,
                ChunkId {
                    generation: 6,
                    index: 0
                },
                results(10, 1.0)
            ),
            Submission::Late
        );
        assert_eq!(
            d.submit(
                1,
                ChunkId {
                    generation: 8,
                    index: 0
                },
                results(10, 1.0)
            ),
            Submission::Unknown
        );
        assert_eq!(
            d.submit(
                1,
                ChunkId {
                    generation: 7,
                    index: 99
                },
                results(10, 1.0)
            ),
            Submission::Unknown
        );

        // Results the work found malformed, and results for the wrong number of genomes.
        let next = d.lease(5, 1, now).remove(0);
        let malformed = || Err(Malformed::NonFinite(3));
        assert_eq!(
            d.submit(5, next.chunk, malformed()),
            Submission::Rejected(Malformed::NonFinite(3))
        );
        assert_eq!(
            d.submit(
                1,
                ChunkId {
                    generation: 8,
                    index: 0
                },
                malformed()
            ),
            Submission::Unknown,
            "a chunk never issued is unknown, whatever its results"
        );
        assert!(
            matches!(d.submit(5, next.chunk, malformed()), Submission::Rejected(why) if why.to_string().contains("non-finite"))
        );
        assert!(
            matches!(d.submit(5, next.chunk, results(9, 1.0)), Submission::Rejected(why) if why.to_string().starts_with("expected 10 results"))
        );
        assert_eq!(d.rejections(5), 3);
        // The rejected chunk is issued again.
        assert_eq!(d.lease(6, 1, now)[0].chunk, next.chunk);
        assert_eq!(d.outstanding(), 2);
    }

    #[test]
    fn two_generations_in_flight_lease_oldest_first_and_come_out_in_order() {
        let mut d = dispatcher();
        d.start(8, vec![0.9; 12 * 3]);
        assert_eq!(d.generations(), vec![7, 8]);
        let now = Instant::now();
        let first = d.lease(1, 3, now);
        assert!(first.iter().all(|l| l.chunk.generation == 7));
        let second = d.lease(2, 5, now);
        assert_eq!(
            second.iter().map(|l| l.chunk).collect::<Vec<_>>(),
            vec![
                ChunkId {
                    generation: 8,
                    index: 0
                },
                ChunkId {
                    generation: 8,
                    index: 1
                }
            ]
        );
        // The younger generation finishes first, but is handed over only after the older.
        for lease in &second {
            d.submit(2, lease.chunk, results(lease.genomes.len() / 3, 8.0));
        }
        assert!(d.take_complete().is_none());
        assert_eq!(d.outstanding(), 3);
        // A worker that disconnects gives its chunks back, across generations.
        assert_eq!(d.release(1), 3);
        for lease in d.lease(3, 5, now) {
            d.submit(3, lease.chunk, results(lease.genomes.len() / 3, 7.0));
        }
        let (g, _, r) = d.take_complete().unwrap();
        let r = r.concat();
        assert_eq!((g, r.len(), r[0]), (7, 25, 7.0));
        let (g, genomes, r) = d.take_complete().unwrap();
        assert_eq!((g, genomes.len(), r.concat().len()), (8, 36, 12));
        assert!(d.take_complete().is_none());
        assert_eq!(
            d.submit(
                2,
                ChunkId {
                    generation: 8,
                    index: 0
                },
                results(10, 1.0)
            ),
            Submission::Late
        );
    }
}
