//! CVT benchmark: seconds to compute centroids (k-means++ seeding plus Lloyd iterations) on all
//! cores, the number of iterations, and the inertia of the result. Prints figures only.
//!
//! Run: `cargo bench -p gaitmap-common --bench cvt` (add `-- --full` for k = 40,000 from 1,000,000).

use gaitmap_common::qd::cvt::{kmeans, Centroids, CvtParams, CvtProgress};
use std::time::Instant;

fn main() {
    let full = std::env::args().any(|a| a == "--full");
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let mut cases = vec![CvtParams {
        k: 4_000,
        dim: 6,
        samples: 100_000,
        seed: 1,
    }];
    if full {
        cases.push(CvtParams {
            k: 40_000,
            dim: 6,
            samples: 1_000_000,
            seed: 1,
        });
    }
    println!("CVT benchmark, {threads} threads");
    for params in cases {
        let start = Instant::now();
        let mut seeded_at = 0.0;
        let mut iterations = 0;
        let centroids = Centroids::compute(params, threads, &mut |p| match p {
            CvtProgress::Seeding { done, k } if done == k => {
                seeded_at = start.elapsed().as_secs_f64()
            }
            CvtProgress::Iteration { iteration, .. } => iterations = iteration,
            _ => {}
        });
        let total = start.elapsed().as_secs_f64();
        let inertia = kmeans::inertia(centroids.tree(), params.dim, 200_000, 99);
        // The goal is for the paper's map: 40,000 centroids from 1,000,000 samples.
        let goal = if params.k == 40_000 {
            "; goal <= 60 s on 2 cores"
        } else {
            ""
        };
        println!(
            "  k = {}, {} samples: {total:.1} s ({seeded_at:.1} s k-means++ seeding, {iterations} Lloyd iterations{goal}), \
             inertia {inertia:.6e} on 200,000 fresh samples",
            params.k, params.samples
        );
    }
}
