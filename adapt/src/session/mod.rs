//! `gaitmap-adapt run`: an M-BOA adaptation session against a map, for one damage (with the
//! simulated robot or a person measuring a real one) or for every combination of a failure
//! scenario (simulated, on all cores). Every trial is appended to a JSON-lines log as it
//! completes, so a session interrupted by a quit, a crash or a flat battery resumes with
//! `--resume LOG` exactly where it stopped.

pub mod log;
pub mod report;
mod request;
mod scenario;
mod single;
mod start;

pub use log::EvaluatorKind;
pub use request::Request;
pub use start::run;
