//! Engine overhead benchmark: breed + insert throughput of CVT-MAP-Elites at 40,000 niches with
//! an instant task (one thread), and the memory a 40k-niche archive takes. Prints figures only.
//!
//! Run: `cargo bench -p gaitmap-common --bench engine`
//!
//! The centroids here are 40,000 uniform random points rather than a converged CVT (a CVT of that
//! size takes minutes to compute); the k-d tree lookups cost the same.

use gaitmap_common::qd::cvt::Centroids;
use gaitmap_common::qd::engine::{EngineConfig, Evaluator, MapElites};
use gaitmap_common::qd::evaluators::Rastrigin;
use rand::{Rng, SeedableRng};
use std::sync::Arc;
use std::time::{Duration, Instant};

const NICHES: usize = 40_000;

fn main() {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let before = resident_bytes();
    let centroids = Arc::new(Centroids::new(
        (0..NICHES * 6).map(|_| rng.random()).collect(),
        6,
    ));
    let with_centroids = resident_bytes();
    let task = Rastrigin {
        genome_len: 32,
        descriptor_dim: 6,
    };
    let config = EngineConfig {
        budget: 3_000_000,
        ..EngineConfig::default()
    };
    let mut engine = MapElites::new(config, centroids, 32);
    let (mut breeding, mut inserting, mut evaluating) =
        (Duration::ZERO, Duration::ZERO, Duration::ZERO);
    while !engine.is_done() {
        let t = Instant::now();
        let genomes = engine.breed();
        breeding += t.elapsed();
        let t = Instant::now();
        let results = task.evaluate(&genomes);
        evaluating += t.elapsed();
        let t = Instant::now();
        // Finding the niches, inserting and the generation's statistics (which a run logs)
        // count as inserting.
        let located = results.locate(engine.archive().centroids());
        let inserted = engine.insert(&genomes, &located);
        std::hint::black_box(engine.report(inserted));
        inserting += t.elapsed();
    }
    let after = resident_bytes();
    let query_ns = nearest_query_ns(engine.archive().centroids(), &mut rng);
    let n = engine.evaluations() as f64;
    let overhead = (breeding + inserting).as_secs_f64();
    println!(
        "engine benchmark: {NICHES} niches, 6-D descriptors, 32 genes, batches of 2390, one thread"
    );
    println!(
        "  breed + insert: {:.2} M evaluations/s ({:.0} ns breeding and {:.0} ns inserting each; \
         the bar is 1 M/s)",
        n / overhead / 1e6,
        breeding.as_secs_f64() / n * 1e9,
        inserting.as_secs_f64() / n * 1e9
    );
    println!(
        "  (the Rastrigin task itself took {:.0} ns per evaluation)",
        evaluating.as_secs_f64() / n * 1e9
    );
    println!(
        "  nearest-centroid query alone: {query_ns:.0} ns (200,000 uniform descriptors in \
         batches of 2390, fastest of 5 passes)"
    );
    println!(
        "  archive: {} of {NICHES} niches filled after {} evaluations; {:.1} MB of archive data \
         (genomes, descriptors, performances); resident memory grew {:.1} MB for the centroids and k-d tree \
         and {:.1} MB for the run",
        engine.archive().len(),
        engine.evaluations(),
        (NICHES * (32 + 6 + 1) * 8) as f64 / 1e6,
        with_centroids.saturating_sub(before) as f64 / 1e6,
        after.saturating_sub(with_centroids) as f64 / 1e6,
    );
}

/// Nanoseconds per niche lookup, as a master's network threads do them (a batch at a time),
/// over uniform descriptors: the fastest of five passes, since this machine's speed wanders.
fn nearest_query_ns(centroids: &Centroids, rng: &mut impl Rng) -> f64 {
    let queries: Vec<f64> = (0..200_000 * centroids.dim).map(|_| rng.random()).collect();
    let mut fastest = Duration::MAX;
    for _ in 0..5 {
        let t = Instant::now();
        for batch in queries.chunks(2390 * centroids.dim) {
            std::hint::black_box(centroids.tree().nearest_each(batch));
        }
        fastest = fastest.min(t.elapsed());
    }
    fastest.as_secs_f64() / 200_000.0 * 1e9
}

/// Resident set size from /proc (0 where it is not available).
fn resident_bytes() -> u64 {
    std::fs::read_to_string("/proc/self/statm")
        .ok()
        .and_then(|s| s.split_whitespace().nth(1)?.parse::<u64>().ok())
        .map_or(0, |pages| pages * 4096)
}
