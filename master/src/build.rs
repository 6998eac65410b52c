//! A map-building run: the CVT (from the cache or computed), the engine, and workers, in-process
//! threads and/or remote gRPC workers, all through the coordinator; a progress bar on a terminal
//! and log lines otherwise.

use crate::checkpoint::{self, Checkpoint};
use crate::config::RunConfig;
use crate::coordinator::{local_worker, Coordinator};
use crate::http;
use crate::live::LiveMap;
use crate::run_dir::RunDir;
use crate::server;
use anyhow::{bail, Context, Result};
use gaitmap_common::cvt::{Centroids, CvtProgress};
use gaitmap_common::engine::MapElites;
use gaitmap_common::sim::{SimSettings, Simulator};
use indicatif::{ProgressBar, ProgressStyle};
use std::collections::VecDeque;
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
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

/// How the generations get evaluated and saved.
pub struct Workers {
    /// Evaluation threads inside the master.
    pub local: usize,
    /// Serve the evaluation service here for remote workers.
    pub listen: Option<std::net::SocketAddr>,
    /// Serve /metrics and /status here.
    pub http: Option<std::net::SocketAddr>,
    /// How long a lease lasts without a heartbeat.
    pub lease_time: Duration,
    /// A checkpoint is written at the first generation boundary this long after the last one.
    pub checkpoint_every: Duration,
    /// The token and TLS identity remote workers and clients meet.
    pub access: server::Access,
}

/// Evaluations per chunk (the paper's scheme: 10 genomes per worker request).
pub const CHUNK_SIZE: usize = 10;

/// How a run ended.
pub enum Outcome {
    /// The budget is spent; the summary was written.
    Finished(serde_json::Value),
    /// Stopped by a signal after writing this checkpoint.
    Interrupted(PathBuf),
}

/// Starts a fresh run of `config` in `dir`.
pub fn run(
    config: &RunConfig,
    dir: &Path,
    cache: &Path,
    threads: usize,
    workers: Workers,
    stop: &AtomicBool,
) -> Result<Outcome> {
    let started = Instant::now();
    let centroids = centroids(config, cache, threads)?;
    let run_dir = RunDir::create(dir, config, &centroids)?;
    let engine = MapElites::new(config.engine.clone(), centroids, config.task.genome_len());
    let start = Start {
        run_dir,
        engine,
        in_flight: Vec::new(),
        fingerprint: fingerprint()?,
    };
    drive(config, start, workers, stop, started)
}

/// Continues the run in `dir` from its newest good checkpoint.
pub fn resume(dir: &Path, workers: Workers, stop: &AtomicBool) -> Result<Outcome> {
    let started = Instant::now();
    let config = RunConfig::load(&dir.join("config.toml"))?;
    let (checkpoint, path) = checkpoint::load_latest(dir)?;
    let (run_dir, centroids) = RunDir::open(dir, &config, checkpoint.log_lines)?;
    if checkpoint.config_hash != run_dir.config_hash {
        bail!("{} was written for another config than {}/config.toml: restore that file or start a new run", path.display(), dir.display());
    }
    if checkpoint.centroids_hash != run_dir.centroids_hash {
        bail!("{} was written for other centroids than the run directory's centroid file: restore that file or start a new run", path.display());
    }
    let fingerprint = fingerprint()?;
    if checkpoint.fingerprint != fingerprint {
        bail!(
            "{} was written by a build with simulator fingerprint {}, this one is {fingerprint}: \
             resume with the build that started the run",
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
    let start = Start {
        run_dir,
        engine,
        in_flight: checkpoint.in_flight,
        fingerprint,
    };
    drive(&config, start, workers, stop, started)
}

/// The fingerprint every worker of this build reports.
fn fingerprint() -> Result<String> {
    Ok(Simulator::new(SimSettings::default())?
        .fingerprint()
        .to_string())
}

/// Where a run starts from: a fresh engine or a checkpoint's.
struct Start {
    run_dir: RunDir,
    engine: MapElites,
    /// The genomes of the generations bred but not inserted when the checkpoint was taken.
    in_flight: Vec<Vec<f64>>,
    /// This build's simulator fingerprint (a 1-s reference simulation: computed once).
    fingerprint: String,
}

/// Runs generations until the budget is spent or `stop` is raised.
fn drive(
    config: &RunConfig,
    start: Start,
    workers: Workers,
    stop: &AtomicBool,
    started: Instant,
) -> Result<Outcome> {
    let Start {
        mut run_dir,
        engine,
        in_flight,
        fingerprint,
    } = start;
    let evaluations_at_start = engine.evaluations();
    let centroids = engine.archive().centroids().clone();
    let first_generation = engine.generation();
    let map = Arc::new(LiveMap::new(engine, false));
    let evaluator = config.task.evaluator(config.duration, 1)?;
    let genome_len = config.task.genome_len();
    let coordinator = Arc::new(Coordinator::new(
        genome_len,
        config.task.descriptor_dim(),
        CHUNK_SIZE,
        workers.lease_time,
        fingerprint.clone(),
    ));
    if let Some(addr) = workers.http {
        http::spawn(
            addr,
            http::Sources {
                map: map.clone(),
                coordinator: coordinator.clone(),
                evaluations_at_start,
                started: Instant::now(),
                total_evaluations: config.engine.total_evaluations(),
            },
        )?;
    }
    let server = match workers.listen {
        Some(addr) => Some(server::spawn(
            addr,
            Some(server::Evaluation {
                coordinator: coordinator.clone(),
                task: config.task,
                duration: config.duration,
                centroids: centroids.clone(),
            }),
            workers.access.clone(),
            map.clone(),
            config.to_toml(),
        )?),
        None => None,
    };
    if let Some(warning) = config.dump_warning() {
        tracing::warn!("{warning}");
    }
    tracing::info!(dir = %run_dir.path.display(), niches = config.niches, budget = config.engine.budget, local_workers = workers.local, listen = ?workers.listen, "map build running");

    let bar = progress_bar(config.engine.total_evaluations(), "evaluations");
    bar.set_position(evaluations_at_start);
    let mut last_line = Instant::now();
    let mut last_checkpoint = Instant::now();
    let save = |run_dir: &RunDir, engine: &MapElites, queue: &VecDeque<Vec<f64>>| {
        checkpoint::write(
            &run_dir.path,
            &Checkpoint {
                generation: engine.generation(),
                config_hash: run_dir.config_hash,
                centroids_hash: run_dir.centroids_hash,
                fingerprint: fingerprint.clone(),
                log_lines: run_dir.log_lines,
                engine: engine.to_bytes(),
                in_flight: queue.iter().cloned().collect(),
            },
        )
    };
    // Bred generations not yet inserted, oldest first; generation ids follow the insert count.
    let mut queue: VecDeque<Vec<f64>> = in_flight.into();
    for (i, genomes) in queue.iter().enumerate() {
        coordinator.dispatch(first_generation + i as u64, genomes.clone());
    }
    let depth = config.scheduling.depth();
    let total_generations = config.engine.total_generations();
    let stopping = || stop.load(Ordering::SeqCst);
    let outcome: Result<Option<PathBuf>> = std::thread::scope(|scope| {
        for i in 0..workers.local {
            let (coordinator, evaluator, centroids) = (&coordinator, &evaluator, &centroids);
            scope.spawn(move || {
                local_worker(
                    coordinator,
                    evaluator.as_ref(),
                    centroids,
                    &format!("local-{i}"),
                )
            });
        }
        let result = (|| {
            loop {
                // Keep `depth` generations in flight: breeding generation g + depth happens
                // right after g is inserted, so the order of breeding is fixed.
                {
                    let mut engine = map.write();
                    while queue.len() < depth
                        && engine.generation() + (queue.len() as u64) < total_generations
                    {
                        let genomes = engine.breed();
                        let generation = engine.generation() + queue.len() as u64;
                        coordinator.dispatch(generation, genomes.clone());
                        queue.push_back(genomes);
                    }
                }
                if queue.is_empty() {
                    return Ok(None);
                }
                if stopping() {
                    return save(&run_dir, &map.read(), &queue).map(Some);
                }
                let Some(results) = coordinator.next_complete(&stopping) else {
                    return save(&run_dir, &map.read(), &queue).map(Some);
                };
                let genomes = queue.pop_front().expect("a generation was in flight");
                let report = map.write().insert(&genomes, &results);
                run_dir.log(&report.log_line())?;
                let view = map.read();
                if report.dump_due {
                    run_dir.dump(view.archive(), report.evaluations)?;
                }
                if last_checkpoint.elapsed() >= workers.checkpoint_every {
                    save(&run_dir, &view, &queue)?;
                    last_checkpoint = Instant::now();
                }
                drop(view);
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
        })();
        map.finish();
        coordinator.finish();
        result
    });
    bar.finish_and_clear();
    if let Some(path) = outcome? {
        return Ok(Outcome::Interrupted(path));
    }
    if let Some(server) = server {
        server.shutdown_after(coordinator.lease_time.min(Duration::from_secs(2)));
    }
    let engine = map.read();
    let final_dump = run_dir.dump(engine.archive(), engine.evaluations())?;
    save(&run_dir, &engine, &VecDeque::new())?;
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
        "wall_seconds_this_session": wall,
        "evaluations_per_second": engine.evaluations() as f64 / wall,
        "local_workers": workers.local,
        "scheduling": config.scheduling,
        "rejected_results": coordinator.rejected(),
        "final_archive": final_dump.file_name().map(|n| n.to_string_lossy().into_owned()),
    });
    run_dir.summary(&summary)?;
    Ok(Outcome::Finished(summary))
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
