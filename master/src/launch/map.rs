//! `gaitmap-master serve MAP`: serves a finished map through the archive service, so adaptation
//! clients can read it remotely (a binary archive, or a reference text map with its centroids),
//! and its page over HTTP, until stopped.

use crate::net::source::{MapToServe, ServedMap};
use crate::net::{http, server};
use anyhow::Result;
use std::net::SocketAddr;
use std::sync::atomic::AtomicBool;
use std::sync::Arc;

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
