//! Where an adaptation session's map comes from: a file (a binary archive, or a map in the
//! reference 45-column text format) or a running master's archive service over gRPC.

use anyhow::{bail, Context, Result};
use clap::Args;
use gaitmap_common::hexapod::robot::LEG_COUNT;
use gaitmap_common::mboa::AdaptationMap;
use gaitmap_common::qd::archive::MapFile;
use gaitmap_common::qd::cvt::Centroids;
use gaitmap_proto as pb;
use std::path::{Path, PathBuf};
use std::sync::Arc;

#[derive(Args, Clone, Debug)]
pub struct MapArgs {
    /// The map file: archive_N.dat from a run directory (the reference 45-column text format,
    /// also as the paper's code wrote it) or a binary gaitmap archive.
    #[arg(long, required_unless_present = "master", conflicts_with = "master")]
    pub map: Option<PathBuf>,
    /// The centroid file of a text map's CVT (centroids_{k}_{dim}.dat): niches then get their CVT
    /// numbers, as a master serving the map numbers them; without it they are numbered by line.
    #[arg(long, requires = "map")]
    pub centroids: Option<PathBuf>,
    /// Read the map from a master's archive service instead, e.g. http://host:50051 (a running
    /// map build, or `gaitmap-master serve`).
    #[arg(long)]
    pub master: Option<String>,
    /// A file holding the master's bearer token (default: the GAITMAP_TOKEN environment variable).
    #[arg(long, requires = "master")]
    pub token_file: Option<PathBuf>,
    /// The PEM certificate of the CA that signed the master's TLS certificate (for https://).
    #[arg(long, requires = "master")]
    pub tls_ca: Option<PathBuf>,
}

impl MapArgs {
    /// Where the map comes from, for reports and the session log.
    pub fn label(&self) -> String {
        match (&self.map, &self.master) {
            (Some(path), _) => path.display().to_string(),
            (None, Some(url)) => url.clone(),
            (None, None) => String::new(),
        }
    }

    /// The flags that name this map again (for a resume hint).
    pub fn flags(&self) -> String {
        match (&self.map, &self.master) {
            (Some(path), _) => format!("--map {}", path.display()),
            (None, Some(url)) => format!("--master {url}"),
            (None, None) => String::new(),
        }
    }

    /// Loads the map.
    pub fn load(&self) -> Result<AdaptationMap> {
        let map = match (&self.map, &self.master) {
            (Some(path), _) => from_file(path, self.centroids.as_deref())?,
            (None, Some(url)) => from_master(url, self)?,
            (None, None) => bail!("give the map with --map FILE or --master URL"),
        };
        if map.is_empty() {
            bail!("the map {} has no elite", self.label());
        }
        Ok(map)
    }
}

/// A map file in either format; a text map takes its CVT numbers from `centroids` if given.
fn from_file(path: &Path, centroids: Option<&Path>) -> Result<AdaptationMap> {
    Ok(match MapFile::read(path, LEG_COUNT)? {
        MapFile::Binary(archive) => AdaptationMap::from_archive(&archive),
        MapFile::Text(text) => match centroids {
            Some(c) => {
                let centroids = Arc::new(Centroids::load(c)?);
                AdaptationMap::from_archive(&text.into_archive(centroids))
            }
            None => AdaptationMap::from_text_map(&text),
        },
    })
}

/// The map a master's archive service serves, in niche order.
fn from_master(url: &str, args: &MapArgs) -> Result<AdaptationMap> {
    let access = pb::ClientAccess::load(args.token_file.as_deref(), args.tls_ca.as_deref())?;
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
