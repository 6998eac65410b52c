//! The robot and what drives it: the URDF model, the 32-gene genome, the leg kinematics, the
//! trajectory gait controller that turns a genome into joint targets, the named reference gaits
//! and the leg failures of the paper's damage scenarios.

pub mod controller;
pub mod damage;
pub mod gaits;
pub mod genome;
pub mod kinematics;
pub mod robot;
