//! The gRPC evaluation service: remote workers join, lease chunks, submit results and keep their
//! leases alive through it, for a map's generations and for outside batches alike. Every
//! message is validated; the coordinator does the bookkeeping.

use crate::coordinator::Coordinator;
use crate::dispatch::{ChunkId, Submission};
use crate::net::wire::{walk_settings, SentResults};
use crate::work::Work;
use gaitmap_common::qd::evaluators::Task;
use gaitmap_proto as pb;
use gaitmap_proto::MAX_CHUNKS_PER_CALL;
use std::sync::Arc;
use tonic::{Request, Response, Status};

/// How long a lease request waits for work before answering empty-handed.
pub const LONG_POLL: std::time::Duration = std::time::Duration::from_secs(1);

/// The evaluation service over a coordinator of `W`.
pub struct EvaluationService<W: Work> {
    /// Where the work comes from and the results go.
    pub coordinator: Arc<Coordinator<W>>,
}

impl<W: Work> EvaluationService<W> {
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
impl<W> pb::evaluation_server::Evaluation for EvaluationService<W>
where
    W: Work,
    W::Returned: From<SentResults>,
{
    async fn join(
        &self,
        request: Request<pb::JoinRequest>,
    ) -> Result<Response<pb::JoinReply>, Status> {
        let r = request.into_inner();
        let id = self
            .coordinator
            .join(&r.name, r.threads, r.protocol, &r.fingerprint)
            .map_err(|refusal| Status::failed_precondition(refusal.to_string()))?;
        // Without a map the chunks are outside batches: hexapod genomes walked as each says.
        let (task, duration_s, shape) = match self.coordinator.work().task() {
            Some(map) => (map.task.name(), map.duration, map.task),
            None => ("", 0.0, Task::Hexapod),
        };
        Ok(Response::new(pb::JoinReply {
            worker_id: id,
            task: task.to_string(),
            duration_s,
            genome_len: shape.genome_len() as u32,
            descriptor_dim: shape.descriptor_dim() as u32,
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
        // Long poll: with nothing to hand out, wait until there is something (the next
        // generation starts, a lease expires) or the run ends, for at most LONG_POLL, so
        // workers never sleep through a boundary. Every change wakes the wait, also those that
        // bring this worker nothing (another worker's results): then it waits again.
        let mut changes = self.coordinator.changes();
        let deadline = tokio::time::Instant::now() + LONG_POLL;
        let mut attempt = self.coordinator.lease(r.worker_id, r.max_chunks as usize);
        while attempt.0.is_empty() && !attempt.1 {
            match tokio::time::timeout_at(deadline, changes.changed()).await {
                Ok(Ok(())) => attempt = self.coordinator.lease(r.worker_id, r.max_chunks as usize),
                // The poll's time is up, or the master is shutting down.
                Ok(Err(_)) | Err(_) => break,
            }
        }
        let (leases, finished) = attempt;
        let work = self.coordinator.work();
        let chunks: Vec<pb::Chunk> = leases
            .into_iter()
            .map(|l| pb::Chunk {
                generation: l.chunk.generation,
                index: l.chunk.index,
                genomes: l.genomes,
                walk: work.walk(l.chunk.generation).as_ref().map(walk_settings),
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
        let coordinator = self.coordinator.clone();
        let worker = r.worker_id;
        // Finding the niches is the costly part of taking a map's results: the coordinator does
        // it on the calling thread, so it runs here, on a blocking thread per call, not in a task.
        let submissions = tokio::task::spawn_blocking(move || {
            let chunks = r.chunks.into_iter().map(|c| {
                let id = ChunkId {
                    generation: c.generation,
                    index: c.index,
                };
                (id, W::Returned::from(SentResults(c)))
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
                    Submission::Rejected(why) => (Outcome::Rejected, why.to_string()),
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

#[cfg(test)]
mod tests {
    use super::*;
    use crate::batch_queue::OutsideBatches;
    use crate::work::{MapOffspring, MapTask};
    use gaitmap_common::hexapod::genome::GENOME_LEN;
    use gaitmap_common::hexapod::robot::LEG_COUNT;
    use gaitmap_common::qd::cvt::Centroids;
    use gaitmap_common::qd::engine::Results;
    use gaitmap_proto::PROTOCOL_VERSION;
    use pb::evaluation_server::Evaluation;
    use std::time::Duration;

    /// A worker with nothing to do keeps waiting when a change brings it nothing (another
    /// worker completing a generation, which wakes every waiting lease) and gets the next
    /// generation's chunks as soon as they exist, instead of an empty answer.
    #[tokio::test]
    async fn an_empty_lease_waits_through_changes_that_bring_it_nothing() {
        let task = MapTask {
            task: Task::Rastrigin,
            duration: 5.0,
        };
        let coordinator = Arc::new(Coordinator::new(
            2,
            Arc::new(MapOffspring::new(
                Arc::new(Centroids::new(vec![0.5], 1)),
                task,
            )),
            10,
            Duration::from_secs(30),
            "this build".into(),
        ));
        let service = Arc::new(EvaluationService {
            coordinator: coordinator.clone(),
        });
        let join = |name| coordinator.join(name, 1, PROTOCOL_VERSION, "this build");
        let (idle, busy) = (join("idle").unwrap(), join("busy").unwrap());
        coordinator.dispatch(0, vec![0.5; 10 * 2]);
        let (held, _) = coordinator.lease(busy, 1);
        assert_eq!(
            held.len(),
            1,
            "the busy worker holds generation 0's only chunk"
        );

        let waiting = tokio::spawn({
            let service = service.clone();
            async move {
                let request = pb::LeaseRequest {
                    worker_id: idle,
                    max_chunks: 4,
                };
                service.lease(Request::new(request)).await
            }
        });
        tokio::time::sleep(Duration::from_millis(50)).await;
        let results = Results {
            performance: vec![1.0; 10],
            descriptors: vec![0.5; 10],
        };
        let outcome = coordinator.submit(busy, [(held[0].chunk, results)]);
        assert_eq!(
            outcome,
            [Submission::Accepted {
                genomes: 10,
                generation_complete: true
            }]
        );
        tokio::time::sleep(Duration::from_millis(50)).await;
        coordinator.dispatch(1, vec![0.25; 10 * 2]);

        let reply = waiting.await.unwrap().unwrap().into_inner();
        let generations: Vec<u64> = reply.chunks.iter().map(|c| c.generation).collect();
        assert_eq!(
            generations,
            [1],
            "the waiting lease got generation 1's chunk"
        );
    }

    /// What a worker joining a coordinator of `work` is told.
    async fn join<W>(work: W) -> pb::JoinReply
    where
        W: Work,
        W::Returned: From<SentResults>,
    {
        let coordinator = Arc::new(Coordinator::new(
            GENOME_LEN,
            Arc::new(work),
            10,
            Duration::from_secs(30),
            "this build".into(),
        ));
        let request = pb::JoinRequest {
            name: "w".into(),
            threads: 1,
            fingerprint: "this build".into(),
            protocol: PROTOCOL_VERSION,
        };
        EvaluationService { coordinator }
            .join(Request::new(request))
            .await
            .unwrap()
            .into_inner()
    }

    /// A map's master names its task and walk length at join; a master of outside batches names
    /// none, so its workers build no map evaluator, and still gives the walks' genome shape.
    #[tokio::test]
    async fn the_join_reply_names_the_map_task_only_when_there_is_a_map() {
        let centroids = Arc::new(Centroids::new(vec![0.5; LEG_COUNT], LEG_COUNT));
        let task = MapTask {
            task: Task::Hexapod,
            duration: 3.0,
        };
        let mapped = join(MapOffspring::new(centroids, task)).await;
        assert_eq!((mapped.task.as_str(), mapped.duration_s), ("hexapod", 3.0));
        let backend = join(OutsideBatches::default()).await;
        assert_eq!((backend.task.as_str(), backend.duration_s), ("", 0.0));
        assert_eq!(
            (backend.genome_len, backend.descriptor_dim),
            (GENOME_LEN as u32, LEG_COUNT as u32)
        );
    }
}
