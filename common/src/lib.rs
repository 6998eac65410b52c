//! gaitmap's library, in the order a gait travels through it: the hexapod (genome, controller,
//! kinematics, damage), its simulated evaluation, the quality-diversity algorithms that build a
//! map of gaits, and M-BOA, which adapts with that map after damage. Nothing here talks to a
//! network; the binaries do.

#![warn(missing_docs)]

pub mod hexapod;
pub mod mboa;
pub mod qd;
pub mod sim;
pub mod util;
