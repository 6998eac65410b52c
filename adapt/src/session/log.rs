//! The session log: JSON lines, one record per line, appended and synced to disk as each trial
//! completes. The first record describes the session (map, damage, evaluator, settings), then
//! one record per trial, then an end record. A line torn by a crash mid-write is dropped on
//! resume (its trial is simply run again).

use anyhow::{bail, Context, Result};
use gaitmap_common::mboa::{Mboa, MboaSettings, StopReason};
use serde::{Deserialize, Serialize};
use std::io::Write;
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
    pub version: u32,
    /// The map's file or master address.
    pub map: String,
    /// The map's content hash (hex), checked on resume.
    pub map_hash: String,
    pub elites: usize,
    pub failed_legs: Vec<usize>,
    /// Who measured the trials.
    pub evaluator: EvaluatorKind,
    pub duration_s: f64,
    pub settings: MboaSettings,
}

/// One trial as it happened.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrialRecord {
    pub trial: usize,
    pub niche: u32,
    /// The elite's position in the loaded map.
    pub candidate: usize,
    /// Metres walked in the trial (0 when skipped).
    pub measured_m: f64,
    pub skipped: bool,
    /// What M-BOA predicted for it.
    pub predicted_m: f64,
    pub genome: Vec<f64>,
}

/// How the session ended.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct EndRecord {
    pub stop: StopReason,
    pub trials: usize,
    pub best_niche: u32,
    pub best_m: f64,
}

/// A line of the log.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "record", rename_all = "kebab-case")]
pub enum LogRecord {
    Session(Header),
    Trial(TrialRecord),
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
    file: std::fs::File,
    path: PathBuf,
}

impl SessionLog {
    /// Starts a new log with its header; an existing file is never overwritten.
    pub fn create(path: &Path, header: &Header) -> Result<SessionLog> {
        let file = std::fs::OpenOptions::new()
            .write(true)
            .create_new(true)
            .open(path)
            .with_context(|| {
                format!(
                    "cannot create the session log {} (to continue a session there, use --resume)",
                    path.display()
                )
            })?;
        let mut log = SessionLog {
            file,
            path: path.to_path_buf(),
        };
        log.append(&LogRecord::Session(header.clone()))?;
        Ok(log)
    }

    /// Opens an existing log (already checked by [`read`]) for appending.
    pub fn reopen(path: &Path) -> Result<SessionLog> {
        let file = std::fs::OpenOptions::new()
            .append(true)
            .open(path)
            .with_context(|| format!("cannot open the session log {}", path.display()))?;
        Ok(SessionLog {
            file,
            path: path.to_path_buf(),
        })
    }

    /// Appends one record and syncs it to disk.
    pub fn append(&mut self, record: &LogRecord) -> std::io::Result<()> {
        let mut line = serde_json::to_string(record)?;
        line.push('\n');
        self.file
            .write_all(line.as_bytes())
            .and_then(|()| self.file.sync_data())
            .map_err(|e| {
                std::io::Error::new(
                    e.kind(),
                    format!("cannot write the session log {}: {e}", self.path.display()),
                )
            })
    }
}

/// Reads a log: its header, its trials, and whether it has an end record. A torn last line is
/// cut off the file (with a warning) so appending continues cleanly.
pub fn read(path: &Path) -> Result<(Header, Vec<TrialRecord>, bool)> {
    let text = std::fs::read_to_string(path)
        .with_context(|| format!("cannot read the session log {}", path.display()))?;
    let mut lines: Vec<&str> = text.split_inclusive('\n').collect();
    if let Some(last) = lines.last() {
        if !last.ends_with('\n') {
            eprintln!(
                "warning: the last line of {} was cut off mid-write; its trial will run again",
                path.display()
            );
            lines.pop();
            gaitmap_common::util::files::write_atomic(path, lines.concat().as_bytes())
                .with_context(|| format!("cannot repair {}", path.display()))?;
        }
    }
    let mut header = None;
    let (mut trials, mut finished) = (Vec::new(), false);
    for (n, line) in lines.iter().enumerate() {
        let record: LogRecord = serde_json::from_str(line).with_context(|| {
            format!(
                "line {} of the session log {} is not a session record",
                n + 1,
                path.display()
            )
        })?;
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
