//! The parts of the simulated world a contact is between: the ground, the body, a leg's link.

use crate::hexapod::robot::JointKind;

/// What a collider belongs to, for contact classification.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Part {
    /// The ground plane.
    Ground,
    /// The robot's body.
    Base,
    /// A leg link: leg number 1..=6 and which link.
    Leg {
        /// The leg, 1..=6.
        leg: usize,
        /// The link, named after the joint that moves it.
        link: JointKind,
    },
}

impl Part {
    /// A readable name, e.g. "tibia of leg 3".
    pub fn describe(self) -> String {
        match self {
            Part::Ground => "the ground".into(),
            Part::Base => "the body".into(),
            Part::Leg { leg, link } => format!("the {link} of leg {leg}"),
        }
    }
}
