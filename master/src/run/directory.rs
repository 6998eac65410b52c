//! A run directory: the config as used, the centroids, the per-generation log, archive dumps in
//! the reference text format, checkpoints, a summary, and the record of budgets extended by
//! `resume` (changes.tsv), each written so that a crash never leaves a torn file (log.dat and
//! progress.jsonl are appended line by line, a torn last line cut when they are reopened;
//! everything else is replaced atomically).

use anyhow::{bail, Context, Result};
use gaitmap_common::qd::archive::Archive;
use gaitmap_common::qd::cvt::{reference_file_name, Centroids};
use gaitmap_common::util::files::write_atomic;
use gaitmap_common::util::hash::Fnv1a;
use gaitmap_rundir::config::RunConfig;
use gaitmap_rundir::progress::{ProgressRecord, PROGRESS_FILE};
use gaitmap_rundir::summary::{Summary, SUMMARY_FILE};
use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

/// The files of one run.
pub struct RunDir {
    /// The directory.
    pub path: PathBuf,
    log: File,
    progress: File,
    /// Lines in log.dat (one per inserted generation).
    pub log_lines: u64,
    /// FNV-1a of config.toml, which checkpoints must match.
    pub config_hash: u64,
    /// FNV-1a of the centroid file, which checkpoints must match.
    pub centroids_hash: u64,
}

impl RunDir {
    /// Creates a fresh run directory (refusing one that already holds a run).
    pub fn create(path: &Path, config: &RunConfig, centroids: &Centroids) -> Result<RunDir> {
        if path.join("config.toml").exists() {
            bail!("{} already holds a run: continue it with `resume`, choose another --out, or remove it", path.display());
        }
        std::fs::create_dir_all(path)
            .with_context(|| format!("cannot create the run directory {}", path.display()))?;
        let config_text = config.to_toml();
        let centroid_text = centroids.to_text();
        write_atomic(
            &path.join(reference_file_name(centroids.len(), centroids.dim)),
            centroid_text.as_bytes(),
        )?;
        write_atomic(&path.join("config.toml"), config_text.as_bytes())?;
        Ok(RunDir {
            path: path.to_path_buf(),
            log: open_log(path)?,
            progress: open_progress(path)?,
            log_lines: 0,
            config_hash: Fnv1a::of(config_text.as_bytes()),
            centroids_hash: Fnv1a::of(centroid_text.as_bytes()),
        })
    }

    /// The hashes a checkpoint of this run may carry: config.toml's, and those it had before
    /// each budget extension in changes.tsv.
    pub fn config_hashes(path: &Path) -> Result<Vec<u64>> {
        let mut hashes = vec![Fnv1a::of(read_config_text(path)?.as_bytes())];
        let changes = path.join(CHANGES_FILE);
        let text = match std::fs::read_to_string(&changes) {
            Ok(text) => text,
            Err(e) if e.kind() == std::io::ErrorKind::NotFound => return Ok(hashes),
            Err(e) => return Err(e).with_context(|| format!("cannot read {}", changes.display())),
        };
        for (number, line) in text.lines().enumerate().skip(1) {
            let hash = line
                .split('\t')
                .nth(5)
                .and_then(|h| u64::from_str_radix(h, 16).ok())
                .with_context(|| {
                    format!(
                        "line {} of {} has no previous config hash in its sixth column",
                        number + 1,
                        changes.display()
                    )
                })?;
            hashes.push(hash);
        }
        Ok(hashes)
    }

    /// Records that `resume` raised the budget of the run in `path` to `budget` at
    /// `evaluations`, then rewrites config.toml with it. In that order: a crash between the two
    /// leaves the old config, which the checkpoints still fit.
    pub fn extend_budget(
        path: &Path,
        config: &RunConfig,
        budget: u64,
        evaluations: u64,
    ) -> Result<RunConfig> {
        let before = read_config_text(path)?;
        let changes = path.join(CHANGES_FILE);
        let mut text =
            std::fs::read_to_string(&changes).unwrap_or_else(|_| CHANGES_HEADER.to_string() + "\n");
        let unix_seconds = std::time::SystemTime::now()
            .duration_since(std::time::UNIX_EPOCH)
            .map_or(0, |d| d.as_secs());
        text += &format!(
            "{unix_seconds}\tbudget\t{}\t{budget}\t{evaluations}\t{:016x}\n",
            config.engine.budget,
            Fnv1a::of(before.as_bytes())
        );
        write_atomic(&changes, text.as_bytes())
            .with_context(|| format!("cannot write {}", changes.display()))?;
        let mut extended = config.clone();
        extended.engine.budget = budget;
        write_atomic(&path.join("config.toml"), extended.to_toml().as_bytes())
            .context("cannot write config.toml")?;
        // The run is no longer finished: job scripts and experiments read summary.json so.
        match std::fs::remove_file(path.join(SUMMARY_FILE)) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                return Err(e).context("cannot remove the finished run's summary.json")
            }
            _ => {}
        }
        Ok(extended)
    }

    /// The run's centroids, read from its directory, and the hash checkpoints must match.
    pub fn centroids(path: &Path, config: &RunConfig) -> Result<(Centroids, u64)> {
        let centroid_path = path.join(reference_file_name(config.niches, config.descriptor_dim()));
        let centroid_text = std::fs::read_to_string(&centroid_path).with_context(|| {
            format!(
                "cannot read the run's centroid file {}",
                centroid_path.display()
            )
        })?;
        let centroids = Centroids::parse(&centroid_text, &centroid_path.display().to_string())?;
        Ok((centroids, Fnv1a::of(centroid_text.as_bytes())))
    }

    /// Reopens a run directory to continue it, cutting log.dat back to its first `log_lines`
    /// lines (lines written after the checkpoint are written again by the resumed run).
    pub fn open(path: &Path, centroids_hash: u64, log_lines: u64) -> Result<RunDir> {
        let config_text = read_config_text(path)?;
        let log_path = path.join("log.dat");
        let log_text = std::fs::read_to_string(&log_path).unwrap_or_default();
        let kept: Vec<&str> = log_text.lines().take(log_lines as usize).collect();
        if (kept.len() as u64) < log_lines {
            bail!("{} has {} lines but the checkpoint expects {log_lines}: the log was edited or lost", log_path.display(), kept.len());
        }
        let text: String = kept.iter().map(|l| format!("{l}\n")).collect();
        write_atomic(&log_path, text.as_bytes())?;
        // Read first: that cuts a line a crash tore before new ones are appended after it.
        gaitmap_rundir::progress::load(path)?;
        Ok(RunDir {
            path: path.to_path_buf(),
            log: open_log(path)?,
            progress: open_progress(path)?,
            log_lines,
            config_hash: Fnv1a::of(config_text.as_bytes()),
            centroids_hash,
        })
    }

    /// Appends one line to `log.dat`.
    pub fn log(&mut self, line: &str) -> Result<()> {
        writeln!(self.log, "{line}").context("cannot append to log.dat")?;
        self.log.flush().context("cannot append to log.dat")?;
        self.log_lines += 1;
        Ok(())
    }

    /// Appends one record to `progress.jsonl`.
    pub fn progress(&mut self, record: &ProgressRecord) -> Result<()> {
        let line = serde_json::to_string(record)? + "\n";
        self.progress
            .write_all(line.as_bytes())
            .and_then(|()| self.progress.flush())
            .with_context(|| format!("cannot append to {PROGRESS_FILE}"))
    }

    /// Writes `archive_{evaluations}.dat` in the reference text format.
    pub fn dump(&self, archive: &Archive, evaluations: u64) -> Result<PathBuf> {
        let path = self.path.join(format!("archive_{evaluations}.dat"));
        archive
            .save_text(&path)
            .with_context(|| format!("cannot write {}", path.display()))?;
        Ok(path)
    }

    /// Writes `summary.json`.
    pub fn summary(&self, summary: &Summary) -> Result<()> {
        let text = serde_json::to_string_pretty(summary)? + "\n";
        write_atomic(&self.path.join(SUMMARY_FILE), text.as_bytes())
            .context("cannot write summary.json")
    }
}

/// The record of budgets extended by `resume`, one line each after the header.
pub const CHANGES_FILE: &str = "changes.tsv";
const CHANGES_HEADER: &str =
    "unix_seconds\tsetting\tfrom\tto\tat_evaluations\tprevious_config_hash";

fn read_config_text(dir: &Path) -> Result<String> {
    let path = dir.join("config.toml");
    std::fs::read_to_string(&path).with_context(|| format!("cannot read {}", path.display()))
}

fn open_log(dir: &Path) -> Result<File> {
    open_append(&dir.join("log.dat"))
}

fn open_progress(dir: &Path) -> Result<File> {
    open_append(&dir.join(PROGRESS_FILE))
}

fn open_append(path: &Path) -> Result<File> {
    OpenOptions::new()
        .create(true)
        .append(true)
        .open(path)
        .with_context(|| format!("cannot open {}", path.display()))
}
