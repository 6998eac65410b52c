//! Outside batches: genomes an outside optimizer sends (pyribs through the Python package, a
//! script over gRPC) walked on the master's workers. Each batch is a generation of the
//! coordinator, so it is cut into chunks and leased, re-dispatched when a worker dies, and
//! handed back complete and in genome order, exactly as a map's generations are; the queue
//! numbers the batches and gives each caller its own results.

use crate::coordinator::Coordinator;
use crate::work::{check_results, Malformed, MapTask, Work};
use gaitmap_common::hexapod::robot::LEG_COUNT;
use gaitmap_common::sim::walk::{Walk, Walks};
use gaitmap_common::sim::OUTCOMES;
use std::collections::HashMap;
use std::sync::{Arc, Mutex, MutexGuard};
use tokio::sync::oneshot;

/// The work of a master that walks outside batches: each batch's walk settings travel with its
/// chunks, and the walks are kept as they come.
#[derive(Default)]
pub struct OutsideBatches {
    walks: Mutex<HashMap<u64, Walk>>,
}

impl OutsideBatches {
    fn walks(&self) -> MutexGuard<'_, HashMap<u64, Walk>> {
        self.walks.lock().unwrap_or_else(|p| p.into_inner())
    }
}

impl Work for OutsideBatches {
    type Returned = Walks;
    type Kept = Walks;
    fn task(&self) -> Option<MapTask> {
        None
    }
    fn walk(&self, generation: u64) -> Option<Walk> {
        self.walks().get(&generation).copied()
    }
    fn take(&self, walks: Walks) -> Result<(Walks, usize), Malformed> {
        let n = check_results(&walks.performance, &walks.descriptors, LEG_COUNT)?;
        if walks.endings.len() != n || walks.stop_steps.len() != n {
            return Err(Malformed::Endings {
                results: n,
                endings: walks.endings.len(),
                stop_steps: walks.stop_steps.len(),
            });
        }
        if let Some(i) = walks.endings.iter().position(|&e| e >= OUTCOMES.len()) {
            return Err(Malformed::UnknownEnding(i));
        }
        Ok((walks, n))
    }
    fn append(kept: &mut Walks, next: Walks) {
        kept.extend(next);
    }
}

/// Numbers the batches, hands them to the coordinator and each batch's walks to its caller.
pub struct BatchQueue {
    coordinator: Arc<Coordinator<OutsideBatches>>,
    queue: Mutex<Queue>,
}

#[derive(Default)]
struct Queue {
    next: u64,
    waiting: HashMap<u64, oneshot::Sender<Walks>>,
}

impl BatchQueue {
    /// A queue over `coordinator`, with the thread that collects complete batches until the
    /// coordinator finishes.
    pub fn start(coordinator: Arc<Coordinator<OutsideBatches>>) -> Arc<BatchQueue> {
        let queue = Arc::new(BatchQueue {
            coordinator,
            queue: Mutex::new(Queue::default()),
        });
        let collector = queue.clone();
        std::thread::Builder::new()
            .name("batch-collector".into())
            .spawn(move || collector.collect())
            .expect("the system can start a thread");
        queue
    }

    fn queue(&self) -> MutexGuard<'_, Queue> {
        self.queue.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// The coordinator the batches go through.
    pub fn coordinator(&self) -> &Arc<Coordinator<OutsideBatches>> {
        &self.coordinator
    }

    /// Queues `genomes` (flat, checked by the caller) to be walked with `walk`; the receiver
    /// gets their walks in genome order, or nothing when the master stops first.
    pub fn submit(&self, genomes: Vec<f64>, walk: Walk) -> oneshot::Receiver<Walks> {
        let (send, receive) = oneshot::channel();
        // Numbered and dispatched under one lock, so batches start in the order of their
        // numbers and the collector meets them in that order.
        let mut queue = self.queue();
        let generation = queue.next;
        queue.next += 1;
        queue.waiting.insert(generation, send);
        self.coordinator.work().walks().insert(generation, walk);
        self.coordinator.dispatch(generation, genomes);
        receive
    }

    /// Batches waiting for their walks.
    pub fn pending(&self) -> usize {
        self.queue().waiting.len()
    }

    /// Hands each complete batch to its caller (a caller that went away is skipped).
    fn collect(&self) {
        let finished = || self.coordinator.is_finished();
        while let Some((generation, _, walks)) = self.coordinator.next_complete(&finished) {
            self.coordinator.work().walks().remove(&generation);
            if let Some(caller) = self.queue().waiting.remove(&generation) {
                let _ = caller.send(walks);
            }
        }
        // The master is stopping: callers still waiting are told by their senders' drop.
        self.queue().waiting.clear();
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dispatch::Submission;
    use gaitmap_proto::PROTOCOL_VERSION;
    use std::time::Duration;

    fn queue() -> Arc<BatchQueue> {
        BatchQueue::start(Arc::new(Coordinator::new(
            2,
            Arc::new(OutsideBatches::default()),
            3,
            Duration::from_secs(30),
            "this build".into(),
        )))
    }

    /// The map-building walk of 5 s.
    fn map_building() -> Walk {
        Walk::checked(&[], 5.0).unwrap()
    }

    /// Walks whose performance is each genome's first gene, so the order is visible.
    fn walks_of(genomes: &[f64]) -> Walks {
        let n = genomes.len() / 2;
        Walks {
            performance: genomes.chunks(2).map(|g| g[0]).collect(),
            descriptors: vec![0.5; n * LEG_COUNT],
            endings: vec![OUTCOMES.iter().position(|&o| o == "collided").unwrap(); n],
            stop_steps: (0..n as i64).collect(),
        }
    }

    #[test]
    fn two_callers_get_their_own_walks_in_genome_order_whoever_finishes_first() {
        let q = queue();
        let c = q.coordinator().clone();
        let worker = c.join("w", 1, PROTOCOL_VERSION, "this build").unwrap();
        let first_genomes: Vec<f64> = (0..14).map(f64::from).collect();
        let second_genomes: Vec<f64> = (100..104).map(f64::from).collect();
        let damaged = Walk::checked(&[2], 3.0).unwrap();
        let first = q.submit(first_genomes.clone(), map_building());
        let second = q.submit(second_genomes.clone(), damaged);
        let leases = c.lease(worker, 10).0;
        assert_eq!(leases.len(), 3 + 1, "7 genomes in chunks of 3, then 2");
        assert_eq!(c.work().walk(1), Some(damaged));
        // The second batch's chunk comes back first, the first's in reverse.
        for lease in leases.iter().rev() {
            let outcome = c.submit(worker, [(lease.chunk, walks_of(&lease.genomes))]);
            assert!(matches!(outcome[0], Submission::Accepted { .. }));
        }
        let first = first.blocking_recv().unwrap();
        let second = second.blocking_recv().unwrap();
        assert_eq!(first.performance, [0., 2., 4., 6., 8., 10., 12.]);
        assert_eq!(first.stop_steps, [0, 1, 2, 0, 1, 2, 0]);
        assert_eq!(second.performance, [100., 102.]);
        assert_eq!(q.pending(), 0);
        assert_eq!(
            c.work().walk(1),
            None,
            "a finished batch's settings are dropped"
        );
        c.finish();
    }

    #[test]
    fn results_without_endings_or_with_unknown_ones_are_refused() {
        let q = queue();
        let c = q.coordinator().clone();
        let worker = c.join("w", 1, PROTOCOL_VERSION, "this build").unwrap();
        let _waiting = q.submit(vec![0.5; 2], map_building());
        let lease = c.lease(worker, 1).0.remove(0);
        let mut no_endings = walks_of(&lease.genomes);
        no_endings.endings.clear();
        let mut unknown = walks_of(&lease.genomes);
        unknown.endings[0] = 17;
        let outcomes = c.submit(worker, [(lease.chunk, no_endings), (lease.chunk, unknown)]);
        assert!(
            outcomes
                .iter()
                .all(|o| matches!(o, Submission::Rejected(_))),
            "{outcomes:?}"
        );
        c.finish();
    }

    #[test]
    fn a_caller_waiting_when_the_master_stops_hears_it() {
        let q = queue();
        let waiting = q.submit(vec![0.5; 2], map_building());
        q.coordinator().finish();
        assert!(waiting.blocking_recv().is_err());
    }
}
