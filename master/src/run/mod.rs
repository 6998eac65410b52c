//! A map-building run, start to finish: the CVT (from the cache or computed), the run
//! directory, the engine, the coordinator every worker evaluates through, checkpoints, and the
//! summary. `start` prepares a fresh run, `reopen` one continued from its newest good
//! checkpoint; `Prepared::drive` runs it. Nothing here knows the network.

pub mod checkpoint;
pub mod directory;
mod generations;
pub mod live;
mod open;
pub mod progress;

pub use generations::{LoopSettings, Outcome, Prepared};
pub use open::{centroids, reopen, start};
