//! Walking a chunk of an outside batch: the batch's walk settings off the wire, its genomes
//! walked with them by `sim::walk`, and the walks back in the wire's terms.

use gaitmap_common::sim::walk::{self, Walk, WalkError, Walkers};
use gaitmap_proto as pb;

/// The results of `chunk`'s genomes walked with `settings`, or why the chunk cannot be walked
/// (settings or genes the master should have refused).
pub fn walk_chunk(
    walkers: &Walkers,
    chunk: &pb::Chunk,
    settings: &pb::WalkSettings,
) -> Result<pb::ChunkResults, WalkError> {
    let legs: Vec<usize> = settings.failed_legs.iter().map(|&l| l as usize).collect();
    let walk = Walk::checked(&legs, settings.duration_s)?;
    let walks = walkers.walk(&walk::genomes(&chunk.genomes)?, &walk, 1)?;
    Ok(pb::ChunkResults {
        generation: chunk.generation,
        index: chunk.index,
        performance: walks.performance,
        descriptors: walks.descriptors,
        endings: walks.endings.into_iter().map(|e| e as i32).collect(),
        stop_steps: walks.stop_steps,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use gaitmap_common::hexapod::damage::FailedLegs;
    use gaitmap_common::hexapod::genome::{Genome, GENOME_LEN};
    use gaitmap_common::sim::{Mode, SimSettings, Simulator, OUTCOMES};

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
        let walkers = Walkers::default();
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
        let out = walk_chunk(&walkers, &chunk, &walk).unwrap();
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
        assert!(walk_chunk(&walkers, &chunk, &bad)
            .unwrap_err()
            .to_string()
            .contains("leg 9"));
    }
}
