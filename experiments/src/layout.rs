//! An experiment directory: `maps/{niches}-seed{seed}/` run directories (one per map, each a
//! normal `gaitmap-master` run directory), `quality.csv`, `adaptation/` (case records, CSV,
//! tables), `stats.csv` and `stats.md`, and `figures/`.

use anyhow::{Context, Result};
use gaitmap_common::hexapod::robot::LEG_COUNT;
use gaitmap_common::mboa::{AdaptationMap, Preset};
use gaitmap_common::qd::cvt::{reference_file_name, Centroids};
use gaitmap_common::qd::map_file::MapFile;
use gaitmap_rundir::config::RunConfig;
use gaitmap_rundir::summary::Summary;
use std::path::{Path, PathBuf};
use std::sync::Arc;

/// The root of an experiment.
#[derive(Clone, Debug)]
pub struct ExperimentDir {
    /// The directory.
    pub root: PathBuf,
}

/// A map of the experiment whose run has finished (its summary exists).
#[derive(Clone, Debug)]
pub struct FinishedMap {
    /// `{niches}-seed{seed}`.
    pub name: String,
    /// Its niches.
    pub niches: usize,
    /// Its seed.
    pub seed: u64,
    /// Its run directory.
    pub dir: PathBuf,
    /// The final archive dump (reference text format).
    pub archive: PathBuf,
    /// Seconds per evaluation the map was built with (performances are per this long).
    pub duration: f64,
}

impl FinishedMap {
    /// The map in run directory `dir`, if the directory is named as a map and its run has
    /// finished.
    pub fn open(dir: PathBuf) -> Result<Option<FinishedMap>> {
        let name = dir
            .file_name()
            .and_then(|n| n.to_str())
            .unwrap_or_default()
            .to_string();
        let Some((niches, seed)) = parse_map_name(&name) else {
            return Ok(None);
        };
        let Some(summary) = Summary::load(&dir)? else {
            return Ok(None);
        };
        let config = RunConfig::load(&dir.join("config.toml"))?;
        Ok(Some(FinishedMap {
            name,
            niches,
            seed,
            archive: dir.join(summary.final_archive),
            duration: config.duration,
            dir,
        }))
    }

    /// The map's centroid file.
    pub fn centroids(&self) -> PathBuf {
        self.dir.join(reference_file_name(self.niches, LEG_COUNT))
    }

    /// The final map in the CVT's niche numbering.
    pub fn load(&self) -> Result<gaitmap_common::qd::archive::Archive> {
        let centroids = Arc::new(Centroids::load(&self.centroids())?);
        Ok(MapFile::open(&self.archive, Some(centroids), LEG_COUNT)?.archive)
    }

    /// The final map as M-BOA needs it.
    pub fn adaptation_map(&self) -> Result<AdaptationMap> {
        Ok(AdaptationMap::from_archive(&self.load()?))
    }
}

/// The M-BOA presets an experiment can adapt with, the paper's first.
pub const PRESETS: [Preset; 2] = [Preset::Mailer2021, Preset::Cully2015];

/// The preset's name on the command line and in titles.
pub fn preset_name(preset: Preset) -> &'static str {
    match preset {
        Preset::Mailer2021 => "mailer2021",
        Preset::Cully2015 => "cully2015",
    }
}

/// What the files of M-BOA preset `preset` add to their names: nothing for the paper's
/// mailer2021 (so its files keep the names they always had), `-cully2015` for the other.
pub fn preset_suffix(preset: Preset) -> String {
    match preset {
        Preset::Mailer2021 => String::new(),
        other => format!("-{}", preset_name(other)),
    }
}

/// `{niches}-seed{seed}` parsed.
fn parse_map_name(name: &str) -> Option<(usize, u64)> {
    let (niches, seed) = name.split_once("-seed")?;
    Some((niches.parse().ok()?, seed.parse().ok()?))
}

impl ExperimentDir {
    /// The experiment at `root` (which need not exist yet).
    pub fn new(root: &Path) -> ExperimentDir {
        ExperimentDir {
            root: root.to_path_buf(),
        }
    }

    /// Where map `seed` of size `niches` runs.
    pub fn map_dir(&self, niches: usize, seed: u64) -> PathBuf {
        self.root.join("maps").join(format!("{niches}-seed{seed}"))
    }

    /// Where the adaptation records and tables of M-BOA preset `preset` go: `adaptation/` for
    /// the paper's mailer2021, `adaptation-cully2015/` for the other, so that one experiment
    /// can hold both.
    pub fn adaptation_dir(&self, preset: Preset) -> PathBuf {
        self.root
            .join(format!("adaptation{}", preset_suffix(preset)))
    }

    /// The case records of preset `preset`, one JSON line per case.
    pub fn adaptation_records(&self, preset: Preset) -> PathBuf {
        self.adaptation_dir(preset).join("records.jsonl")
    }

    /// Where the figures go.
    pub fn figures_dir(&self) -> PathBuf {
        self.root.join("figures")
    }

    /// The finished maps, by size then seed.
    pub fn finished_maps(&self) -> Result<Vec<FinishedMap>> {
        let maps = self.root.join("maps");
        let entries = std::fs::read_dir(&maps).with_context(|| {
            format!(
                "{} has no maps/ directory: run the map-size experiment first",
                self.root.display()
            )
        })?;
        let mut found = Vec::new();
        for entry in entries {
            found.extend(FinishedMap::open(entry?.path())?);
        }
        found.sort_by_key(|m| (m.niches, m.seed));
        Ok(found)
    }
}

#[cfg(test)]
mod tests {
    #[test]
    fn map_names() {
        assert_eq!(super::parse_map_name("20000-seed3"), Some((20000, 3)));
        assert_eq!(super::parse_map_name("notes"), None);
    }
}
