//! `summary.json`: what a finished run reports about itself. Written by the run, read back by
//! `gaitmap-experiments` (which finds a map's final archive and size through it) through this
//! same type, so writer and reader cannot drift apart.

use crate::config::Scheduling;
use anyhow::{Context, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The file name inside a run directory.
pub const SUMMARY_FILE: &str = "summary.json";

/// A finished run's figures.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    /// Evaluations in the whole run.
    pub evaluations: u64,
    /// Generations inserted.
    pub generations: u64,
    /// Niches of the map.
    pub niches: usize,
    /// Filled niches.
    pub elites: usize,
    /// Filled share.
    pub coverage: f64,
    /// The best elite's performance.
    pub max_performance: f64,
    /// The elites' mean performance.
    pub mean_performance: f64,
    /// Sum of the elites' performances.
    pub qd_score: f64,
    /// Wall time of the session that finished the run (a resumed run counts only its last).
    pub wall_seconds_this_session: f64,
    /// That session's evaluations over its wall time (a resumed run's earlier ones left out).
    pub evaluations_per_second: f64,
    /// In-process evaluation threads.
    pub local_workers: usize,
    /// How generations were scheduled.
    pub scheduling: Scheduling,
    /// Results refused as malformed.
    pub rejected_results: u64,
    /// The final archive dump's file name, inside the run directory.
    pub final_archive: String,
}

impl Summary {
    /// Reads `dir/summary.json`; None when the run has not finished.
    pub fn load(dir: &Path) -> Result<Option<Summary>> {
        let path = dir.join(SUMMARY_FILE);
        let text = match std::fs::read_to_string(&path) {
            Ok(text) => text,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(None),
            Err(e) => return Err(e).with_context(|| format!("cannot read {}", path.display())),
        };
        serde_json::from_str(&text)
            .map(Some)
            .with_context(|| format!("{} is not a gaitmap run summary", path.display()))
    }
}
