//! Dispatch benchmark: how many evaluations per second a master hands out and inserts when the
//! evaluation itself is instant (Rastrigin), with worker processes on loopback, at the paper's
//! 40,000 niches and batches of 2,390, in both schedules; and the master's peak memory. The rate
//! is the steady one, between 10 % and 90 % of the budget (read from `/status`), so start-up and
//! the final archive dump do not count. Prints figures only.
//!
//! Run: `cargo bench -p gaitmap-e2e --bench dispatch` (after `cargo build --release --workspace`,
//! which builds gaitmap-master and gaitmap-worker). With `-- --page`, every configuration runs
//! twice, without and then with the live map page open in headless Chromium (Debian's chromium
//! package), to show what the page costs the master.

use gaitmap_e2e::{binary, http_get, process_figures, scratch, BenchMaster, Process};
use std::time::{Duration, Instant};

/// The goal this benchmark measures against.
const GOAL: f64 = 200_000.0;

fn evaluations(http: u16) -> Option<u64> {
    let (_, body) = http_get(http, "/status")?;
    serde_json::from_str::<serde_json::Value>(&body).ok()?["evaluations"].as_u64()
}

/// Headless Chromium showing the page at `url` until it is dropped.
fn open_page(url: &str, dir: &std::path::Path) -> Process {
    let profile = dir.join("chromium-profile");
    let profile = format!("--user-data-dir={}", profile.display());
    Process::start(
        std::path::Path::new("/usr/bin/chromium"),
        &[
            "--headless",
            "--no-sandbox",
            "--disable-gpu",
            "--disable-dev-shm-usage",
            "--remote-debugging-port=0",
            &profile,
            url,
        ],
        &dir.join("chromium.log"),
    )
}

fn main() {
    let budget = 2_000_000u64;
    let cpus = std::thread::available_parallelism().map_or(1, |n| n.get());
    let pages: &[bool] = if std::env::args().any(|a| a == "--page") {
        &[false, true]
    } else {
        &[false]
    };
    println!("dispatch benchmark on {cpus} cores; the goal is {GOAL:.0} evaluations/s");
    for scheduling in ["generational", "pipelined"] {
        for (workers, &page) in [2usize, 4]
            .into_iter()
            .flat_map(|w| pages.iter().map(move |p| (w, p)))
        {
            let dir = scratch(&format!("dispatch-{scheduling}-{workers}"));
            let BenchMaster {
                process: mut master,
                port,
                http,
                ..
            } = BenchMaster::start(&dir, budget, 2390, scheduling);
            let url = format!("http://127.0.0.1:{port}");
            let _workers: Vec<Process> = (0..workers)
                .map(|i| {
                    Process::start(
                        &binary("gaitmap-worker"),
                        &["--master", &url, "--threads", "1"],
                        &dir.join(format!("w{i}.log")),
                    )
                })
                .collect();
            let _page = page.then(|| open_page(&format!("http://127.0.0.1:{http}/"), &dir));
            let pid = master.child.id();
            let (mut peak_kb, mut first, mut last) = (0u64, None, None);
            while master.child.try_wait().unwrap().is_none() {
                peak_kb = peak_kb.max(process_figures(pid).0);
                if let Some(n) = evaluations(http) {
                    let now = Instant::now();
                    if n >= budget / 10 && first.is_none() {
                        first = Some((now, n));
                    }
                    if n <= budget * 9 / 10 {
                        last = Some((now, n));
                    }
                }
                std::thread::sleep(Duration::from_millis(50));
            }
            let rate = match (first, last) {
                (Some((t0, n0)), Some((t1, n1))) if t1 > t0 => {
                    (n1 - n0) as f64 / (t1 - t0).as_secs_f64()
                }
                _ => f64::NAN,
            };
            println!(
                "  {scheduling:>12}, {workers} worker processes x 1 thread, 40000 niches, batches \
                 of 2390 in chunks of 10, {budget} instant evaluations{}: {rate:.0} evaluations/s \
                 ({:.0} % of the goal); master peak RSS {:.1} MB",
                if page { ", the map page open" } else { "" },
                100.0 * rate / GOAL,
                peak_kb as f64 / 1024.0
            );
        }
    }
}
