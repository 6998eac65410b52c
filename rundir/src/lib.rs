//! What a run directory promises its readers: `config.toml`, the settings a map was built with
//! (presets, TOML, validation), `progress.jsonl`, when each generation was inserted and at what
//! CPU cost, and `summary.json`, what a finished run reports. The master writes them and
//! `gaitmap-experiments` reads them through these same types, without depending on the
//! master's network stack.

#![warn(missing_docs)]

pub mod config;
pub mod progress;
pub mod summary;
