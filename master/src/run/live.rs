//! The map being built, shared with its readers without copying it: the run loop takes the write
//! lock only to breed or insert a generation, and the archive service and the HTTP endpoints
//! read under the read lock, so they always see whole generations and never a copy of 40,000
//! genomes per generation.

use gaitmap_common::qd::engine::MapElites;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::{RwLock, RwLockReadGuard, RwLockWriteGuard};

/// The engine of the run (or a finished map being served), and whether the run is over.
pub struct LiveMap {
    engine: RwLock<MapElites>,
    finished: AtomicBool,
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
    /// Shares `engine`; `finished` for a map that will not change.
    pub fn new(engine: MapElites, finished: bool) -> LiveMap {
        LiveMap {
            engine: RwLock::new(engine),
            finished: AtomicBool::new(finished),
        }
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
