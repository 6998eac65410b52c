//! The plumbing every gaitmap binary shares, written once: logging to standard error, the stop
//! signals (SIGTERM and Ctrl-C), the core count, clap parsers for durations, and turning a
//! command's result into an exit status with a one-line error.

#![warn(missing_docs)]

mod args;
mod exit;
mod logging;
mod signals;

pub use args::{non_negative_seconds, positive_seconds, threads};
pub use exit::exit_status;
pub use logging::init_logging;
pub use signals::{raise_on_stop_signal, stop_signal};
