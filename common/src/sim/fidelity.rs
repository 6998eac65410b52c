//! Fidelity of the damaged robot: the tripod under all 21 damage combinations against the
//! reference simulator (PyBullet with the paper's robot), so a physics change that makes the
//! damaged robot walk unlike the reference fails CI.

use super::reference::{
    damaged_tripod_speeds, DamagedSpeed, DAMAGED_TOLERANCE, DAMAGED_TRIPOD_SPEEDS,
};
use super::*;
use crate::hexapod::damage::{FailedLegs, Scenario};

#[test]
fn the_damaged_tripod_walks_like_the_reference_in_all_21_combinations() {
    let threads = std::thread::available_parallelism().map_or(1, |n| n.get());
    let speeds = damaged_tripod_speeds(&SimSettings::default(), threads);
    let mut failures = Vec::new();
    for DamagedSpeed {
        failed,
        speed,
        reference,
    } in &speeds
    {
        if (speed - reference).abs() > DAMAGED_TOLERANCE {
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
            .filter(|d| combinations.contains(&d.failed))
            .map(|d| d.speed)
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
    assert_eq!(damaged.len(), DAMAGED_TRIPOD_SPEEDS.len());
    for combination in damaged {
        let listed = DAMAGED_TRIPOD_SPEEDS
            .iter()
            .filter(|(legs, _)| FailedLegs::of(legs) == combination)
            .count();
        assert_eq!(listed, 1, "legs {combination}");
    }
}
