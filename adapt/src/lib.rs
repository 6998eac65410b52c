//! gaitmap-adapt's library: adaptation sessions (`session`: M-BOA against a map, simulated or
//! with a person measuring, logged so they resume), where their map comes from (`map_source`),
//! the operator's prompt (`manual`) and 3-D replays (`replay`); `cli` is the command line, so
//! the binary's `main` only parses it.

#![warn(missing_docs)]

pub mod cli;
pub mod manual;
pub mod map_source;
pub mod replay;
pub mod session;
