//! Worker utilisation benchmark: busy time over wall time of workers, with generational and
//! pipelined scheduling. A real master process (Rastrigin, instant) serves gRPC on loopback;
//! the workers are gRPC clients in this process that evaluate each chunk and then sleep as a
//! simulation would take. Two parts:
//!
//! * four workers of uneven speed, sleeping 1, 1, 2 or 4 ms per genome, batches of 200 and
//!   2,390. In generational mode the fast workers wait at every generation boundary for the
//!   slow one's last chunk; in pipelined mode the next generation is already on offer.
//! * a cluster: 240 workers (the paper's pool), a 40,000-niche map, batches of 2,390, each
//!   genome costing a time drawn from measured offspring costs
//!   (`tests/benches/data/offspring_costs.tsv`, one 5-s map-building walk each, written by
//!   `GAITMAP_OFFSPRING_COSTS=tests/benches/data/offspring_costs.tsv cargo bench -p
//!   gaitmap-common --bench simulation`). It also prints evaluations per second and the
//!   master's CPU time and peak memory.
//!
//! Prints figures only. Run: `cargo bench -p gaitmap-e2e --bench utilisation` (after `cargo
//! build --release --workspace`); options after `--`: `--workers N` (240), `--generations G`
//! (40) and `--batch B` (2,390) for the cluster, `--cluster-only`.

use gaitmap_common::qd::evaluators::Task;
use gaitmap_e2e::{
    bench_option, binary, free_port, process_figures, scratch, wait_for_port, BenchMaster, Process,
};
use gaitmap_proto as pb;
use pb::evaluation_client::EvaluationClient;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Arc;
use std::time::{Duration, Instant};

/// Milliseconds each of the four uneven workers sleeps per genome evaluated.
const MS_PER_GENOME: [u64; 4] = [1, 1, 2, 4];
/// The measured offspring costs the cluster's genomes draw from.
const OFFSPRING_COSTS: &str = concat!(
    env!("CARGO_MANIFEST_DIR"),
    "/benches/data/offspring_costs.tsv"
);
/// The paper's batch: 239 workers of 10 genomes.
const PAPER_BATCH: u64 = 2390;

/// How long a worker takes per genome.
#[derive(Clone)]
enum Cost {
    /// The same milliseconds for every genome.
    Fixed(u64),
    /// Milliseconds drawn, for each genome, from measured costs (a seeded SplitMix64 stream).
    Drawn { costs: Arc<Vec<f64>>, state: u64 },
}

impl Cost {
    /// The time `genomes` genomes take.
    fn of(&mut self, genomes: u64) -> Duration {
        match self {
            Cost::Fixed(ms) => Duration::from_millis(*ms * genomes),
            Cost::Drawn { costs, state } => {
                let mut ms = 0.0;
                for _ in 0..genomes {
                    *state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
                    let mut z = *state;
                    z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
                    z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
                    ms += costs[((z ^ (z >> 31)) % costs.len() as u64) as usize];
                }
                Duration::from_secs_f64(ms / 1e3)
            }
        }
    }
}

/// The milliseconds column of the offspring costs file (`outcome<TAB>ms` lines, `#` comments).
fn offspring_costs() -> Vec<f64> {
    let text = std::fs::read_to_string(OFFSPRING_COSTS)
        .unwrap_or_else(|e| panic!("cannot read {OFFSPRING_COSTS}: {e}"));
    text.lines()
        .filter(|l| !l.starts_with('#') && !l.trim().is_empty())
        .map(|l| {
            l.split('\t')
                .nth(1)
                .and_then(|ms| ms.trim().parse().ok())
                .unwrap_or_else(|| panic!("{OFFSPRING_COSTS}: not `outcome<TAB>ms`: {l}"))
        })
        .collect()
}

/// What one worker did.
struct Work {
    /// When it was told the run had finished.
    end: Instant,
    /// When each chunk's evaluation started and ended, and its genomes.
    chunks: Vec<(Instant, Instant, u64)>,
}

impl Work {
    fn genomes(&self) -> u64 {
        self.chunks.iter().map(|&(_, _, n)| n).sum()
    }

    /// Seconds spent evaluating between `from` and `to`.
    fn busy_between(&self, from: Instant, to: Instant) -> f64 {
        self.chunks
            .iter()
            .map(|&(start, end, _)| {
                let (start, end) = (start.max(from), end.min(to));
                if end > start {
                    (end - start).as_secs_f64()
                } else {
                    0.0
                }
            })
            .sum()
    }
}

async fn worker(url: String, name: String, mut cost: Cost, fingerprint: String) -> Work {
    let mut client = EvaluationClient::connect(url)
        .await
        .expect("master reachable");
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
    let task: Task = join.task.parse().expect("a known task");
    let evaluator = task.evaluator(join.duration_s, 1).expect("an evaluator");
    let mut chunks = Vec::new();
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
                end: Instant::now(),
                chunks,
            };
        }
        for chunk in reply.chunks {
            let started = Instant::now();
            let results = evaluator.evaluate(&chunk.genomes);
            let n = (chunk.genomes.len() / evaluator.genome_len()) as u64;
            tokio::time::sleep(cost.of(n)).await;
            chunks.push((started, Instant::now(), n));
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
    if !std::env::args().any(|a| a == "--cluster-only") {
        uneven_workers(&runtime, &fingerprint);
    }
    cluster(&runtime, &fingerprint);
}

/// The workers' busy time between `from` and `to` over that time, in per cent of all of them;
/// and the seconds between.
fn busy_share_between(work: &[Work], from: Instant, to: Instant) -> (f64, f64) {
    let busy: f64 = work.iter().map(|w| w.busy_between(from, to)).sum();
    let window = (to - from).as_secs_f64();
    (100.0 * busy / (window * work.len() as f64), window)
}

/// The workers' busy share over the whole run, from `start` to the last one's end.
fn busy_share(work: &[Work], start: Instant) -> (f64, f64) {
    let end = work.iter().map(|w| w.end).max().expect("workers");
    busy_share_between(work, start, end)
}

/// The workers' busy share in the steady state: between the moments 10 % and 90 % of the
/// genomes were done, leaving out the workers' ramp-up and the last generation's drain (a
/// paper-size run is 16,700 generations of 2,390, all steady state). Also the window's length.
fn steady_busy_share(work: &[Work]) -> (f64, f64) {
    let mut ends: Vec<(Instant, u64)> = work
        .iter()
        .flat_map(|w| w.chunks.iter().map(|&(_, end, n)| (end, n)))
        .collect();
    ends.sort();
    let total: u64 = ends.iter().map(|&(_, n)| n).sum();
    let moment = |share: f64| {
        let mut done = 0;
        ends.iter()
            .find(|&&(_, n)| {
                done += n;
                done as f64 >= share * total as f64
            })
            .map(|&(at, _)| at)
            .expect("chunks")
    };
    busy_share_between(work, moment(0.1), moment(0.9))
}

/// Runs `costs.len()` workers against the master at `url` until it finishes.
fn run_workers(
    runtime: &tokio::runtime::Runtime,
    url: &str,
    costs: Vec<(String, Cost)>,
    fingerprint: &str,
) -> Vec<Work> {
    runtime.block_on(async {
        let handles: Vec<_> = costs
            .into_iter()
            .map(|(name, cost)| {
                tokio::spawn(worker(url.to_string(), name, cost, fingerprint.to_string()))
            })
            .collect();
        let mut work = Vec::new();
        for h in handles {
            work.push(h.await.expect("worker task"));
        }
        work
    })
}

/// 240 workers on a paper-size master, each genome as dear as a measured offspring.
fn cluster(runtime: &tokio::runtime::Runtime, fingerprint: &str) {
    let costs = Arc::new(offspring_costs());
    let mean_ms = costs.iter().sum::<f64>() / costs.len() as f64;
    let workers = bench_option("--workers", 240);
    let generations = bench_option("--generations", 40);
    let batch = bench_option("--batch", PAPER_BATCH);
    let budget = batch * generations;
    println!(
        "cluster: {workers} workers, 40,000 niches, batches of {batch} (chunks of 10), \
         {budget} evaluations; each genome costs one of {} measured offspring walks \
         (mean {mean_ms:.1} ms; {OFFSPRING_COSTS})",
        costs.len()
    );
    for scheduling in ["generational", "pipelined"] {
        let dir = scratch(&format!("utilisation-cluster-{scheduling}"));
        let master = BenchMaster::start(&dir, budget, batch, scheduling);
        let pid = master.process.child.id();
        let (_, _, cpu_before) = process_figures(pid);
        // The master's resident memory, sampled while the workers run.
        let running = Arc::new(AtomicBool::new(true));
        let sampler = {
            let running = running.clone();
            std::thread::spawn(move || {
                let mut peak = 0;
                while running.load(Ordering::Relaxed) {
                    peak = peak.max(process_figures(pid).0);
                    std::thread::sleep(Duration::from_millis(100));
                }
                peak
            })
        };
        let url = format!("http://127.0.0.1:{}", master.port);
        let start = Instant::now();
        let worker_costs = (0..workers)
            .map(|i| {
                let cost = Cost::Drawn {
                    costs: costs.clone(),
                    state: i + 1,
                };
                (format!("cluster-{i}"), cost)
            })
            .collect();
        let work = run_workers(runtime, url.as_str(), worker_costs, fingerprint);
        let (_, _, cpu_after) = process_figures(pid);
        running.store(false, Ordering::Relaxed);
        let peak_kb = sampler.join().expect("sampler");
        let (busy, wall) = busy_share(&work, start);
        let (steady, window) = steady_busy_share(&work);
        let genomes: u64 = work.iter().map(Work::genomes).sum();
        println!(
            "  {scheduling:>12}: {steady:.1} % busy in the steady state ({window:.1} s between 10 % \
             and 90 % of the genomes), {busy:.1} % over the whole {wall:.1} s; {:.0} evaluations/s \
             ({genomes} evaluated); master {:.1} s of CPU ({:.0} % of a core), peak {:.1} MB \
             (the paper's MPI pool: about 40 % busy)",
            genomes as f64 / wall,
            cpu_after - cpu_before,
            100.0 * (cpu_after - cpu_before) / wall,
            peak_kb as f64 / 1024.0
        );
    }
}

/// Four workers of uneven speed on a small master.
fn uneven_workers(runtime: &tokio::runtime::Runtime, fingerprint: &str) {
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
            let costs = MS_PER_GENOME
                .iter()
                .map(|&ms| (format!("bench-{ms}ms"), Cost::Fixed(ms)))
                .collect();
            let work = run_workers(runtime, &url, costs, fingerprint);
            let (busy, wall) = busy_share(&work, start);
            let per_worker: Vec<String> = work
                .iter()
                .zip(MS_PER_GENOME)
                .map(|(w, ms)| {
                    format!(
                        "{ms} ms/genome: {:.0} % busy, {} genomes",
                        100.0 * w.busy_between(start, w.end) / wall,
                        w.genomes()
                    )
                })
                .collect();
            println!(
                "utilisation: {scheduling:>12}, batches of {batch} ({} chunks of 10), {budget} evaluations, \
                 4 workers: {busy:.1} % busy over {wall:.1} s wall ({})",
                batch.div_ceil(10),
                per_worker.join("; ")
            );
        }
    }
}
