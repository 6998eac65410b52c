//! Leg failures: sets of failed legs and the paper's five failure scenarios (S0, no failure, and
//! the 21 damage combinations of S1-S4).

use crate::hexapod::robot::LEG_COUNT;
use std::fmt;
use std::str::FromStr;

/// Why a set of failed legs was refused, in the words of `--failed-legs`.
#[derive(Clone, Debug, PartialEq, Eq, thiserror::Error)]
pub enum LegsError {
    /// A field that is not a number.
    #[error("{0:?} is not a leg number (1-6)")]
    NotANumber(String),
    /// A number that is not a leg.
    #[error("leg {0} does not exist: legs are numbered 1-6")]
    NoSuchLeg(usize),
    /// A leg given twice.
    #[error("leg {0} is listed twice")]
    Twice(usize),
    /// Every leg.
    #[error("all six legs failed: nothing could walk")]
    All,
}

/// A set of failed legs (leg numbers 1..=6).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub struct FailedLegs(pub [bool; LEG_COUNT]);

impl FailedLegs {
    /// The set of the given leg numbers.
    pub fn of(legs: &[usize]) -> FailedLegs {
        let mut set = [false; LEG_COUNT];
        for &leg in legs {
            set[leg - 1] = true;
        }
        FailedLegs(set)
    }

    /// Failed leg numbers in ascending order.
    pub fn legs(&self) -> Vec<usize> {
        (1..=LEG_COUNT).filter(|&leg| self.0[leg - 1]).collect()
    }
}

impl fmt::Display for FailedLegs {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let legs: Vec<String> = self.legs().iter().map(usize::to_string).collect();
        if legs.is_empty() {
            f.write_str("none")
        } else {
            f.write_str(&legs.join(","))
        }
    }
}

impl FailedLegs {
    /// The set of `legs` as a user gives them (the Python package, the batch service): leg
    /// numbers 1..=6, each at most once, at most 5 legs; the messages of `--failed-legs`.
    pub fn checked(legs: &[usize]) -> Result<FailedLegs, LegsError> {
        let mut set = [false; LEG_COUNT];
        for &leg in legs {
            if !(1..=LEG_COUNT).contains(&leg) {
                return Err(LegsError::NoSuchLeg(leg));
            }
            if std::mem::replace(&mut set[leg - 1], true) {
                return Err(LegsError::Twice(leg));
            }
        }
        if set.iter().all(|&f| f) {
            return Err(LegsError::All);
        }
        Ok(FailedLegs(set))
    }
}

impl FromStr for FailedLegs {
    type Err = LegsError;
    /// Parses `1,4` (or `none`); leg numbers are 1..=6, each at most once, at most 5 legs.
    fn from_str(text: &str) -> Result<FailedLegs, LegsError> {
        let text = text.trim();
        if text.is_empty() || text == "none" {
            return Ok(FailedLegs::default());
        }
        let legs = text
            .split(',')
            .map(|field| {
                field
                    .trim()
                    .parse()
                    .map_err(|_| LegsError::NotANumber(field.to_string()))
            })
            .collect::<Result<Vec<usize>, LegsError>>()?;
        FailedLegs::checked(&legs)
    }
}

/// The paper's failure scenarios.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Scenario {
    /// No failure.
    S0,
    /// One leg.
    S1,
    /// Two legs separated by two.
    S2,
    /// Two legs separated by one.
    S3,
    /// Two adjacent legs.
    S4,
}

impl Scenario {
    /// All scenarios in order.
    pub const ALL: [Scenario; 5] = [
        Scenario::S0,
        Scenario::S1,
        Scenario::S2,
        Scenario::S3,
        Scenario::S4,
    ];

    /// The scenarios with failed legs, S1-S4: 21 combinations in all.
    pub const DAMAGED: [Scenario; 4] = [Scenario::S1, Scenario::S2, Scenario::S3, Scenario::S4];

    /// The leg combinations of this scenario, in the paper's order.
    pub fn combinations(self) -> Vec<FailedLegs> {
        let pairs: &[[usize; 2]] = match self {
            Scenario::S0 => return vec![FailedLegs::default()],
            Scenario::S1 => return (1..=LEG_COUNT).map(|leg| FailedLegs::of(&[leg])).collect(),
            Scenario::S2 => &[[1, 4], [2, 5], [3, 6]],
            Scenario::S3 => &[[1, 3], [2, 4], [3, 5], [4, 6], [5, 1], [6, 2]],
            Scenario::S4 => &[[1, 2], [2, 3], [3, 4], [4, 5], [5, 6], [6, 1]],
        };
        pairs.iter().map(|pair| FailedLegs::of(pair)).collect()
    }
}

impl fmt::Display for Scenario {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{self:?}")
    }
}

impl FromStr for Scenario {
    type Err = String;
    fn from_str(text: &str) -> Result<Scenario, String> {
        Scenario::ALL
            .into_iter()
            .find(|s| s.to_string().eq_ignore_ascii_case(text.trim()))
            .ok_or_else(|| {
                format!("unknown scenario {text:?}: the scenarios are S0, S1, S2, S3, S4")
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn twenty_one_damage_combinations_plus_the_intact_robot() {
        let combinations = |scenarios: &[Scenario]| -> Vec<FailedLegs> {
            scenarios.iter().flat_map(|s| s.combinations()).collect()
        };
        let damaged = combinations(&Scenario::DAMAGED);
        assert_eq!(damaged.len(), 21);
        assert!(damaged.iter().all(|f| !f.legs().is_empty()));
        let all = combinations(&Scenario::ALL);
        assert_eq!(all.len(), 22);
        assert_eq!(all[0], FailedLegs::default());
        let unique: std::collections::HashSet<_> = all.iter().collect();
        assert_eq!(unique.len(), all.len());
        assert_eq!(Scenario::S3.combinations()[4].legs(), vec![1, 5]);
    }

    #[test]
    fn failed_legs_parse_with_clear_errors() {
        assert_eq!("1,4".parse::<FailedLegs>().unwrap().legs(), vec![1, 4]);
        assert_eq!("none".parse::<FailedLegs>().unwrap(), FailedLegs::default());
        assert_eq!(
            "7".parse::<FailedLegs>().unwrap_err().to_string(),
            "leg 7 does not exist: legs are numbered 1-6"
        );
        assert_eq!(
            "2,2".parse::<FailedLegs>().unwrap_err().to_string(),
            "leg 2 is listed twice"
        );
        assert!("x"
            .parse::<FailedLegs>()
            .unwrap_err()
            .to_string()
            .contains("not a leg number"));
        assert_eq!("s4".parse::<Scenario>(), Ok(Scenario::S4));
    }
}
