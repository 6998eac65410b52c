//! The session log: JSON lines, one record per line, appended and synced to disk as each trial
//! completes. The first record describes the session (map, damage, evaluator, settings), then
//! one record per trial, then an end record. A line torn by a crash mid-write is dropped on
//! resume (its trial is simply run again).

use anyhow::{bail, Context, Result};
use gaitmap_common::mboa::{Mboa, MboaSettings, StopReason};
use gaitmap_common::util::jsonl::{self, Appender};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Who measures the trials of a session.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum EvaluatorKind {
    /// The damaged robot in the simulator (5-s runs).
    Sim,
    /// A person runs each gait on the real robot and types the distance walked.
    Manual,
}

/// The log format's version.
pub const VERSION: u32 = 1;

/// What a session is.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Header {
    /// The log format's version ([`VERSION`]).
    pub version: u32,
    /// The map's file or master address.
    pub map: String,
    /// The map's content hash (hex), checked on resume.
    pub map_hash: String,
    /// Elites in the map.
    pub elites: usize,
    /// The failed legs (1-6).
    pub failed_legs: Vec<usize>,
    /// Who measured the trials.
    pub evaluator: EvaluatorKind,
    /// Seconds per trial.
    pub duration_s: f64,
    /// M-BOA's settings, kept by a resumed session.
    pub settings: MboaSettings,
}

/// One trial as it happened.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrialRecord {
    /// The trial's number, from 1.
    pub trial: usize,
    /// The niche tried.
    pub niche: u32,
    /// The elite's position in the loaded map.
    pub candidate: usize,
    /// Metres walked in the trial (0 when skipped).
    pub measured_m: f64,
    /// Whether the operator skipped the trial (the gait could not be run).
    pub skipped: bool,
    /// What M-BOA predicted for it.
    pub predicted_m: f64,
    /// The gait tried.
    pub genome: Vec<f64>,
}

/// How the session ended.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EndRecord {
    /// Why the search stopped.
    pub stop: StopReason,
    /// Trials made.
    pub trials: usize,
    /// The best trial's niche.
    pub best_niche: u32,
    /// The best trial's distance, m.
    pub best_m: f64,
}

/// A line of the log.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "record", rename_all = "kebab-case")]
pub enum LogRecord {
    /// The first line: what the session is.
    Session(Header),
    /// A trial, as it completed.
    Trial(TrialRecord),
    /// The last line of a finished session.
    End(EndRecord),
}

/// The end record of a finished session.
pub fn end_record(mboa: &Mboa, stop: &StopReason) -> EndRecord {
    let best = mboa.best().expect("a finished session has a trial");
    EndRecord {
        stop: stop.clone(),
        trials: mboa.trials().len(),
        best_niche: best.niche,
        best_m: best.measured,
    }
}

/// A hash as the log writes it.
pub fn hex(hash: u64) -> String {
    format!("{hash:016x}")
}

/// `session-<unix seconds>.jsonl` in the current directory.
pub fn default_path() -> PathBuf {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    PathBuf::from(format!("session-{secs}.jsonl"))
}

/// An open log, appended to record by record.
pub struct SessionLog {
    log: Appender,
}

impl SessionLog {
    /// Starts a new log with its header; an existing file is never overwritten.
    pub fn create(path: &Path, header: &Header) -> Result<SessionLog> {
        let log = Appender::create_new(path).with_context(|| {
            format!(
                "cannot create the session log {} (to continue a session there, use --resume)",
                path.display()
            )
        })?;
        let mut log = SessionLog { log };
        log.append(&LogRecord::Session(header.clone()))?;
        Ok(log)
    }

    /// Opens an existing log (already checked by [`read`]) for appending.
    pub fn reopen(path: &Path) -> Result<SessionLog> {
        let log = Appender::open(path)
            .with_context(|| format!("cannot open the session log {}", path.display()))?;
        Ok(SessionLog { log })
    }

    /// Appends one record and syncs it to disk.
    pub fn append(&mut self, record: &LogRecord) -> std::io::Result<()> {
        self.log.append(record)
    }
}

/// Reads a log: its header, its trials, and whether it has an end record. A torn last line is
/// cut off the file (with a warning) so appending continues cleanly.
pub fn read(path: &Path) -> Result<(Header, Vec<TrialRecord>, bool)> {
    let read = jsonl::read_repairing::<LogRecord>(path, "a session record")?;
    if read.dropped_torn_line {
        eprintln!(
            "warning: the last line of {} was cut off mid-write; its trial will run again",
            path.display()
        );
    }
    let mut header = None;
    let (mut trials, mut finished) = (Vec::new(), false);
    for (n, record) in read.records.into_iter().enumerate() {
        match (record, &header) {
            (LogRecord::Session(h), None) if n == 0 => {
                if h.version != VERSION {
                    bail!(
                        "{} has log format version {}; this build reads version {VERSION}",
                        path.display(),
                        h.version
                    );
                }
                header = Some(h)
            }
            (LogRecord::Trial(t), Some(_)) if !finished => {
                if t.trial != trials.len() + 1 {
                    bail!("line {} of {} is trial {} where trial {} was due", n + 1, path.display(), t.trial, trials.len() + 1);
                }
                trials.push(t)
            }
            (LogRecord::End(_), Some(_)) if !finished => finished = true,
            _ => bail!(
                "line {} of the session log {} is out of place (a log starts with one session record)",
                n + 1,
                path.display()
            ),
        }
    }
    let header = header.with_context(|| format!("the session log {} is empty", path.display()))?;
    Ok((header, trials, finished))
}
