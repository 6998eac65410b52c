//! The HTTP endpoints: Prometheus metrics and the JSON status.

use gaitmap_e2e::{binary, free_port, scratch, wait_for_port, Process};
use std::time::Duration;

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
