//! The archive service: the map read while it is built, and a finished map served.

use super::{local_run, remote_master, run_flags};
use gaitmap_e2e::{binary, free_port, scratch, succeeded, wait_for_port, Process};
use gaitmap_proto as pb;
use std::time::Duration;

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
    let text = succeeded(&status);
    assert!(text.contains("\"niches\": 200"), "{text}");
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
