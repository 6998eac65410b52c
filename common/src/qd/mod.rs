//! Quality diversity: the CVT of the behaviour space, the archive of elites and its files, the variation
//! operators, the CVT-MAP-Elites engine that breeds and inserts generations, the evaluators it
//! can drive (the simulator and instant test tasks), and the paper's map-quality metrics.

pub mod archive;
pub mod cvt;
pub mod engine;
pub mod evaluators;
pub mod map_file;
pub mod quality;
pub mod variation;
