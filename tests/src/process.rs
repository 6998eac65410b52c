//! Child processes for the tests: started with their output in a log, killed when dropped;
//! a finished map served by the master; what /proc says of a running one.

use crate::binaries::binary;
use crate::loopback::{free_port, wait_for_port};
use std::path::Path;
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// A child process killed (SIGKILL) when dropped.
pub struct Process {
    /// The running child.
    pub child: Child,
}

impl Process {
    /// Starts `binary` with `args`, output to `log`.
    pub fn start(binary: &Path, args: &[&str], log: &Path) -> Process {
        Process::start_with_env(binary, args, log, &[])
    }

    /// Starts `binary` with `args` and extra environment variables, output to `log`.
    pub fn start_with_env(
        binary: &Path,
        args: &[&str],
        log: &Path,
        env: &[(&str, &str)],
    ) -> Process {
        let out = std::fs::File::create(log).expect("log file");
        let child = Command::new(binary)
            .args(args)
            // A token in the developer's environment must not leak into the tests.
            .env_remove("GAITMAP_TOKEN")
            .envs(env.iter().copied())
            .stdout(out.try_clone().expect("log file"))
            .stderr(out)
            .stdin(Stdio::null())
            .spawn()
            .expect("the binary starts");
        Process { child }
    }

    /// Waits up to `timeout` for the process to exit, returning its status.
    pub fn wait(&mut self, timeout: Duration) -> Option<std::process::ExitStatus> {
        let start = Instant::now();
        while start.elapsed() < timeout {
            if let Some(status) = self.child.try_wait().expect("wait") {
                return Some(status);
            }
            std::thread::sleep(Duration::from_millis(50));
        }
        None
    }

    /// SIGKILL now.
    pub fn kill(&mut self) {
        let _ = self.child.kill();
        let _ = self.child.wait();
    }
}

impl Drop for Process {
    fn drop(&mut self) {
        self.kill();
    }
}

/// A finished map served by `gaitmap-master serve` on loopback (a text map with its centroid
/// file), its archive service on a free port and, with `page`, its HTTP page on another; ready
/// when returned, with the ports (gRPC, HTTP). Its output goes to `log`.
pub fn serve_map(
    map: &Path,
    centroids: &Path,
    page: bool,
    log: &Path,
) -> (Process, u16, Option<u16>) {
    let grpc = free_port();
    let http = page.then(free_port);
    let listen = format!("127.0.0.1:{grpc}");
    let mut args = vec![
        "serve".to_string(),
        map.display().to_string(),
        "--centroids".to_string(),
        centroids.display().to_string(),
        "--listen".to_string(),
        listen,
    ];
    if let Some(http) = http {
        args.extend(["--http".to_string(), format!("127.0.0.1:{http}")]);
    }
    let args: Vec<&str> = args.iter().map(String::as_str).collect();
    let server = Process::start(&binary("gaitmap-master"), &args, log);
    wait_for_port(http.unwrap_or(grpc), Duration::from_secs(30));
    (server, grpc, http)
}

/// What /proc says of a running process: resident memory (kB), open file descriptors, and CPU
/// time (user + system, seconds). Zeros once it has exited.
pub fn process_figures(pid: u32) -> (u64, usize, f64) {
    let status = std::fs::read_to_string(format!("/proc/{pid}/status")).unwrap_or_default();
    let rss = status
        .lines()
        .find(|l| l.starts_with("VmRSS:"))
        .and_then(|l| l.split_whitespace().nth(1)?.parse().ok())
        .unwrap_or(0);
    let fds = std::fs::read_dir(format!("/proc/{pid}/fd")).map_or(0, |d| d.count());
    let stat = std::fs::read_to_string(format!("/proc/{pid}/stat")).unwrap_or_default();
    // After the command name (which may hold spaces), utime and stime are fields 12 and 13.
    let fields: Vec<&str> = stat
        .rsplit_once(')')
        .map_or("", |(_, rest)| rest)
        .split_whitespace()
        .collect();
    let ticks = |i: usize| {
        fields
            .get(i)
            .and_then(|v| v.parse::<f64>().ok())
            .unwrap_or(0.0)
    };
    (rss, fds, (ticks(11) + ticks(12)) / 100.0)
}
