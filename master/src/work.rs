//! What a generation is: work of one of two kinds, and all that the coordinator and the
//! evaluation service need to know of it ([`Work`]). A map's offspring ([`MapOffspring`]) are
//! evaluated with the run's task and placed in the niches of its CVT as their results arrive;
//! an outside batch (`batch_queue::OutsideBatches`) is walked with the settings it came with,
//! which travel with its chunks, and its walks are kept as they are. The dispatcher only counts
//! genomes and keeps whatever the work makes of a chunk's results.

use gaitmap_common::qd::cvt::Centroids;
use gaitmap_common::qd::engine::{Located, Results};
use gaitmap_common::qd::evaluators::Task;
use gaitmap_common::sim::walk::Walk;
use std::sync::Arc;

/// A kind of work the coordinator hands out in chunks.
pub trait Work: Send + Sync + 'static {
    /// What a worker returns for a chunk.
    type Returned: Send;
    /// What is kept of it until the chunk's generation is complete.
    type Kept: Default + Send;
    /// The task a worker evaluates this work's chunks with, when it is a map's; none when each
    /// chunk carries its walk.
    fn task(&self) -> Option<MapTask>;
    /// How the chunks of `generation` are walked, when they carry it (an outside batch's).
    fn walk(&self, generation: u64) -> Option<Walk>;
    /// A chunk's returned results checked and made ready for keeping, with the number of
    /// genomes they are for, or why they are malformed. It runs on the submitting thread,
    /// before the coordinator's lock: a map's niches are found here.
    fn take(&self, returned: Self::Returned) -> Result<(Self::Kept, usize), Malformed>;
    /// Appends the next chunk's kept results (a generation assembled in genome order).
    fn append(kept: &mut Self::Kept, next: Self::Kept);
}

/// What a map's chunks are evaluated with.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MapTask {
    /// The task.
    pub task: Task,
    /// Seconds of walking per evaluation (the hexapod's).
    pub duration: f64,
}

/// A map's offspring: evaluated with the run's task, their results placed in the niches of the
/// run's CVT as they arrive.
pub struct MapOffspring {
    centroids: Arc<Centroids>,
    task: MapTask,
}

impl MapOffspring {
    /// The offspring of a map over `centroids`, evaluated with `task`.
    pub fn new(centroids: Arc<Centroids>, task: MapTask) -> MapOffspring {
        MapOffspring { centroids, task }
    }
}

impl Work for MapOffspring {
    type Returned = Results;
    type Kept = Located;
    fn task(&self) -> Option<MapTask> {
        Some(self.task)
    }
    fn walk(&self, _generation: u64) -> Option<Walk> {
        None
    }
    fn take(&self, returned: Results) -> Result<(Located, usize), Malformed> {
        let n = check_results(
            &returned.performance,
            &returned.descriptors,
            self.centroids.dim,
        )?;
        Ok((returned.locate(&self.centroids), n))
    }
    fn append(kept: &mut Located, next: Located) {
        kept.extend(next);
    }
}

/// Why a chunk's results cannot be taken: the worker that sent them is told, and the chunk is
/// issued again.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum Malformed {
    /// The descriptors do not match the performances.
    #[error("{results} results need {dim} descriptor values each, got {values} descriptor values")]
    Descriptors {
        /// Performances sent.
        results: usize,
        /// Values per descriptor.
        dim: usize,
        /// Descriptor values sent.
        values: usize,
    },
    /// A performance is NaN or infinite.
    #[error("result {0} has a non-finite performance")]
    NonFinite(usize),
    /// A descriptor value lies outside [0, 1].
    #[error("result {0} has a descriptor value outside [0, 1]")]
    OutsideUnitRange(usize),
    /// A walk's ending or stop step is missing.
    #[error("expected {results} endings and stop steps, got {endings} and {stop_steps}")]
    Endings {
        /// Performances sent.
        results: usize,
        /// Endings sent.
        endings: usize,
        /// Stop steps sent.
        stop_steps: usize,
    },
    /// An ending this build does not know.
    #[error("result {0} has an unknown ending")]
    UnknownEnding(usize),
    /// The results are for another number of genomes than the chunk has.
    #[error("expected {expected} results, got {got}")]
    Count {
        /// Genomes in the chunk.
        expected: usize,
        /// Results sent.
        got: usize,
    },
}

/// How many results `performance` and `descriptors` (`dim` values each) are, or why they cannot
/// be results.
pub fn check_results(
    performance: &[f64],
    descriptors: &[f64],
    dim: usize,
) -> Result<usize, Malformed> {
    let n = performance.len();
    if descriptors.len() != n * dim {
        return Err(Malformed::Descriptors {
            results: n,
            dim,
            values: descriptors.len(),
        });
    }
    if let Some(i) = performance.iter().position(|p| !p.is_finite()) {
        return Err(Malformed::NonFinite(i));
    }
    if let Some(i) = descriptors.iter().position(|d| !(0.0..=1.0).contains(d)) {
        return Err(Malformed::OutsideUnitRange(i / dim));
    }
    Ok(n)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Offspring of a map over 4 niches on a line, at 0.125, 0.375, 0.625, 0.875.
    fn offspring() -> MapOffspring {
        MapOffspring::new(
            Arc::new(Centroids::new(vec![0.125, 0.375, 0.625, 0.875], 1)),
            MapTask {
                task: Task::Rastrigin,
                duration: 5.0,
            },
        )
    }

    fn results(n: usize) -> Results {
        Results {
            performance: vec![1.0; n],
            descriptors: vec![0.5; n],
        }
    }

    #[test]
    fn malformed_results_are_refused_with_what_is_wrong() {
        let work = offspring();
        let mut nan = results(10);
        nan.performance[3] = f64::NAN;
        assert_eq!(
            work.take(nan).unwrap_err().to_string(),
            "result 3 has a non-finite performance"
        );
        let mut outside = results(10);
        outside.descriptors[4] = 1.5;
        assert_eq!(
            work.take(outside).unwrap_err().to_string(),
            "result 4 has a descriptor value outside [0, 1]"
        );
        let mut short = results(10);
        short.descriptors.pop();
        assert_eq!(
            work.take(short).unwrap_err().to_string(),
            "10 results need 1 descriptor values each, got 9 descriptor values"
        );
    }

    #[test]
    fn a_maps_results_are_taken_in_the_niches_of_their_descriptors() {
        let descriptors = vec![0.05, 0.3, 0.55, 0.99, 0.4];
        let (located, n) = offspring()
            .take(Results {
                performance: vec![1.0; 5],
                descriptors: descriptors.clone(),
            })
            .unwrap();
        assert_eq!(n, 5);
        assert_eq!(located.niches, [0, 1, 2, 3, 1]);
        assert_eq!(located.results.descriptors, descriptors);
    }
}
