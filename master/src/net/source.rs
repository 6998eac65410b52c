//! What the archive service and the HTTP endpoints read: the map of a run in progress, shared
//! with its loop, or a finished map loaded from a file, which `serve` owns outright. A reader
//! sees whole generations; a map file does not record how many evaluations built it, so those
//! counts are absent rather than made up (its run directory's log.dat, when beside it, gives
//! its curves).

use crate::run::live::{thin, CheckpointNote, LiveMap, MapView, ProgressPoint};
use gaitmap_common::qd::archive::Archive;
use std::path::PathBuf;
use std::sync::Arc;

/// A finished map served from a file, with what its run directory says about it.
pub struct ServedMap {
    /// The map.
    pub archive: Archive,
    /// The map file as given, and the centroid file that numbered a text map (the page shows
    /// the commands that replay a niche of it).
    pub file: PathBuf,
    /// The centroid file, for a text map.
    pub centroids: Option<PathBuf>,
    /// Seconds of walking per evaluation, when performances are metres (a hexapod map).
    pub duration: Option<f64>,
    /// The curves of the run that built it, from its log.dat (empty without one).
    pub progress: Vec<ProgressPoint>,
}

/// The map the services read.
#[derive(Clone)]
pub enum MapToServe {
    /// A run's map, growing while its loop inserts generations.
    Run(Arc<LiveMap>),
    /// A finished map loaded from a file.
    File(Arc<ServedMap>),
}

/// One look at the map, held until dropped (a run's loop waits for it to insert).
pub struct MapRead<'a> {
    held: Held<'a>,
}

enum Held<'a> {
    Run(MapView<'a>),
    File(&'a Archive),
}

impl MapToServe {
    /// The map as it is now.
    pub fn read(&self) -> MapRead<'_> {
        MapRead {
            held: match self {
                MapToServe::Run(map) => Held::Run(map.read()),
                MapToServe::File(served) => Held::File(&served.archive),
            },
        }
    }

    /// The run's progress in this session, or a map file's from its log.dat, at most `points`
    /// of it.
    pub fn progress(&self, points: usize) -> Vec<ProgressPoint> {
        match self {
            MapToServe::Run(map) => map.progress(points),
            MapToServe::File(served) => thin(&served.progress, points),
        }
    }

    /// The served map file, if the map is one.
    pub fn served(&self) -> Option<&ServedMap> {
        match self {
            MapToServe::Run(_) => None,
            MapToServe::File(served) => Some(served),
        }
    }

    /// The run's last checkpoint in this session; none for a map file.
    pub fn last_checkpoint(&self) -> Option<CheckpointNote> {
        match self {
            MapToServe::Run(map) => map.last_checkpoint(),
            MapToServe::File(_) => None,
        }
    }
}

impl MapRead<'_> {
    /// The archive.
    pub fn archive(&self) -> &Archive {
        match &self.held {
            Held::Run(view) => view.archive(),
            Held::File(archive) => archive,
        }
    }

    /// Evaluations inserted so far (unknown for a map file).
    pub fn evaluations(&self) -> Option<u64> {
        match &self.held {
            Held::Run(view) => Some(view.evaluations()),
            Held::File(_) => None,
        }
    }

    /// Generations inserted so far (unknown for a map file).
    pub fn generation(&self) -> Option<u64> {
        match &self.held {
            Held::Run(view) => Some(view.generation()),
            Held::File(_) => None,
        }
    }

    /// Whether the map will not change again.
    pub fn finished(&self) -> bool {
        match &self.held {
            Held::Run(view) => view.finished,
            Held::File(_) => true,
        }
    }
}
