//! Opening a run: a fresh one from its config (the CVT from the cache or computed, the run
//! directory made) or one continued from its newest good checkpoint, checked to breed exactly
//! what the run from its start breeds.

use super::checkpoint;
use super::directory::RunDir;
use super::generations::{LoopSettings, Prepared, Start};
use super::progress::CvtReporter;
use anyhow::{bail, Context, Result};
use gaitmap_common::qd::cvt::Centroids;
use gaitmap_common::qd::engine::MapElites;
use gaitmap_common::sim::fingerprint;
use gaitmap_rundir::config::RunConfig;
use std::path::Path;
use std::sync::Arc;
use std::time::Instant;

/// The CVT of `config`, from `cache` when it was computed before.
pub fn centroids(config: &RunConfig, cache: &Path, threads: usize) -> Result<Arc<Centroids>> {
    let reporter = CvtReporter::new(config.niches);
    let centroids = Centroids::cached(config.cvt(), cache, threads, &mut |p| reporter.report(p))?;
    reporter.finish();
    release_freed_memory();
    Ok(Arc::new(centroids))
}

/// Hands the memory the CVT freed back to the system: glibc's allocator keeps the tens of
/// megabytes a large CVT frees in its heaps, and the run would not reuse them (the measured
/// peaks are in docs/performance.md).
fn release_freed_memory() {
    #[cfg(all(target_os = "linux", target_env = "gnu"))]
    // SAFETY: malloc_trim only returns unused pages of the allocator's heaps to the system.
    unsafe {
        libc::malloc_trim(0);
    }
}

/// Prepares a fresh run of `config` in `dir`.
pub fn start(
    config: &RunConfig,
    dir: &Path,
    cache: &Path,
    threads: usize,
    settings: LoopSettings,
) -> Result<Prepared> {
    let started = Instant::now();
    let centroids = centroids(config, cache, threads)?;
    let run_dir = RunDir::create(dir, config, &centroids)?;
    let engine = MapElites::new(config.engine.clone(), centroids, config.task.genome_len());
    let start = Start {
        run_dir,
        engine,
        in_flight: Vec::new(),
        fingerprint: fingerprint::this_build()?,
    };
    Prepared::new(config.clone(), start, settings, started)
}

/// Prepares the run in `dir` to continue from its newest good checkpoint that fits it, or from
/// the beginning when it has none (a run killed before its first one, as a job requeued in its
/// first minutes is). A `budget` above the run's extends it: the change is recorded in
/// changes.tsv, and the run ends where one started with that budget would.
pub fn reopen(dir: &Path, budget: Option<u64>, settings: LoopSettings) -> Result<Prepared> {
    let started = Instant::now();
    let mut config = RunConfig::load(&dir.join("config.toml"))?;
    let mut target = config.clone();
    if let Some(budget) = budget {
        target.engine.budget = budget;
    }
    let (centroids, centroids_hash) = RunDir::centroids(dir, &config)?;
    let centroids = Arc::new(centroids);
    let config_hashes = RunDir::config_hashes(dir)?;
    let fingerprint = fingerprint::this_build()?;
    let found = checkpoint::load_latest(dir, |c| continues_exactly(c, &target))?;
    let (mut engine, in_flight, log_lines) = match found {
        Some((checkpoint, path)) => {
            if !config_hashes.contains(&checkpoint.config_hash) {
                bail!("{} was written for another config than {}/config.toml: restore that file or start a new run", path.display(), dir.display());
            }
            if checkpoint.centroids_hash != centroids_hash {
                bail!("{} was written for other centroids than the run directory's centroid file: restore that file or start a new run", path.display());
            }
            if checkpoint.fingerprint != fingerprint {
                bail!(
                    "{} was written by a build with simulator fingerprint {}, this one is \
                     {fingerprint}: resume with the build that started the run",
                    path.display(),
                    checkpoint.fingerprint
                );
            }
            let engine = MapElites::from_bytes(config.engine.clone(), &checkpoint.engine)
                .with_context(|| format!("cannot restore the engine from {}", path.display()))?;
            if engine.archive().niches() != centroids.len() {
                bail!(
                    "{} holds an archive of {} niches but the centroid file has {}",
                    path.display(),
                    engine.archive().niches(),
                    centroids.len()
                );
            }
            tracing::info!(checkpoint = %path.display(), generation = checkpoint.generation, evaluations = engine.evaluations(), "resuming");
            (engine, checkpoint.in_flight, checkpoint.log_lines)
        }
        None => {
            tracing::warn!(
                "{} has no checkpoint to continue from: the run starts again from the \
                 beginning with its config.toml (it ends as it would have)",
                dir.display()
            );
            let engine = MapElites::new(config.engine.clone(), centroids, config.task.genome_len());
            (engine, Vec::new(), 0)
        }
    };
    if let Some(budget) = budget {
        config = RunDir::extend_budget(dir, &config, budget, engine.evaluations())?;
        tracing::info!(budget, "budget extended (recorded in changes.tsv)");
    }
    engine.config = config.engine.clone();
    let start = Start {
        run_dir: RunDir::open(dir, centroids_hash, log_lines)?,
        engine,
        in_flight,
        fingerprint,
    };
    Prepared::new(config, start, settings, started)
}

/// Whether continuing from `c` breeds exactly what a run of `config` from its start breeds. A
/// checkpoint after g generations holds those in flight then (a run ending earlier holds
/// fewer); of the ones `config` would have, only the newest was bred from the archive as it is
/// at g (breeding it now is the same), the older ones earlier. So a pipelined run that ended at
/// a smaller budget continues from its checkpoint before the end, not from the end.
fn continues_exactly(c: &checkpoint::Checkpoint, config: &RunConfig) -> Result<(), String> {
    let depth = config.scheduling.depth() as u64;
    let wanted = depth.min(
        config
            .engine
            .total_generations()
            .saturating_sub(c.generation),
    );
    let held = c.in_flight.len() as u64;
    if held == wanted || held + 1 == depth && wanted == depth {
        return Ok(());
    }
    Err(format!(
        "it holds {held} generations in flight where this run continues with {wanted} \
         (it was written at the end of a smaller budget)"
    ))
}
