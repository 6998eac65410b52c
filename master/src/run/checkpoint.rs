//! Checkpoints of a run: everything needed to continue exactly. That is the engine (archive,
//! generator, counters), the genomes of the generations in flight (re-dispatched on resume), the
//! log length at that point, and hashes of the config, the centroids and the simulator
//! fingerprint, which resume compares with the run directory. Each checkpoint is written
//! atomically with a format version and a checksum; the last two are kept, so a corrupt newest one
//! falls back to the one before.

use super::directory::RunDir;
use anyhow::{bail, Context, Result};
use gaitmap_common::qd::engine::MapElites;
use gaitmap_common::util::codec::{self, Encoder, FrameError};
use gaitmap_common::util::files::write_atomic;
use std::path::{Path, PathBuf};

const MAGIC: &[u8; 8] = b"GMCHKPT\0";
const VERSION: u32 = 2;
/// Version 1 held at most one generation in flight; it is still read.
const VERSION_ONE_IN_FLIGHT: u32 = 1;

/// One checkpoint's contents.
#[derive(Clone, Debug, PartialEq)]
pub struct Checkpoint {
    /// Generations inserted when it was taken.
    pub generation: u64,
    /// FNV-1a of the run's config.toml.
    pub config_hash: u64,
    /// FNV-1a of the run's centroid file.
    pub centroids_hash: u64,
    /// The simulator fingerprint of the build that wrote it.
    pub fingerprint: String,
    /// Lines of log.dat that belong to the checkpointed state.
    pub log_lines: u64,
    /// `MapElites::to_bytes`.
    pub engine: Vec<u8>,
    /// The genomes of the generations bred but not inserted, oldest first (flat, one entry per
    /// generation; empty when the checkpoint falls between generations).
    pub in_flight: Vec<Vec<f64>>,
}

impl Checkpoint {
    fn to_bytes(&self) -> Vec<u8> {
        let mut out = Encoder::new(MAGIC, VERSION, self.engine.len() + 128);
        out.u64(self.generation)
            .u64(self.config_hash)
            .u64(self.centroids_hash)
            .u64(self.log_lines)
            .u64(self.fingerprint.len() as u64)
            .bytes(self.fingerprint.as_bytes())
            .u64(self.engine.len() as u64)
            .bytes(&self.engine)
            .u64(self.in_flight.len() as u64);
        for genomes in &self.in_flight {
            out.u64(genomes.len() as u64);
            for &v in genomes {
                out.f64(v);
            }
        }
        out.finish()
    }

    pub(super) fn from_bytes(bytes: &[u8]) -> Result<Checkpoint, CheckpointError> {
        let mut r = codec::open(bytes, MAGIC)?;
        if r.version != VERSION && r.version != VERSION_ONE_IN_FLIGHT {
            return Err(CheckpointError::Version(r.version));
        }
        let generation = r.u64()?;
        let config_hash = r.u64()?;
        let centroids_hash = r.u64()?;
        let log_lines = r.u64()?;
        let len = r.u64()? as usize;
        let fingerprint =
            String::from_utf8(r.take(len)?.to_vec()).map_err(|_| CheckpointError::Fingerprint)?;
        let len = r.u64()? as usize;
        let engine = r.take(len)?.to_vec();
        let generations = if r.version == VERSION_ONE_IN_FLIGHT {
            r.take(1)?[0] as u64
        } else {
            r.u64()?
        };
        let mut in_flight = Vec::new();
        for _ in 0..generations {
            let len = r.u64()? as usize;
            let values = r.take(len.checked_mul(8).ok_or(FrameError::Truncated)?)?;
            in_flight.push(
                values
                    .chunks_exact(8)
                    .map(|c| f64::from_le_bytes(c.try_into().expect("8 bytes")))
                    .collect(),
            );
        }
        Ok(Checkpoint {
            generation,
            config_hash,
            centroids_hash,
            fingerprint,
            log_lines,
            engine,
            in_flight,
        })
    }
}

/// Why a checkpoint file is refused.
#[derive(Debug, thiserror::Error)]
pub enum CheckpointError {
    /// Not a checkpoint, damaged, or cut short.
    #[error("{}", match .0 { FrameError::Foreign => "it is not a gaitmap checkpoint".to_string(), other => other.to_string() })]
    Frame(#[from] FrameError),
    /// Written by a build with another format.
    #[error("it has format version {0}; this build reads version {VERSION}")]
    Version(u32),
    /// The simulator fingerprint inside is not text.
    #[error("its fingerprint is not text")]
    Fingerprint,
}

/// The checkpoint files of a run directory, newest first.
fn checkpoints(dir: &Path) -> Result<Vec<(u64, PathBuf)>> {
    let mut found = Vec::new();
    for entry in std::fs::read_dir(dir)
        .with_context(|| format!("cannot read the run directory {}", dir.display()))?
    {
        let path = entry?.path();
        let name = path
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or_default();
        if let Some(g) = name
            .strip_prefix("checkpoint-")
            .and_then(|n| n.strip_suffix(".bin"))
            .and_then(|g| g.parse::<u64>().ok())
        {
            found.push((g, path));
        }
    }
    found.sort_by_key(|c| std::cmp::Reverse(c.0));
    Ok(found)
}

/// Checkpoints `engine` in `run_dir` with the genomes of the generations in flight.
pub fn save(
    run_dir: &RunDir,
    engine: &MapElites,
    in_flight: Vec<Vec<f64>>,
    fingerprint: &str,
) -> Result<PathBuf> {
    write(
        &run_dir.path,
        &Checkpoint {
            generation: engine.generation(),
            config_hash: run_dir.config_hash,
            centroids_hash: run_dir.centroids_hash,
            fingerprint: fingerprint.to_string(),
            log_lines: run_dir.log_lines,
            engine: engine.to_bytes(),
            in_flight,
        },
    )
}

/// The name of the checkpoint taken after `generation` generations: eight digits, so that the
/// names sort as the generations do.
pub fn file_name(generation: u64) -> String {
    format!("checkpoint-{generation:08}.bin")
}

/// Writes a checkpoint atomically and keeps only the two newest.
pub fn write(dir: &Path, checkpoint: &Checkpoint) -> Result<PathBuf> {
    let path = dir.join(file_name(checkpoint.generation));
    write_atomic(&path, &checkpoint.to_bytes())
        .with_context(|| format!("cannot write the checkpoint {}", path.display()))?;
    for (_, old) in checkpoints(dir)?.into_iter().skip(2) {
        std::fs::remove_file(&old)
            .with_context(|| format!("cannot remove the old checkpoint {}", old.display()))?;
    }
    Ok(path)
}

/// The newest readable checkpoint that `fits` accepts, or None when the directory has none or
/// `fits` refuses them all (the run then starts again from the beginning, which ends where
/// they would). A corrupt one is reported and passed over; when every checkpoint is corrupt,
/// the refusal names each.
pub fn load_latest(
    dir: &Path,
    fits: impl Fn(&Checkpoint) -> Result<(), String>,
) -> Result<Option<(Checkpoint, PathBuf)>> {
    let mut problems = Vec::new();
    for (_, path) in checkpoints(dir)? {
        let bytes =
            std::fs::read(&path).with_context(|| format!("cannot read {}", path.display()))?;
        match Checkpoint::from_bytes(&bytes) {
            Ok(c) => match fits(&c) {
                Ok(()) => {
                    for p in &problems {
                        tracing::warn!("{p}; using {} instead", path.display());
                    }
                    return Ok(Some((c, path)));
                }
                Err(why) => tracing::info!("{} is passed over: {why}", path.display()),
            },
            Err(why) => problems.push(format!(
                "the checkpoint {} is refused: {why}",
                path.display()
            )),
        }
    }
    if problems.is_empty() {
        return Ok(None);
    }
    bail!("{}", problems.join("; "))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sample(generation: u64) -> Checkpoint {
        Checkpoint {
            generation,
            config_hash: 1,
            centroids_hash: 2,
            fingerprint: "gaitmap-common 0.1.0; rapier3d 0.36.1; reference 00".into(),
            log_lines: generation,
            engine: vec![7; 100],
            in_flight: if generation % 2 == 0 {
                vec![vec![0.25, 0.5], vec![0.75]]
            } else {
                Vec::new()
            },
        }
    }

    #[test]
    fn round_trip_keep_two_and_fall_back_past_a_corrupt_one() {
        let dir = std::env::temp_dir().join(format!("gaitmap-ckpt-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        for g in 1..=4 {
            write(&dir, &sample(g)).unwrap();
        }
        assert_eq!(
            checkpoints(&dir)
                .unwrap()
                .iter()
                .map(|c| c.0)
                .collect::<Vec<_>>(),
            vec![4, 3]
        );
        let all = |_: &Checkpoint| Ok(());
        let (latest, _) = load_latest(&dir, all).unwrap().unwrap();
        assert_eq!(latest, sample(4));
        // Corrupt the newest: the previous one is used.
        let newest = dir.join("checkpoint-00000004.bin");
        let mut bytes = std::fs::read(&newest).unwrap();
        bytes[30] ^= 0xff;
        std::fs::write(&newest, &bytes).unwrap();
        assert_eq!(load_latest(&dir, all).unwrap().unwrap().0, sample(3));

        // Both corrupt: a clear refusal naming them.
        std::fs::write(dir.join("checkpoint-00000003.bin"), b"GMCHKPT\0garbage").unwrap();
        let err = load_latest(&dir, all).unwrap_err().to_string();
        assert!(err.contains("checksum does not match"), "{err}");
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_checkpoint_that_does_not_fit_is_passed_over_and_none_means_start_again() {
        let dir = std::env::temp_dir().join(format!("gaitmap-ckpt-fit-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        let all = |_: &Checkpoint| Ok(());
        assert_eq!(load_latest(&dir, all).unwrap(), None, "no checkpoint yet");
        write(&dir, &sample(5)).unwrap();
        write(&dir, &sample(6)).unwrap();
        let odd = |c: &Checkpoint| {
            (c.generation % 2 == 1)
                .then_some(())
                .ok_or("even".to_string())
        };
        assert_eq!(load_latest(&dir, odd).unwrap().unwrap().0, sample(5));
        let none = |_: &Checkpoint| Err("never".to_string());
        assert_eq!(load_latest(&dir, none).unwrap(), None);
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn a_version_one_checkpoint_with_one_generation_in_flight_is_read() {
        let mut c = sample(3);
        c.in_flight = vec![vec![0.25, 0.5]];
        let v2 = c.to_bytes();
        // Version 1 wrote a presence byte where version 2 writes a generation count.
        let count_at = v2.len() - 8 - (8 + 8 + 16);
        let mut v1 = v2[..count_at].to_vec();
        v1[MAGIC.len()..MAGIC.len() + 4].copy_from_slice(&VERSION_ONE_IN_FLIGHT.to_le_bytes());
        v1.push(1);
        v1.extend_from_slice(&v2[count_at + 8..v2.len() - 8]);
        let checksum = gaitmap_common::util::hash::Fnv1a::of(&v1);
        v1.extend_from_slice(&checksum.to_le_bytes());
        assert_eq!(Checkpoint::from_bytes(&v1).unwrap(), c);
    }
}
