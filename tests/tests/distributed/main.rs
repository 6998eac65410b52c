//! A master and worker processes over real gRPC on loopback: the archive must not depend on how
//! many workers there were, which of them died, or what garbage a client sent. One module per
//! concern; the helpers that start masters and workers are here.

mod archive;
mod auth;
mod batches;
mod faults;
mod http;
mod scheduling;

use gaitmap_e2e::{binary, succeeded, wait_for_port, Process};
use std::path::Path;
use std::time::Duration;

pub const RUN_TIMEOUT: Duration = Duration::from_secs(240);

/// Common flags of a small run.
pub fn run_flags<'a>(
    task: &'a str,
    niches: &'a str,
    budget: &'a str,
    batch: &'a str,
    extra: &[&'a str],
) -> Vec<&'a str> {
    let mut flags = vec![
        "run",
        "--task",
        task,
        "--niches",
        niches,
        "--budget",
        budget,
        "--batch-size",
        batch,
    ];
    flags.extend_from_slice(extra);
    flags
}

/// Runs the master locally (in-process workers) to the end.
pub fn local_run(dir: &Path, flags: &[&str]) {
    let out = dir.join("local");
    let cache = dir.join("cache");
    let mut args = flags.to_vec();
    args.extend([
        "--out",
        out.to_str().unwrap(),
        "--cvt-cache",
        cache.to_str().unwrap(),
    ]);
    let status = std::process::Command::new(binary("gaitmap-master"))
        .args(&args)
        .output()
        .unwrap();
    succeeded(&status);
}

/// Starts a master that waits for remote workers on `port`.
pub fn remote_master(dir: &Path, flags: &[&str], port: u16, lease_seconds: &str) -> Process {
    let out = dir.join("remote");
    let cache = dir.join("cache");
    let listen = format!("127.0.0.1:{port}");
    let mut args = flags.to_vec();
    args.extend([
        "--out",
        out.to_str().unwrap(),
        "--cvt-cache",
        cache.to_str().unwrap(),
        "--listen",
        &listen,
    ]);
    args.extend(["--lease-seconds", lease_seconds]);
    let master = Process::start(&binary("gaitmap-master"), &args, &dir.join("master.log"));
    wait_for_port(port, Duration::from_secs(60));
    master
}

pub fn worker(dir: &Path, port: u16, name: &str) -> Process {
    let url = format!("http://127.0.0.1:{port}");
    Process::start(
        &binary("gaitmap-worker"),
        &["--master", &url, "--threads", "1", "--name", name],
        &dir.join(format!("{name}.log")),
    )
}

pub fn read(path: &Path) -> Vec<u8> {
    std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

pub fn finish(master: &mut Process, dir: &Path) {
    let status = master
        .wait(RUN_TIMEOUT)
        .expect("the master finished in time");
    let log = String::from_utf8_lossy(&read(&dir.join("master.log"))).into_owned();
    assert!(status.success(), "master failed:\n{log}");
}

/// The fingerprint of this build, as a worker computes it.
pub fn fingerprint() -> String {
    gaitmap_common::sim::Simulator::new(gaitmap_common::sim::SimSettings::default())
        .unwrap()
        .fingerprint()
        .to_string()
}
