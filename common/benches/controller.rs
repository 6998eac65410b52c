//! Controller benchmark: the cost of turning a genome into gait tables (decode, build, check),
//! and the share of uniformly random genomes the feasibility check rejects. Prints figures only.
//!
//! Run: `cargo bench -p gaitmap-common --bench controller`

use gaitmap_common::hexapod::controller::{GaitController, Infeasible, InfeasibleCause};
use gaitmap_common::hexapod::gaits::ReferenceGait;
use gaitmap_common::hexapod::genome::{Genome, GENOME_LEN};
use gaitmap_common::hexapod::robot::RobotModel;
use rand::{Rng, SeedableRng};
use std::collections::BTreeMap;
use std::hint::black_box;
use std::time::Instant;

const RANDOM_GENOMES: usize = 100_000;

fn main() {
    let controller = GaitController::new(&RobotModel::embedded().expect("embedded model"));

    let tripod = ReferenceGait::Tripod.genome();
    let rounds = 20_000;
    let start = Instant::now();
    for _ in 0..rounds {
        black_box(
            controller
                .build(black_box(&tripod))
                .expect("tripod is feasible"),
        );
    }
    let feasible_us = start.elapsed().as_secs_f64() * 1e6 / rounds as f64;

    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2021);
    let genomes: Vec<Genome> = (0..RANDOM_GENOMES)
        .map(|_| {
            Genome(std::array::from_fn::<f64, GENOME_LEN, _>(|_| {
                rng.random::<f64>()
            }))
        })
        .collect();
    let mut causes: BTreeMap<&str, usize> = BTreeMap::new();
    let start = Instant::now();
    for genome in &genomes {
        let key = match controller.build(black_box(genome)) {
            Ok(_) => "feasible",
            Err(Infeasible::DutyFactorEdge { .. }) => "duty-factor edge",
            Err(Infeasible::Unreachable { cause, .. }) => match cause {
                InfeasibleCause::OutOfReach { .. } => "out of reach",
                InfeasibleCause::TooClose { .. } => "too close",
                InfeasibleCause::InsideCoxa { .. } => "inside the coxa",
                InfeasibleCause::NotANumber => "not a number",
                InfeasibleCause::Mismatch { .. } => "IK mismatch",
            },
        };
        *causes.entry(key).or_default() += 1;
    }
    let random_us = start.elapsed().as_secs_f64() * 1e6 / RANDOM_GENOMES as f64;
    let feasible = causes.get("feasible").copied().unwrap_or(0);

    println!(
        "controller benchmark (one thread, {} logical CPUs on this machine)",
        available_cpus()
    );
    println!(
        "  tripod (feasible, full 6 x 240 table): {feasible_us:.2} us per decode + build + check"
    );
    println!("  uniform random genomes (seed 2021, n = {RANDOM_GENOMES}): {random_us:.2} us each on average");
    println!(
        "  infeasible share: {:.2} % ({} of {RANDOM_GENOMES}; the reference controller rejects about 98.7 %)",
        100.0 * (RANDOM_GENOMES - feasible) as f64 / RANDOM_GENOMES as f64,
        RANDOM_GENOMES - feasible
    );
    for (cause, count) in &causes {
        println!("    {cause:>17}: {count}");
    }
}

fn available_cpus() -> usize {
    std::thread::available_parallelism().map_or(1, |n| n.get())
}
