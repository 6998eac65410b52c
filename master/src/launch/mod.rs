//! What the master serves, for each of its three jobs, until the job ends or a stop signal
//! comes: a run with its services around it (`run`), a finished map (`map`), and the
//! evaluation backend for outside optimizers (`backend`).

pub mod backend;
pub mod map;
mod run;

pub use run::{launch, Services};
