//! What the archive service and the HTTP endpoints read: the map of a run in progress, shared
//! with its loop, or a finished map loaded from a file, which `serve` owns outright. A reader
//! sees whole generations; a map file does not record how many evaluations built it, so those
//! counts are absent rather than made up (its run directory's log.dat, when beside it, gives
//! its curves).

use crate::run::live::{thin, CheckpointNote, LiveMap, MapView, ProgressPoint};
use anyhow::{bail, Result};
use gaitmap_common::hexapod::genome::GENOME_LEN;
use gaitmap_common::hexapod::robot::LEG_COUNT;
use gaitmap_common::qd::archive::Archive;
use gaitmap_common::qd::cvt::Centroids;
use gaitmap_common::qd::map_file::MapFile;
use gaitmap_common::qd::quality::parse_log;
use gaitmap_rundir::config::{RunConfig, Task};
use std::path::{Path, PathBuf};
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

impl ServedMap {
    /// The map file `map` (numbered by `centroids` if it is a text map) with what the run
    /// directory it sits in says about it: the walk length from its config.toml (else the
    /// reference format's 5 s for a map of hexapod genomes), and the curves of its log.dat up to
    /// the map's own evaluations (archive_N.dat).
    pub fn open(map: &Path, centroids: Option<&Path>) -> Result<ServedMap> {
        let archive = load_map(map, centroids)?;
        let dir = map
            .parent()
            .filter(|d| !d.as_os_str().is_empty())
            .unwrap_or(Path::new("."));
        let hexapod_shaped =
            archive.genome_len() == GENOME_LEN && archive.centroids().dim == LEG_COUNT;
        let duration = match RunConfig::load(&dir.join("config.toml")) {
            Ok(config) => (config.task == Task::Hexapod).then_some(config.duration),
            Err(_) => hexapod_shaped.then_some(5.0),
        };
        let up_to = map.file_name().and_then(|n| n.to_str()).and_then(|n| {
            n.strip_prefix("archive_")?
                .strip_suffix(".dat")?
                .parse::<u64>()
                .ok()
        });
        let log = dir.join("log.dat");
        let progress = match std::fs::read_to_string(&log) {
            Ok(text) => match parse_log(&text, &log.display().to_string()) {
                Ok(entries) => entries
                    .iter()
                    .filter(|e| up_to.is_none_or(|n| e.evaluations <= n))
                    .map(|e| ProgressPoint {
                        evaluations: e.evaluations,
                        elites: e.archive_size,
                        max: e.max,
                        mean: e.mean,
                        qd_score: e.mean * e.archive_size as f64,
                    })
                    .collect(),
                Err(why) => {
                    tracing::warn!("the map's curves are not shown: {why}");
                    Vec::new()
                }
            },
            Err(_) => Vec::new(),
        };
        Ok(ServedMap {
            archive,
            file: map.to_path_buf(),
            centroids: centroids.map(Path::to_path_buf),
            duration,
            progress,
        })
    }
}

/// Loads a map: the binary archive format, or the reference text format with its centroid file.
fn load_map(map: &Path, centroids: Option<&Path>) -> Result<Archive> {
    let centroids = centroids.map(Centroids::load).transpose()?.map(Arc::new);
    let opened = MapFile::open(map, centroids, LEG_COUNT)?;
    if !opened.whole_cvt {
        // Served niches are CVT numbers (the page draws them, clients replay them by number).
        bail!(
            "{} is a text map: give its centroid file with --centroids (centroids_{{k}}_{{dim}}.dat)",
            map.display()
        );
    }
    Ok(opened.archive)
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
