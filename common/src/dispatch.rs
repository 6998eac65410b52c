//! Generational dispatch: a generation of genomes is cut into chunks (10 genomes each in the
//! paper's scheme) that workers lease, evaluate and return. A lease that expires or whose worker
//! leaves sends its chunk to the next worker that asks; results of a chunk that is already done,
//! or of a chunk the dispatcher never issued, are ignored; malformed results are refused and the
//! chunk is issued again. When every chunk is back the results are handed over in genome order,
//! so the archive never depends on which worker did what, or when.
//!
//! Time is passed in by the caller, so the rules are tested without sleeping.

use crate::engine::Results;
use std::collections::HashMap;
use std::time::{Duration, Instant};

/// Identifies a chunk across the whole run: generation and position in it.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub struct ChunkId {
    pub generation: u64,
    pub index: u32,
}

/// A chunk handed to a worker.
#[derive(Clone, Debug, PartialEq)]
pub struct Lease {
    pub chunk: ChunkId,
    /// Flat genomes, `genome_len` values each.
    pub genomes: Vec<f64>,
}

/// What happened to a submitted result.
#[derive(Clone, Debug, PartialEq)]
pub enum Submission {
    /// Accepted; `generation_complete` when it was the generation's last chunk.
    Accepted { generation_complete: bool },
    /// The chunk was already done or belongs to a finished generation: ignored.
    Late,
    /// The dispatcher never issued this chunk.
    Unknown,
    /// The results are malformed; the chunk will be issued again.
    Rejected(String),
}

#[derive(Clone, Debug)]
enum ChunkState {
    Pending,
    Leased { worker: u64, deadline: Instant },
    Done,
}

/// The chunks of the generation in flight and who holds them.
#[derive(Debug)]
pub struct Dispatcher {
    genome_len: usize,
    descriptor_dim: usize,
    chunk_size: usize,
    lease_time: Duration,
    generation: Option<u64>,
    genomes: Vec<f64>,
    chunks: Vec<ChunkState>,
    results: Vec<Option<Results>>,
    done: usize,
    /// Rejected submissions per worker, for dropping a worker that keeps sending garbage.
    rejections: HashMap<u64, u32>,
}

impl Dispatcher {
    /// A dispatcher for genomes of `genome_len` genes and descriptors of `descriptor_dim` values.
    pub fn new(
        genome_len: usize,
        descriptor_dim: usize,
        chunk_size: usize,
        lease_time: Duration,
    ) -> Dispatcher {
        Dispatcher {
            genome_len,
            descriptor_dim,
            chunk_size: chunk_size.max(1),
            lease_time,
            generation: None,
            genomes: Vec::new(),
            chunks: Vec::new(),
            results: Vec::new(),
            done: 0,
            rejections: HashMap::new(),
        }
    }

    /// Starts dispatching generation `generation` (replacing one that is complete).
    pub fn start(&mut self, generation: u64, genomes: Vec<f64>) {
        let n = genomes.len() / self.genome_len;
        let chunks = n.div_ceil(self.chunk_size);
        self.generation = Some(generation);
        self.genomes = genomes;
        self.chunks = vec![ChunkState::Pending; chunks];
        self.results = vec![None; chunks];
        self.done = 0;
    }

    /// The generation in flight, if any.
    pub fn generation(&self) -> Option<u64> {
        self.generation
    }

    /// Whether every chunk of the generation in flight is back.
    pub fn is_complete(&self) -> bool {
        self.generation.is_some() && self.done == self.chunks.len()
    }

    /// Chunks not yet back (pending or leased).
    pub fn outstanding(&self) -> usize {
        self.chunks.len() - self.done
    }

    /// Leases up to `max` chunks to `worker`: pending ones first, then ones whose lease expired.
    pub fn lease(&mut self, worker: u64, max: usize, now: Instant) -> Vec<Lease> {
        let Some(generation) = self.generation else {
            return Vec::new();
        };
        let mut leases = Vec::new();
        for (index, state) in self.chunks.iter_mut().enumerate() {
            if leases.len() >= max {
                break;
            }
            let free = match state {
                ChunkState::Pending => true,
                ChunkState::Leased { deadline, .. } => *deadline <= now,
                ChunkState::Done => false,
            };
            if free {
                *state = ChunkState::Leased {
                    worker,
                    deadline: now + self.lease_time,
                };
                let g = self.genome_len;
                let start = index * self.chunk_size * g;
                let end = ((index + 1) * self.chunk_size * g).min(self.genomes.len());
                leases.push(Lease {
                    chunk: ChunkId {
                        generation,
                        index: index as u32,
                    },
                    genomes: self.genomes[start..end].to_vec(),
                });
            }
        }
        leases
    }

    /// Extends the leases `worker` holds (a heartbeat).
    pub fn renew(&mut self, worker: u64, now: Instant) {
        for state in &mut self.chunks {
            if let ChunkState::Leased {
                worker: w,
                deadline,
            } = state
            {
                if *w == worker {
                    *deadline = now + self.lease_time;
                }
            }
        }
    }

    /// Returns `worker`'s unfinished chunks to the pool (it left or was dropped).
    pub fn release(&mut self, worker: u64) -> usize {
        let mut released = 0;
        for state in &mut self.chunks {
            if matches!(state, ChunkState::Leased { worker: w, .. } if *w == worker) {
                *state = ChunkState::Pending;
                released += 1;
            }
        }
        released
    }

    /// Takes the results of a chunk from `worker`.
    pub fn submit(&mut self, worker: u64, chunk: ChunkId, results: Results) -> Submission {
        match self.generation {
            Some(g) if chunk.generation < g => return Submission::Late,
            Some(g) if chunk.generation == g => {}
            _ => return Submission::Unknown,
        }
        let index = chunk.index as usize;
        let Some(state) = self.chunks.get(index) else {
            return Submission::Unknown;
        };
        if matches!(state, ChunkState::Done) {
            return Submission::Late;
        }
        if let Err(why) = self.validate(index, &results) {
            *self.rejections.entry(worker).or_default() += 1;
            if matches!(state, ChunkState::Leased { worker: w, .. } if *w == worker) {
                self.chunks[index] = ChunkState::Pending;
            }
            return Submission::Rejected(why);
        }
        self.chunks[index] = ChunkState::Done;
        self.results[index] = Some(results);
        self.done += 1;
        Submission::Accepted {
            generation_complete: self.done == self.chunks.len(),
        }
    }

    /// How many malformed submissions `worker` has sent.
    pub fn rejections(&self, worker: u64) -> u32 {
        self.rejections.get(&worker).copied().unwrap_or(0)
    }

    fn validate(&self, index: usize, results: &Results) -> Result<(), String> {
        let start = index * self.chunk_size;
        let n = (start + self.chunk_size).min(self.genomes.len() / self.genome_len) - start;
        if results.performance.len() != n || results.descriptors.len() != n * self.descriptor_dim {
            return Err(format!(
                "expected {n} results with {} descriptor values each, got {} performances and {} descriptor values",
                self.descriptor_dim,
                results.performance.len(),
                results.descriptors.len()
            ));
        }
        if let Some(i) = results.performance.iter().position(|p| !p.is_finite()) {
            return Err(format!("result {i} has a non-finite performance"));
        }
        if let Some(i) = results
            .descriptors
            .iter()
            .position(|d| !(0.0..=1.0).contains(d))
        {
            return Err(format!(
                "result {} has a descriptor value outside [0, 1]",
                i / self.descriptor_dim
            ));
        }
        Ok(())
    }

    /// The generation's genomes and results in genome order, once complete; the dispatcher is
    /// then idle until the next [`Dispatcher::start`].
    pub fn take_complete(&mut self) -> Option<(u64, Vec<f64>, Results)> {
        if !self.is_complete() {
            return None;
        }
        let generation = self.generation.take()?;
        let mut results = Results::default();
        for r in self.results.drain(..) {
            let r = r.expect("a complete generation has every result");
            results.performance.extend(r.performance);
            results.descriptors.extend(r.descriptors);
        }
        self.chunks.clear();
        self.done = 0;
        Some((generation, std::mem::take(&mut self.genomes), results))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn results(n: usize, value: f64) -> Results {
        Results {
            performance: vec![value; n],
            descriptors: vec![0.5; n * 2],
        }
    }

    fn dispatcher() -> Dispatcher {
        let mut d = Dispatcher::new(3, 2, 10, Duration::from_secs(30));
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
        let (generation, genomes, r) = d.take_complete().unwrap();
        assert_eq!(
            (generation, genomes.len(), r.performance.len()),
            (7, 75, 25)
        );
        assert_eq!(
            &r.performance[..11],
            &[1.0; 10].iter().chain(&[2.0]).copied().collect::<Vec<_>>()[..]
        );
        assert!(d.generation().is_none());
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

        let next = d.lease(5, 1, now).remove(0);
        let mut nan = results(10, 1.0);
        nan.performance[3] = f64::NAN;
        assert_eq!(
            d.submit(5, next.chunk, nan),
            Submission::Rejected("result 3 has a non-finite performance".into())
        );
        let mut outside = results(10, 1.0);
        outside.descriptors[4] = 1.5;
        assert!(
            matches!(d.submit(5, next.chunk, outside), Submission::Rejected(why) if why.contains("outside [0, 1]"))
        );
        assert!(
            matches!(d.submit(5, next.chunk, results(9, 1.0)), Submission::Rejected(why) if why.starts_with("expected 10 results"))
        );
        assert_eq!(d.rejections(5), 3);
        // The rejected chunk is issued again.
        assert_eq!(d.lease(6, 1, now)[0].chunk, next.chunk);
        assert_eq!(d.outstanding(), 2);
    }
}
