//! The paper's experiments as library calls: the map-size experiment (`maps`), the adaptation
//! experiment (`adaptation`), Welch's t-tests (`stats`) and the figures (`figures`, drawn with
//! plotters), over an experiment directory (`layout`). The `gaitmap-experiments` binary is a
//! thin command line over them.

#![warn(missing_docs)]

pub mod adaptation;
pub mod cli;
pub mod figures;
pub mod layout;
pub mod maps;
pub mod plots;
pub mod stats;
