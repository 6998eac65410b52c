//! The gRPC evaluation service: remote workers join, lease chunks, submit results and keep their
//! leases alive through it. Every message is validated; the coordinator does the bookkeeping.

use crate::coordinator::Coordinator;
use gaitmap_common::dispatch::{ChunkId, Submission};
use gaitmap_common::engine::Results;
use gaitmap_common::tasks::Task;
use gaitmap_proto as pb;
use std::sync::Arc;
use tonic::{Request, Response, Status};

/// Most chunks one lease request may ask for.
pub const MAX_CHUNKS_PER_LEASE: u32 = 64;

/// The evaluation service over a coordinator.
pub struct EvaluationService {
    pub coordinator: Arc<Coordinator>,
    pub task: Task,
    pub duration: f64,
}

impl EvaluationService {
    fn known(&self, worker: u64) -> Result<(), Status> {
        if self.coordinator.knows(worker) {
            Ok(())
        } else {
            Err(Status::not_found(format!(
                "worker {worker} is not registered (it left or was dropped): join again"
            )))
        }
    }
}

#[tonic::async_trait]
impl pb::evaluation_server::Evaluation for EvaluationService {
    async fn join(
        &self,
        request: Request<pb::JoinRequest>,
    ) -> Result<Response<pb::JoinReply>, Status> {
        let r = request.into_inner();
        let id = self
            .coordinator
            .join(&r.name, r.threads, &r.fingerprint)
            .map_err(|refusal| Status::failed_precondition(refusal.to_string()))?;
        Ok(Response::new(pb::JoinReply {
            worker_id: id,
            task: self.task.name().to_string(),
            duration_s: self.duration,
            genome_len: self.task.genome_len() as u32,
            descriptor_dim: self.task.descriptor_dim() as u32,
            lease_s: self.coordinator.lease_time.as_secs_f64(),
        }))
    }

    async fn lease(
        &self,
        request: Request<pb::LeaseRequest>,
    ) -> Result<Response<pb::LeaseReply>, Status> {
        let r = request.into_inner();
        self.known(r.worker_id)?;
        if r.max_chunks == 0 || r.max_chunks > MAX_CHUNKS_PER_LEASE {
            return Err(Status::invalid_argument(format!(
                "max_chunks must be 1 to {MAX_CHUNKS_PER_LEASE}"
            )));
        }
        let (leases, finished) = self.coordinator.lease(r.worker_id, r.max_chunks as usize);
        let chunks: Vec<pb::Chunk> = leases
            .into_iter()
            .map(|l| pb::Chunk {
                generation: l.chunk.generation,
                index: l.chunk.index,
                genomes: l.genomes,
            })
            .collect();
        let retry_after_s = if chunks.is_empty() && !finished {
            0.05
        } else {
            0.0
        };
        Ok(Response::new(pb::LeaseReply {
            chunks,
            finished,
            retry_after_s,
        }))
    }

    async fn submit(
        &self,
        request: Request<pb::SubmitRequest>,
    ) -> Result<Response<pb::SubmitReply>, Status> {
        let r = request.into_inner();
        self.known(r.worker_id)?;
        let chunk = ChunkId {
            generation: r.generation,
            index: r.index,
        };
        let results = Results {
            performance: r.performance,
            descriptors: r.descriptors,
        };
        use pb::submit_reply::Outcome;
        let (outcome, reason) = match self.coordinator.submit(r.worker_id, chunk, results) {
            Submission::Accepted { .. } => (Outcome::Accepted, String::new()),
            Submission::Late => (Outcome::Late, "the chunk was already done".to_string()),
            Submission::Unknown => (Outcome::Unknown, "no such chunk was issued".to_string()),
            Submission::Rejected(why) => (Outcome::Rejected, why),
        };
        Ok(Response::new(pb::SubmitReply {
            outcome: outcome as i32,
            reason,
        }))
    }

    async fn heartbeat(
        &self,
        request: Request<pb::HeartbeatRequest>,
    ) -> Result<Response<pb::HeartbeatReply>, Status> {
        let r = request.into_inner();
        self.known(r.worker_id)?;
        self.coordinator.heartbeat(r.worker_id);
        Ok(Response::new(pb::HeartbeatReply {}))
    }

    async fn leave(
        &self,
        request: Request<pb::LeaveRequest>,
    ) -> Result<Response<pb::LeaveReply>, Status> {
        let r = request.into_inner();
        let released = self.coordinator.leave(r.worker_id) as u32;
        Ok(Response::new(pb::LeaveReply {
            released_chunks: released,
        }))
    }
}
