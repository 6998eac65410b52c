//! Fidelity of the damaged robot: the tripod under all 21 damage combinations against the
//! reference simulator (PyBullet with the paper's robot), so a physics change that makes the
//! damaged robot walk unlike the reference fails CI.

use super::*;
use crate::hexapod::damage::{FailedLegs, Scenario};
use crate::hexapod::gaits::ReferenceGait;
use crate::util::parallel::map_on_cores;

/// The reference simulator's tripod speeds, m/s (5 s), by failed legs. Produced by
/// `python3 tools/reference/hexapod_reference.py --all-damage` (PyBullet 3.2.7, the paper's
/// URDF and meshes from `../shared/seed_robot`); its undamaged tripod walks 0.2834 m/s against
/// the spec's 0.2832, and its scenario means are the paper's published tripod table (S1 0.142,
/// S2 0 clipped, S3 0.089, S4 0.023).
const REFERENCE: [(&[usize], f64); 21] = [
    (&[1], 0.1934),
    (&[2], 0.0642),
    (&[3], 0.1517),
    (&[4], 0.1525),
    (&[5], 0.0990),
    (&[6], 0.1896),
    (&[1, 4], -0.0140),
    (&[2, 5], -0.0164),
    (&[3, 6], -0.0116),
    (&[1, 3], 0.0696),
    (&[2, 4], 0.1151),
    (&[3, 5], 0.1365),
    (&[4, 6], 0.0202),
    (&[1, 5], 0.1110),
    (&[2, 6], 0.0803),
    (&[1, 2], 0.0252),
    (&[2, 3], 0.0163),
    (&[3, 4], -0.0145),
    (&[4, 5], 0.0282),
    (&[5, 6], 0.0409),
    (&[1, 6], 0.0287),
];

/// How far each damaged speed may be from the reference's, m/s.
const TOLERANCE: f64 = 0.03;

fn tripod_speeds() -> Vec<(FailedLegs, f64, f64)> {
    let sim = Simulator::new(SimSettings::default()).expect("embedded robot");
    let genome = ReferenceGait::Tripod.genome();
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    map_on_cores(&REFERENCE, threads, |&(legs, reference)| {
        let failed = FailedLegs::of(legs);
        let speed = sim.trial(&genome.0, &failed) / sim.settings.duration;
        (failed, speed, reference)
    })
}

#[test]
fn the_damaged_tripod_walks_like_the_reference_in_all_21_combinations() {
    let speeds = tripod_speeds();
    let mut failures = Vec::new();
    for (failed, speed, reference) in &speeds {
        if (speed - reference).abs() > TOLERANCE {
            failures.push(format!(
                "legs {failed}: {speed:.4} m/s, reference {reference:.4}"
            ));
        }
    }
    assert!(failures.is_empty(), "{}", failures.join("\n"));

    let mean = |scenario: Scenario| {
        let combinations = scenario.combinations();
        let speeds: Vec<f64> = speeds
            .iter()
            .filter(|(f, _, _)| combinations.contains(f))
            .map(|(_, s, _)| *s)
            .collect();
        assert_eq!(speeds.len(), combinations.len(), "{scenario}");
        speeds.iter().sum::<f64>() / speeds.len() as f64
    };
    let [s1, s2, s3, s4] = [Scenario::S1, Scenario::S2, Scenario::S3, Scenario::S4].map(mean);
    assert!(
        s1 > s3 && s3 > s4 && s4 > s2,
        "scenario means S1 {s1:.4}, S2 {s2:.4}, S3 {s3:.4}, S4 {s4:.4}: expected S1 > S3 > S4 > S2"
    );
    assert!(
        s2 <= 0.0,
        "S2 (opposite legs failed) walks {s2:.4} m/s on average"
    );
}

#[test]
fn the_reference_table_covers_every_damage_combination_once() {
    let damaged: Vec<FailedLegs> = Scenario::DAMAGED
        .iter()
        .flat_map(|s| s.combinations())
        .collect();
    assert_eq!(damaged.len(), REFERENCE.len());
    for combination in damaged {
        let listed = REFERENCE
            .iter()
            .filter(|(legs, _)| FailedLegs::of(legs) == combination)
            .count();
        assert_eq!(listed, 1, "legs {combination}");
    }
}
