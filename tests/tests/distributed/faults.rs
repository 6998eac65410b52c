//! Workers that die and clients that send garbage: nothing is lost and the run goes on.

use super::{fingerprint, finish, local_run, read, remote_master, run_flags, worker, RUN_TIMEOUT};
use gaitmap_e2e::{free_port, http_get, scratch, Process};
use gaitmap_proto as pb;
use std::time::Duration;

/// The port of the live map page the master announced in its log.
fn live_page_port(log: &std::path::Path) -> u16 {
    let text = String::from_utf8_lossy(&read(log)).into_owned();
    text.split("live map page: http://127.0.0.1:")
        .nth(1)
        .and_then(|rest| rest.split('/').next())
        .and_then(|port| port.parse().ok())
        .unwrap_or_else(|| panic!("the master announced no page:\n{text}"))
}

/// Whether the worker called `name` holds two chunks or more now, by the master's /status.
fn holds_chunks(http: u16, name: &str) -> bool {
    let Some((200, body)) = http_get(http, "/status") else {
        return false;
    };
    let status: serde_json::Value = serde_json::from_str(&body).unwrap_or_default();
    status["worker_list"].as_array().is_some_and(|workers| {
        workers
            .iter()
            .any(|w| w["name"] == name && w["leased_chunks"].as_u64().unwrap_or(0) >= 2)
    })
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
    // Kill it while it holds at least two chunks, as the master's /status shows them (a fixed
    // wait let the run end first on a loaded machine; with one chunk in hand the victim could
    // return it between the look and the kill, leaving nothing to re-dispatch).
    let http = live_page_port(&dir.join("master.log"));
    while !holds_chunks(http, "victim") {
        assert!(
            start.elapsed() < RUN_TIMEOUT,
            "the victim never held a chunk"
        );
        std::thread::sleep(Duration::from_millis(5));
    }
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
            ..Default::default()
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
