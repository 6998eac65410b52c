//! The evaluation backend: batches from outside optimizers walked on remote workers, in order,
//! with the bits of an in-process walk, whoever of several clients sent them.

use super::worker;
use gaitmap_common::hexapod::damage::FailedLegs;
use gaitmap_common::hexapod::gaits::ReferenceGait;
use gaitmap_common::hexapod::genome::{Genome, GENOME_LEN};
use gaitmap_common::sim::{Mode, SimSettings, Simulator};
use gaitmap_e2e::{binary, free_port, scratch, wait_for_port, Process};
use gaitmap_proto as pb;
use std::time::Duration;

/// The tripod, a tripod with a slower cycle and a wider stance, and genomes of constant genes
/// (most of them infeasible): walks that complete, collide and never start.
fn genomes() -> Vec<f64> {
    let tripod = ReferenceGait::Tripod.genome().0;
    let mut genes = tripod.to_vec();
    for g in [0.2, 0.35, 0.5, 0.65, 0.8] {
        genes.extend([g; GENOME_LEN]);
    }
    for edit in [0.1, -0.1] {
        genes.extend(tripod.iter().map(|g| (g + edit).clamp(0.0, 1.0)));
    }
    genes
}

fn in_process(genes: &[f64], walk: &pb::WalkSettings) -> pb::EvaluateReply {
    let legs: Vec<usize> = walk.failed_legs.iter().map(|&l| l as usize).collect();
    let mode = Mode::with_failed(FailedLegs::checked(&legs).unwrap());
    let sim = Simulator::new(SimSettings::walking(walk.duration_s).unwrap()).unwrap();
    let mut reply = pb::EvaluateReply::default();
    for genome in genes.chunks(GENOME_LEN) {
        let e = sim.evaluate(&Genome::new(genome).unwrap(), mode);
        let (ending, step) = e.termination.outcome_index();
        reply.performance.push(e.performance);
        reply.descriptors.extend(e.descriptor);
        reply.endings.push(ending as i32);
        reply.stop_steps.push(step.map_or(-1, |s| s as i64));
    }
    reply
}

#[test]
fn batches_of_two_clients_come_back_whole_in_order_and_as_walked_in_process() {
    let dir = scratch("backend");
    let port = free_port();
    let listen = format!("127.0.0.1:{port}");
    let _master = Process::start(
        &binary("gaitmap-master"),
        &["backend", "--listen", &listen],
        &dir.join("master.log"),
    );
    wait_for_port(port, Duration::from_secs(60));
    let _workers = [worker(&dir, port, "w1"), worker(&dir, port, "w2")];
    let url = format!("http://{listen}");
    let runtime = tokio::runtime::Runtime::new().unwrap();
    let genes = genomes();
    let walks = [
        pb::WalkSettings {
            failed_legs: vec![],
            duration_s: 2.0,
        },
        pb::WalkSettings {
            failed_legs: vec![2, 5],
            duration_s: 1.5,
        },
    ];
    let replies = runtime.block_on(async {
        let client = pb::ClientAccess::default()
            .batches_client(&url)
            .await
            .unwrap();
        let calls = walks.iter().map(|walk| {
            let mut client = client.clone();
            let request = pb::EvaluateRequest {
                genomes: genes.clone(),
                walk: Some(walk.clone()),
            };
            tokio::spawn(async move { client.evaluate(request).await })
        });
        let mut replies = Vec::new();
        for call in calls.collect::<Vec<_>>() {
            replies.push(call.await.unwrap().unwrap().into_inner());
        }
        replies
    });
    for (reply, walk) in replies.iter().zip(&walks) {
        assert_eq!(reply, &in_process(&genes, walk), "{walk:?}");
    }
    let endings: Vec<i32> = replies.iter().flat_map(|r| r.endings.clone()).collect();
    for ending in [pb::Ending::Completed, pb::Ending::Infeasible] {
        assert!(endings.contains(&(ending as i32)), "{endings:?}");
    }

    // A bad batch is refused whole, with the command line's words.
    let refused = runtime.block_on(async {
        let mut client = pb::ClientAccess::default()
            .batches_client(&url)
            .await
            .unwrap();
        let request = pb::EvaluateRequest {
            genomes: genes.clone(),
            walk: Some(pb::WalkSettings {
                failed_legs: vec![7],
                duration_s: 1.0,
            }),
        };
        client.evaluate(request).await.unwrap_err()
    });
    assert_eq!(refused.code(), tonic::Code::InvalidArgument);
    assert_eq!(
        refused.message(),
        "leg 7 does not exist: legs are numbered 1-6"
    );
}
