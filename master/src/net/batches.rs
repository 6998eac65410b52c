//! The gRPC batch service: an outside optimizer's `Evaluate` calls, checked here with the
//! messages the command line and the Python package give, then walked on the workers through
//! the batch queue.

use crate::batch_queue::BatchQueue;
use gaitmap_common::hexapod::genome::GENOME_LEN;
use gaitmap_common::sim::walk::{self, Walk};
use gaitmap_common::sim::SimSettings;
use gaitmap_proto as pb;
use gaitmap_proto::MAX_GENOMES_PER_BATCH;
use std::sync::Arc;
use tonic::{Request, Response, Status};

/// The batch service over a queue.
pub struct BatchService {
    /// Where the batches go.
    pub queue: Arc<BatchQueue>,
}

/// How to walk `request`, or why it cannot be walked, in the words of the command line (the
/// wire's batch limit, then `sim::walk`'s checks of the genomes, the failed legs and the
/// duration). Without walk settings it is the map-building walk of 5 s.
pub fn check(request: &pb::EvaluateRequest) -> Result<Walk, Status> {
    let refused = |why: walk::WalkError| Status::invalid_argument(why.to_string());
    let n = request.genomes.len() / GENOME_LEN;
    if n > MAX_GENOMES_PER_BATCH {
        return Err(Status::invalid_argument(format!(
            "{n} genomes in one call: send at most {MAX_GENOMES_PER_BATCH} per call"
        )));
    }
    walk::genomes(&request.genomes).map_err(refused)?;
    let settings = request.walk.clone().unwrap_or(pb::WalkSettings {
        failed_legs: Vec::new(),
        duration_s: SimSettings::default().duration,
    });
    let legs: Vec<usize> = settings.failed_legs.iter().map(|&l| l as usize).collect();
    Walk::checked(&legs, settings.duration_s).map_err(refused)
}

#[tonic::async_trait]
impl pb::batches_server::Batches for BatchService {
    async fn evaluate(
        &self,
        request: Request<pb::EvaluateRequest>,
    ) -> Result<Response<pb::EvaluateReply>, Status> {
        let request = request.into_inner();
        let walk = check(&request)?;
        if request.genomes.is_empty() {
            return Ok(Response::new(pb::EvaluateReply::default()));
        }
        let walks = self
            .queue
            .submit(request.genomes, walk)
            .await
            .map_err(|_| Status::unavailable("the master is stopping: send the batch again"))?;
        Ok(Response::new(pb::EvaluateReply {
            performance: walks.performance,
            descriptors: walks.descriptors,
            endings: walks.endings.into_iter().map(|e| e as i32).collect(),
            stop_steps: walks.stop_steps,
        }))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn request(genomes: Vec<f64>, failed_legs: Vec<u32>, duration_s: f64) -> pb::EvaluateRequest {
        pb::EvaluateRequest {
            genomes,
            walk: Some(pb::WalkSettings {
                failed_legs,
                duration_s,
            }),
        }
    }

    #[test]
    fn bad_batches_are_refused_with_the_command_lines_words() {
        let ok = vec![0.5; 2 * GENOME_LEN];
        assert!(check(&request(ok.clone(), vec![1, 4], 5.0)).is_ok());
        let cases = [
            (
                request(vec![0.5; 31], vec![], 5.0),
                "31 values are not whole genomes of 32 genes",
            ),
            (
                request(ok.clone(), vec![7], 5.0),
                "leg 7 does not exist: legs are numbered 1-6",
            ),
            (
                request(ok.clone(), vec![2, 2], 5.0),
                "leg 2 is listed twice",
            ),
            (
                request(ok.clone(), vec![], 0.0),
                "the duration must be more than 0",
            ),
            (
                request(
                    vec![0.5; (MAX_GENOMES_PER_BATCH + 1) * GENOME_LEN],
                    vec![],
                    5.0,
                ),
                "send at most 10000 per call",
            ),
        ];
        for (request, expected) in cases {
            let error = check(&request).unwrap_err();
            assert!(
                error.message().contains(expected),
                "{error:?} lacks {expected:?}"
            );
        }
        let mut bad_gene = ok;
        bad_gene[GENOME_LEN + 3] = 1.5;
        let error = check(&request(bad_gene, vec![], 5.0)).unwrap_err();
        assert!(error.message().starts_with("genome 1: "), "{error}");
    }

    #[test]
    fn no_walk_settings_is_the_map_building_walk() {
        let walk = check(&pb::EvaluateRequest {
            genomes: vec![0.5; GENOME_LEN],
            walk: None,
        })
        .unwrap();
        assert_eq!(walk, Walk::checked(&[], 5.0).unwrap());
    }
}
