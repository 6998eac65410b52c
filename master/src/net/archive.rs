//! The gRPC archive service: read-only access to the map (its summary, every elite, one
//! niche), while it is being built or after, for adaptation clients and `gaitmap-master status`.

use crate::net::source::MapToServe;
use gaitmap_common::qd::archive::Archive;
use gaitmap_proto as pb;
use tonic::{Request, Response, Status};

/// The archive service: read-only access to the map, also while it is being built.
pub struct ArchiveService {
    /// The map it reads.
    pub map: MapToServe,
    /// The run's config.toml (empty for a map file).
    pub config: String,
}

/// The message for `niche`, None when it is empty.
fn elite_message(archive: &Archive, niche: usize) -> Option<pb::Elite> {
    let e = archive.elite(niche)?;
    Some(pb::Elite {
        niche: niche as u32,
        performance: e.performance,
        centroid: archive.centroids().centroid(niche).to_vec(),
        descriptor: e.descriptor,
        genome: e.genome,
    })
}

#[tonic::async_trait]
impl pb::archive_server::Archive for ArchiveService {
    async fn info(&self, _: Request<pb::InfoRequest>) -> Result<Response<pb::InfoReply>, Status> {
        let p = self.map.read();
        let stats = p.archive().stats();
        Ok(Response::new(pb::InfoReply {
            niches: p.archive().niches() as u32,
            descriptor_dim: p.archive().centroids().dim as u32,
            genome_len: p.archive().genome_len() as u32,
            evaluations: p.evaluations().unwrap_or(0),
            generation: p.generation().unwrap_or(0),
            elites: p.archive().len() as u32,
            max_performance: if stats.size > 0 { stats.max } else { 0.0 },
            finished: p.finished(),
            config: self.config.clone(),
        }))
    }

    type ElitesStream = tokio_stream::Iter<std::vec::IntoIter<Result<pb::Elite, Status>>>;

    async fn elites(
        &self,
        _: Request<pb::ElitesRequest>,
    ) -> Result<Response<Self::ElitesStream>, Status> {
        let p = self.map.read();
        let elites: Vec<Result<pb::Elite, Status>> = p
            .archive()
            .filled()
            .iter()
            .filter_map(|&n| elite_message(p.archive(), n as usize))
            .map(Ok)
            .collect();
        Ok(Response::new(tokio_stream::iter(elites)))
    }

    async fn get_elite(
        &self,
        request: Request<pb::GetEliteRequest>,
    ) -> Result<Response<pb::Elite>, Status> {
        let niche = request.into_inner().niche as usize;
        let p = self.map.read();
        if niche >= p.archive().niches() {
            return Err(Status::invalid_argument(format!(
                "niche {niche} does not exist: the map has {} niches",
                p.archive().niches()
            )));
        }
        elite_message(p.archive(), niche)
            .map(Response::new)
            .ok_or_else(|| Status::not_found(format!("niche {niche} is empty")))
    }
}
