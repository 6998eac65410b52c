//! The simulation fingerprint: crate versions, the settings, and a hash of a fixed reference
//! evaluation. Two workers with the same fingerprint give bit-identical results, so a master can
//! refuse one whose build or platform would silently change a map.

use super::settings::SimSettings;
use super::{Mode, Simulator};
use crate::hexapod::gaits::ReferenceGait;
use crate::hexapod::robot::ModelError;
use crate::util::hash::Fnv1a;
use std::fmt;

/// The fingerprint of this build's simulator with the default settings: what every worker
/// reports when it joins and every checkpoint records.
pub fn this_build() -> Result<String, ModelError> {
    Ok(Simulator::new(SimSettings::default())?
        .fingerprint()
        .to_string())
}

/// The rapier3d version the workspace pins (checked against Cargo.toml by a test).
pub const RAPIER_VERSION: &str = "0.36.1";

/// Identity of a simulator build and configuration.
#[derive(Clone, Debug, PartialEq, Eq)]
pub struct Fingerprint {
    /// `gaitmap-common X; rapier3d Y`.
    pub versions: String,
    /// FNV-1a of the settings and of the bits of a 1-s tripod evaluation.
    pub reference_hash: u64,
}

impl fmt::Display for Fingerprint {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "{}; reference {:016x}",
            self.versions, self.reference_hash
        )
    }
}

impl Simulator {
    /// Runs the reference evaluation (1 s of the tripod with these settings) and fingerprints it.
    pub fn fingerprint(&self) -> Fingerprint {
        let mut reference = self.clone();
        reference.settings.duration = 1.0;
        let e = reference.evaluate(&ReferenceGait::Tripod.genome(), Mode::MapBuilding);
        let mut hash = Fnv1a::new();
        hash.write(format!("{:?}", self.settings).as_bytes());
        hash.write(&e.performance.to_bits().to_le_bytes());
        for d in e.descriptor {
            hash.write(&d.to_bits().to_le_bytes());
        }
        hash.write(e.termination.to_string().as_bytes());
        Fingerprint {
            versions: format!(
                "gaitmap-common {}; rapier3d {RAPIER_VERSION}",
                env!("CARGO_PKG_VERSION")
            ),
            reference_hash: hash.finish(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sim::SimSettings;

    #[test]
    fn the_pinned_rapier_version_is_the_one_reported() {
        let manifest = include_str!("../../../Cargo.toml");
        assert!(
            manifest.contains(&format!("rapier3d = \"={RAPIER_VERSION}\"")),
            "update RAPIER_VERSION"
        );
    }

    #[test]
    fn fingerprints_are_stable_and_see_setting_changes() {
        let sim = Simulator::new(SimSettings::default()).unwrap();
        assert_eq!(sim.fingerprint(), sim.fingerprint());
        let other = Simulator::new(SimSettings {
            servo_gain: 20.0,
            ..SimSettings::default()
        })
        .unwrap();
        assert_ne!(
            sim.fingerprint().reference_hash,
            other.fingerprint().reference_hash
        );
        assert!(sim
            .fingerprint()
            .to_string()
            .starts_with("gaitmap-common 0.1.0; rapier3d 0.36.1; reference "));
    }
}
