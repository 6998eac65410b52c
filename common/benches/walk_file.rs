//! The simulation alone on a file of genomes: what `gaitmap.evaluate` does beneath the Python
//! layer (the same simulator, the same map-building walk, the same thread pool), so that
//! `python/benches/overhead.py` can measure the layer against it in one run. Prints figures.
//!
//! Run: `GAITMAP_GENOMES=genomes.csv cargo bench -p gaitmap-common --bench walk_file`
//! (one genome of 32 comma-separated genes a line).

use gaitmap_common::hexapod::genome::Genome;
use gaitmap_common::sim::{Mode, SimSettings, Simulator};
use gaitmap_common::util::parallel;
use std::hint::black_box;
use std::time::Instant;

fn main() {
    let Ok(path) = std::env::var("GAITMAP_GENOMES") else {
        eprintln!(
            "set GAITMAP_GENOMES to a file of genomes, one of 32 comma-separated genes a line"
        );
        std::process::exit(2);
    };
    let text = std::fs::read_to_string(&path).unwrap_or_else(|e| {
        eprintln!("cannot read {path}: {e}");
        std::process::exit(2);
    });
    let genomes: Vec<Genome> = text
        .lines()
        .enumerate()
        .map(|(i, line)| {
            let genes: Vec<f64> = line
                .split(',')
                .filter_map(|g| g.trim().parse().ok())
                .collect();
            Genome::new(&genes).unwrap_or_else(|e| {
                eprintln!("{path} line {}: {e}", i + 1);
                std::process::exit(2);
            })
        })
        .collect();
    let sim = Simulator::new(SimSettings::default()).expect("the embedded robot loads");
    for threads in [1, 2] {
        let mut calls = Vec::new();
        for _ in 0..20 {
            let started = Instant::now();
            black_box(parallel::map_on_cores(&genomes, threads, |g| {
                sim.evaluate(g, Mode::MapBuilding)
            }));
            calls.push(started.elapsed().as_secs_f64());
        }
        calls.sort_by(f64::total_cmp);
        println!(
            "{threads} thread(s): {} genomes in {:.1} ms at best of 20 (median {:.1} ms)",
            genomes.len(),
            calls[0] * 1e3,
            calls[10] * 1e3
        );
    }
}
