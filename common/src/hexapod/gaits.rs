//! The named reference gaits: the paper's tripod (the baseline every result is compared with)
//! and the classic wave and quadruped patterns, all as genomes the controller accepts.

use crate::hexapod::genome::{GaitParams, Genome, LegParams};
use crate::hexapod::robot::LEG_COUNT;
use std::fmt;
use std::str::FromStr;

/// A gait known by name.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ReferenceGait {
    /// Legs 1, 3, 5 and 2, 4, 6 alternate, duty factor 1/2.
    Tripod,
    /// One leg swings at a time, duty factor 5/6.
    Wave,
    /// Two legs swing at a time, duty factor 2/3.
    Quadruped,
}

impl ReferenceGait {
    /// Every named gait.
    pub const ALL: [ReferenceGait; 3] = [
        ReferenceGait::Tripod,
        ReferenceGait::Wave,
        ReferenceGait::Quadruped,
    ];

    /// The name accepted on command lines.
    pub fn name(self) -> &'static str {
        match self {
            ReferenceGait::Tripod => "tripod",
            ReferenceGait::Wave => "wave",
            ReferenceGait::Quadruped => "quadruped",
        }
    }

    /// Physical parameters: the tripod's body and leg placement, with each pattern's phases.
    pub fn params(self) -> GaitParams {
        let (phases, beta): ([f64; LEG_COUNT], f64) = match self {
            ReferenceGait::Tripod => ([0.5, 0.0, 0.5, 0.0, 0.5, 0.0], 0.5),
            ReferenceGait::Wave => (std::array::from_fn(|i| i as f64 / 6.0), 5.0 / 6.0),
            ReferenceGait::Quadruped => (
                [0.0, 1.0 / 3.0, 2.0 / 3.0, 0.0, 1.0 / 3.0, 2.0 / 3.0],
                2.0 / 3.0,
            ),
        };
        GaitParams {
            h: 0.14,
            v: 0.3,
            legs: phases.map(|phi| LegParams {
                r: 0.15,
                theta: 0.0,
                s: 0.05,
                phi,
                beta,
            }),
        }
    }

    /// The genome of this gait.
    pub fn genome(self) -> Genome {
        Genome::encode(&self.params()).expect("reference gaits lie inside the gene ranges")
    }
}

impl fmt::Display for ReferenceGait {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl FromStr for ReferenceGait {
    type Err = String;
    fn from_str(name: &str) -> Result<ReferenceGait, String> {
        ReferenceGait::ALL
            .into_iter()
            .find(|g| g.name() == name)
            .ok_or_else(|| {
                let names: Vec<&str> = ReferenceGait::ALL.iter().map(|g| g.name()).collect();
                format!(
                    "unknown gait {name:?}; the named gaits are {}",
                    names.join(", ")
                )
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tripod_genome_decodes_to_the_papers_tripod() {
        let genome = ReferenceGait::Tripod.genome();
        assert!((genome.0[0] - 0.7).abs() < 1e-12 && (genome.0[1] - 0.6).abs() < 1e-12);
        let leg1 = &genome.0[2..7];
        let expected = [0.5, 0.5, 0.04 / 0.19, 0.5, 0.5];
        assert!(
            leg1.iter()
                .zip(expected)
                .all(|(a, b)| (a - b).abs() < 1e-12),
            "{leg1:?}"
        );
        let p = genome.decode();
        assert!((p.h - 0.14).abs() < 1e-12 && (p.v - 0.3).abs() < 1e-12);
        for (i, leg) in p.legs.iter().enumerate() {
            assert!(
                (leg.r - 0.15).abs() < 1e-12
                    && leg.theta.abs() < 1e-12
                    && (leg.s - 0.05).abs() < 1e-12
            );
            assert_eq!(leg.phi, if i % 2 == 0 { 0.5 } else { 0.0 });
            assert_eq!(leg.beta, 0.5);
        }
    }

    #[test]
    fn names_parse_and_unknown_names_list_the_choices() {
        assert_eq!("wave".parse::<ReferenceGait>(), Ok(ReferenceGait::Wave));
        let err = "trot".parse::<ReferenceGait>().unwrap_err();
        assert_eq!(
            err,
            "unknown gait \"trot\"; the named gaits are tripod, wave, quadruped"
        );
    }
}
