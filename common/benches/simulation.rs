//! Simulation benchmark: wall time of 5-s evaluations on one core (the tripod, and a fixed seeded
//! set of feasible, varied genomes), and throughput with 1 and 2 threads. Prints figures only.
//!
//! Run: `cargo bench -p gaitmap-common --bench simulation`

use gaitmap_common::hexapod::controller::GaitController;
use gaitmap_common::hexapod::gaits::ReferenceGait;
use gaitmap_common::hexapod::genome::{Genome, GENOME_LEN};
use gaitmap_common::hexapod::robot::RobotModel;
use gaitmap_common::sim::{Mode, SimSettings, Simulator, Termination};
use rand::{Rng, SeedableRng};
use std::time::Instant;

const VARIED: usize = 24;

fn main() {
    let sim = Simulator::new(SimSettings::default()).expect("embedded robot");
    let tripod = ReferenceGait::Tripod.genome();
    sim.evaluate(&tripod, Mode::MapBuilding); // warm caches and allocator
    let rounds = 10;
    let start = Instant::now();
    for _ in 0..rounds {
        std::hint::black_box(sim.evaluate(&tripod, Mode::MapBuilding));
    }
    let tripod_s = start.elapsed().as_secs_f64() / rounds as f64;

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
    let varied_s = passes[1];

    let one = throughput(&sim, &genomes, 1);
    let two = throughput(&sim, &genomes, 2);

    println!(
        "simulation benchmark ({} logical CPUs on this machine), 5-s evaluations at 240 Hz",
        cpus()
    );
    println!(
        "  tripod, one core: {:.1} ms per evaluation ({:.2} evaluations/s)",
        tripod_s * 1e3,
        1.0 / tripod_s
    );
    println!(
        "  {VARIED} feasible varied genomes (seed 7, tripod + noise), one core: {:.1} ms per evaluation \
         (median of 3 passes after a warm-up; {completed} ran the full 5 s, the rest ended early at \
         a collision or body contact)",
        varied_s * 1e3
    );
    println!(
        "  throughput on the varied set: 1 thread {one:.2}/s, 2 threads {two:.2}/s (x{:.2})",
        two / one
    );
    println!(
        "  the reference simulator, to run beside this in the same session: \
         python3 tools/reference/hexapod_reference.py --time 5"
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
