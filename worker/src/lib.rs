//! A stateless evaluation worker for a gaitmap master: it joins, leases chunks of genomes,
//! evaluates them on its cores and sends the results back until the run is over (`session`);
//! an outside batch's chunks are walked with their own settings (`walk`); `cli` is the command
//! line, so the binary's `main` only parses it.

#![warn(missing_docs)]

pub mod cli;
pub mod session;
pub mod walk;
