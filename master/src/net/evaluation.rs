//! The gRPC evaluation service: remote workers join, lease chunks, submit results and keep their
//! leases alive through it. Every message is validated; the coordinator does the bookkeeping.

use crate::coordinator::Coordinator;
use crate::dispatch::{ChunkId, Submission};
use gaitmap_common::qd::cvt::Centroids;
use gaitmap_common::qd::engine::Results;
use gaitmap_common::qd::evaluators::Task;
use gaitmap_proto as pb;
use std::sync::Arc;
use tonic::{Request, Response, Status};

/// How long a lease request waits for work before answering empty-handed.
pub const LONG_POLL: std::time::Duration = std::time::Duration::from_secs(1);

/// Most chunks one lease request may ask for, and one submission may carry.
pub const MAX_CHUNKS_PER_CALL: u32 = 1024;

/// The evaluation service over a coordinator.
pub struct EvaluationService {
    /// Where the work comes from and the results go.
    pub coordinator: Arc<Coordinator>,
    /// What the workers evaluate.
    pub task: Task,
    /// Seconds of walking per evaluation.
    pub duration: f64,
    /// The run's CVT: submitted results are placed in their niches as they arrive.
    pub centroids: Arc<Centroids>,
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
            .join(&r.name, r.threads, r.protocol, &r.fingerprint)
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
        if r.max_chunks == 0 || r.max_chunks > MAX_CHUNKS_PER_CALL {
            return Err(Status::invalid_argument(format!(
                "max_chunks must be 1 to {MAX_CHUNKS_PER_CALL}"
            )));
        }
        // Long poll: with nothing to hand out, wait until the next generation starts or the
        // run ends (or a second), so workers never sleep through a boundary.
        let mut changes = self.coordinator.changes();
        let mut attempt = self.coordinator.lease(r.worker_id, r.max_chunks as usize);
        if attempt.0.is_empty() && !attempt.1 {
            let _ = tokio::time::timeout(LONG_POLL, changes.changed()).await;
            attempt = self.coordinator.lease(r.worker_id, r.max_chunks as usize);
        }
        let (leases, finished) = attempt;
        let chunks: Vec<pb::Chunk> = leases
            .into_iter()
            .map(|l| pb::Chunk {
                generation: l.chunk.generation,
                index: l.chunk.index,
                genomes: l.genomes,
            })
            .collect();
        // The long poll already waited: an empty answer may be retried at once.
        Ok(Response::new(pb::LeaseReply {
            chunks,
            finished,
            retry_after_s: 0.0,
        }))
    }

    async fn submit(
        &self,
        request: Request<pb::SubmitRequest>,
    ) -> Result<Response<pb::SubmitReply>, Status> {
        let r = request.into_inner();
        self.known(r.worker_id)?;
        if r.chunks.is_empty() || r.chunks.len() > MAX_CHUNKS_PER_CALL as usize {
            return Err(Status::invalid_argument(format!(
                "a submission carries 1 to {MAX_CHUNKS_PER_CALL} chunks, this one {}",
                r.chunks.len()
            )));
        }
        let centroids = self.centroids.clone();
        let coordinator = self.coordinator.clone();
        let worker = r.worker_id;
        // Finding the niches is the costly part of taking results: it runs here, on a blocking
        // thread per call, instead of in the master's run loop.
        let submissions = tokio::task::spawn_blocking(move || {
            let chunks = r.chunks.into_iter().map(|c| {
                let id = ChunkId {
                    generation: c.generation,
                    index: c.index,
                };
                let mut results = Results {
                    performance: c.performance,
                    descriptors: c.descriptors,
                    niches: Vec::new(),
                };
                results.locate(&centroids);
                (id, results)
            });
            coordinator.submit(worker, chunks.collect::<Vec<_>>())
        })
        .await
        .map_err(|e| Status::internal(format!("taking the results failed: {e}")))?;
        use pb::chunk_outcome::Outcome;
        let outcomes = submissions
            .into_iter()
            .map(|submission| {
                let (outcome, reason) = match submission {
                    Submission::Accepted { .. } => (Outcome::Accepted, String::new()),
                    Submission::Late => (Outcome::Late, "the chunk was already done".to_string()),
                    Submission::Unknown => {
                        (Outcome::Unknown, "no such chunk was issued".to_string())
                    }
                    Submission::Rejected(why) => (Outcome::Rejected, why),
                };
                pb::ChunkOutcome {
                    outcome: outcome as i32,
                    reason,
                }
            })
            .collect();
        Ok(Response::new(pb::SubmitReply { outcomes }))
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

    type AttachStream = tokio_stream::wrappers::ReceiverStream<Result<pb::AttachEvent, Status>>;

    async fn attach(
        &self,
        request: Request<pb::AttachRequest>,
    ) -> Result<Response<Self::AttachStream>, Status> {
        let worker = request.into_inner().worker_id;
        self.known(worker)?;
        self.coordinator.attached(worker);
        let (events, stream) = tokio::sync::mpsc::channel(1);
        let coordinator = self.coordinator.clone();
        // The stream's receiver is dropped when the connection goes: `closed` then fires. The
        // stream ends when the run does (the coordinator announces it).
        let mut changes = coordinator.changes();
        tokio::spawn(async move {
            loop {
                if coordinator.is_finished() {
                    return;
                }
                tokio::select! {
                    _ = events.closed() => {
                        coordinator.disconnected(worker);
                        return;
                    }
                    changed = changes.changed() => {
                        if changed.is_err() {
                            return;
                        }
                    }
                }
            }
        });
        Ok(Response::new(tokio_stream::wrappers::ReceiverStream::new(
            stream,
        )))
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
