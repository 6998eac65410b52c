//! A run directory: the config as used, the centroids, the per-generation log, archive dumps in
//! the reference text format, and a summary, each written so that a crash never leaves a torn file
//! (the log is appended line by line; everything else is replaced atomically).

use crate::config::RunConfig;
use anyhow::{bail, Context, Result};
use gaitmap_common::archive::Archive;
use gaitmap_common::cvt::{reference_file_name, Centroids};
use gaitmap_common::files::write_atomic;
use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

/// The files of one run.
pub struct RunDir {
    pub path: PathBuf,
    log: File,
}

impl RunDir {
    /// Creates a fresh run directory (refusing one that already holds a run).
    pub fn create(path: &Path, config: &RunConfig, centroids: &Centroids) -> Result<RunDir> {
        if path.join("config.toml").exists() {
            bail!(
                "{} already holds a run: choose another --out, or remove it to start again",
                path.display()
            );
        }
        std::fs::create_dir_all(path)
            .with_context(|| format!("cannot create the run directory {}", path.display()))?;
        write_atomic(&path.join("config.toml"), config.to_toml().as_bytes())?;
        centroids.save(&path.join(reference_file_name(centroids.len(), centroids.dim)))?;
        let log = OpenOptions::new()
            .create(true)
            .append(true)
            .open(path.join("log.dat"))
            .with_context(|| format!("cannot open {}", path.join("log.dat").display()))?;
        Ok(RunDir {
            path: path.to_path_buf(),
            log,
        })
    }

    /// Appends one line to `log.dat`.
    pub fn log(&mut self, line: &str) -> Result<()> {
        writeln!(self.log, "{line}").context("cannot append to log.dat")?;
        self.log.flush().context("cannot append to log.dat")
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
    pub fn summary(&self, summary: &serde_json::Value) -> Result<()> {
        let text = serde_json::to_string_pretty(summary)? + "\n";
        write_atomic(&self.path.join("summary.json"), text.as_bytes())
            .context("cannot write summary.json")
    }
}
