//! Who may join: the token, the exposure rule, and TLS with a pinned CA.

use super::{finish, remote_master, run_flags};
use gaitmap_e2e::{binary, free_port, scratch, wait_for_port, Process};
use std::path::{Path, PathBuf};
use std::time::Duration;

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
