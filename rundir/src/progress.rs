//! `progress.jsonl`: one record per generation a run inserts, with the time and the CPU time it
//! was inserted at, so tools read a run's pace and cost from the run directory itself (not from
//! the master's log lines, whose wording may change). The master appends it; a line torn by a
//! crash is dropped when it is read.

use anyhow::{Context, Result};
use gaitmap_common::util::jsonl;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The file name inside a run directory.
pub const PROGRESS_FILE: &str = "progress.jsonl";

/// One inserted generation. Every session appends its own records, those a resume repeats
/// included, so each record is a measurement of the session that wrote it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ProgressRecord {
    /// When the session that wrote it started, in Unix seconds (its identity).
    pub session_started: f64,
    /// Generations inserted, this one included.
    pub generation: u64,
    /// Evaluations inserted, this generation's included.
    pub evaluations: u64,
    /// Filled niches after it.
    pub elites: usize,
    /// Whether the archive after it still breeds random genomes (at most `random_init` of the
    /// niches filled). With pipelined scheduling the next generation was bred before this one
    /// was inserted, so the first bred generation follows the first `false` by up to one.
    pub random_phase: bool,
    /// When it was inserted, in Unix seconds.
    pub unix_seconds: f64,
    /// CPU seconds (user and system) the master process had used by then, since it started:
    /// with in-process workers only, the difference between two records of a session is the
    /// core-seconds their evaluations cost, whatever else shared the machine.
    pub process_cpu_seconds: f64,
    /// The machine's load average over the last minute then (Linux; none elsewhere, and in
    /// records written before it was kept): a figure above the run's own threads says something
    /// else shared the cores, so its times (not its CPU seconds) are not the run's alone.
    #[serde(default)]
    pub load_average: Option<f64>,
    /// In-process evaluation threads.
    pub local_workers: usize,
    /// Workers registered then, the in-process ones included.
    pub workers: usize,
}

/// Reads `dir/progress.jsonl` (empty when the run wrote none: runs before this file existed).
pub fn load(dir: &Path) -> Result<Vec<ProgressRecord>> {
    let path = dir.join(PROGRESS_FILE);
    if !path.exists() {
        return Ok(Vec::new());
    }
    let read = jsonl::read_repairing(&path, "a progress record")
        .with_context(|| format!("cannot read the progress of {}", dir.display()))?;
    Ok(read.records)
}
