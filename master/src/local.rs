//! A map-building run: the CVT (from the cache or computed), the engine, and workers, in-process
//! threads and/or remote gRPC workers, all through the coordinator; a progress bar on a terminal
//! and log lines otherwise.

use crate::config::RunConfig;
use crate::coordinator::{local_worker, Coordinator};
use crate::run_dir::RunDir;
use crate::server;
use anyhow::Result;
use gaitmap_common::cvt::{Centroids, CvtProgress};
use gaitmap_common::engine::MapElites;
use gaitmap_common::sim::{SimSettings, Simulator};
use indicatif::{ProgressBar, ProgressStyle};
use std::io::IsTerminal;
use std::path::Path;
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Shows a CVT computation's progress: a bar on a terminal, log lines otherwise.
pub struct CvtReporter {
    bar: ProgressBar,
}

impl CvtReporter {
    /// A reporter for seeding `k` centres and then iterating.
    pub fn new(k: usize) -> CvtReporter {
        CvtReporter {
            bar: progress_bar(k as u64, "centres seeded"),
        }
    }

    /// Shows one progress event.
    pub fn report(&self, progress: CvtProgress) {
        match progress {
            CvtProgress::Seeding { done, .. } => self.bar.set_position(done as u64),
            CvtProgress::Iteration {
                iteration,
                shift,
                tolerance,
            } if self.bar.is_hidden() => {
                tracing::info!(iteration, shift, tolerance, "CVT Lloyd iteration")
            }
            CvtProgress::Iteration {
                iteration,
                shift,
                tolerance,
            } => self.bar.set_message(format!(
                "Lloyd iteration {iteration}: shift {shift:.2e} (stop at {tolerance:.2e})"
            )),
        }
    }

    /// Removes the bar.
    pub fn finish(&self) {
        self.bar.finish_and_clear();
    }
}

/// The CVT of `config`, from `cache` when it was computed before.
pub fn centroids(config: &RunConfig, cache: &Path, threads: usize) -> Result<Arc<Centroids>> {
    let reporter = CvtReporter::new(config.niches);
    let centroids = Centroids::cached(config.cvt(), cache, threads, &mut |p| reporter.report(p))?;
    reporter.finish();
    Ok(Arc::new(centroids))
}

/// How the generations get evaluated.
pub struct Workers {
    /// Evaluation threads inside the master.
    pub local: usize,
    /// Serve the evaluation service here for remote workers.
    pub listen: Option<std::net::SocketAddr>,
    /// How long a lease lasts without a heartbeat.
    pub lease_time: Duration,
}

/// Evaluations per chunk (the paper's scheme: 10 genomes per worker request).
pub const CHUNK_SIZE: usize = 10;

/// Runs `config` to the end in `dir`, returning the summary written there.
pub fn run(
    config: &RunConfig,
    dir: &Path,
    cache: &Path,
    threads: usize,
    workers: Workers,
) -> Result<serde_json::Value> {
    let started = Instant::now();
    let centroids = centroids(config, cache, threads)?;
    let evaluator = config.task.evaluator(config.duration, 1)?;
    let fingerprint = Simulator::new(SimSettings::default())?
        .fingerprint()
        .to_string();
    let genome_len = config.task.genome_len();
    let coordinator = Arc::new(Coordinator::new(
        genome_len,
        config.task.descriptor_dim(),
        CHUNK_SIZE,
        workers.lease_time,
        fingerprint,
    ));
    let mut run_dir = RunDir::create(dir, config, &centroids)?;
    let mut engine = MapElites::new(config.engine.clone(), centroids, genome_len);
    let server = match workers.listen {
        Some(addr) => Some(server::spawn(
            addr,
            coordinator.clone(),
            config.task,
            config.duration,
        )?),
        None => None,
    };
    tracing::info!(dir = %dir.display(), niches = config.niches, budget = config.engine.budget, local_workers = workers.local, listen = ?workers.listen, "map build started");

    let total = config.engine.total_evaluations();
    let bar = progress_bar(total, "evaluations");
    let mut last_line = Instant::now();
    let outcome: Result<()> = std::thread::scope(|scope| {
        for i in 0..workers.local {
            let (coordinator, evaluator) = (&coordinator, &evaluator);
            scope.spawn(move || {
                local_worker(coordinator, evaluator.as_ref(), &format!("local-{i}"))
            });
        }
        let result = (|| {
            while !engine.is_done() {
                let Some(report) = coordinator.run_generation(&mut engine, &|| false) else {
                    break;
                };
                run_dir.log(&report.log_line())?;
                if report.dump_due {
                    run_dir.dump(engine.archive(), report.evaluations)?;
                }
                let s = &report.stats;
                bar.set_position(report.evaluations);
                bar.set_message(format!("{} elites, best {:.3}", s.size, s.max));
                if bar.is_hidden() && last_line.elapsed() > Duration::from_secs(10) {
                    last_line = Instant::now();
                    tracing::info!(
                        evaluations = report.evaluations,
                        elites = s.size,
                        max = s.max,
                        mean = s.mean,
                        "generation"
                    );
                }
            }
            Ok(())
        })();
        coordinator.finish();
        result
    });
    outcome?;
    bar.finish_and_clear();
    if let Some(server) = server {
        server.shutdown_after(coordinator.lease_time.min(Duration::from_secs(2)));
    }
    let final_dump = run_dir.dump(engine.archive(), engine.evaluations())?;
    let wall = started.elapsed().as_secs_f64();
    let s = engine.archive().stats();
    let summary = serde_json::json!({
        "evaluations": engine.evaluations(),
        "generations": engine.generation(),
        "niches": config.niches,
        "elites": s.size,
        "coverage": s.size as f64 / config.niches as f64,
        "max_performance": s.max,
        "mean_performance": s.mean,
        "qd_score": s.qd_score,
        "wall_seconds": wall,
        "evaluations_per_second": engine.evaluations() as f64 / wall,
        "local_workers": workers.local,
        "rejected_results": coordinator.rejected(),
        "final_archive": final_dump.file_name().map(|n| n.to_string_lossy().into_owned()),
    });
    run_dir.summary(&summary)?;
    Ok(summary)
}

/// A bar on an interactive terminal, hidden otherwise (log lines take over).
fn progress_bar(len: u64, what: &str) -> ProgressBar {
    if !std::io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::new(len);
    let template =
        format!("{{elapsed_precise}} [{{bar:30}}] {{pos}}/{{len}} {what} (eta {{eta}}) {{msg}}");
    bar.set_style(
        ProgressStyle::with_template(&template)
            .expect("valid template")
            .progress_chars("=> "),
    );
    bar
}
