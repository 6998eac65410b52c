//! Dispatch benchmark: how many evaluations per second a master hands out and inserts when the
//! evaluation itself is instant (Rastrigin), with worker processes on loopback, and the master's
//! peak memory. Prints figures only.
//!
//! Run: `cargo bench -p gaitmap-e2e --bench dispatch` (after `cargo build --release --workspace`,
//! which builds gaitmap-master and gaitmap-worker).

use gaitmap_e2e::{binary, free_port, scratch, wait_for_port, Process};
use std::path::PathBuf;
use std::time::{Duration, Instant};

fn main() {
    let budget = 400_000u64;
    for (niches, workers) in [(40_000usize, 2usize), (40_000, 4)] {
        let dir = scratch(&format!("dispatch-{workers}"));
        let port = free_port();
        let listen = format!("127.0.0.1:{port}");
        let out = dir.join("run");
        let cache = PathBuf::from(std::env::var("HOME").unwrap_or_else(|_| ".".into()))
            .join(".cache/gaitmap");
        let args = [
            "run",
            "--task",
            "rastrigin",
            "--niches",
            &niches.to_string(),
            "--budget",
            &budget.to_string(),
            "--batch-size",
            "2390",
            "--dump-period",
            "1000000000",
            "--out",
            out.to_str().unwrap(),
            "--cvt-cache",
            cache.to_str().unwrap(),
            "--listen",
            &listen,
        ];
        let mut master = Process::start(&binary("gaitmap-master"), &args, &dir.join("master.log"));
        wait_for_port(port, Duration::from_secs(900));
        let url = format!("http://127.0.0.1:{port}");
        let start = Instant::now();
        let _workers: Vec<Process> = (0..workers)
            .map(|i| {
                Process::start(
                    &binary("gaitmap-worker"),
                    &["--master", &url, "--threads", "1"],
                    &dir.join(format!("w{i}.log")),
                )
            })
            .collect();
        let mut peak_kb = 0u64;
        while master.child.try_wait().unwrap().is_none() {
            let status = std::fs::read_to_string(format!("/proc/{}/status", master.child.id()))
                .unwrap_or_default();
            if let Some(kb) = status
                .lines()
                .find(|l| l.starts_with("VmRSS:"))
                .and_then(|l| l.split_whitespace().nth(1)?.parse().ok())
            {
                peak_kb = peak_kb.max(kb);
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        // The master keeps answering for 2 s after the last generation so workers hear the end.
        let wall = start.elapsed().as_secs_f64() - 2.0;
        println!(
            "dispatch: {niches} niches, {workers} worker processes x 1 thread, batches of 2390 in chunks of 10, \
             {budget} instant evaluations: {:.0} evaluations/s; master peak RSS {:.1} MB",
            budget as f64 / wall,
            peak_kb as f64 / 1024.0
        );
    }
}
