//! Where an adaptation session's map comes from: a file (a binary archive, or a map in the
//! reference 45-column text format) or a running master's archive service over gRPC.

use anyhow::{bail, Context, Result};
use gaitmap_common::hexapod::robot::LEG_COUNT;
use gaitmap_common::mboa::AdaptationMap;
use gaitmap_common::qd::cvt::Centroids;
use gaitmap_common::qd::map_file::MapFile;
use gaitmap_proto as pb;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// Where a session's map comes from.
#[derive(Clone, Debug)]
pub enum MapSource {
    /// A map file, and the centroid file that numbers a text map's niches as its CVT does.
    File {
        /// The map file (binary archive or reference text format).
        map: PathBuf,
        /// The centroid file of a text map (without it, niches are numbered by line).
        centroids: Option<PathBuf>,
    },
    /// A master's archive service.
    Master {
        /// Its address, e.g. http://host:50051.
        url: String,
        /// The bearer token and the CA of the master's TLS certificate.
        access: pb::ClientAccess,
    },
}

impl MapSource {
    /// Where the map comes from, for reports and the session log.
    pub fn label(&self) -> String {
        match self {
            MapSource::File { map, .. } => map.display().to_string(),
            MapSource::Master { url, .. } => url.clone(),
        }
    }

    /// The flags that name this map again (for a resume hint).
    pub fn flags(&self) -> String {
        match self {
            MapSource::File { map, .. } => format!("--map {}", map.display()),
            MapSource::Master { url, .. } => format!("--master {url}"),
        }
    }

    /// Loads the map.
    pub fn load(&self) -> Result<AdaptationMap> {
        let map = match self {
            MapSource::File { map, centroids } => from_file(map, centroids.as_deref())?,
            MapSource::Master { url, access } => from_master(url, access)?,
        };
        if map.is_empty() {
            bail!("the map {} has no elite", self.label());
        }
        Ok(map)
    }
}

/// A map file in either format; a text map takes its CVT numbers from `centroids` if given.
fn from_file(path: &Path, centroids: Option<&Path>) -> Result<AdaptationMap> {
    let centroids = centroids.map(Centroids::load).transpose()?.map(Arc::new);
    let opened = MapFile::open(path, centroids, LEG_COUNT)?;
    Ok(AdaptationMap::from_archive(&opened.archive))
}

/// The map a master's archive service serves, in niche order.
fn from_master(url: &str, access: &pb::ClientAccess) -> Result<AdaptationMap> {
    let runtime = tokio::runtime::Builder::new_current_thread()
        .enable_all()
        .build()
        .context("cannot start the network runtime")?;
    runtime.block_on(async {
        let mut client = access.archive_client(url).await?;
        let refused = |s: tonic::Status| anyhow::anyhow!("the master refused: {}", s.message());
        let info = client
            .info(pb::InfoRequest {})
            .await
            .map_err(refused)?
            .into_inner();
        let (dim, genome_len) = (info.descriptor_dim as usize, info.genome_len as usize);
        let mut elites = Vec::new();
        let mut stream = client
            .elites(pb::ElitesRequest {})
            .await
            .map_err(refused)?
            .into_inner();
        while let Some(e) = stream.message().await.map_err(refused)? {
            if e.centroid.len() != dim || e.descriptor.len() != dim || e.genome.len() != genome_len
            {
                bail!(
                    "the master sent a malformed elite for niche {} ({} centroid, {} descriptor, {} genome values)",
                    e.niche,
                    e.centroid.len(),
                    e.descriptor.len(),
                    e.genome.len()
                );
            }
            elites.push(e);
        }
        // Niche order, as a map file gives it, so a session does not depend on the source.
        elites.sort_by_key(|e| e.niche);
        let mut map = AdaptationMap::new(dim, genome_len);
        for e in elites {
            map.push(e.niche, e.performance, &e.centroid, &e.descriptor, &e.genome);
        }
        anyhow::Ok(map)
    })
}
