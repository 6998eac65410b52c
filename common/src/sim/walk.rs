//! Walking a batch of genomes as an outside caller asks for it (the Python package, and the
//! batch service through its workers): the checks a batch and its walk settings pass, in the
//! command line's words; one simulator per walk length; and the walks, with how each ended.

use super::outcome::Evaluation;
use super::settings::{DurationError, SimSettings};
use super::simulator::{Mode, Simulator};
use crate::hexapod::damage::{FailedLegs, LegsError};
use crate::hexapod::genome::{Genome, GenomeError, GENOME_LEN};
use crate::hexapod::robot::ModelError;
use crate::util::parallel;
use std::collections::HashMap;
use std::sync::{Arc, Mutex};

/// Why a batch cannot be walked.
#[derive(Debug, thiserror::Error)]
pub enum WalkError {
    /// The genes do not divide into genomes.
    #[error("{0} values are not whole genomes of {GENOME_LEN} genes")]
    Ragged(usize),
    /// A genome that is not one.
    #[error("genome {index}: {why}")]
    Genome {
        /// Its place in the batch, from 0.
        index: usize,
        /// What is wrong with it.
        why: GenomeError,
    },
    /// The failed legs.
    #[error(transparent)]
    Legs(#[from] LegsError),
    /// The walk length.
    #[error(transparent)]
    Duration(#[from] DurationError),
    /// The embedded robot did not load.
    #[error(transparent)]
    Robot(#[from] ModelError),
}

/// How a batch is walked: its failed legs (none: the map-building walk, else the damaged
/// robot's) and the walk length, both checked.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Walk {
    /// The legs that failed.
    pub failed: FailedLegs,
    /// Seconds per walk.
    pub duration: f64,
}

impl Walk {
    /// The walk with `failed_legs` (leg numbers) for `duration` seconds, as a caller gives them.
    pub fn checked(failed_legs: &[usize], duration: f64) -> Result<Walk, WalkError> {
        let failed = FailedLegs::checked(failed_legs)?;
        SimSettings::walking(duration)?;
        Ok(Walk { failed, duration })
    }

    /// The evaluation this walk is.
    pub fn mode(&self) -> Mode {
        Mode::with_failed(self.failed)
    }
}

/// The genomes of a flat batch of genes, or the first that is not one.
pub fn genomes(flat: &[f64]) -> Result<Vec<Genome>, WalkError> {
    if flat.len() % GENOME_LEN != 0 {
        return Err(WalkError::Ragged(flat.len()));
    }
    flat.chunks(GENOME_LEN)
        .enumerate()
        .map(|(index, genes)| Genome::new(genes).map_err(|why| WalkError::Genome { index, why }))
        .collect()
}

/// A batch's walks, one entry per genome in the batch's order.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Walks {
    /// Metres walked along x (0 unless the walk completed).
    pub performance: Vec<f64>,
    /// Flat: the six duty factors per genome (zeros unless completed).
    pub descriptors: Vec<f64>,
    /// How each walk ended, as its index in [`super::OUTCOMES`].
    pub endings: Vec<usize>,
    /// The physics step (from 0) after which each walk stopped; -1 for one that did not.
    pub stop_steps: Vec<i64>,
}

impl Walks {
    /// Walks in the batch.
    pub fn len(&self) -> usize {
        self.performance.len()
    }

    /// Whether there is none.
    pub fn is_empty(&self) -> bool {
        self.performance.is_empty()
    }

    /// Adds `more` after these.
    pub fn extend(&mut self, more: Walks) {
        self.performance.extend(more.performance);
        self.descriptors.extend(more.descriptors);
        self.endings.extend(more.endings);
        self.stop_steps.extend(more.stop_steps);
    }
}

impl FromIterator<Evaluation> for Walks {
    fn from_iter<I: IntoIterator<Item = Evaluation>>(evaluations: I) -> Walks {
        let mut walks = Walks::default();
        for e in evaluations {
            let (ending, step) = e.termination.outcome_index();
            walks.performance.push(e.performance);
            walks.descriptors.extend(e.descriptor);
            walks.endings.push(ending);
            walks.stop_steps.push(step.map_or(-1, |s| s as i64));
        }
        walks
    }
}

/// Simulators by walk length, built once each: a caller that walks batches of several
/// durations (a worker serving outside batches, the Python package) pays for loading the robot
/// and its hulls once per duration, not per batch.
#[derive(Default)]
pub struct Walkers {
    by_duration: Mutex<HashMap<u64, Arc<Simulator>>>,
}

impl Walkers {
    /// The simulator of walks of `duration` seconds (see [`SimSettings::walking`] for what is
    /// refused).
    pub fn get(&self, duration: f64) -> Result<Arc<Simulator>, WalkError> {
        let mut by_duration = self.by_duration.lock().unwrap_or_else(|p| p.into_inner());
        if let Some(sim) = by_duration.get(&duration.to_bits()) {
            return Ok(sim.clone());
        }
        let sim = Arc::new(Simulator::new(SimSettings::walking(duration)?)?);
        by_duration.insert(duration.to_bits(), sim.clone());
        Ok(sim)
    }

    /// Walks `genomes` with `walk` on `threads` threads (1: on the caller's).
    pub fn walk(
        &self,
        genomes: &[Genome],
        walk: &Walk,
        threads: usize,
    ) -> Result<Walks, WalkError> {
        let sim = self.get(walk.duration)?;
        let mode = walk.mode();
        Ok(if threads <= 1 {
            genomes.iter().map(|g| sim.evaluate(g, mode)).collect()
        } else {
            parallel::map_on_cores(genomes, threads, |g| sim.evaluate(g, mode))
                .into_iter()
                .collect()
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::hexapod::gaits::ReferenceGait;

    #[test]
    fn bad_batches_are_refused_with_the_command_lines_words() {
        let cases: [(Result<Walk, WalkError>, &str); 4] = [
            (
                Walk::checked(&[7], 5.0),
                "leg 7 does not exist: legs are numbered 1-6",
            ),
            (Walk::checked(&[2, 2], 5.0), "leg 2 is listed twice"),
            (Walk::checked(&[], 0.0), "the duration must be more than 0"),
            (
                Walk::checked(&[1, 2, 3, 4, 5, 6], 5.0),
                "all six legs failed",
            ),
        ];
        for (result, expected) in cases {
            let error = result.unwrap_err().to_string();
            assert!(error.contains(expected), "{error:?} lacks {expected:?}");
        }
        let ragged = genomes(&[0.5; 31]).unwrap_err().to_string();
        assert_eq!(ragged, "31 values are not whole genomes of 32 genes");
        let mut bad_gene = vec![0.5; 2 * GENOME_LEN];
        bad_gene[GENOME_LEN + 3] = 1.5;
        let error = genomes(&bad_gene).unwrap_err().to_string();
        assert!(error.starts_with("genome 1: "), "{error}");
    }

    #[test]
    fn a_batch_walks_as_the_simulator_does_on_any_number_of_threads() {
        let walk = Walk::checked(&[1], 1.0).unwrap();
        let mut flat = ReferenceGait::Tripod.genome().0.to_vec();
        flat.extend([0.0; GENOME_LEN]);
        flat.extend(ReferenceGait::Tripod.genome().0);
        let genomes = genomes(&flat).unwrap();
        let walkers = Walkers::default();
        let one = walkers.walk(&genomes, &walk, 1).unwrap();
        let sim = Simulator::new(SimSettings::walking(1.0).unwrap()).unwrap();
        let expected: Walks = genomes
            .iter()
            .map(|g| sim.evaluate(g, walk.mode()))
            .collect();
        assert_eq!(one, expected);
        assert_eq!(walkers.walk(&genomes, &walk, 3).unwrap(), expected);
        assert_eq!(one.len(), 3);
        assert_eq!(one.endings[1], 2, "the zero genome is infeasible");
        assert_eq!(one.stop_steps, [-1, -1, -1]);
    }

    #[test]
    fn one_simulator_per_duration() {
        let walkers = Walkers::default();
        let a = walkers.get(2.0).unwrap();
        assert!(Arc::ptr_eq(&a, &walkers.get(2.0).unwrap()));
        assert_eq!(a.settings.duration, 2.0);
        assert_eq!(walkers.get(3.0).unwrap().settings.duration, 3.0);
        assert!(walkers
            .get(-1.0)
            .unwrap_err()
            .to_string()
            .contains("duration"));
    }
}
