//! Worker utilisation benchmark: busy time over wall time of workers of uneven speed, with
//! generational and pipelined scheduling. A real master process (Rastrigin, instant) serves
//! gRPC on loopback; the workers are gRPC clients in this process that evaluate each chunk and
//! then sleep 1, 1, 2 or 4 ms per genome, so one worker is four times slower than the fastest.
//! In generational mode the fast workers wait at every generation boundary for the slow one's
//! last chunk; in pipelined mode the next generation is already on offer. Prints figures only.
//!
//! Run: `cargo bench -p gaitmap-e2e --bench utilisation` (after `cargo build --release
//! --workspace`).

use gaitmap_common::qd::evaluators::Task;
use gaitmap_e2e::{binary, free_port, scratch, wait_for_port, Process};
use gaitmap_proto as pb;
use pb::evaluation_client::EvaluationClient;
use std::time::{Duration, Instant};

/// Milliseconds each worker sleeps per genome evaluated.
const MS_PER_GENOME: [u64; 4] = [1, 1, 2, 4];

/// What one worker did.
struct Work {
    busy: Duration,
    end: Instant,
    genomes: u64,
}

async fn worker(url: String, ms_per_genome: u64, fingerprint: String) -> Work {
    let mut client = EvaluationClient::connect(url)
        .await
        .expect("master reachable");
    let join = client
        .join(pb::JoinRequest {
            name: format!("bench-{ms_per_genome}ms"),
            threads: 1,
            fingerprint,
            protocol: pb::PROTOCOL_VERSION,
        })
        .await
        .expect("joined")
        .into_inner();
    let task: Task = join.task.parse().expect("a known task");
    let evaluator = task.evaluator(join.duration_s, 1).expect("an evaluator");
    let (mut busy, mut genomes) = (Duration::ZERO, 0);
    loop {
        let reply = client
            .lease(pb::LeaseRequest {
                worker_id: join.worker_id,
                max_chunks: 1,
            })
            .await
            .expect("lease")
            .into_inner();
        if reply.finished {
            return Work {
                busy,
                end: Instant::now(),
                genomes,
            };
        }
        for chunk in reply.chunks {
            let started = Instant::now();
            let results = evaluator.evaluate(&chunk.genomes);
            let n = (chunk.genomes.len() / evaluator.genome_len()) as u64;
            tokio::time::sleep(Duration::from_millis(ms_per_genome * n)).await;
            busy += started.elapsed();
            genomes += n;
            client
                .submit(pb::SubmitRequest {
                    worker_id: join.worker_id,
                    chunks: vec![pb::ChunkResults {
                        generation: chunk.generation,
                        index: chunk.index,
                        performance: results.performance,
                        descriptors: results.descriptors,
                        ..Default::default()
                    }],
                })
                .await
                .expect("submit");
        }
    }
}

fn main() {
    let fingerprint =
        gaitmap_common::sim::Simulator::new(gaitmap_common::sim::SimSettings::default())
            .expect("simulator")
            .fingerprint()
            .to_string();
    let runtime = tokio::runtime::Runtime::new().expect("runtime");
    for (batch, budget) in [(200u64, 20_000u64), (2390, 19_120)] {
        for scheduling in ["generational", "pipelined"] {
            let dir = scratch(&format!("utilisation-{batch}-{scheduling}"));
            let port = free_port();
            let listen = format!("127.0.0.1:{port}");
            let out = dir.join("run");
            let cache = dir.join("cache");
            let (batch_s, budget_s) = (batch.to_string(), budget.to_string());
            let args = [
                "run",
                "--task",
                "rastrigin",
                "--niches",
                "1000",
                "--budget",
                &budget_s,
                "--batch-size",
                &batch_s,
                "--scheduling",
                scheduling,
                "--out",
                out.to_str().unwrap(),
                "--cvt-cache",
                cache.to_str().unwrap(),
                "--listen",
                &listen,
            ];
            let _master = Process::start(&binary("gaitmap-master"), &args, &dir.join("master.log"));
            wait_for_port(port, Duration::from_secs(300));
            let url = format!("http://127.0.0.1:{port}");
            let start = Instant::now();
            let work: Vec<Work> = runtime.block_on(async {
                let handles: Vec<_> = MS_PER_GENOME
                    .iter()
                    .map(|&ms| tokio::spawn(worker(url.clone(), ms, fingerprint.clone())))
                    .collect();
                let mut work = Vec::new();
                for h in handles {
                    work.push(h.await.expect("worker task"));
                }
                work
            });
            let end = work.iter().map(|w| w.end).max().expect("workers");
            let wall = (end - start).as_secs_f64();
            let busy: f64 = work.iter().map(|w| w.busy.as_secs_f64()).sum();
            let per_worker: Vec<String> = work
                .iter()
                .zip(MS_PER_GENOME)
                .map(|(w, ms)| {
                    format!(
                        "{ms} ms/genome: {:.0} % busy, {} genomes",
                        100.0 * w.busy.as_secs_f64() / wall,
                        w.genomes
                    )
                })
                .collect();
            println!(
                "utilisation: {scheduling:>12}, batches of {batch} ({} chunks of 10), {budget} evaluations, \
                 4 workers: {:.1} % busy over {wall:.1} s wall ({})",
                batch.div_ceil(10),
                100.0 * busy / (wall * MS_PER_GENOME.len() as f64),
                per_worker.join("; ")
            );
        }
    }
}
