//! Walking a chunk of an outside batch: the hexapod with the batch's failed legs for its
//! duration, reporting how each walk ended.

use gaitmap_common::hexapod::damage::FailedLegs;
use gaitmap_common::hexapod::genome::{Genome, GENOME_LEN};
use gaitmap_common::sim::{Mode, Walkers};
use gaitmap_proto as pb;

/// The simulators of the durations asked for so far, shared by a worker's threads.
#[derive(Default)]
pub struct Walker {
    simulators: Walkers,
}

impl Walker {
    /// The results of `chunk`'s genomes walked with `walk`, or why the chunk cannot be walked
    /// (settings or genes the master should have refused).
    pub fn walk(
        &self,
        chunk: &pb::Chunk,
        walk: &pb::WalkSettings,
    ) -> Result<pb::ChunkResults, String> {
        let legs: Vec<usize> = walk.failed_legs.iter().map(|&l| l as usize).collect();
        let mode = Mode::with_failed(FailedLegs::checked(&legs)?);
        let sim = self.simulators.get(walk.duration_s)?;
        let mut out = pb::ChunkResults {
            generation: chunk.generation,
            index: chunk.index,
            ..Default::default()
        };
        for genes in chunk.genomes.chunks(GENOME_LEN) {
            let genome = Genome::new(genes).map_err(|e| e.to_string())?;
            let e = sim.evaluate(&genome, mode);
            let (ending, step) = e.termination.outcome_index();
            out.performance.push(e.performance);
            out.descriptors.extend(e.descriptor);
            out.endings.push(ending as i32);
            out.stop_steps.push(step.map_or(-1, |s| s as i64));
        }
        Ok(out)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use gaitmap_common::sim::{SimSettings, Simulator, OUTCOMES};

    #[test]
    fn the_wire_numbers_the_endings_as_the_outcomes_are_listed() {
        for (i, name) in OUTCOMES.iter().enumerate() {
            let wire = pb::Ending::try_from(i as i32).unwrap();
            assert_eq!(wire.as_str_name(), name.to_uppercase().replace('-', "_"));
        }
        assert!(pb::Ending::try_from(OUTCOMES.len() as i32).is_err());
    }

    #[test]
    fn a_chunk_walks_as_the_simulator_does_with_its_settings() {
        let walker = Walker::default();
        let tripod = gaitmap_common::hexapod::gaits::ReferenceGait::Tripod.genome();
        let mut genomes = tripod.0.to_vec();
        genomes.extend([0.0; GENOME_LEN]);
        let chunk = pb::Chunk {
            generation: 3,
            index: 1,
            genomes,
            walk: None,
        };
        let walk = pb::WalkSettings {
            failed_legs: vec![1],
            duration_s: 1.0,
        };
        let out = walker.walk(&chunk, &walk).unwrap();
        let sim = Simulator::new(SimSettings::walking(1.0).unwrap()).unwrap();
        let failed = FailedLegs::of(&[1]);
        for (i, genes) in chunk.genomes.chunks(GENOME_LEN).enumerate() {
            let e = sim.evaluate(&Genome::new(genes).unwrap(), Mode::with_failed(failed));
            assert_eq!(out.performance[i].to_bits(), e.performance.to_bits());
            assert_eq!(out.descriptors[6 * i..6 * i + 6], e.descriptor);
            assert_eq!(out.endings[i] as usize, e.termination.outcome_index().0);
        }
        assert_eq!((out.generation, out.index), (3, 1));
        let bad = pb::WalkSettings {
            failed_legs: vec![9],
            duration_s: 1.0,
        };
        assert!(walker.walk(&chunk, &bad).unwrap_err().contains("leg 9"));
    }
}
