//! Helpers for the end-to-end tests in `tests/`: finding the built binaries, free loopback
//! ports, and child processes that are killed when a test ends.

#![warn(missing_docs)]

use std::net::TcpListener;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

/// A built binary of the workspace (`cargo test --workspace` builds them before running tests).
pub fn binary(name: &str) -> PathBuf {
    let exe = std::env::current_exe().expect("test executable path");
    let dir = exe
        .parent()
        .and_then(Path::parent)
        .expect("target/<profile>/deps/..");
    let path = dir.join(name);
    assert!(
        path.exists(),
        "{} is not built: run the tests with `cargo test --workspace`",
        path.display()
    );
    path
}

/// The standard output of a command that must have succeeded (else both outputs in the panic).
pub fn succeeded(out: &std::process::Output) -> String {
    assert!(
        out.status.success(),
        "{}{}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8_lossy(&out.stdout).into_owned()
}

/// A loopback port nothing listens on right now.
pub fn free_port() -> u16 {
    TcpListener::bind("127.0.0.1:0")
        .and_then(|l| l.local_addr())
        .expect("a free port")
        .port()
}

/// A fresh scratch directory for one test, removed when the test passes (kept for a look
/// when it fails).
pub struct Scratch(PathBuf);

impl std::ops::Deref for Scratch {
    type Target = Path;
    fn deref(&self) -> &Path {
        &self.0
    }
}

impl Drop for Scratch {
    fn drop(&mut self) {
        if !std::thread::panicking() {
            let _ = std::fs::remove_dir_all(&self.0);
        }
    }
}

/// A fresh scratch directory named after the test.
pub fn scratch(name: &str) -> Scratch {
    let dir = std::env::temp_dir().join(format!("gaitmap-e2e-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).expect("scratch directory");
    Scratch(dir)
}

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

/// Waits until something accepts connections on `port`.
pub fn wait_for_port(port: u16, timeout: Duration) {
    let start = Instant::now();
    while connect(port).is_none() {
        assert!(
            start.elapsed() < timeout,
            "nothing listened on port {port} within {timeout:?}"
        );
        std::thread::sleep(Duration::from_millis(50));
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

/// A connection to a listener on loopback `port`. Polling a port nobody listens on yet can
/// connect a socket to itself (TCP's simultaneous open, when the kernel happens to pick `port`
/// as the source port): that is no listener, and counts as no connection.
fn connect(port: u16) -> Option<std::net::TcpStream> {
    let stream = std::net::TcpStream::connect(("127.0.0.1", port)).ok()?;
    (stream.local_addr().ok()? != stream.peer_addr().ok()?).then_some(stream)
}

/// One HTTP/1.1 GET on loopback: the status line's code and the body (None when the server did
/// not answer within ten seconds).
pub fn http_get(port: u16, path: &str) -> Option<(u16, String)> {
    http_get_with(port, path, &[])
}

/// [`http_get`] with extra request headers (name, value).
pub fn http_get_with(port: u16, path: &str, headers: &[(&str, &str)]) -> Option<(u16, String)> {
    use std::io::{Read, Write};
    let mut stream = connect(port)?;
    stream
        .set_read_timeout(Some(Duration::from_secs(10)))
        .ok()?;
    let extra: String = headers
        .iter()
        .map(|(name, value)| format!("{name}: {value}\r\n"))
        .collect();
    write!(
        stream,
        "GET {path} HTTP/1.1\r\nHost: localhost\r\n{extra}Connection: close\r\n\r\n"
    )
    .ok()?;
    let mut response = String::new();
    stream.read_to_string(&mut response).ok()?;
    let code = response.split_whitespace().nth(1)?.parse().ok()?;
    let body = response.split("\r\n\r\n").nth(1).unwrap_or_default();
    Some((code, body.to_string()))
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
