//! CVT benchmark: seconds to compute centroids (k-means++ seeding plus Lloyd iterations) on all
//! cores, the number of iterations, and the inertia of the result. Prints figures only.
//!
//! Run: `cargo bench -p gaitmap-common --bench cvt` (add `-- --full` for k = 40,000 from 1,000,000,
//! or `-- --k K --samples N` for one size of your choice). `tools/cvt_sklearn.py` runs
//! scikit-learn on the same problem and reports the same inertia, for comparison.

use gaitmap_common::qd::cvt::{kmeans, Centroids, CvtParams, CvtProgress};
use std::time::Instant;

/// The value after `--name` on the command line, if any.
fn option(name: &str) -> Option<usize> {
    let args: Vec<String> = std::env::args().collect();
    let at = args.iter().position(|a| a == name)?;
    match args.get(at + 1).map(|v| v.parse()) {
        Some(Ok(v)) => Some(v),
        _ => {
            eprintln!("{name} needs a whole number");
            std::process::exit(2);
        }
    }
}

fn main() {
    let full = std::env::args().any(|a| a == "--full");
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let case = |k, samples| CvtParams {
        k,
        dim: 6,
        samples,
        seed: 1,
    };
    let cases = match (option("--k"), option("--samples")) {
        (Some(k), Some(samples)) if k >= 1 && samples >= k => vec![case(k, samples)],
        (None, None) if full => vec![case(4_000, 100_000), case(40_000, 1_000_000)],
        (None, None) => vec![case(4_000, 100_000)],
        _ => {
            eprintln!("--k and --samples go together, with 1 <= k <= samples");
            std::process::exit(2);
        }
    };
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
    println!(
        "  scikit-learn on the same problem: python3 tools/cvt_sklearn.py --k K --samples N \
         (scikit-learn from the Python package registry)"
    );
}
