//! A run directory: the config as used, the centroids, the per-generation log, archive dumps in
//! the reference text format, checkpoints and a summary, each written so that a crash never
//! leaves a torn file (the log is appended line by line; everything else is replaced atomically).

use anyhow::{bail, Context, Result};
use gaitmap_common::qd::archive::Archive;
use gaitmap_common::qd::cvt::{reference_file_name, Centroids};
use gaitmap_common::util::files::write_atomic;
use gaitmap_common::util::hash::Fnv1a;
use gaitmap_rundir::config::RunConfig;
use gaitmap_rundir::summary::{Summary, SUMMARY_FILE};
use std::fs::{File, OpenOptions};
use std::io::Write;
use std::path::{Path, PathBuf};

/// The files of one run.
pub struct RunDir {
    /// The directory.
    pub path: PathBuf,
    log: File,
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
            log_lines: 0,
            config_hash: Fnv1a::of(config_text.as_bytes()),
            centroids_hash: Fnv1a::of(centroid_text.as_bytes()),
        })
    }

    /// Reopens a run directory to continue it, cutting log.dat back to its first `log_lines`
    /// lines (lines written after the checkpoint are written again by the resumed run).
    pub fn open(path: &Path, config: &RunConfig, log_lines: u64) -> Result<(RunDir, Centroids)> {
        let centroid_path = path.join(reference_file_name(config.niches, config.descriptor_dim()));
        let centroid_text = std::fs::read_to_string(&centroid_path).with_context(|| {
            format!(
                "cannot read the run's centroid file {}",
                centroid_path.display()
            )
        })?;
        let centroids = Centroids::parse(&centroid_text, &centroid_path.display().to_string())?;
        let config_text =
            std::fs::read_to_string(path.join("config.toml")).context("cannot read config.toml")?;
        let log_path = path.join("log.dat");
        let log_text = std::fs::read_to_string(&log_path).unwrap_or_default();
        let kept: Vec<&str> = log_text.lines().take(log_lines as usize).collect();
        if (kept.len() as u64) < log_lines {
            bail!("{} has {} lines but the checkpoint expects {log_lines}: the log was edited or lost", log_path.display(), kept.len());
        }
        let text: String = kept.iter().map(|l| format!("{l}\n")).collect();
        write_atomic(&log_path, text.as_bytes())?;
        let dir = RunDir {
            path: path.to_path_buf(),
            log: open_log(path)?,
            log_lines,
            config_hash: Fnv1a::of(config_text.as_bytes()),
            centroids_hash: Fnv1a::of(centroid_text.as_bytes()),
        };
        Ok((dir, centroids))
    }

    /// Appends one line to `log.dat`.
    pub fn log(&mut self, line: &str) -> Result<()> {
        writeln!(self.log, "{line}").context("cannot append to log.dat")?;
        self.log.flush().context("cannot append to log.dat")?;
        self.log_lines += 1;
        Ok(())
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

fn open_log(dir: &Path) -> Result<File> {
    let path = dir.join("log.dat");
    OpenOptions::new()
        .create(true)
        .append(true)
        .open(&path)
        .with_context(|| format!("cannot open {}", path.display()))
}
