//! `gaitmap-adapt run`: the flags of an adaptation session (the map, the damage, who measures,
//! M-BOA's settings, the log) and the session request they make.

use crate::map_source::MapSource;
use crate::session::{self, EvaluatorKind, Request};
use anyhow::{bail, Result};
use clap::Args;
use gaitmap_common::hexapod::damage::{FailedLegs, Scenario};
use gaitmap_common::mboa::{Bonus, GpInputs, MboaSettings, Preset, StopTest};
use gaitmap_common::util::parallel;
use gaitmap_proto as pb;
use serde::de::DeserializeOwned;
use std::path::PathBuf;

/// Parses a setting's value by its serde name (`variance`, `after-update`, ...).
fn by_name<T: DeserializeOwned>(text: &str) -> Result<T, String> {
    serde_json::from_value(serde_json::Value::String(text.to_string())).map_err(|e| e.to_string())
}

/// M-BOA's settings: a preset, and any setting overridden.
#[derive(Args, Clone, Debug)]
pub struct SettingsArgs {
    /// mailer2021 (the code behind the GECCO 2021 numbers) or cully2015 (Nature 2015).
    #[arg(long, default_value = "mailer2021", value_parser = by_name::<Preset>)]
    pub preset: Preset,
    /// Matern 5/2 length scale (rho) on the unit cube.
    #[arg(long)]
    pub length_scale: Option<f64>,
    /// GP noise variance.
    #[arg(long)]
    pub noise_variance: Option<f64>,
    /// Weight of the exploration bonus.
    #[arg(long)]
    pub kappa: Option<f64>,
    /// Stop once the best trial reaches alpha x the best prediction.
    #[arg(long)]
    pub alpha: Option<f64>,
    /// Exploration bonus: variance or deviation (standard deviation).
    #[arg(long, value_parser = by_name::<Bonus>)]
    pub bonus: Option<Bonus>,
    /// GP inputs: centroid (the niche's) or descriptor (the elite's measured one).
    #[arg(long, value_parser = by_name::<GpInputs>)]
    pub inputs: Option<GpInputs>,
    /// Most trials.
    #[arg(long)]
    pub trial_limit: Option<usize>,
    /// When the alpha test looks at the predictions: before-update or after-update.
    #[arg(long, value_parser = by_name::<StopTest>)]
    pub stop_test: Option<StopTest>,
}

impl SettingsArgs {
    /// The preset with the overrides applied.
    pub fn settings(&self) -> Result<MboaSettings> {
        let mut s = MboaSettings::preset(self.preset);
        s.length_scale = self.length_scale.unwrap_or(s.length_scale);
        s.noise_variance = self.noise_variance.unwrap_or(s.noise_variance);
        s.kappa = self.kappa.unwrap_or(s.kappa);
        s.alpha = self.alpha.unwrap_or(s.alpha);
        s.bonus = self.bonus.unwrap_or(s.bonus);
        s.inputs = self.inputs.unwrap_or(s.inputs);
        s.trial_limit = self.trial_limit.unwrap_or(s.trial_limit);
        s.stop_test = self.stop_test.unwrap_or(s.stop_test);
        s.validate()?;
        Ok(s)
    }

    /// Whether any single setting was given (a resumed session keeps its own).
    fn overridden(&self) -> bool {
        self.length_scale.is_some()
            || self.noise_variance.is_some()
            || self.kappa.is_some()
            || self.alpha.is_some()
            || self.bonus.is_some()
            || self.inputs.is_some()
            || self.trial_limit.is_some()
            || self.stop_test.is_some()
    }
}

/// Which map a session adapts with: a file or a master.
#[derive(Args, Clone, Debug)]
pub struct MapArgs {
    /// The map file: archive_N.dat from a run directory (the reference 45-column text format,
    /// also as the paper's code wrote it) or a binary gaitmap archive.
    #[arg(long, required_unless_present = "master", conflicts_with = "master")]
    pub map: Option<PathBuf>,
    /// The centroid file of a text map's CVT (centroids_{k}_{dim}.dat): niches then get their CVT
    /// numbers, as a master serving the map numbers them; without it they are numbered by line.
    #[arg(long, requires = "map")]
    pub centroids: Option<PathBuf>,
    /// Read the map from a master's archive service instead, e.g. http://host:50051 (a running
    /// map build, or `gaitmap-master serve`).
    #[arg(long)]
    pub master: Option<String>,
    /// A file holding the master's bearer token (default: the GAITMAP_TOKEN environment variable).
    #[arg(long, requires = "master")]
    pub token_file: Option<PathBuf>,
    /// The PEM certificate of the CA that signed the master's TLS certificate (for https://).
    #[arg(long, requires = "master")]
    pub tls_ca: Option<PathBuf>,
}

impl MapArgs {
    /// The map these flags name (reading the token and CA files for a master).
    pub fn source(&self) -> Result<MapSource> {
        match (&self.map, &self.master) {
            (Some(map), _) => Ok(MapSource::File {
                map: map.clone(),
                centroids: self.centroids.clone(),
            }),
            (None, Some(url)) => Ok(MapSource::Master {
                url: url.clone(),
                access: pb::ClientAccess::load(self.token_file.as_deref(), self.tls_ca.as_deref())?,
            }),
            (None, None) => bail!("give the map with --map FILE or --master URL"),
        }
    }
}

/// Flags of `gaitmap-adapt run`.
#[derive(Args)]
pub struct RunArgs {
    #[command(flatten)]
    map: MapArgs,
    /// Failed legs, e.g. `1,4` (legs 1-6 counter-clockwise from the left front); none by default.
    #[arg(long, conflicts_with = "scenario")]
    failed_legs: Option<FailedLegs>,
    /// Adapt to every leg combination of a failure scenario (S0-S4), in simulation, on all cores.
    #[arg(long, conflicts_with_all = ["log", "resume"])]
    scenario: Option<Scenario>,
    /// Who measures each trial.
    #[arg(long, value_enum, default_value = "sim")]
    evaluator: EvaluatorKind,
    #[command(flatten)]
    settings: SettingsArgs,
    /// Seconds per simulated trial (map performances are per 5 s).
    #[arg(long, default_value_t = 5.0)]
    duration: f64,
    /// Append every trial to this JSON-lines log (default for manual sessions:
    /// session-<unix time>.jsonl).
    #[arg(long)]
    log: Option<PathBuf>,
    /// Continue the session in this log (give the same map; damage and settings come from the log).
    #[arg(long, conflicts_with_all = ["failed_legs", "log"])]
    resume: Option<PathBuf>,
    /// Print the final report as JSON.
    #[arg(long)]
    json: bool,
    /// Write a self-contained HTML page here that replays the best gait's walk in 3-D, simulated
    /// under the session's damage (not with --scenario).
    #[arg(long, conflicts_with = "scenario")]
    replay: Option<PathBuf>,
    /// Threads for --scenario (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
}

impl RunArgs {
    /// The session these flags ask for.
    fn request(&self) -> Result<Request> {
        if self.resume.is_some() && self.settings.overridden() {
            bail!("a resumed session keeps the settings in its log: drop the setting flags");
        }
        Ok(Request {
            map: self.map.source()?,
            failed_legs: self.failed_legs.unwrap_or_default(),
            scenario: self.scenario,
            evaluator: self.evaluator,
            preset: self.settings.preset,
            settings: self.settings.settings()?,
            duration: self.duration,
            log: self.log.clone(),
            resume: self.resume.clone(),
            json: self.json,
            replay: self.replay.clone(),
            threads: self.threads.unwrap_or_else(parallel::cores),
        })
    }
}

/// Runs `gaitmap-adapt run`.
pub fn run(args: &RunArgs) -> Result<()> {
    session::run(&args.request()?)
}
