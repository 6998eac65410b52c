//! gaitmap's library: the hexapod model, the gait controller, and (in later modules) the
//! simulation and the algorithms. Nothing here talks to a network; the binaries do.

pub mod controller;
pub mod damage;
pub mod files;
pub mod gaits;
pub mod genome;
pub mod kinematics;
pub mod robot;
pub mod sim;
