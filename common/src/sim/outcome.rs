//! What one evaluation gives: the performance, the behaviour descriptor and how the walk ended,
//! with the outcome classes the command line, the Python package and the fidelity tools count.

use super::parts::Part;
use crate::hexapod::controller::Infeasible;
use crate::hexapod::robot::LEG_COUNT;
use std::fmt;

/// The classes of how a walk ends, as the command line, the Python package and the fidelity
/// tools name them; the gRPC `Ending` enum numbers them in this order.
pub const OUTCOMES: [&str; 4] = ["completed", "collided", "infeasible", "non-finite"];

/// Why an evaluation ended.
#[derive(Clone, Debug, PartialEq)]
pub enum Termination {
    /// Ran the full duration.
    Completed,
    /// Never simulated: the controller cannot run the genome.
    Infeasible(Infeasible),
    /// Two robot parts touched (map building).
    RobotCollision {
        /// The physics step, from 0.
        step: usize,
        /// One part.
        first: Part,
        /// The other.
        second: Part,
    },
    /// A link other than a tibia touched the ground (map building).
    BodyGround {
        /// The physics step, from 0.
        step: usize,
        /// The part that touched.
        part: Part,
    },
    /// The physics produced a non-finite state.
    NonFinite {
        /// The physics step, from 0.
        step: usize,
    },
}

impl Termination {
    /// Whether the result is a real measurement (only completed runs are).
    pub fn is_valid(&self) -> bool {
        matches!(self, Termination::Completed)
    }

    /// The class a fidelity comparison counts (one of [`OUTCOMES`]) and the physics step
    /// (from 0) after which the run stopped, if it did.
    pub fn outcome(&self) -> (&'static str, Option<usize>) {
        let (class, step) = self.outcome_index();
        (OUTCOMES[class], step)
    }

    /// The class as its index in [`OUTCOMES`] (the wire's `Ending`), and the step.
    pub fn outcome_index(&self) -> (usize, Option<usize>) {
        match self {
            Termination::Completed => (0, None),
            Termination::RobotCollision { step, .. } | Termination::BodyGround { step, .. } => {
                (1, Some(*step))
            }
            Termination::Infeasible(_) => (2, None),
            Termination::NonFinite { step } => (3, Some(*step)),
        }
    }
}

impl fmt::Display for Termination {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Termination::Completed => write!(f, "completed"),
            Termination::Infeasible(why) => write!(f, "infeasible: {why}"),
            Termination::RobotCollision {
                step,
                first,
                second,
            } => {
                write!(
                    f,
                    "leg collision at step {step}: {} touched {}",
                    first.describe(),
                    second.describe()
                )
            }
            Termination::BodyGround { step, part } => {
                write!(
                    f,
                    "body-ground contact at step {step}: {} touched the ground",
                    part.describe()
                )
            }
            Termination::NonFinite { step } => write!(f, "non-finite physics state at step {step}"),
        }
    }
}

/// The outcome of one evaluation.
#[derive(Clone, Debug, PartialEq)]
pub struct Evaluation {
    /// World x of the base after the run, m per `duration` (0 unless completed).
    pub performance: f64,
    /// Share of steps each foot touched the ground (zeros unless completed).
    pub descriptor: [f64; LEG_COUNT],
    /// How the run ended.
    pub termination: Termination,
}

/// The evaluation of a walk that ended early (or never started): no performance, no behaviour.
pub(super) fn failed(termination: Termination) -> Evaluation {
    Evaluation {
        performance: 0.0,
        descriptor: [0.0; LEG_COUNT],
        termination,
    }
}
