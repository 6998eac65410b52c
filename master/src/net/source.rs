//! What the archive service and the HTTP endpoints read: the map of a run in progress, shared
//! with its loop, or a finished map loaded from a file, which `serve` owns outright. A reader
//! sees whole generations; a map file does not record how many evaluations built it, so those
//! counts are absent rather than made up.

use crate::run::live::{CheckpointNote, LiveMap, MapView, ProgressPoint};
use gaitmap_common::qd::archive::Archive;
use std::sync::Arc;

/// The map the services read.
#[derive(Clone)]
pub enum MapSource {
    /// A run's map, growing while its loop inserts generations.
    Run(Arc<LiveMap>),
    /// A finished map loaded from a file.
    File(Arc<Archive>),
}

/// One look at the map, held until dropped (a run's loop waits for it to insert).
pub struct MapRead<'a> {
    held: Held<'a>,
}

enum Held<'a> {
    Run(MapView<'a>),
    File(&'a Archive),
}

impl MapSource {
    /// The map as it is now.
    pub fn read(&self) -> MapRead<'_> {
        MapRead {
            held: match self {
                MapSource::Run(map) => Held::Run(map.read()),
                MapSource::File(archive) => Held::File(archive),
            },
        }
    }

    /// The run's progress in this session, at most `points` of it; none for a map file.
    pub fn progress(&self, points: usize) -> Vec<ProgressPoint> {
        match self {
            MapSource::Run(map) => map.progress(points),
            MapSource::File(_) => Vec::new(),
        }
    }

    /// The run's last checkpoint in this session; none for a map file.
    pub fn last_checkpoint(&self) -> Option<CheckpointNote> {
        match self {
            MapSource::Run(map) => map.last_checkpoint(),
            MapSource::File(_) => None,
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
