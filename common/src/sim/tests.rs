//! Fidelity and behaviour tests of the simulated robot against the reference simulator's numbers.

use super::reference::TRIPOD_SPEED;
use super::world::World;
use super::*;
use crate::hexapod::damage::FailedLegs;
use crate::hexapod::gaits::ReferenceGait;
use crate::hexapod::genome::{GaitParams, Genome};
use crate::hexapod::robot::{JointKind, RobotModel, LEG_COUNT};

fn simulator(duration: f64) -> Simulator {
    Simulator::new(SimSettings {
        duration,
        ..SimSettings::default()
    })
    .expect("embedded robot")
}

fn tripod_with(edit: impl Fn(&mut GaitParams)) -> Genome {
    let mut params = ReferenceGait::Tripod.params();
    edit(&mut params);
    Genome::encode(&params).unwrap()
}

fn trace(sim: &Simulator, genome: &Genome, mode: Mode) -> (Evaluation, Vec<StepRecord>) {
    let mut records = Vec::new();
    let evaluation = sim.evaluate_traced(genome, mode, |r| records.push(r.clone()));
    (evaluation, records)
}

#[test]
fn undamaged_tripod_walks_like_the_reference() {
    let sim = simulator(5.0);
    let (e, records) = trace(&sim, &ReferenceGait::Tripod.genome(), Mode::MapBuilding);
    assert_eq!(e.termination, Termination::Completed);
    let speed = e.performance / 5.0;
    assert!(
        (speed / TRIPOD_SPEED - 1.0).abs() <= 0.03,
        "tripod speed {speed} m/s, reference {TRIPOD_SPEED}"
    );
    assert_eq!(records.len(), 1200);
    for r in &records {
        assert!(
            (0.12..=0.16).contains(&r.position[2]),
            "base height {} at step {}",
            r.position[2],
            r.step
        );
    }
    let last = records.last().unwrap();
    assert!(
        last.position[1].abs() < 0.1,
        "lateral drift {} m",
        last.position[1]
    );
    let yaw_change = last.orientation[2] - std::f64::consts::FRAC_PI_6;
    assert!(yaw_change.abs() < 0.1, "yaw changed by {yaw_change} rad");
    for (leg, share) in e.descriptor.iter().enumerate() {
        assert!(
            (0.5..=0.65).contains(share),
            "leg {} duty factor {share}",
            leg + 1
        );
    }
}

#[test]
fn every_tripod_foot_is_on_the_ground_at_the_start() {
    let (_, records) = trace(
        &simulator(0.05),
        &ReferenceGait::Tripod.genome(),
        Mode::MapBuilding,
    );
    assert_eq!(records[0].feet, [true; LEG_COUNT]);
}

#[test]
fn failed_legs_stay_locked_and_give_no_support() {
    let failed = FailedLegs::of(&[1, 4]);
    let (e, records) = trace(
        &simulator(2.0),
        &ReferenceGait::Tripod.genome(),
        Mode::Damaged { failed: failed.0 },
    );
    assert_eq!(e.termination, Termination::Completed);
    for r in &records {
        for leg in [0, 3] {
            for (q, lock) in r.joints[leg].iter().zip(LOCKED_LEG_ANGLES) {
                assert!(
                    (q - lock).abs() < 10f64.to_radians(),
                    "leg {} joint at {q}, lock {lock}",
                    leg + 1
                );
            }
            assert!(
                !r.feet[leg],
                "a locked leg touched the ground at step {}",
                r.step
            );
        }
    }
    assert_eq!((e.descriptor[0], e.descriptor[3]), (0.0, 0.0));
}

#[test]
fn crossing_legs_end_with_the_leg_collision_reason() {
    // Legs 1 and 2 both reach for the point between them.
    let genome = tripod_with(|p| {
        p.v = 0.0;
        p.legs[0].theta = 1.0;
        p.legs[1].theta = -1.0;
    });
    let e = simulator(1.0).evaluate(&genome, Mode::MapBuilding);
    let Termination::RobotCollision { first, second, .. } = e.termination else {
        panic!("expected a leg collision, got {}", e.termination);
    };
    let legs = [first, second].map(|p| match p {
        Part::Leg { leg, .. } => leg,
        other => panic!("a leg was expected, not {}", other.describe()),
    });
    assert!(legs.contains(&1) && legs.contains(&2), "{legs:?}");
    assert_eq!((e.performance, e.descriptor), (0.0, [0.0; LEG_COUNT]));
}

#[test]
fn a_dragging_body_ends_with_the_body_ground_reason() {
    // At 3 cm the coxae hang 2 mm above the ground.
    let genome = tripod_with(|p| {
        p.h = 0.03;
        p.legs.iter_mut().for_each(|leg| leg.r = 0.2);
    });
    let e = simulator(1.0).evaluate(&genome, Mode::MapBuilding);
    let Termination::BodyGround { part, .. } = e.termination else {
        panic!("expected the body on the ground, got {}", e.termination);
    };
    assert!(
        !matches!(
            part,
            Part::Leg {
                link: JointKind::Tibia,
                ..
            } | Part::Ground
        ),
        "{part:?}"
    );
    assert!(e
        .termination
        .to_string()
        .starts_with("body-ground contact at step"));
    // The damaged-robot evaluation never stops early.
    let damaged = simulator(1.0).evaluate(
        &genome,
        Mode::Damaged {
            failed: [false; LEG_COUNT],
        },
    );
    assert_eq!(damaged.termination, Termination::Completed);
}

#[test]
fn infeasible_genomes_are_not_simulated() {
    let genome = tripod_with(|p| p.legs[2].r = 0.3);
    let e = simulator(5.0).evaluate(&genome, Mode::MapBuilding);
    assert!(
        matches!(e.termination, Termination::Infeasible(_)),
        "{}",
        e.termination
    );
    assert_eq!((e.performance, e.descriptor), (0.0, [0.0; LEG_COUNT]));
}

#[test]
fn repeated_evaluations_are_bit_identical() {
    let sim = simulator(1.0);
    let genome = tripod_with(|p| {
        p.v = 0.22;
        p.legs[3].s = 0.08;
    });
    let bits = |e: &Evaluation| (e.performance.to_bits(), e.descriptor.map(f64::to_bits));
    let first = sim.evaluate(&genome, Mode::MapBuilding);
    let second = sim.evaluate(&genome, Mode::MapBuilding);
    assert_eq!(first.termination, Termination::Completed);
    assert_eq!(bits(&first), bits(&second));
    assert_ne!(first.performance, 0.0);
}

#[test]
fn evaluations_are_the_ones_earlier_builds_computed() {
    // Changes meant to make the simulation cheaper without changing it (the position limits
    // switched on only for steps in which they can act) must keep every bit: the 5-s tripod
    // intact, with legs 1 and 4 locked, and a wider gait. A change that moves a value on
    // purpose updates the hash here, and its commit says so (and CHANGELOG.md).
    let sim = simulator(5.0);
    let wide = tripod_with(|p| {
        p.v = 0.3;
        for leg in &mut p.legs {
            leg.s = 0.12;
        }
    });
    let runs = [
        (ReferenceGait::Tripod.genome(), Mode::MapBuilding),
        (
            ReferenceGait::Tripod.genome(),
            Mode::with_failed(FailedLegs::of(&[1, 4])),
        ),
        (wide, Mode::MapBuilding),
    ];
    let mut bytes = Vec::new();
    for (genome, mode) in runs {
        let e = sim.evaluate(&genome, mode);
        bytes.extend(e.performance.to_bits().to_le_bytes());
        e.descriptor
            .iter()
            .for_each(|d| bytes.extend(d.to_bits().to_le_bytes()));
        bytes.extend(e.termination.to_string().bytes());
    }
    let hash = crate::util::hash::Fnv1a::of(&bytes);
    assert_eq!(hash, 0x738a_8c61_0502_a116, "hash {hash:#018x}");
}

#[test]
fn a_joint_driven_past_its_limit_is_held_at_it() {
    // The limits are switched on only for steps in which they can act; a servo told to go
    // past one (the controller never does) must still be stopped there.
    let model = RobotModel::embedded().expect("embedded robot");
    let settings = SimSettings::default();
    let limit = model.legs[0].joints[2].limits.upper;
    let mut targets = [[0.0, 0.6, -1.8]; LEG_COUNT];
    targets[0][2] = limit + 0.3;
    let mut world = World::new(&model, &settings, 0.5, &targets, &[false; LEG_COUNT], None);
    for _ in 0..48 {
        world.command(&targets, settings.servo_gain);
        world.physics.step();
    }
    let q = world.joint_angles()[0][2];
    assert!(
        q <= limit + 0.01,
        "tibia of leg 1 at {q:.4} rad, its upper limit {limit:.4}"
    );
    assert!(
        q > limit - 0.05,
        "tibia of leg 1 at {q:.4} rad, not pressed against {limit:.4}"
    );
}
