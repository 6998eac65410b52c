//! The map being built, shared with its readers without copying it: the run loop takes the write
//! lock only to breed or insert a generation, and the archive service and the HTTP endpoints
//! read under the read lock, so they always see whole generations and never a copy of 40,000
//! genomes per generation. Beside it, a small journal of the session (the progress after each
//! generation, the last checkpoint) for the status page.

use gaitmap_common::qd::archive::ArchiveStats;
use gaitmap_common::qd::engine::MapElites;
use serde::Serialize;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{Mutex, RwLock, RwLockReadGuard, RwLockWriteGuard};
use std::time::SystemTime;

/// The engine of the run, whether the run is over, and what the run has done in this session
/// (for the status page).
pub struct LiveMap {
    engine: RwLock<MapElites>,
    finished: AtomicBool,
    journal: Mutex<Journal>,
}

/// The archive after one generation: a point of the progress curves.
#[derive(Clone, Copy, Debug, PartialEq, Serialize)]
pub struct ProgressPoint {
    /// Evaluations so far.
    pub evaluations: u64,
    /// Filled niches.
    pub elites: usize,
    /// Best performance.
    pub max: f64,
    /// Mean performance.
    pub mean: f64,
    /// Sum of the performances.
    pub qd_score: f64,
}

/// At most `points` of `all`, evenly thinned, the last kept: what a progress chart draws.
pub fn thin(all: &[ProgressPoint], points: usize) -> Vec<ProgressPoint> {
    let step = all.len().div_ceil(points.max(1)).max(1);
    let mut thinned: Vec<ProgressPoint> = all.iter().step_by(step).copied().collect();
    if let Some(last) = all.last() {
        if thinned.last() != Some(last) {
            thinned.push(*last);
        }
    }
    thinned
}

/// The last checkpoint written.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CheckpointNote {
    /// Its file name in the run directory.
    pub file: String,
    /// Seconds since the Unix epoch when it was written.
    pub unix_seconds: u64,
}

/// What the run loop tells its readers besides the map itself.
#[derive(Default)]
struct Journal {
    progress: Vec<ProgressPoint>,
    last_checkpoint: Option<CheckpointNote>,
}

/// A reader's view: the map as it was after the latest generation, held until dropped.
pub struct MapView<'a> {
    engine: RwLockReadGuard<'a, MapElites>,
    /// Whether the run is over (the map will not change again).
    pub finished: bool,
}

impl std::ops::Deref for MapView<'_> {
    type Target = MapElites;
    fn deref(&self) -> &MapElites {
        &self.engine
    }
}

impl LiveMap {
    /// Shares `engine`, whose run is going on.
    pub fn new(engine: MapElites) -> LiveMap {
        LiveMap {
            engine: RwLock::new(engine),
            finished: AtomicBool::new(false),
            journal: Mutex::new(Journal::default()),
        }
    }

    fn journal(&self) -> std::sync::MutexGuard<'_, Journal> {
        self.journal.lock().unwrap_or_else(|p| p.into_inner())
    }

    /// Notes the archive after a generation.
    pub fn record_generation(&self, evaluations: u64, stats: &ArchiveStats) {
        self.journal().progress.push(ProgressPoint {
            evaluations,
            elites: stats.size,
            max: stats.max,
            mean: stats.mean,
            qd_score: stats.qd_score,
        });
    }

    /// Notes a checkpoint written to `file`.
    pub fn record_checkpoint(&self, file: &std::path::Path) {
        self.journal().last_checkpoint = Some(CheckpointNote {
            file: file
                .file_name()
                .map(|n| n.to_string_lossy().into_owned())
                .unwrap_or_default(),
            unix_seconds: SystemTime::now()
                .duration_since(SystemTime::UNIX_EPOCH)
                .map_or(0, |d| d.as_secs()),
        });
    }

    /// The progress of this session, at most `points` of it (evenly thinned, the last kept).
    pub fn progress(&self, points: usize) -> Vec<ProgressPoint> {
        thin(&self.journal().progress, points)
    }

    /// The last checkpoint of this session.
    pub fn last_checkpoint(&self) -> Option<CheckpointNote> {
        self.journal().last_checkpoint.clone()
    }

    /// The map for reading (blocks while a generation is being bred or inserted).
    pub fn read(&self) -> MapView<'_> {
        MapView {
            engine: self.engine.read().unwrap_or_else(|p| p.into_inner()),
            finished: self.finished.load(Ordering::SeqCst),
        }
    }

    /// The engine, for the run loop.
    pub fn write(&self) -> RwLockWriteGuard<'_, MapElites> {
        self.engine.write().unwrap_or_else(|p| p.into_inner())
    }

    /// Marks the map final.
    pub fn finish(&self) {
        self.finished.store(true, Ordering::SeqCst);
    }
}
