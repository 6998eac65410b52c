//! What the benchmarks share: their options, the CVT cache, a master started as they run it.

use crate::binaries::binary;
use crate::loopback::{free_port, wait_for_port};
use crate::process::Process;
use std::path::{Path, PathBuf};
use std::time::Duration;

/// A benchmark's numeric option from its command line (`-- --name N`), or `default`.
pub fn bench_option(name: &str, default: u64) -> u64 {
    let args: Vec<String> = std::env::args().collect();
    args.iter()
        .position(|a| a == name)
        .and_then(|i| args.get(i + 1))
        .map(|v| {
            v.parse()
                .unwrap_or_else(|_| panic!("{name} takes a number"))
        })
        .unwrap_or(default)
}

/// The user's CVT cache (`~/.cache/gaitmap`), which benchmarks share so that the 40,000-niche
/// CVT is computed once per machine rather than once per run.
pub fn user_cvt_cache() -> PathBuf {
    PathBuf::from(std::env::var("HOME").unwrap_or_else(|_| ".".into())).join(".cache/gaitmap")
}

/// A master as the master-side benchmarks run it: an instant task (Rastrigin) at the paper's
/// 40,000 niches from the user's CVT cache, no archive dump before the end, serving workers and
/// HTTP on free loopback ports; ready (listening) when returned.
pub struct BenchMaster {
    /// The master process.
    pub process: Process,
    /// The evaluation and archive services' port.
    pub port: u16,
    /// The `/status` and `/metrics` port.
    pub http: u16,
    /// The run directory.
    pub out: PathBuf,
}

impl BenchMaster {
    /// Starts a run of `budget` evaluations in batches of `batch`, scheduled `scheduling`, in `dir`.
    pub fn start(dir: &Path, budget: u64, batch: u64, scheduling: &str) -> BenchMaster {
        let (port, http) = (free_port(), free_port());
        let (listen, http_listen) = (format!("127.0.0.1:{port}"), format!("127.0.0.1:{http}"));
        let (out, cache) = (dir.join("run"), user_cvt_cache());
        let (budget, batch) = (budget.to_string(), batch.to_string());
        let args = [
            "run",
            "--task",
            "rastrigin",
            "--niches",
            "40000",
            "--budget",
            &budget,
            "--batch-size",
            &batch,
            "--scheduling",
            scheduling,
            "--dump-period",
            "1000000000",
            "--out",
            out.to_str().expect("a UTF-8 path"),
            "--cvt-cache",
            cache.to_str().expect("a UTF-8 path"),
            "--listen",
            &listen,
            "--http",
            &http_listen,
        ];
        let process = Process::start(&binary("gaitmap-master"), &args, &dir.join("master.log"));
        // The first run on a machine computes the 40,000-niche CVT.
        wait_for_port(port, Duration::from_secs(900));
        BenchMaster {
            process,
            port,
            http,
            out,
        }
    }
}
