//! One evaluation of a genome in Rapier: build the gait tables, spawn the robot, step the
//! physics at 240 Hz while the servos follow the tables, and turn what happened into a
//! performance (world x of the base) and a behaviour descriptor (each foot's ground-contact share).
//!
//! Two modes: map building (an intact robot; any robot-robot contact or body-ground contact ends
//! the run with zero performance) and damaged (failed legs locked out of the way, no early end).
//! The loop is in `simulator`, what it returns in `outcome`, the world it steps in `world`.

#[cfg(test)]
mod fidelity;
pub mod fingerprint;
mod hulls;
mod outcome;
#[cfg(test)]
mod outcome_fidelity;
mod parts;
pub mod reference;
mod settings;
mod simulator;
mod support;
#[cfg(test)]
mod tests;
pub mod trace;
pub mod walk;
mod world;

pub use outcome::{Evaluation, Termination, OUTCOMES};
pub use parts::Part;
pub use settings::SimSettings;
pub use simulator::{Mode, Simulator, StepRecord, LOCKED_LEG_ANGLES};
pub use world::LinkShape;
