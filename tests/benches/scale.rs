//! Scale benchmark: one real master process and a thousand workers, each a gRPC client with its
//! own TCP connection and an open Attach stream (as a `gaitmap-worker` keeps), on loopback, for
//! a bounded budget. Every worker leases, "evaluates" (Rastrigin, then sleeps a fixed time per
//! genome, as a simulation would take) and submits. Meanwhile `/status` and `/metrics` are
//! polled. Prints figures only: evaluations counted by the master against those the workers had
//! accepted (each must be counted once), how evenly the chunks were spread, how fast the master
//! kept answering, and its file descriptors, memory and CPU time.
//!
//! Run: `cargo bench -p gaitmap-e2e --bench scale` (after `cargo build --release --workspace`).
//! Options after `--`: `--workers N` (default 1000), `--ms-per-genome M` (default 20),
//! `--budget E` (default 1,000,000).

use gaitmap_common::qd::evaluators::Task;
use gaitmap_e2e::{bench_option, http_get, process_figures, scratch, BenchMaster};
use gaitmap_proto as pb;
use pb::evaluation_client::EvaluationClient;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};
use tonic::transport::Endpoint;

/// What one worker did.
#[derive(Default)]
struct Tally {
    accepted_genomes: u64,
    accepted_chunks: u64,
    late_chunks: u64,
    other_chunks: u64,
}

async fn worker(url: String, fingerprint: String, ms_per_genome: u64, name: String) -> Tally {
    // A connection of its own: an endpoint connected once per worker.
    let channel = Endpoint::from_shared(url)
        .expect("a valid url")
        .connect()
        .await
        .expect("master reachable");
    let mut client = EvaluationClient::new(channel);
    let join = client
        .join(pb::JoinRequest {
            name,
            threads: 1,
            fingerprint,
            protocol: pb::PROTOCOL_VERSION,
        })
        .await
        .expect("joined")
        .into_inner();
    let id = join.worker_id;
    let mut attach = client.clone();
    let stream = tokio::spawn(async move {
        if let Ok(reply) = attach.attach(pb::AttachRequest { worker_id: id }).await {
            let mut events = reply.into_inner();
            while let Ok(Some(_)) = events.message().await {}
        }
    });
    let task: Task = join.task.parse().expect("a known task");
    let evaluator = task.evaluator(join.duration_s, 1).expect("an evaluator");
    let mut tally = Tally::default();
    loop {
        let reply = client
            .lease(pb::LeaseRequest {
                worker_id: id,
                max_chunks: 2,
            })
            .await
            .expect("lease")
            .into_inner();
        if reply.finished {
            break;
        }
        let mut chunks = Vec::new();
        for chunk in reply.chunks {
            let n = (chunk.genomes.len() / evaluator.genome_len()) as u64;
            let results = evaluator.evaluate(&chunk.genomes);
            tokio::time::sleep(Duration::from_millis(ms_per_genome * n)).await;
            chunks.push((
                n,
                pb::ChunkResults {
                    generation: chunk.generation,
                    index: chunk.index,
                    performance: results.performance,
                    descriptors: results.descriptors,
                    ..Default::default()
                },
            ));
        }
        if chunks.is_empty() {
            continue;
        }
        let sizes: Vec<u64> = chunks.iter().map(|c| c.0).collect();
        let reply = client
            .submit(pb::SubmitRequest {
                worker_id: id,
                chunks: chunks.into_iter().map(|c| c.1).collect(),
            })
            .await
            .expect("submit")
            .into_inner();
        use pb::chunk_outcome::Outcome;
        for (outcome, n) in reply.outcomes.iter().zip(sizes) {
            match outcome.outcome {
                o if o == Outcome::Accepted as i32 => {
                    tally.accepted_chunks += 1;
                    tally.accepted_genomes += n;
                }
                o if o == Outcome::Late as i32 => tally.late_chunks += 1,
                _ => tally.other_chunks += 1,
            }
        }
    }
    stream.abort();
    tally
}

/// One HTTP GET on loopback: the time it took, and whether a 200 came back.
fn timed_get(port: u16, path: &str) -> (Duration, bool) {
    let start = Instant::now();
    let ok = http_get(port, path).is_some_and(|(code, _)| code == 200);
    (start.elapsed(), ok)
}

fn soft_limit_line() -> String {
    let limits = std::fs::read_to_string("/proc/self/limits").unwrap_or_default();
    limits
        .lines()
        .find(|l| l.starts_with("Max open files"))
        .map(|l| l.split_whitespace().collect::<Vec<_>>().join(" "))
        .unwrap_or_else(|| "unknown".into())
}

fn main() {
    let workers = bench_option("--workers", 1000) as usize;
    let ms_per_genome = bench_option("--ms-per-genome", 20);
    let budget = bench_option("--budget", 1_000_000);
    let batch = 10 * workers as u64;
    let fingerprint =
        gaitmap_common::sim::Simulator::new(gaitmap_common::sim::SimSettings::default())
            .expect("simulator")
            .fingerprint()
            .to_string();
    let dir = scratch("scale");
    let BenchMaster {
        process: mut master,
        port,
        http,
        out,
    } = BenchMaster::start(&dir, budget, batch, "pipelined");
    let pid = master.child.id();
    let (idle_rss, idle_fds, idle_cpu) = process_figures(pid);

    // The observer: /status and /metrics every 200 ms, and the master's figures.
    let done = Arc::new(AtomicBool::new(false));
    let observer = {
        let done = done.clone();
        std::thread::spawn(move || {
            let (mut latencies, mut failures, mut peak_rss, mut peak_fds) = (Vec::new(), 0, 0, 0);
            let mut last_cpu = 0.0;
            while !done.load(Ordering::SeqCst) {
                for path in ["/status", "/metrics"] {
                    let (took, ok) = timed_get(http, path);
                    latencies.push(took);
                    failures += usize::from(!ok);
                }
                let (rss, fds, cpu) = process_figures(pid);
                peak_rss = peak_rss.max(rss);
                peak_fds = peak_fds.max(fds);
                if cpu > 0.0 {
                    last_cpu = cpu;
                }
                std::thread::sleep(Duration::from_millis(200));
            }
            (latencies, failures, peak_rss, peak_fds, last_cpu)
        })
    };

    let url = format!("http://127.0.0.1:{port}");
    let runtime = tokio::runtime::Runtime::new().expect("runtime");
    let start = Instant::now();
    let tallies: Vec<Tally> = runtime.block_on(async {
        let handles: Vec<_> = (0..workers)
            .map(|i| {
                tokio::spawn(worker(
                    url.clone(),
                    fingerprint.clone(),
                    ms_per_genome,
                    format!("scale-{i}"),
                ))
            })
            .collect();
        let mut tallies = Vec::new();
        for h in handles {
            tallies.push(h.await.expect("worker task"));
        }
        tallies
    });
    let wall = start.elapsed().as_secs_f64();
    // The run is over: the master answers a little longer, then exits; the polls stop here.
    done.store(true, Ordering::SeqCst);
    let status = master
        .wait(Duration::from_secs(120))
        .expect("the master finished");
    let (mut latencies, failures, peak_rss, peak_fds, last_cpu) =
        observer.join().expect("observer");
    assert!(status.success(), "the master failed");
    let summary: serde_json::Value = serde_json::from_slice(
        &std::fs::read(out.join("summary.json")).expect("the run's summary"),
    )
    .expect("summary JSON");
    let counted = summary["evaluations"].as_u64().expect("evaluations");
    let accepted: u64 = tallies.iter().map(|t| t.accepted_genomes).sum();
    let late: u64 = tallies.iter().map(|t| t.late_chunks).sum();
    let other: u64 = tallies.iter().map(|t| t.other_chunks).sum();
    let mut chunks: Vec<u64> = tallies.iter().map(|t| t.accepted_chunks).collect();
    chunks.sort_unstable();
    let sum: f64 = chunks.iter().map(|&c| c as f64).sum();
    let squares: f64 = chunks.iter().map(|&c| (c as f64).powi(2)).sum();
    let jain = sum * sum / (chunks.len() as f64 * squares);
    latencies.sort_unstable();
    let p99 = latencies
        .get(latencies.len() * 99 / 100)
        .copied()
        .unwrap_or_default();
    let max = latencies.last().copied().unwrap_or_default();
    let cpu = last_cpu - idle_cpu;
    println!(
        "scale: {workers} workers, each with its own connection and Attach stream, {ms_per_genome} ms \
         per genome, batches of {batch} ({} chunks), pipelined, 40,000 niches, {budget} evaluations \
         in {wall:.1} s ({:.0} evaluations/s)",
        batch / 10,
        budget as f64 / wall
    );
    println!(
        "  counted once: the master counted {counted}, the workers had {accepted} accepted{} \
         ({late} chunks answered late, {other} refused)",
        if counted == accepted && counted == budget {
            " (equal, and equal to the budget)"
        } else {
            " (NOT EQUAL)"
        }
    );
    println!(
        "  fairness: accepted chunks per worker min {} / median {} / max {}, Jain's index {jain:.3}",
        chunks[0],
        chunks[chunks.len() / 2],
        chunks[chunks.len() - 1]
    );
    println!(
        "  /status and /metrics: {} requests, {failures} failed, p99 {:.1} ms, max {:.1} ms",
        latencies.len(),
        p99.as_secs_f64() * 1e3,
        max.as_secs_f64() * 1e3
    );
    println!(
        "  master: {peak_fds} file descriptors at peak ({idle_fds} before the workers joined), \
         resident memory {:.1} MB at peak ({:.1} MB before), {cpu:.1} CPU seconds while they \
         worked ({:.0} % of one core)",
        peak_rss as f64 / 1e3,
        idle_rss as f64 / 1e3,
        100.0 * cpu / wall
    );
    println!("  this process: {}", soft_limit_line());
}
