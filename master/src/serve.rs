//! `gaitmap-master serve MAP`: serves a finished map through the archive service, so adaptation
//! clients can read it remotely (a binary archive, or a reference text map with its centroids).

use crate::live::LiveMap;
use crate::server;
use anyhow::{bail, Context, Result};
use gaitmap_common::archive::{Archive, TextMap};
use gaitmap_common::cvt::Centroids;
use gaitmap_common::engine::MapElites;
use std::net::SocketAddr;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::Duration;

/// Loads a map: the binary archive format, or the reference text format with its centroid file.
pub fn load_map(map: &Path, centroids: Option<&Path>) -> Result<Archive> {
    let bytes =
        std::fs::read(map).with_context(|| format!("cannot read the map {}", map.display()))?;
    if bytes.starts_with(b"GAITMAP\0") {
        return Ok(Archive::from_binary(&bytes, &map.display().to_string())?);
    }
    let Some(centroids) = centroids else {
        bail!("{} is a text map: give its centroid file with --centroids (centroids_{{k}}_{{dim}}.dat)", map.display());
    };
    let centroids = Arc::new(Centroids::load(centroids)?);
    let text = String::from_utf8(bytes)
        .with_context(|| format!("{} is neither a binary archive nor text", map.display()))?;
    let parsed = TextMap::parse(&text, centroids.dim, &map.display().to_string())?;
    Ok(parsed.into_archive(centroids))
}

/// Serves `archive` on `addr` until `stop` is raised.
pub fn serve(
    archive: Archive,
    addr: SocketAddr,
    access: server::Access,
    stop: &AtomicBool,
) -> Result<()> {
    let elites = archive.len();
    let map = Arc::new(LiveMap::new(MapElites::finished(archive), true));
    let _server = server::spawn(addr, None, access, map, String::new())?;
    println!("serving a map of {elites} elites on {addr}; stop with Ctrl-C");
    while !stop.load(Ordering::SeqCst) {
        std::thread::sleep(Duration::from_millis(100));
    }
    Ok(())
}
