//! CVT-MAP-Elites as a sequence of generations: breed a batch (uniform random genomes while the
//! archive holds at most 1 % of its niches, offspring of uniformly drawn elites after that), have
//! it evaluated, insert the results in genome order. The engine does not evaluate anything
//! itself: a local thread pool or a distributed master plugs in through [`Evaluator`], and
//! [`MapElites::breed`] / [`MapElites::insert`] let a scheduler drive generations itself.
//!
//! Everything random comes from one seeded ChaCha generator whose state is part of
//! [`MapElites::to_bytes`], so a run stopped after any generation continues exactly.

use crate::qd::archive::{Archive, ArchiveError, ArchiveStats};
use crate::qd::cvt::Centroids;
use crate::qd::variation::Variation;
use crate::util::codec::{self, Encoder};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use serde::{Deserialize, Serialize};
use std::sync::Arc;

/// The settings of a map-building run (the defaults are the paper's).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct EngineConfig {
    /// Genomes per generation (the paper: 239 workers x 10).
    pub batch_size: usize,
    /// Random genomes are bred while the archive holds at most this share of the niches.
    pub random_init: f64,
    /// Generations run while fewer evaluations than this have been made.
    pub budget: u64,
    /// An archive dump is due once this many evaluations have passed since the last one.
    pub dump_period: u64,
    /// The variation operator.
    pub variation: Variation,
    /// Seed of the run's generator.
    pub seed: u64,
}

impl Default for EngineConfig {
    fn default() -> EngineConfig {
        EngineConfig {
            batch_size: 2390,
            random_init: 0.01,
            budget: 40_000_000,
            dump_period: 5_000_000,
            variation: Variation::default(),
            seed: 1,
        }
    }
}

impl EngineConfig {
    /// Evaluations a complete run makes: whole generations until the budget is reached.
    pub fn total_evaluations(&self) -> u64 {
        self.total_generations() * self.batch_size as u64
    }

    /// Generations a complete run makes.
    pub fn total_generations(&self) -> u64 {
        self.budget.div_ceil(self.batch_size as u64)
    }

    /// Why the settings cannot run, if they cannot.
    pub fn validate(&self) -> Result<(), EngineConfigError> {
        if self.batch_size == 0 {
            return Err(EngineConfigError::NoBatch);
        }
        if !(0.0..=1.0).contains(&self.random_init) {
            return Err(EngineConfigError::RandomInit(self.random_init));
        }
        if self.dump_period == 0 {
            return Err(EngineConfigError::NoDumpPeriod);
        }
        Ok(())
    }
}

/// Why engine settings cannot run.
#[derive(Clone, Copy, Debug, PartialEq, thiserror::Error)]
pub enum EngineConfigError {
    /// A generation of no genomes.
    #[error("batch_size must be at least 1")]
    NoBatch,
    /// The random-initialisation share (its value) is not a share.
    #[error("random_init is {0}, it must be a share in [0, 1]")]
    RandomInit(f64),
    /// Dumps every 0 evaluations.
    #[error("dump_period must be at least 1 evaluation")]
    NoDumpPeriod,
}

/// A batch of results, in the order of the genomes that produced them.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Results {
    /// One performance per result.
    pub performance: Vec<f64>,
    /// Flat: `descriptor_dim` values per result.
    pub descriptors: Vec<f64>,
}

impl Results {
    /// Places every result in the niche of its descriptor: the one place niches are decided.
    /// A niche is a pure function of the descriptor, so a master does this where results
    /// arrive, on many threads, and its run loop only inserts them.
    pub fn locate(self, centroids: &Centroids) -> Located {
        let niches = centroids.tree().nearest_each(&self.descriptors);
        Located {
            results: self,
            niches,
        }
    }
}

/// Results with the niche of each: what [`MapElites::insert`] takes.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Located {
    /// The results, in genome order.
    pub results: Results,
    /// The niche of each result's descriptor.
    pub niches: Vec<u32>,
}

impl Located {
    /// Appends `other` after these results (a generation assembled from its chunks).
    pub fn extend(&mut self, other: Located) {
        self.results.performance.extend(other.results.performance);
        self.results.descriptors.extend(other.results.descriptors);
        self.niches.extend(other.niches);
    }
}

/// Anything that turns genomes into (performance, descriptor) pairs.
pub trait Evaluator: Sync {
    /// Genes per genome.
    fn genome_len(&self) -> usize;
    /// Values per descriptor.
    fn descriptor_dim(&self) -> usize;
    /// Evaluates `genomes` (flat, `genome_len` values each), results in the same order.
    fn evaluate(&self, genomes: &[f64]) -> Results;
}

/// What inserting one generation did. [`MapElites::report`] adds the archive's statistics,
/// kept apart so that a master can breed and send out the next generation before it spends
/// time on them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Inserted {
    /// The generation, from 1.
    pub generation: u64,
    /// Evaluations so far, this generation's included.
    pub evaluations: u64,
    /// Whether this generation made an archive dump due.
    pub dump_due: bool,
}

/// What one generation did, with the reference log line.
#[derive(Clone, Debug, PartialEq)]
pub struct GenerationReport {
    /// The generation, from 1.
    pub generation: u64,
    /// Evaluations so far, this generation's included.
    pub evaluations: u64,
    /// The archive after it.
    pub stats: ArchiveStats,
    /// Whether this generation made an archive dump due.
    pub dump_due: bool,
}

impl GenerationReport {
    /// `n_evals archive_size max mean median p5 p95`, the reference log format.
    pub fn log_line(&self) -> String {
        let s = &self.stats;
        format!(
            "{} {} {:?} {:?} {:?} {:?} {:?}",
            self.evaluations, s.size, s.max, s.mean, s.median, s.p5, s.p95
        )
    }
}

/// Why a saved engine state could not be restored.
#[derive(Debug, thiserror::Error)]
pub enum StateError {
    /// The bytes do not decode.
    #[error("the engine state is truncated or corrupt")]
    Corrupt,
    /// The state's format version (not this build's).
    #[error("the engine state was saved by another format version ({0})")]
    Version(u32),
    /// The archive inside it does not decode.
    #[error(transparent)]
    Archive(#[from] ArchiveError),
}

/// A CVT-MAP-Elites run in progress.
#[derive(Clone, Debug)]
pub struct MapElites {
    /// The settings of the run.
    pub config: EngineConfig,
    archive: Archive,
    rng: ChaCha8Rng,
    evaluations: u64,
    since_dump: u64,
    generation: u64,
}

impl MapElites {
    /// A fresh run over `centroids` for genomes of `genome_len` genes.
    pub fn new(config: EngineConfig, centroids: Arc<Centroids>, genome_len: usize) -> MapElites {
        let rng = ChaCha8Rng::seed_from_u64(config.seed);
        MapElites {
            config,
            archive: Archive::new(centroids, genome_len),
            rng,
            evaluations: 0,
            since_dump: 0,
            generation: 0,
        }
    }

    /// The map so far.
    pub fn archive(&self) -> &Archive {
        &self.archive
    }

    /// Evaluations inserted so far.
    pub fn evaluations(&self) -> u64 {
        self.evaluations
    }

    /// Generations inserted so far.
    pub fn generation(&self) -> u64 {
        self.generation
    }

    /// Whether the budget is spent.
    pub fn is_done(&self) -> bool {
        self.evaluations >= self.config.budget
    }

    /// Whether the next generation is random genomes: the archive holds at most the
    /// configured share of its niches.
    pub fn in_random_phase(&self) -> bool {
        self.archive.len() as f64 <= self.config.random_init * self.archive.niches() as f64
    }

    /// The next generation's genomes (flat): random while the archive is nearly empty, else
    /// SBX (or the configured operator) children of two uniformly drawn elites.
    pub fn breed(&mut self) -> Vec<f64> {
        let g = self.archive.genome_len();
        let n = self.config.batch_size;
        let mut genomes = vec![0.0; n * g];
        if self.in_random_phase() {
            genomes.iter_mut().for_each(|v| *v = self.rng.random());
            return genomes;
        }
        let (archive, filled) = (&self.archive, self.archive.filled());
        self.config.variation.breed_into(
            &mut genomes,
            g,
            filled.len(),
            |i| archive.genome(filled[i] as usize),
            &mut self.rng,
        );
        genomes
    }

    /// Inserts a generation's results in genome order and counts its evaluations.
    pub fn insert(&mut self, genomes: &[f64], located: &Located) -> Inserted {
        let g = self.archive.genome_len();
        let dim = self.archive.centroids().dim;
        let results = &located.results;
        for (i, genome) in genomes.chunks(g).enumerate() {
            let descriptor = &results.descriptors[i * dim..(i + 1) * dim];
            self.archive.insert_in(
                located.niches[i] as usize,
                genome,
                results.performance[i],
                descriptor,
            );
        }
        let n = (genomes.len() / g) as u64;
        self.evaluations += n;
        self.since_dump += n;
        self.generation += 1;
        let dump_due = self.since_dump >= self.config.dump_period;
        if dump_due {
            self.since_dump = 0;
        }
        Inserted {
            generation: self.generation,
            evaluations: self.evaluations,
            dump_due,
        }
    }

    /// The report of the generation `inserted` describes, with the archive's statistics as
    /// they are now: call it before the next insertion (breeding leaves the archive as it is).
    pub fn report(&self, inserted: Inserted) -> GenerationReport {
        GenerationReport {
            generation: inserted.generation,
            evaluations: inserted.evaluations,
            stats: self.archive.stats(),
            dump_due: inserted.dump_due,
        }
    }

    /// Runs generations with `evaluator` until the budget is spent, reporting each one.
    pub fn run(
        &mut self,
        evaluator: &dyn Evaluator,
        report: &mut dyn FnMut(&MapElites, &GenerationReport),
    ) {
        while !self.is_done() {
            let genomes = self.breed();
            let located = evaluator
                .evaluate(&genomes)
                .locate(self.archive.centroids());
            let inserted = self.insert(&genomes, &located);
            report(self, &self.report(inserted));
        }
    }

    /// The whole state (counters, generator, archive) as bytes, checksummed.
    pub fn to_bytes(&self) -> Vec<u8> {
        let archive = self.archive.to_binary();
        let mut out = Encoder::new(STATE_MAGIC, STATE_VERSION, 72 + archive.len());
        out.u64(self.evaluations)
            .u64(self.since_dump)
            .u64(self.generation)
            .bytes(&self.rng.get_seed())
            .u64(self.rng.get_stream())
            .bytes(&self.rng.get_word_pos().to_le_bytes())
            .bytes(&archive);
        out.finish()
    }

    /// Restores a state saved by [`MapElites::to_bytes`] under `config`.
    pub fn from_bytes(config: EngineConfig, bytes: &[u8]) -> Result<MapElites, StateError> {
        let mut r = codec::open(bytes, STATE_MAGIC).map_err(|_| StateError::Corrupt)?;
        if r.version != STATE_VERSION {
            return Err(StateError::Version(r.version));
        }
        let corrupt = |_| StateError::Corrupt;
        let evaluations = r.u64().map_err(corrupt)?;
        let since_dump = r.u64().map_err(corrupt)?;
        let generation = r.u64().map_err(corrupt)?;
        let seed: [u8; 32] = r.array().map_err(corrupt)?;
        let stream = r.u64().map_err(corrupt)?;
        let word_pos = u128::from_le_bytes(r.array().map_err(corrupt)?);
        let mut rng = ChaCha8Rng::from_seed(seed);
        rng.set_stream(stream);
        rng.set_word_pos(word_pos);
        let archive = Archive::from_binary(r.rest(), "engine state")?;
        Ok(MapElites {
            config,
            archive,
            rng,
            evaluations,
            since_dump,
            generation,
        })
    }
}

const STATE_MAGIC: &[u8; 8] = b"GMENGINE";
const STATE_VERSION: u32 = 1;

#[cfg(test)]
mod tests {
    use super::*;
    use crate::qd::cvt::CvtParams;
    use crate::qd::evaluators::Rastrigin;

    fn centroids(k: usize, dim: usize) -> Arc<Centroids> {
        Arc::new(Centroids::compute(
            CvtParams {
                k,
                dim,
                samples: k * 20,
                seed: 5,
            },
            2,
            &mut |_| {},
        ))
    }

    fn small_config() -> EngineConfig {
        EngineConfig {
            batch_size: 50,
            budget: 2_000,
            dump_period: 700,
            seed: 11,
            ..EngineConfig::default()
        }
    }

    #[test]
    fn the_papers_budget_ends_at_40_001_430_evaluations() {
        let config = EngineConfig::default();
        assert_eq!(config.total_evaluations(), 40_001_430);
        assert_eq!(config.total_evaluations() / 2390, 16_737);
    }

    #[test]
    fn a_run_counts_its_budget_and_logs_every_generation() {
        let task = Rastrigin {
            genome_len: 8,
            descriptor_dim: 2,
        };
        let mut engine = MapElites::new(
            EngineConfig {
                budget: 1_990,
                ..small_config()
            },
            centroids(100, 2),
            8,
        );
        let mut lines = Vec::new();
        let mut dumps = Vec::new();
        engine.run(&task, &mut |_, r| {
            lines.push(r.log_line());
            if r.dump_due {
                dumps.push(r.evaluations);
            }
        });
        assert_eq!(engine.evaluations(), 2_000);
        assert_eq!(lines.len(), 40);
        assert!(lines[0].starts_with("50 "), "{}", lines[0]);
        assert_eq!(lines[0].split(' ').count(), 7);
        assert_eq!(dumps, vec![700, 1400]);
    }

    /// An engine over 200 niches (1 % is 2) whose archive holds elites in the first `filled`
    /// niches, each with its own genome.
    fn engine_with_elites(filled: usize) -> MapElites {
        let c = centroids(200, 2);
        let mut engine = MapElites::new(small_config(), c.clone(), 4);
        let genomes: Vec<f64> = (0..filled * 4).map(|i| (i as f64 * 0.137) % 1.0).collect();
        let results = Results {
            performance: (0..filled).map(|i| 1.0 + i as f64).collect(),
            descriptors: (0..filled).flat_map(|i| c.centroid(i).to_vec()).collect(),
        };
        engine.insert(&genomes, &results.locate(&c));
        assert_eq!(engine.archive().len(), filled);
        engine
    }

    #[test]
    fn located_results_land_where_the_archive_would_place_them() {
        let c = centroids(200, 2);
        let task = crate::qd::evaluators::Rastrigin {
            genome_len: 4,
            descriptor_dim: 2,
        };
        let mut engine = MapElites::new(small_config(), c.clone(), 4);
        let mut by_descriptor = Archive::new(c.clone(), 4);
        for _ in 0..10 {
            let genomes = engine.breed();
            let results = task.evaluate(&genomes);
            for (i, genome) in genomes.chunks(4).enumerate() {
                let descriptor = &results.descriptors[2 * i..2 * i + 2];
                by_descriptor.insert_in(
                    c.niche_of(descriptor),
                    genome,
                    results.performance[i],
                    descriptor,
                );
            }
            let located = results.locate(&c);
            assert_eq!(located.niches.len(), located.results.performance.len());
            engine.insert(&genomes, &located);
        }
        assert!(engine.archive().len() > 10);
        assert_eq!(engine.archive().to_binary(), by_descriptor.to_binary());
    }

    #[test]
    fn random_genomes_up_to_one_percent_of_the_niches() {
        for filled in [0, 1, 2] {
            let mut engine = engine_with_elites(filled);
            let mut rng = engine.rng.clone();
            let expected: Vec<f64> = (0..50 * 4).map(|_| rng.random()).collect();
            assert_eq!(engine.breed(), expected, "{filled} elites of 200 niches");
        }
    }

    #[test]
    fn past_one_percent_every_child_is_the_sbx_of_two_archived_parents() {
        let mut engine = engine_with_elites(3);
        let mut rng = engine.rng.clone();
        let children = engine.breed();
        let filled = engine.archive().filled();
        let mut parents_used = std::collections::HashSet::new();
        for child in children.chunks(4) {
            let a = filled[rng.random_range(0..filled.len())] as usize;
            let b = filled[rng.random_range(0..filled.len())] as usize;
            parents_used.extend([a, b]);
            let mut expected = [0.0; 4];
            engine.config.variation.apply(
                engine.archive().genome(a),
                engine.archive().genome(b),
                &mut expected,
                &mut rng,
            );
            assert_eq!(child, expected);
        }
        assert_eq!(parents_used.len(), 3, "parents are drawn from every elite");
    }

    #[test]
    fn same_seed_same_run() {
        let task = Rastrigin {
            genome_len: 6,
            descriptor_dim: 2,
        };
        let c = centroids(64, 2);
        let run = |seed| {
            let mut e = MapElites::new(
                EngineConfig {
                    seed,
                    ..small_config()
                },
                c.clone(),
                6,
            );
            e.run(&task, &mut |_, _| {});
            e.archive().to_text()
        };
        assert_eq!(run(3), run(3));
        assert_ne!(run(3), run(4));
    }

    #[test]
    fn stop_restore_continue_equals_an_uninterrupted_run() {
        let task = Rastrigin {
            genome_len: 6,
            descriptor_dim: 2,
        };
        let c = centroids(64, 2);
        let config = EngineConfig {
            variation: Variation::ISO_LINE_DD,
            ..small_config()
        };
        let mut straight = MapElites::new(config.clone(), c.clone(), 6);
        straight.run(&task, &mut |_, _| {});

        for stop_after in [1, 7, 23] {
            let mut first = MapElites::new(config.clone(), c.clone(), 6);
            while first.generation() < stop_after {
                let g = first.breed();
                first.insert(&g, &task.evaluate(&g).locate(first.archive().centroids()));
            }
            let saved = first.to_bytes();
            drop(first);
            let mut resumed = MapElites::from_bytes(config.clone(), &saved).unwrap();
            resumed.run(&task, &mut |_, _| {});
            assert_eq!(
                resumed.archive().to_binary(),
                straight.archive().to_binary(),
                "stopped after {stop_after}"
            );
            assert_eq!(resumed.evaluations(), straight.evaluations());
        }
    }

    #[test]
    fn a_corrupt_state_is_refused() {
        let mut e = MapElites::new(small_config(), centroids(16, 2), 3);
        let g = e.breed();
        let task = Rastrigin {
            genome_len: 3,
            descriptor_dim: 2,
        };
        e.insert(&g, &task.evaluate(&g).locate(e.archive().centroids()));
        let mut bytes = e.to_bytes();
        let last = bytes.len() - 20;
        bytes[last] ^= 0x40;
        assert!(matches!(
            MapElites::from_bytes(small_config(), &bytes),
            Err(StateError::Corrupt)
        ));
    }

    /// A map built with each operator, hashed: the bits earlier builds produced (taken from the
    /// build before SBX was computed in blocks of genes).
    #[test]
    fn breeding_gives_the_maps_earlier_builds_gave() {
        let task = Rastrigin {
            genome_len: 13,
            descriptor_dim: 2,
        };
        let mut hashes = Vec::new();
        for variation in [
            Variation::default(),
            Variation::ISO_LINE_DD,
            Variation::POLYNOMIAL,
        ] {
            let config = EngineConfig {
                variation,
                budget: 3_000,
                ..small_config()
            };
            let mut engine = MapElites::new(config, centroids(100, 2), 13);
            engine.run(&task, &mut |_, _| {});
            hashes.push(crate::util::hash::Fnv1a::of(&engine.to_bytes()));
        }
        assert_eq!(
            hashes,
            [
                0x5696_16fc_b145_4a7a,
                0x2029_8f31_6355_1f82,
                0x95e0_81cc_18f3_e69b
            ],
            "{hashes:#018x?}"
        );
    }
}
