//! Helpers for the end-to-end tests in `tests/`: finding the built binaries (`binaries`),
//! child processes that are killed when a test ends (`process`), loopback ports and HTTP
//! (`loopback`), scratch directories (`scratch`), and what the benchmarks share (`bench`).

#![warn(missing_docs)]

mod bench;
mod binaries;
mod loopback;
mod process;
mod scratch;

pub use bench::*;
pub use binaries::*;
pub use loopback::*;
pub use process::*;
pub use scratch::*;
