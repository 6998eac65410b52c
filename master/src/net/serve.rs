//! `gaitmap-master serve MAP`: serves a finished map through the archive service, so adaptation
//! clients can read it remotely (a binary archive, or a reference text map with its centroids).

use crate::net::source::{MapToServe, ServedMap};
use crate::net::{http, server};
use crate::run::live::ProgressPoint;
use anyhow::{bail, Result};
use gaitmap_common::hexapod::genome::GENOME_LEN;
use gaitmap_common::hexapod::robot::LEG_COUNT;
use gaitmap_common::qd::archive::Archive;
use gaitmap_common::qd::cvt::Centroids;
use gaitmap_common::qd::map_file::MapFile;
use gaitmap_common::qd::quality::parse_log;
use gaitmap_rundir::config::{RunConfig, Task};
use std::net::SocketAddr;
use std::path::Path;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

/// Loads a map: the binary archive format, or the reference text format with its centroid file.
pub fn load_map(map: &Path, centroids: Option<&Path>) -> Result<Archive> {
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

/// The map file `map` (numbered by `centroids` if it is a text map) with what the run
/// directory it sits in says about it: the walk length from its config.toml (else the
/// reference format's 5 s for a map of hexapod genomes), and the curves of its log.dat up to
/// the map's own evaluations (archive_N.dat).
pub fn served_map(map: &Path, centroids: Option<&Path>) -> Result<ServedMap> {
    let archive = load_map(map, centroids)?;
    let dir = map
        .parent()
        .filter(|d| !d.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let hexapod_shaped = archive.genome_len() == GENOME_LEN && archive.centroids().dim == LEG_COUNT;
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

/// Serves `served` on `addr` (and the map page and its JSON on `http`, if given) until `stop`
/// is raised.
pub fn serve(
    served: ServedMap,
    addr: SocketAddr,
    http: Option<SocketAddr>,
    access: crate::net::auth::Access,
    stop: &AtomicBool,
) -> Result<()> {
    let elites = served.archive.len();
    let map = MapToServe::File(Arc::new(served));
    if let Some(http) = http {
        let http = http::spawn(
            http,
            http::Sources {
                map: map.clone(),
                run: None,
                token: access.token.clone(),
            },
        )?;
        println!("map page: http://{http}/");
    }
    let services = server::Services::new(access.token.clone()).archive(map, String::new());
    let _server = server::spawn(addr, services, access)?;
    println!("serving a map of {elites} elites on {addr}; stop with Ctrl-C");
    server::wait_for_stop(stop);
    Ok(())
}
