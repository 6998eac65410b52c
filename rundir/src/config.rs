//! What a map-building run is: the task, the CVT, the engine and the simulation settings.
//! Presets give the paper's 20k and 40k maps and a quick map that builds in minutes; a TOML file
//! and flags override them, and the run directory keeps the config as used.

use anyhow::{bail, Context, Result};
use gaitmap_common::qd::cvt::CvtParams;
use gaitmap_common::qd::engine::EngineConfig;
pub use gaitmap_common::qd::evaluators::Task;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// Most archive dumps a run writes before its final one when its dump period is fitted
/// ([`RunConfig::fit_dump_period`]).
pub const MOST_DUMPS: u64 = 10;

/// The smallest of 1, 2 and 5 times a power of ten that is at least `n`: dump periods a reader
/// of the run directory recognises (archive_200000.dat, not archive_183000.dat).
fn round_up_to_1_2_5(n: u64) -> u64 {
    let mut power = 1u64;
    loop {
        for step in [1, 2, 5] {
            if let Some(v) = power.checked_mul(step).filter(|&v| v >= n) {
                return v;
            }
        }
        match power.checked_mul(10) {
            Some(next) => power = next,
            None => return n,
        }
    }
}

/// A named starting point for a run's settings.
#[derive(Clone, Copy, Debug, PartialEq, Eq, clap::ValueEnum)]
pub enum Preset {
    /// 200 niches and 10,000 evaluations in batches of 100: about 2 minutes on 2 cores, nearly
    /// all of it spent on offspring (random genomes are cheap: most are infeasible or collide at
    /// once, and 1 % of 200 niches is soon filled).
    Quick,
    /// The paper's 20,000-niche map: 40 M evaluations in batches of 2,390.
    #[value(name = "paper-20k")]
    Paper20k,
    /// The paper's 40,000-niche map.
    #[value(name = "paper-40k")]
    Paper40k,
}

/// How generations are scheduled over the workers. Both are deterministic: the archive depends
/// only on the config and the seed.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Scheduling {
    /// The paper's scheme: breed a generation, wait for all of it, insert, breed the next.
    /// Workers idle while the last chunks of each generation finish.
    #[default]
    Generational,
    /// Generation g+1 is bred from the archive as it was before generation g is inserted, so it
    /// is already being evaluated while g's last chunks finish: workers never wait for a
    /// generation boundary. Parents are one generation older than in the paper's scheme.
    Pipelined,
}

impl Scheduling {
    /// Generations in flight at once.
    pub fn depth(self) -> usize {
        match self {
            Scheduling::Generational => 1,
            Scheduling::Pipelined => 2,
        }
    }
}

/// The whole configuration of a run, as written to `config.toml` in its directory.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RunConfig {
    /// What is evaluated.
    pub task: Task,
    /// Niches (CVT centroids).
    pub niches: usize,
    /// Uniform samples the CVT is computed from.
    pub cvt_samples: usize,
    /// Seed of the CVT's samples and seeding.
    pub cvt_seed: u64,
    /// Seconds of simulated walking per evaluation (hexapod only).
    pub duration: f64,
    /// How generations are scheduled (configs written before this setting existed are
    /// generational).
    #[serde(default)]
    pub scheduling: Scheduling,
    /// The engine's settings (budget, batch, variation, dumps).
    pub engine: EngineConfig,
}

impl RunConfig {
    /// The settings of a preset.
    pub fn preset(preset: Preset) -> RunConfig {
        let paper = |niches| RunConfig {
            task: Task::Hexapod,
            niches,
            cvt_samples: 1_000_000,
            cvt_seed: 1,
            duration: 5.0,
            scheduling: Scheduling::Generational,
            engine: EngineConfig::default(),
        };
        match preset {
            Preset::Quick => RunConfig {
                niches: 200,
                cvt_samples: 50_000,
                engine: EngineConfig {
                    batch_size: 100,
                    budget: 10_000,
                    dump_period: 2_000,
                    ..EngineConfig::default()
                },
                ..paper(200)
            },
            Preset::Paper20k => paper(20_000),
            Preset::Paper40k => paper(40_000),
        }
    }

    /// Reads a TOML config file.
    pub fn load(path: &Path) -> Result<RunConfig> {
        let text = std::fs::read_to_string(path)
            .with_context(|| format!("cannot read the config {}", path.display()))?;
        let config: RunConfig = toml::from_str(&text)
            .with_context(|| format!("the config {} is invalid", path.display()))?;
        config.validate()?;
        Ok(config)
    }

    /// The config as TOML.
    pub fn to_toml(&self) -> String {
        toml::to_string_pretty(self).expect("a run config always serialises")
    }

    /// Checks the settings together, with one line naming what is wrong.
    pub fn validate(&self) -> Result<()> {
        if self.niches < 2 {
            bail!("niches is {}: a map needs at least 2", self.niches);
        }
        if self.cvt_samples < self.niches {
            bail!(
                "cvt_samples ({}) must be at least niches ({})",
                self.cvt_samples,
                self.niches
            );
        }
        if !(self.duration.is_finite() && self.duration > 0.0) {
            bail!(
                "duration is {}: it must be a positive number of seconds",
                self.duration
            );
        }
        Ok(self.engine.validate()?)
    }

    /// What in these settings would make the run slow or futile, one line each.
    pub fn warnings(&self) -> Vec<String> {
        [self.dump_warning(), self.random_phase_warning()]
            .into_iter()
            .flatten()
            .collect()
    }

    /// Why breeding would start from a single elite, if it would: the random phase ends once
    /// more than `random_init` of the niches hold an elite, and the SBX child of an elite with
    /// itself is a copy of it, so such a run never leaves its first niche.
    fn random_phase_warning(&self) -> Option<String> {
        let niches = self.niches as f64;
        (self.engine.random_init * niches < 1.0).then(|| {
            format!(
                "random_init is {} at {} niches: offspring would be bred from the first elite \
                 alone, and SBX only copies it; consider --random-init {} or more",
                self.engine.random_init,
                self.niches,
                (1e4 / niches).ceil() / 1e4
            )
        })
    }

    /// Why the archive dumps would slow this run down, if they would: every dump writes each
    /// elite as text (about 12 us apiece, 0.5 s at 40,000 niches), so dumping more often than
    /// every two evaluations per niche costs more than the map build itself with fast tasks.
    fn dump_warning(&self) -> Option<String> {
        let enough = 2 * self.niches as u64;
        (self.engine.dump_period < enough && self.engine.budget > self.engine.dump_period).then(
            || {
                format!(
                    "dump_period is {} evaluations at {} niches: each dump writes the whole \
                     archive as text; consider --dump-period {enough} or more",
                    self.engine.dump_period, self.niches
                )
            },
        )
    }

    /// Raises the dump period when the one set would not fit the run: at most [`MOST_DUMPS`]
    /// dumps before the final one (so the dumps take at most that many times the final
    /// archive's space, whatever the niches and the budget) and none more often than every two
    /// evaluations per niche (each dump writes every elite as text). The presets fit as they
    /// are; a preset with more niches or a larger budget gets a longer period.
    pub fn fit_dump_period(&mut self) {
        let fewest = self
            .engine
            .budget
            .div_ceil(MOST_DUMPS)
            .max(2 * self.niches as u64);
        if self.engine.dump_period < fewest {
            self.engine.dump_period = round_up_to_1_2_5(fewest);
        }
    }

    /// Descriptor dimension of the task.
    pub fn descriptor_dim(&self) -> usize {
        self.task.descriptor_dim()
    }

    /// The CVT this run uses.
    pub fn cvt(&self) -> CvtParams {
        CvtParams {
            k: self.niches,
            dim: self.descriptor_dim(),
            samples: self.cvt_samples,
            seed: self.cvt_seed,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn presets_round_trip_through_toml() {
        for preset in [Preset::Quick, Preset::Paper20k, Preset::Paper40k] {
            let config = RunConfig::preset(preset);
            config.validate().unwrap();
            let back: RunConfig = toml::from_str(&config.to_toml()).unwrap();
            assert_eq!(back, config);
        }
        assert_eq!(
            RunConfig::preset(Preset::Paper40k)
                .engine
                .total_evaluations(),
            40_001_430
        );
    }

    #[test]
    fn frequent_dumps_of_a_big_map_are_flagged_and_the_presets_are_not() {
        for preset in [Preset::Quick, Preset::Paper20k, Preset::Paper40k] {
            let warnings = RunConfig::preset(preset).warnings();
            assert!(warnings.is_empty(), "{preset:?}: {warnings:?}");
        }
        let mut c = RunConfig::preset(Preset::Quick);
        c.niches = 40_000;
        let warning = c
            .dump_warning()
            .expect("2,000 at 40,000 niches is too often");
        assert!(warning.contains("--dump-period 80000"), "{warning}");
        c.engine.budget = 2_000;
        assert_eq!(c.dump_warning(), None, "no dump before the end");
    }

    #[test]
    fn a_fitted_dump_period_bounds_the_dumps_whatever_the_niches_and_budget() {
        for preset in [Preset::Quick, Preset::Paper20k, Preset::Paper40k] {
            let mut fitted = RunConfig::preset(preset);
            fitted.fit_dump_period();
            assert_eq!(
                fitted,
                RunConfig::preset(preset),
                "{preset:?} fits as it is"
            );
        }
        // The quick preset with the paper's 40,000 niches: no dump before the final one, where
        // its 2,000 wrote the whole archive every 20 generations.
        let mut c = RunConfig::preset(Preset::Quick);
        c.niches = 40_000;
        c.fit_dump_period();
        assert_eq!(c.engine.dump_period, 100_000);
        assert_eq!(c.dump_warning(), None);
        for (niches, budget) in [
            (200, 1_000_000),
            (40_000, 40_000_000),
            (7, 3),
            (300, 123_457),
        ] {
            let mut c = RunConfig::preset(Preset::Quick);
            c.niches = niches;
            c.engine.budget = budget;
            c.fit_dump_period();
            let period = c.engine.dump_period;
            assert!(
                budget.div_ceil(period) <= MOST_DUMPS,
                "{niches} {budget}: {period}"
            );
            assert!(period >= 2 * niches as u64, "{niches} {budget}: {period}");
            assert_eq!(c.dump_warning(), None);
        }
        assert_eq!(round_up_to_1_2_5(1), 1);
        assert_eq!(round_up_to_1_2_5(123_457), 200_000);
        assert_eq!(round_up_to_1_2_5(30_001), 50_000);
        assert_eq!(round_up_to_1_2_5(u64::MAX), u64::MAX);
    }

    #[test]
    fn a_random_phase_that_would_leave_a_single_elite_to_breed_from_is_flagged() {
        let mut c = RunConfig::preset(Preset::Quick);
        c.niches = 300;
        c.engine.random_init = 0.001;
        let warning = c.random_phase_warning().expect("0.001 of 300 is no elite");
        assert!(warning.contains("--random-init 0.0034"), "{warning}");
        c.engine.random_init = 0.0034;
        assert_eq!(
            c.random_phase_warning(),
            None,
            "1.02 elites: breeding starts at 2"
        );
        assert_eq!(c.warnings(), Vec::<String>::new());
    }

    #[test]
    fn bad_settings_are_named() {
        let mut c = RunConfig::preset(Preset::Quick);
        c.cvt_samples = 10;
        assert_eq!(
            c.validate().unwrap_err().to_string(),
            "cvt_samples (10) must be at least niches (200)"
        );
        let err = toml::from_str::<RunConfig>("task = \"hexapod\"\nniches = 10\nbogus = 1\n")
            .unwrap_err();
        assert!(err.to_string().contains("bogus"), "{err}");
    }
}
