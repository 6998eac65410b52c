//! A master and worker processes over real gRPC on loopback: the archive must not depend on how
//! many workers there were, which of them died, or what garbage a client sent.

use gaitmap_e2e::{binary, free_port, scratch, wait_for_port, Process};
use gaitmap_proto as pb;
use std::path::{Path, PathBuf};
use std::time::Duration;

const RUN_TIMEOUT: Duration = Duration::from_secs(240);

/// Common flags of a small run.
fn run_flags<'a>(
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
fn local_run(dir: &Path, flags: &[&str]) {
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
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
}

/// Starts a master that waits for remote workers on `port`.
fn remote_master(dir: &Path, flags: &[&str], port: u16, lease_seconds: &str) -> Process {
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

fn worker(dir: &Path, port: u16, name: &str) -> Process {
    let url = format!("http://127.0.0.1:{port}");
    Process::start(
        &binary("gaitmap-worker"),
        &["--master", &url, "--threads", "1", "--name", name],
        &dir.join(format!("{name}.log")),
    )
}

fn read(path: &Path) -> Vec<u8> {
    std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

fn finish(master: &mut Process, dir: &Path) {
    let status = master
        .wait(RUN_TIMEOUT)
        .expect("the master finished in time");
    let log = String::from_utf8_lossy(&read(&dir.join("master.log"))).into_owned();
    assert!(status.success(), "master failed:\n{log}");
}

#[test]
fn three_workers_build_the_same_map_as_local_mode() {
    for scheduling in ["generational", "pipelined"] {
        let dir = scratch(&format!("three-workers-{scheduling}"));
        let flags = run_flags(
            "rastrigin",
            "200",
            "5000",
            "250",
            &["--scheduling", scheduling],
        );
        local_run(&dir, &flags);
        let port = free_port();
        let mut master = remote_master(&dir, &flags, port, "60");
        let _workers: Vec<Process> = (0..3)
            .map(|i| worker(&dir, port, &format!("w{i}")))
            .collect();
        finish(&mut master, &dir);
        assert_eq!(
            read(&dir.join("remote/archive_5000.dat")),
            read(&dir.join("local/archive_5000.dat")),
            "{scheduling}"
        );
        assert_eq!(
            read(&dir.join("remote/log.dat")),
            read(&dir.join("local/log.dat")),
            "{scheduling}"
        );
    }
}

#[test]
fn a_killed_worker_loses_no_evaluation() {
    let dir = scratch("kill-worker");
    // The quick preset's CVT, short walks: past the random phase (about 10,000 evaluations for
    // this seed and batch size) the offspring are simulated for real, and the victim dies then.
    let flags = run_flags("hexapod", "1000", "12800", "400", &["--duration", "0.2"]);
    local_run(&dir, &flags);
    let port = free_port();
    // Leases outlast the test's patience: only noticing the broken connection gets the
    // victim's chunks re-dispatched in time.
    let mut master = remote_master(&dir, &flags, port, "600");
    let mut victim = worker(&dir, port, "victim");
    let _others: Vec<Process> = (0..2)
        .map(|i| worker(&dir, port, &format!("w{i}")))
        .collect();
    // Let the victim take chunks, then kill it without warning.
    let log = dir.join("remote/log.dat");
    let start = std::time::Instant::now();
    while std::fs::read_to_string(&log).map_or(0, |l| l.lines().count()) < 27 {
        assert!(start.elapsed() < RUN_TIMEOUT, "the run made no progress");
        std::thread::sleep(Duration::from_millis(20));
    }
    // Mid-generation (one takes seconds here), so the victim holds chunks.
    std::thread::sleep(Duration::from_millis(500));
    victim.kill();
    finish(&mut master, &dir);
    let master_log = String::from_utf8_lossy(&read(&dir.join("master.log"))).into_owned();
    assert!(
        master_log.contains("worker disconnected; its chunks are re-dispatched"),
        "{master_log}"
    );
    let last = std::fs::read_to_string(&log)
        .unwrap()
        .lines()
        .last()
        .unwrap()
        .to_string();
    assert!(
        last.starts_with("12800 "),
        "evaluation count must be exact: {last}"
    );
    let elites: usize = last.split(' ').nth(1).unwrap().parse().unwrap();
    assert!(
        elites > 20,
        "the run must have got past the random phase: {last}"
    );
    assert_eq!(
        read(&dir.join("remote/archive_12800.dat")),
        read(&dir.join("local/archive_12800.dat"))
    );
}

/// The fingerprint of this build, as a worker computes it.
fn fingerprint() -> String {
    gaitmap_common::sim::Simulator::new(gaitmap_common::sim::SimSettings::default())
        .unwrap()
        .fingerprint()
        .to_string()
}

#[test]
fn bad_clients_are_refused_and_the_run_goes_on() {
    let dir = scratch("bad-clients");
    let flags = run_flags("rastrigin", "100", "1000", "100", &[]);
    local_run(&dir, &flags);
    let port = free_port();
    let mut master = remote_master(&dir, &flags, port, "60");
    let url = format!("http://127.0.0.1:{port}");
    let runtime = tokio::runtime::Runtime::new().unwrap();
    runtime.block_on(async {
        let mut client = pb::evaluation_client::EvaluationClient::connect(url.clone())
            .await
            .unwrap();
        // A worker from another build is refused, and told why.
        let refused = client
            .join(pb::JoinRequest {
                name: "stranger".into(),
                threads: 1,
                fingerprint: "gaitmap-common 0.0.0; other".into(),
                protocol: pb::PROTOCOL_VERSION,
            })
            .await
            .unwrap_err();
        assert_eq!(refused.code(), tonic::Code::FailedPrecondition);
        assert!(
            refused.message().contains("fingerprint"),
            "{}",
            refused.message()
        );
        // So is a worker of protocol 1 (it sends no protocol field), before it can misread
        // anything, even with the right fingerprint.
        let old = client
            .join(pb::JoinRequest {
                name: "old".into(),
                threads: 1,
                fingerprint: fingerprint(),
                protocol: 0,
            })
            .await
            .unwrap_err();
        assert_eq!(old.code(), tonic::Code::FailedPrecondition);
        assert!(
            old.message().contains(&format!(
                "protocol 1 and this master protocol {}",
                pb::PROTOCOL_VERSION
            )),
            "{}",
            old.message()
        );
        // Unknown workers cannot lease.
        let unknown = client
            .lease(pb::LeaseRequest {
                worker_id: 999,
                max_chunks: 1,
            })
            .await
            .unwrap_err();
        assert_eq!(unknown.code(), tonic::Code::NotFound);

        // A joined client sends garbage: NaN, a descriptor outside [0, 1], the wrong count.
        let join = client
            .join(pb::JoinRequest {
                name: "rogue".into(),
                threads: 1,
                fingerprint: fingerprint(),
                protocol: pb::PROTOCOL_VERSION,
            })
            .await
            .unwrap()
            .into_inner();
        let id = join.worker_id;
        let chunk = loop {
            let reply = client
                .lease(pb::LeaseRequest {
                    worker_id: id,
                    max_chunks: 1,
                })
                .await
                .unwrap()
                .into_inner();
            if let Some(chunk) = reply.chunks.into_iter().next() {
                break chunk;
            }
            tokio::time::sleep(Duration::from_millis(50)).await;
        };
        let n = chunk.genomes.len() / join.genome_len as usize;
        let dim = join.descriptor_dim as usize;
        let mut nan = vec![0.5; n];
        nan[0] = f64::NAN;
        let results = |generation, performance, descriptors| pb::ChunkResults {
            generation,
            index: chunk.index,
            performance,
            descriptors,
        };
        // Three malformed results and one for a chunk never issued, in one call: each gets its
        // own outcome, in order.
        let reply = client
            .submit(pb::SubmitRequest {
                worker_id: id,
                chunks: vec![
                    results(chunk.generation, nan, vec![0.5; n * dim]),
                    results(chunk.generation, vec![0.5; n], vec![2.0; n * dim]),
                    results(chunk.generation, vec![0.5; n - 1], vec![0.5; (n - 1) * dim]),
                    results(99, vec![0.0; n], vec![0.5; n * dim]),
                ],
            })
            .await
            .unwrap()
            .into_inner();
        use pb::chunk_outcome::Outcome;
        let outcomes: Vec<i32> = reply.outcomes.iter().map(|o| o.outcome).collect();
        assert_eq!(
            outcomes,
            [
                Outcome::Rejected as i32,
                Outcome::Rejected as i32,
                Outcome::Rejected as i32,
                Outcome::Unknown as i32
            ],
            "{:?}",
            reply.outcomes
        );
        assert!(
            reply.outcomes[0].reason.contains("non-finite performance"),
            "{:?}",
            reply.outcomes[0]
        );
        // An empty submission is a malformed call.
        let empty = client
            .submit(pb::SubmitRequest {
                worker_id: id,
                chunks: vec![],
            })
            .await
            .unwrap_err();
        assert_eq!(empty.code(), tonic::Code::InvalidArgument);
    });
    // An honest worker finishes the run; the garbage changed nothing.
    let _honest = worker(&dir, port, "honest");
    finish(&mut master, &dir);
    assert_eq!(
        read(&dir.join("remote/archive_1000.dat")),
        read(&dir.join("local/archive_1000.dat"))
    );
    let summary = String::from_utf8(read(&dir.join("remote/summary.json"))).unwrap();
    assert!(summary.contains("\"rejected_results\": 3"), "{summary}");
}

#[test]
fn only_workers_with_the_token_may_join() {
    let dir = scratch("token");
    let token = "correct-horse-battery-staple";
    let port = free_port();
    let out = dir.join("remote");
    let listen = format!("127.0.0.1:{port}");
    let cache = dir.join("cache");
    let args = [
        "run",
        "--task",
        "rastrigin",
        "--niches",
        "100",
        "--budget",
        "1000",
        "--batch-size",
        "100",
        "--out",
        out.to_str().unwrap(),
        "--cvt-cache",
        cache.to_str().unwrap(),
        "--listen",
        &listen,
    ];
    let mut master = Process::start_with_env(
        &binary("gaitmap-master"),
        &args,
        &dir.join("master.log"),
        &[("GAITMAP_TOKEN", token)],
    );
    wait_for_port(port, Duration::from_secs(60));
    let url = format!("http://127.0.0.1:{port}");

    let wrong = dir.join("wrong-token");
    std::fs::write(&wrong, "not-the-token-at-all").unwrap();
    let refused = std::process::Command::new(binary("gaitmap-worker"))
        .args(["--master", &url, "--token-file", wrong.to_str().unwrap()])
        .env_remove("GAITMAP_TOKEN")
        .output()
        .unwrap();
    assert!(!refused.status.success());
    let stderr = String::from_utf8_lossy(&refused.stderr);
    assert!(
        stderr
            .lines()
            .last()
            .unwrap()
            .contains("missing or wrong token"),
        "{stderr}"
    );
    let none = std::process::Command::new(binary("gaitmap-worker"))
        .args(["--master", &url])
        .env_remove("GAITMAP_TOKEN")
        .output()
        .unwrap();
    assert!(!none.status.success());

    let right = dir.join("token");
    std::fs::write(&right, format!("{token}\n")).unwrap();
    let _worker = Process::start(
        &binary("gaitmap-worker"),
        &["--master", &url, "--token-file", right.to_str().unwrap()],
        &dir.join("w.log"),
    );
    finish(&mut master, &dir);
    assert!(out.join("archive_1000.dat").exists());
}

#[test]
fn listening_beyond_loopback_needs_a_token_or_insecure() {
    let dir = scratch("exposure");
    let out = std::process::Command::new(binary("gaitmap-master"))
        .args([
            "run",
            "--task",
            "rastrigin",
            "--listen",
            "0.0.0.0:0",
            "--out",
            dir.join("r").to_str().unwrap(),
        ])
        .env_remove("GAITMAP_TOKEN")
        .output()
        .unwrap();
    assert!(!out.status.success());
    let stderr = String::from_utf8_lossy(&out.stderr);
    assert_eq!(stderr.lines().count(), 1, "{stderr}");
    assert!(
        stderr.contains("refusing to listen on 0.0.0.0:0 without a token"),
        "{stderr}"
    );
    assert!(!dir.join("r").exists(), "nothing was written");
}

#[test]
fn the_archive_can_be_read_while_the_map_is_built() {
    let dir = scratch("archive-service");
    let port = free_port();
    let flags = run_flags(
        "rastrigin",
        "200",
        "100000",
        "100",
        &["--local-workers", "1"],
    );
    let mut master = remote_master(&dir, &flags, port, "60");
    let url = format!("http://127.0.0.1:{port}");
    let runtime = tokio::runtime::Runtime::new().unwrap();
    runtime.block_on(async {
        let mut client = pb::archive_client::ArchiveClient::connect(url.clone())
            .await
            .unwrap();
        let info = loop {
            let info = client.info(pb::InfoRequest {}).await.unwrap().into_inner();
            if info.elites > 10 {
                break info;
            }
            tokio::time::sleep(Duration::from_millis(20)).await;
        };
        assert_eq!(
            (info.niches, info.descriptor_dim, info.genome_len),
            (200, 6, 32)
        );
        assert!(
            info.config.contains("task = \"rastrigin\""),
            "{}",
            info.config
        );
        let mut stream = client
            .elites(pb::ElitesRequest {})
            .await
            .unwrap()
            .into_inner();
        let mut elites = Vec::new();
        while let Some(elite) = stream.message().await.unwrap() {
            elites.push(elite);
        }
        assert!(
            elites.len() >= info.elites as usize,
            "{} elites streamed, {} announced",
            elites.len(),
            info.elites
        );
        let first = &elites[0];
        assert_eq!(
            (
                first.centroid.len(),
                first.descriptor.len(),
                first.genome.len()
            ),
            (6, 6, 32)
        );
        let again = client
            .get_elite(pb::GetEliteRequest { niche: first.niche })
            .await
            .unwrap()
            .into_inner();
        assert_eq!(again.niche, first.niche);
        assert!(
            again.performance >= first.performance,
            "an elite is only ever replaced by a better one"
        );
        let missing = client
            .get_elite(pb::GetEliteRequest { niche: 5000 })
            .await
            .unwrap_err();
        assert_eq!(missing.code(), tonic::Code::InvalidArgument);
    });
    let status = std::process::Command::new(binary("gaitmap-master"))
        .args(["status", &url])
        .env_remove("GAITMAP_TOKEN")
        .output()
        .unwrap();
    assert!(
        status.status.success(),
        "{}",
        String::from_utf8_lossy(&status.stderr)
    );
    let text = String::from_utf8_lossy(&status.stdout);
    assert!(text.contains("\"niches\": 200"), "{text}");
    master.kill();
}

/// A plain HTTP GET over loopback, returning the response body.
fn http_get(port: u16, path: &str) -> String {
    let (code, body) = gaitmap_e2e::http_get(port, path).expect("an HTTP answer");
    assert_eq!(code, 200, "{body}");
    body
}

#[test]
fn metrics_and_status_over_http() {
    let dir = scratch("http");
    let port = free_port();
    let http = format!("127.0.0.1:{port}");
    let out = dir.join("run");
    let cache = dir.join("cache");
    let args = [
        "run",
        "--task",
        "rastrigin",
        "--niches",
        "200",
        "--budget",
        "200000",
        "--batch-size",
        "100",
        "--threads",
        "2",
        "--http",
        &http,
        "--out",
        out.to_str().unwrap(),
        "--cvt-cache",
        cache.to_str().unwrap(),
    ];
    let mut master = Process::start(&binary("gaitmap-master"), &args, &dir.join("master.log"));
    wait_for_port(port, Duration::from_secs(60));
    let status = loop {
        let body = http_get(port, "/status");
        if body.contains("\"elites\":") && !body.contains("\"evaluations\":0,") {
            break body;
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    assert!(
        status.contains("\"niches\":200") && status.contains("\"workers\":2"),
        "{status}"
    );
    let metrics = http_get(port, "/metrics");
    assert!(
        metrics.contains("# TYPE gaitmap_evaluations_total counter"),
        "{metrics}"
    );
    let evaluations: f64 = metrics
        .lines()
        .find_map(|l| l.strip_prefix("gaitmap_evaluations_total "))
        .expect("the evaluation counter")
        .parse()
        .unwrap();
    assert!(
        evaluations > 0.0 && evaluations % 100.0 == 0.0,
        "{evaluations}"
    );
    master.kill();
}

#[test]
fn a_finished_map_is_served_to_remote_clients() {
    let dir = scratch("serve");
    let flags = run_flags("rastrigin", "100", "2000", "100", &[]);
    local_run(&dir, &flags);
    let map = dir.join("local/archive_2000.dat");
    let lines = std::fs::read_to_string(&map).unwrap().lines().count();
    let port = free_port();
    let listen = format!("127.0.0.1:{port}");
    let centroids = dir.join("local/centroids_100_6.dat");
    let args = [
        "serve",
        map.to_str().unwrap(),
        "--centroids",
        centroids.to_str().unwrap(),
        "--listen",
        &listen,
    ];
    let mut server = Process::start(&binary("gaitmap-master"), &args, &dir.join("serve.log"));
    wait_for_port(port, Duration::from_secs(30));
    let runtime = tokio::runtime::Runtime::new().unwrap();
    runtime.block_on(async {
        let mut client = pb::archive_client::ArchiveClient::connect(format!("http://{listen}"))
            .await
            .unwrap();
        let info = client.info(pb::InfoRequest {}).await.unwrap().into_inner();
        assert_eq!(
            (info.niches, info.elites as usize, info.finished),
            (100, lines, true)
        );
        let mut stream = client
            .elites(pb::ElitesRequest {})
            .await
            .unwrap()
            .into_inner();
        let mut count = 0;
        while let Some(elite) = stream.message().await.unwrap() {
            assert_eq!(elite.genome.len(), 32);
            count += 1;
        }
        assert_eq!(count, lines);
    });
    server.kill();
    // A text map without its centroids is a clear one-line error.
    let out = std::process::Command::new(binary("gaitmap-master"))
        .args(["serve", map.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(!out.status.success());
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("give its centroid file with --centroids")
    );
}

/// A throw-away CA and a certificate for localhost signed by it, made with the openssl CLI.
fn test_certificates(dir: &Path) -> (PathBuf, PathBuf, PathBuf) {
    let run = |args: &[&str]| {
        let out = std::process::Command::new("openssl")
            .args(args)
            .current_dir(dir)
            .output()
            .expect("the openssl command (Debian package openssl)");
        assert!(
            out.status.success(),
            "openssl {args:?}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    };
    run(&[
        "req",
        "-x509",
        "-newkey",
        "rsa:2048",
        "-nodes",
        "-keyout",
        "ca.key",
        "-out",
        "ca.pem",
        "-days",
        "2",
        "-subj",
        "/CN=gaitmap test CA",
    ]);
    run(&[
        "req",
        "-newkey",
        "rsa:2048",
        "-nodes",
        "-keyout",
        "server.key",
        "-out",
        "server.csr",
        "-subj",
        "/CN=localhost",
    ]);
    std::fs::write(
        dir.join("san.ext"),
        "subjectAltName=DNS:localhost,IP:127.0.0.1\n",
    )
    .unwrap();
    run(&[
        "x509",
        "-req",
        "-in",
        "server.csr",
        "-CA",
        "ca.pem",
        "-CAkey",
        "ca.key",
        "-CAcreateserial",
        "-out",
        "server.pem",
        "-days",
        "2",
        "-extfile",
        "san.ext",
    ]);
    (
        dir.join("ca.pem"),
        dir.join("server.pem"),
        dir.join("server.key"),
    )
}

#[test]
fn workers_reach_a_tls_master_with_a_pinned_ca() {
    let dir = scratch("tls");
    let (ca, cert, key) = test_certificates(&dir);
    let flags = run_flags(
        "rastrigin",
        "100",
        "1000",
        "100",
        &[
            "--tls-cert",
            cert.to_str().unwrap(),
            "--tls-key",
            key.to_str().unwrap(),
        ],
    );
    let port = free_port();
    let mut master = remote_master(&dir, &flags, port, "60");
    let https = format!("https://localhost:{port}");
    // Without the CA the worker says what is missing.
    let out = std::process::Command::new(binary("gaitmap-worker"))
        .args(["--master", &https])
        .output()
        .unwrap();
    assert!(
        String::from_utf8_lossy(&out.stderr).contains("give the CA certificate"),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let _worker = Process::start(
        &binary("gaitmap-worker"),
        &["--master", &https, "--tls-ca", ca.to_str().unwrap()],
        &dir.join("w.log"),
    );
    finish(&mut master, &dir);
    assert!(dir.join("remote/archive_1000.dat").exists());
}
