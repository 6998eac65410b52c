//! The generation loop of a run: keep the scheduling's number of generations in flight, take
//! the oldest back when it is complete, insert it, log, dump and checkpoint; then the final
//! dump and the summary. The in-process workers run beside it; it knows no network: whoever
//! starts a run puts the services around its map and coordinator (the launch module).

use super::checkpoint;
use super::directory::RunDir;
use super::live::LiveMap;
use super::progress::GenerationProgress;
use crate::coordinator::{local_worker, Coordinator};
use crate::dispatch::CHUNK_SIZE;
use crate::work::{MapOffspring, MapTask};
use anyhow::Result;
use gaitmap_common::qd::engine::{Evaluator, Inserted, MapElites};
use gaitmap_rundir::config::RunConfig;
use gaitmap_rundir::progress::ProgressRecord;
use gaitmap_rundir::summary::Summary;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// How the loop evaluates and saves: in-process workers, leases, checkpoints.
pub struct LoopSettings {
    /// Evaluation threads inside the master.
    pub local: usize,
    /// How long a lease lasts without a heartbeat.
    pub lease_time: Duration,
    /// A checkpoint is written at the first generation boundary this long after the last one.
    pub checkpoint_every: Duration,
}

/// How a run ended.
pub enum Outcome {
    /// The budget is spent; the summary was written.
    Finished(Summary),
    /// Stopped by a signal after writing the map so far (the archive) and a checkpoint.
    Interrupted {
        /// The archive of every generation inserted before the stop.
        archive: PathBuf,
        /// The checkpoint a resume continues from.
        checkpoint: PathBuf,
    },
}

/// Where a run starts from: a fresh engine or a checkpoint's.
pub(super) struct Start {
    pub(super) run_dir: RunDir,
    pub(super) engine: MapElites,
    /// The genomes of the generations bred but not inserted when the checkpoint was taken.
    pub(super) in_flight: Vec<Vec<f64>>,
    /// This build's simulator fingerprint (a 1-s reference simulation: computed once).
    pub(super) fingerprint: String,
}

/// A run ready to go: its map and coordinator exist (services may be put around them) and the
/// generations a checkpoint left in flight are out again.
pub struct Prepared {
    /// The run's config.
    pub config: RunConfig,
    run_dir: RunDir,
    map: Arc<LiveMap>,
    coordinator: Arc<Coordinator<MapOffspring>>,
    evaluator: Box<dyn Evaluator + Send>,
    fingerprint: String,
    evaluations_at_start: u64,
    settings: LoopSettings,
    started: Instant,
}

impl Prepared {
    /// Builds the map and the coordinator of `start` and puts its in-flight generations out.
    pub(super) fn new(
        config: RunConfig,
        start: Start,
        settings: LoopSettings,
        started: Instant,
    ) -> Result<Prepared> {
        let Start {
            run_dir,
            engine,
            in_flight,
            fingerprint,
        } = start;
        let evaluations_at_start = engine.evaluations();
        let first_generation = engine.generation();
        let centroids = engine.archive().centroids().clone();
        let map = Arc::new(LiveMap::new(engine));
        let evaluator = config.task.evaluator(config.duration, 1)?;
        let coordinator = Arc::new(Coordinator::new(
            config.task.genome_len(),
            Arc::new(MapOffspring::new(
                centroids,
                MapTask {
                    task: config.task,
                    duration: config.duration,
                },
            )),
            CHUNK_SIZE,
            settings.lease_time,
            fingerprint.clone(),
        ));
        // The generations a checkpoint left in flight go out first, under the numbers they had.
        for (i, genomes) in in_flight.into_iter().enumerate() {
            coordinator.dispatch(first_generation + i as u64, genomes);
        }
        Ok(Prepared {
            config,
            run_dir,
            map,
            coordinator,
            evaluator,
            fingerprint,
            evaluations_at_start,
            settings,
            started,
        })
    }

    /// The map as it grows, for readers.
    pub fn map(&self) -> &Arc<LiveMap> {
        &self.map
    }

    /// The coordinator every worker leases from.
    pub fn coordinator(&self) -> &Arc<Coordinator<MapOffspring>> {
        &self.coordinator
    }

    /// Evaluations done before this session.
    pub fn evaluations_at_start(&self) -> u64 {
        self.evaluations_at_start
    }

    /// Runs generations until the budget is spent or `stop` is raised.
    pub fn drive(mut self, stop: &AtomicBool) -> Result<Outcome> {
        let (map, coordinator, settings) = (&self.map, &self.coordinator, &self.settings);
        let config = &self.config;
        for warning in config.warnings() {
            tracing::warn!("{warning}");
        }
        tracing::info!(dir = %self.run_dir.path.display(), niches = config.niches, budget = config.engine.budget, local_workers = settings.local, "map build running");
        let mut progress =
            GenerationProgress::new(config.engine.total_evaluations(), self.evaluations_at_start);
        let mut loop_state = Loop {
            config,
            session_started: unix_seconds(),
            local_workers: settings.local,
            run_dir: &mut self.run_dir,
            map,
            coordinator,
            fingerprint: &self.fingerprint,
            progress: &mut progress,
            checkpoint_every: settings.checkpoint_every,
            stop,
        };
        let outcome: Result<Option<(PathBuf, PathBuf)>> = std::thread::scope(|scope| {
            for i in 0..settings.local {
                let evaluator = &self.evaluator;
                scope.spawn(move || {
                    local_worker(coordinator, evaluator.as_ref(), &format!("local-{i}"))
                });
            }
            let result = loop_state.run();
            map.finish();
            coordinator.finish();
            result
        });
        progress.finish();
        if let Some((archive, checkpoint)) = outcome? {
            return Ok(Outcome::Interrupted {
                archive,
                checkpoint,
            });
        }
        let engine = map.read();
        let final_dump = self.run_dir.dump(engine.archive(), engine.evaluations())?;
        checkpoint::save(&self.run_dir, &engine, Vec::new(), &self.fingerprint)?;
        let wall = self.started.elapsed().as_secs_f64();
        let s = engine.archive().stats();
        let summary = Summary {
            evaluations: engine.evaluations(),
            generations: engine.generation(),
            niches: config.niches,
            elites: s.size,
            coverage: s.size as f64 / config.niches as f64,
            max_performance: s.max,
            mean_performance: s.mean,
            qd_score: s.qd_score,
            wall_seconds_this_session: wall,
            evaluations_per_second: (engine.evaluations() - self.evaluations_at_start) as f64
                / wall,
            local_workers: settings.local,
            scheduling: config.scheduling,
            rejected_results: coordinator.rejected(),
            final_archive: final_dump
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default(),
        };
        self.run_dir.summary(&summary)?;
        Ok(Outcome::Finished(summary))
    }
}

/// What the loop reads and writes while generations go round.
struct Loop<'a> {
    config: &'a RunConfig,
    /// When this session started, in Unix seconds (its progress records carry it).
    session_started: f64,
    local_workers: usize,
    run_dir: &'a mut RunDir,
    map: &'a LiveMap,
    coordinator: &'a Coordinator<MapOffspring>,
    fingerprint: &'a str,
    progress: &'a mut GenerationProgress,
    checkpoint_every: Duration,
    stop: &'a AtomicBool,
}

impl Loop<'_> {
    /// Breeds, waits and inserts until the budget is spent (None) or a stop is requested (the
    /// archive and the checkpoint written then).
    fn run(&mut self) -> Result<Option<(PathBuf, PathBuf)>> {
        let depth = self.config.scheduling.depth();
        let total_generations = self.config.engine.total_generations();
        let stopping = || self.stop.load(Ordering::SeqCst);
        let mut last_checkpoint = Instant::now();
        let mut inserted = None;
        loop {
            // Keep `depth` generations in flight: breeding generation g + depth happens right
            // after g is inserted, so the order of breeding is fixed. The workers get it
            // before g's statistics, log line and any dump or checkpoint are made (breeding
            // leaves the archive as g left it): with one generation in flight they would
            // otherwise wait for all of that.
            self.breed(depth, total_generations);
            if let Some(inserted) = inserted.take() {
                self.record(inserted, &mut last_checkpoint)?;
            }
            if self.coordinator.in_flight() == 0 {
                return Ok(None);
            }
            if stopping() {
                return self.stop_here().map(Some);
            }
            let Some((_, genomes, results)) = self.coordinator.next_complete(&stopping) else {
                return self.stop_here().map(Some);
            };
            inserted = Some(self.map.write().insert(&genomes, &results));
        }
    }

    /// Logs an inserted generation, dumps the archive when due and checkpoints when one is
    /// due (a checkpoint comes after the log line it counts).
    fn record(&mut self, inserted: Inserted, last_checkpoint: &mut Instant) -> Result<()> {
        let view = self.map.read();
        let report = view.report(inserted);
        self.run_dir.log(&report.log_line())?;
        self.run_dir.progress(&ProgressRecord {
            session_started: self.session_started,
            generation: report.generation,
            evaluations: report.evaluations,
            elites: report.stats.size,
            random_phase: view.in_random_phase(),
            unix_seconds: unix_seconds(),
            process_cpu_seconds: process_cpu_seconds(),
            load_average: load_average(),
            local_workers: self.local_workers,
            workers: self.coordinator.worker_count(),
        })?;
        if report.dump_due {
            self.run_dir.dump(view.archive(), report.evaluations)?;
        }
        if last_checkpoint.elapsed() >= self.checkpoint_every {
            self.save(&view)?;
            *last_checkpoint = Instant::now();
        }
        drop(view);
        self.map
            .record_generation(report.evaluations, &report.stats);
        self.progress.generation(report.evaluations, &report.stats);
        Ok(())
    }

    /// Breeds generations until `depth` are in flight or the budget has them all.
    fn breed(&self, depth: usize, total_generations: u64) {
        let mut engine = self.map.write();
        loop {
            let in_flight = self.coordinator.in_flight() as u64;
            if in_flight >= depth as u64 || engine.generation() + in_flight >= total_generations {
                return;
            }
            let genomes = engine.breed();
            self.coordinator
                .dispatch(engine.generation() + in_flight, genomes);
        }
    }

    /// Leaves the map so far (a researcher who stops a run has it, as after a finished one)
    /// and a checkpoint to continue from.
    fn stop_here(&self) -> Result<(PathBuf, PathBuf)> {
        let engine = self.map.read();
        let archive = self.run_dir.dump(engine.archive(), engine.evaluations())?;
        Ok((archive, self.save(&engine)?))
    }

    /// A checkpoint of `engine` and the generations in flight.
    fn save(&self, engine: &MapElites) -> Result<PathBuf> {
        let path = checkpoint::save(
            self.run_dir,
            engine,
            self.coordinator.genomes_in_flight(),
            self.fingerprint,
        )?;
        self.map.record_checkpoint(&path);
        Ok(path)
    }
}

fn unix_seconds() -> f64 {
    std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0.0, |d| d.as_secs_f64())
}

/// The one-minute load average (Linux's /proc/loadavg), if the system says.
fn load_average() -> Option<f64> {
    std::fs::read_to_string("/proc/loadavg")
        .ok()?
        .split_whitespace()
        .next()?
        .parse()
        .ok()
}

/// User and system CPU seconds this process has used (0 where the system does not say).
fn process_cpu_seconds() -> f64 {
    let mut usage = std::mem::MaybeUninit::<libc::rusage>::zeroed();
    // SAFETY: getrusage fills the struct it is given; RUSAGE_SELF is always valid.
    if unsafe { libc::getrusage(libc::RUSAGE_SELF, usage.as_mut_ptr()) } != 0 {
        return 0.0;
    }
    // SAFETY: getrusage returned 0, so it filled the struct.
    let usage = unsafe { usage.assume_init() };
    let seconds = |t: libc::timeval| t.tv_sec as f64 + t.tv_usec as f64 * 1e-6;
    seconds(usage.ru_utime) + seconds(usage.ru_stime)
}

#[cfg(test)]
mod tests {
    use super::*;
    use gaitmap_rundir::config::{Preset, Scheduling, Task};

    #[test]
    fn the_next_generation_goes_out_before_the_last_one_is_logged_and_checkpointed() {
        let dir = std::env::temp_dir().join(format!("gaitmap-order-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        let mut config = RunConfig::preset(Preset::Quick);
        config.task = Task::Rastrigin;
        config.niches = 50;
        config.cvt_samples = 5_000;
        config.scheduling = Scheduling::Generational;
        config.engine.batch_size = 20;
        config.engine.budget = 60;
        let settings = LoopSettings {
            local: 1,
            lease_time: Duration::from_secs(10),
            checkpoint_every: Duration::ZERO,
        };
        let outcome = super::super::start(&config, &dir.join("run"), &dir.join("cvt"), 1, settings)
            .unwrap()
            .drive(&AtomicBool::new(false))
            .unwrap();
        assert!(matches!(outcome, Outcome::Finished(_)));
        // Three generations, a checkpoint after each one's log line: the one after the second
        // already holds the third, bred and sent out before the second was logged.
        let bytes = std::fs::read(dir.join("run/checkpoint-00000002.bin")).unwrap();
        let second = checkpoint::Checkpoint::from_bytes(&bytes).unwrap();
        assert_eq!(second.log_lines, 2);
        assert_eq!(second.in_flight.len(), 1);
        assert_eq!(second.in_flight[0].len(), 20 * config.task.genome_len());
        let log = std::fs::read_to_string(dir.join("run/log.dat")).unwrap();
        assert_eq!(log.lines().count(), 3);
        // One progress record per logged generation, in order, with the clocks running on.
        let progress = gaitmap_rundir::progress::load(&dir.join("run")).unwrap();
        let generations: Vec<(u64, u64)> = progress
            .iter()
            .map(|r| (r.generation, r.evaluations))
            .collect();
        assert_eq!(generations, [(1, 20), (2, 40), (3, 60)]);
        for pair in progress.windows(2) {
            assert!(pair[1].process_cpu_seconds >= pair[0].process_cpu_seconds);
            assert!(pair[1].unix_seconds >= pair[0].unix_seconds);
            assert_eq!(pair[1].session_started, pair[0].session_started);
        }
        assert!(progress
            .iter()
            .all(|r| r.local_workers == 1 && r.workers == 1));
        // 1 % of 50 niches: random genomes until a niche holds an elite.
        assert!(progress.iter().any(|r| !r.random_phase));
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
