//! The reference simulator's figures (PyBullet with the paper's robot) that this simulation is
//! held to: the fidelity tests assert them and the simulation benchmark prints them beside its
//! timings, so a faster physics setting shows at once what it costs in fidelity.

use super::{SimSettings, Simulator};
use crate::hexapod::damage::FailedLegs;
use crate::hexapod::gaits::ReferenceGait;
use crate::util::parallel::map_on_cores;

/// The undamaged tripod's speed in the spec, m/s (5 s).
pub const TRIPOD_SPEED: f64 = 0.2832;

/// The reference simulator's tripod speeds, m/s (5 s), by failed legs. Produced by
/// `python3 tools/reference/hexapod_reference.py --all-damage` (PyBullet 3.2.7, the paper's
/// URDF and meshes from `../shared/seed_robot`); its undamaged tripod walks 0.2834 m/s against
/// the spec's 0.2832, and its scenario means are the paper's published tripod table (S1 0.142,
/// S2 0 clipped, S3 0.089, S4 0.023).
pub const DAMAGED_TRIPOD_SPEEDS: [(&[usize], f64); 21] = [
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

/// How far each damaged speed may be from the reference's, m/s (the fidelity tests' bound).
pub const DAMAGED_TOLERANCE: f64 = 0.03;

/// One damage combination: our tripod's speed and the reference's, m/s.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct DamagedSpeed {
    /// The failed legs.
    pub failed: FailedLegs,
    /// This simulation's tripod speed.
    pub speed: f64,
    /// The reference simulator's.
    pub reference: f64,
}

/// The tripod under all 21 damage combinations with `settings`, on `threads` threads, in the
/// order of [`DAMAGED_TRIPOD_SPEEDS`].
pub fn damaged_tripod_speeds(settings: &SimSettings, threads: usize) -> Vec<DamagedSpeed> {
    let sim = Simulator::new(settings.clone()).expect("embedded robot");
    let genome = ReferenceGait::Tripod.genome();
    map_on_cores(&DAMAGED_TRIPOD_SPEEDS, threads, |&(legs, reference)| {
        let failed = FailedLegs::of(legs);
        DamagedSpeed {
            failed,
            speed: sim.trial(&genome.0, &failed) / sim.settings.duration,
            reference,
        }
    })
}
