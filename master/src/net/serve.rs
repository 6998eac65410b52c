//! `gaitmap-master serve MAP`: serves a finished map through the archive service, so adaptation
//! clients can read it remotely (a binary archive, or a reference text map with its centroids).

use crate::net::source::MapSource;
use crate::net::{http, server};
use anyhow::{bail, Result};
use gaitmap_common::hexapod::robot::LEG_COUNT;
use gaitmap_common::qd::archive::{Archive, MapFile};
use gaitmap_common::qd::cvt::Centroids;
use std::net::SocketAddr;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

/// Loads a map: the binary archive format, or the reference text format with its centroid file.
pub fn load_map(map: &Path, centroids: Option<&Path>) -> Result<Archive> {
    // A text map's descriptors have the dimension of its centroids; a binary one knows its own.
    let centroids = centroids.map(Centroids::load).transpose()?.map(Arc::new);
    let dim = centroids.as_ref().map_or(LEG_COUNT, |c| c.dim);
    match (MapFile::read(map, dim)?, centroids) {
        (MapFile::Binary(archive), _) => Ok(archive),
        (MapFile::Text(text), Some(centroids)) => Ok(text.into_archive(centroids)),
        (MapFile::Text(_), None) => bail!(
            "{} is a text map: give its centroid file with --centroids (centroids_{{k}}_{{dim}}.dat)",
            map.display()
        ),
    }
}

/// Serves `archive` on `addr` (and the map page and its JSON on `http`, if given) until `stop`
/// is raised.
pub fn serve(
    archive: Archive,
    addr: SocketAddr,
    http: Option<SocketAddr>,
    access: crate::net::auth::Access,
    stop: &AtomicBool,
) -> Result<()> {
    let elites = archive.len();
    let map = MapSource::File(Arc::new(archive));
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
    while !stop.load(Ordering::SeqCst) {
        std::thread::sleep(Duration::from_millis(100));
    }
    Ok(())
}
