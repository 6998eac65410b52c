//! gaitmap's library: the hexapod model and gait controller, the simulated evaluation, and the
//! algorithms (CVT, archive, MAP-Elites, quality metrics). Nothing here talks to a network; the
//! binaries do.

pub mod archive;
pub mod controller;
pub mod cvt;
pub mod damage;
pub mod dispatch;
pub mod engine;
pub mod files;
pub mod gaits;
pub mod genome;
pub mod gp;
pub mod hash;
pub mod kinematics;
pub mod mboa;
pub mod numbers;
pub mod parallel;
pub mod quality;
pub mod robot;
pub mod sim;
pub mod tasks;
pub mod token;
pub mod variation;
