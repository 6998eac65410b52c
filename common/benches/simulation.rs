//! Simulation benchmark: what one 5-s evaluation costs on one core (the tripod, a fixed seeded
//! set of feasible varied genomes, and the offspring a small evolving map really breeds), the
//! throughput with 1 and 2 threads, and beside them the fidelity figures the physics is held to
//! (the undamaged tripod and the 21 damaged cases against the reference simulator). Prints
//! figures only.
//!
//! Run: `cargo bench -p gaitmap-common --bench simulation`. With
//! `GAITMAP_OFFSPRING_COSTS=FILE` it also writes each timed offspring's outcome class and
//! milliseconds to FILE (TSV), the costs the cluster benchmark (`--bench utilisation`) draws
//! its workers' per-genome times from.

use gaitmap_common::hexapod::controller::GaitController;
use gaitmap_common::hexapod::gaits::ReferenceGait;
use gaitmap_common::hexapod::genome::{Genome, GENOME_LEN};
use gaitmap_common::hexapod::robot::RobotModel;
use gaitmap_common::qd::cvt::{Centroids, CvtParams};
use gaitmap_common::qd::engine::{EngineConfig, Evaluator, MapElites};
use gaitmap_common::qd::evaluators::LocalSimulator;
use gaitmap_common::sim::reference::{
    damaged_tripod_speeds, DAMAGED_TOLERANCE, DAMAGED_TRIPOD_SPEEDS, TRIPOD_SPEED,
};
use gaitmap_common::sim::{Mode, SimSettings, Simulator, Termination};
use gaitmap_common::util::files::write_atomic;
use rand::{Rng, SeedableRng};
use std::sync::Arc;
use std::time::Instant;

const VARIED: usize = 24;
/// The goals of the speed issue: 10x the reference simulator's 0.388 s, and real offspring.
const GOAL_TRIPOD_MS: f64 = 39.0;
const GOAL_OFFSPRING_PER_S: f64 = 25.0;

fn main() {
    let sim = Simulator::new(SimSettings::default()).expect("embedded robot");
    println!(
        "simulation benchmark ({} logical CPUs on this machine), 5-s evaluations at 240 Hz",
        cpus()
    );

    let tripod = ReferenceGait::Tripod.genome();
    let walk = sim.evaluate(&tripod, Mode::MapBuilding); // also warms caches and allocator
    let rounds = 10;
    let start = Instant::now();
    for _ in 0..rounds {
        std::hint::black_box(sim.evaluate(&tripod, Mode::MapBuilding));
    }
    let tripod_s = start.elapsed().as_secs_f64() / rounds as f64;
    println!(
        "  tripod, one core: {:.1} ms per evaluation ({:.2} evaluations/s; goal <= {GOAL_TRIPOD_MS} ms)",
        tripod_s * 1e3,
        1.0 / tripod_s
    );

    let genomes = varied_genomes();
    // One untimed pass, then the median of three timed ones: the first pass over a new set was
    // seen to run up to 30 % away from the passes after it.
    let completed = genomes
        .iter()
        .filter(|g| sim.evaluate(g, Mode::MapBuilding).termination == Termination::Completed)
        .count();
    let mut passes: Vec<f64> = (0..3)
        .map(|_| {
            let start = Instant::now();
            for genome in &genomes {
                std::hint::black_box(sim.evaluate(genome, Mode::MapBuilding));
            }
            start.elapsed().as_secs_f64() / genomes.len() as f64
        })
        .collect();
    passes.sort_by(f64::total_cmp);
    println!(
        "  {VARIED} feasible varied genomes (seed 7, tripod + noise), one core: {:.1} ms per evaluation \
         (median of 3 passes after a warm-up; {completed} ran the full 5 s, the rest ended early at \
         a collision or body contact)",
        passes[1] * 1e3
    );

    let one = throughput(&sim, &genomes, 1);
    let two = throughput(&sim, &genomes, 2);
    println!(
        "  throughput on the varied set: 1 thread {one:.2}/s, 2 threads {two:.2}/s (x{:.2})",
        two / one
    );

    offspring(&sim);
    fidelity(&sim, &walk);
    println!(
        "  the reference simulator, to run beside this in the same session: \
         python3 tools/reference/hexapod_reference.py --time 5"
    );
}

/// Evolves a small map (200 niches, batches of 100, the paper's operator) past its random phase
/// and five generations of offspring on all cores, then times one more bred generation of 200
/// genomes one by one on one core: what a map's evaluations cost once it is evolving.
fn offspring(sim: &Simulator) {
    let centroids = Centroids::compute(
        CvtParams {
            k: 200,
            dim: 6,
            samples: 20_000,
            seed: 1,
        },
        cpus(),
        &mut |_| {},
    );
    let config = EngineConfig {
        batch_size: 100,
        budget: u64::MAX,
        seed: 11,
        ..EngineConfig::default()
    };
    let mut engine = MapElites::new(config, Arc::new(centroids), GENOME_LEN);
    let evaluator = LocalSimulator {
        simulator: sim.clone(),
        threads: cpus(),
    };
    let mut bred = 0;
    while bred < 5 {
        bred += usize::from(!engine.in_random_phase());
        let genomes = engine.breed();
        let located = evaluator
            .evaluate(&genomes)
            .locate(engine.archive().centroids());
        engine.insert(&genomes, &located);
    }
    let mut genomes = engine.breed();
    genomes.extend(engine.breed());

    // Per class: count and seconds; and each genome's class and milliseconds.
    let mut classes = [(0usize, 0.0f64); 3];
    let mut costs = format!(
        "# Each bred genome's cost: one 5-s map-building evaluation on one core of {} logical \
         CPUs (GAITMAP_OFFSPRING_COSTS=FILE cargo bench -p gaitmap-common --bench simulation)\n\
         # outcome\tms\n",
        cpus()
    );
    let start = Instant::now();
    for genes in genomes.chunks_exact(GENOME_LEN) {
        let genome = Genome(genes.try_into().expect("whole genomes"));
        let one = Instant::now();
        let evaluation = sim.evaluate(&genome, Mode::MapBuilding);
        let class = match evaluation.termination {
            Termination::Infeasible(_) => 0,
            Termination::Completed => 2,
            _ => 1,
        };
        let seconds = one.elapsed().as_secs_f64();
        classes[class].0 += 1;
        classes[class].1 += seconds;
        let outcome = ["infeasible", "ended-early", "completed"][class];
        costs.push_str(&format!("{outcome}\t{:.3}\n", seconds * 1e3));
    }
    if let Ok(path) = std::env::var("GAITMAP_OFFSPRING_COSTS") {
        if let Err(e) = write_atomic(std::path::Path::new(&path), costs.as_bytes()) {
            eprintln!("cannot write {path}: {e}");
            std::process::exit(2);
        }
        println!("  each offspring's cost written to {path}");
    }
    let total = start.elapsed().as_secs_f64();
    let n = genomes.len() / GENOME_LEN;
    let stats = engine.archive().stats();
    println!(
        "  offspring of a 200-niche map after {} evaluations ({} niches filled, best {:.3} m), \
         one core: {:.1} evaluations/s over {n} bred genomes, {:.1} ms each (goal >= \
         {GOAL_OFFSPRING_PER_S}/s)",
        engine.evaluations(),
        stats.size,
        stats.max,
        n as f64 / total,
        total / n as f64 * 1e3
    );
    for ((count, seconds), name) in classes.iter().zip([
        "infeasible (never simulated)",
        "ended early (collision or body contact)",
        "ran the full 5 s",
    ]) {
        let mean_ms = if *count == 0 {
            0.0
        } else {
            seconds / *count as f64 * 1e3
        };
        println!("    {count:>4} {name}: {mean_ms:.2} ms each");
    }
}

/// The fidelity figures of the settings benchmarked: the undamaged tripod and the 21 damaged
/// cases against the reference simulator.
fn fidelity(sim: &Simulator, walk: &gaitmap_common::sim::Evaluation) {
    let speed = walk.performance / sim.settings.duration;
    let duty: Vec<String> = walk.descriptor.iter().map(|d| format!("{d:.3}")).collect();
    println!(
        "  fidelity: undamaged tripod {speed:.4} m/s ({:+.1} % from the reference's \
         {TRIPOD_SPEED}; the tests allow 3 %), duty factors {}",
        (speed / TRIPOD_SPEED - 1.0) * 100.0,
        duty.join(" ")
    );
    let damaged = damaged_tripod_speeds(&sim.settings, cpus());
    let s1: Vec<String> = damaged[..6]
        .iter()
        .map(|d| format!("{} {:.3}/{:.3}", d.failed, d.speed, d.reference))
        .collect();
    println!("    S1, ours/reference m/s: {}", s1.join(", "));
    let worst = damaged
        .iter()
        .max_by(|a, b| {
            (a.speed - a.reference)
                .abs()
                .total_cmp(&(b.speed - b.reference).abs())
        })
        .expect("21 cases");
    let within = damaged
        .iter()
        .filter(|d| (d.speed - d.reference).abs() <= DAMAGED_TOLERANCE)
        .count();
    let mean = damaged
        .iter()
        .map(|d| (d.speed - d.reference).abs())
        .sum::<f64>()
        / damaged.len() as f64;
    println!(
        "    damaged: {within} of {} within {DAMAGED_TOLERANCE} m/s of the reference (the tests \
         need all), mean |difference| {mean:.4}, worst legs {} ({:.4} against {:.4})",
        DAMAGED_TRIPOD_SPEEDS.len(),
        worst.failed,
        worst.speed,
        worst.reference
    );
}

/// Feasible genomes scattered around the tripod (each gene moved by up to +-0.15), seeded.
fn varied_genomes() -> Vec<Genome> {
    let controller = GaitController::new(&RobotModel::embedded().expect("embedded robot"));
    let tripod = ReferenceGait::Tripod.genome();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
    let mut genomes = Vec::new();
    while genomes.len() < VARIED {
        let genes: [f64; GENOME_LEN] =
            std::array::from_fn(|i| (tripod.0[i] + rng.random_range(-0.15..0.15)).clamp(0.0, 1.0));
        let genome = Genome(genes);
        if controller.build(&genome).is_ok() {
            genomes.push(genome);
        }
    }
    genomes
}

/// Evaluations per second with `threads` threads sharing the genomes (each thread evaluates all).
fn throughput(sim: &Simulator, genomes: &[Genome], threads: usize) -> f64 {
    let start = Instant::now();
    std::thread::scope(|scope| {
        for _ in 0..threads {
            scope.spawn(|| {
                for genome in genomes {
                    std::hint::black_box(sim.evaluate(genome, Mode::MapBuilding));
                }
            });
        }
    });
    (threads * genomes.len()) as f64 / start.elapsed().as_secs_f64()
}

fn cpus() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}
