//! `gaitmap-adapt run`: an M-BOA adaptation session against a map, for one damage (with the
//! simulated robot or a person measuring a real one) or for every combination of a failure
//! scenario (simulated, on all cores). Every trial is appended to a JSON-lines log as it
//! completes, so a session interrupted by a quit, a crash or a flat battery resumes with
//! `--resume LOG` exactly where it stopped.

pub mod log;
pub mod report;

use crate::manual::Operator;
use crate::map_source::MapArgs;
use crate::replay::write_replay;
use anyhow::{bail, Result};
use clap::Args;
use gaitmap_common::hexapod::damage::{FailedLegs, Scenario};
use gaitmap_common::hexapod::gaits::ReferenceGait;
use gaitmap_common::hexapod::genome::Genome;
use gaitmap_common::mboa::driver::{self, Ending, Event, Replayed, SimRunner, TrialRunner};
use gaitmap_common::mboa::{AdaptationMap, Bonus, GpInputs, Mboa, MboaSettings, Preset, StopTest};
use gaitmap_common::sim::{SimSettings, Simulator};
use gaitmap_common::util::parallel;
use log::{EvaluatorKind, Header, LogRecord, SessionLog, TrialRecord};
use report::SessionReport;
use serde::de::DeserializeOwned;
use std::io::Write;
use std::path::{Path, PathBuf};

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

/// Runs `gaitmap-adapt run`.
pub fn run(args: &RunArgs) -> Result<()> {
    if !(args.duration.is_finite() && args.duration > 0.0) {
        bail!(
            "--duration is {}: it must be a positive number of seconds",
            args.duration
        );
    }
    if let Some(scenario) = args.scenario {
        if args.evaluator == EvaluatorKind::Manual {
            bail!("--scenario runs simulated sessions; for a real robot give --failed-legs");
        }
        return scenario_sessions(args, scenario);
    }
    let map = args.map.load()?;
    let (header, replay, log_path) = match &args.resume {
        Some(path) => {
            if args.settings.overridden() {
                bail!("a resumed session keeps the settings in its log: drop the setting flags");
            }
            let (header, records, finished) = log::read(path)?;
            if header.map_hash != log::hex(map.hash()) {
                bail!(
                    "{} was recorded against another map ({} elites, from {}): give that map",
                    path.display(),
                    header.elites,
                    header.map
                );
            }
            if finished {
                bail!(
                    "the session in {} is already finished; start a new one",
                    path.display()
                );
            }
            (header, records, path.clone())
        }
        None => {
            let header = Header {
                version: log::VERSION,
                map: args.map.label(),
                map_hash: log::hex(map.hash()),
                elites: map.len(),
                failed_legs: args.failed_legs.unwrap_or_default().legs(),
                evaluator: args.evaluator,
                duration_s: args.duration,
                settings: args.settings.settings()?,
            };
            let path = match (&args.log, args.evaluator) {
                (Some(p), _) => Some(p.clone()),
                (None, EvaluatorKind::Manual) => Some(log::default_path()),
                (None, EvaluatorKind::Sim) => None,
            };
            match path {
                Some(p) => (header, Vec::new(), p),
                None => return single_session(&map, header, &[], None, args),
            }
        }
    };
    let mut log = if args.resume.is_some() {
        SessionLog::reopen(&log_path)?
    } else {
        SessionLog::create(&log_path, &header)?
    };
    eprintln!("session log: {}", log_path.display());
    single_session(&map, header, &replay, Some((&mut log, &log_path)), args)
}

/// A session through the M-BOA driver, every trial and the end appended to `log` if given.
fn logged_session<'m>(
    map: &'m AdaptationMap,
    settings: MboaSettings,
    replay: &[TrialRecord],
    runner: &mut dyn TrialRunner,
    mut log: Option<&mut SessionLog>,
) -> Result<(Mboa<'m>, Ending)> {
    let replay: Vec<Replayed> = replay
        .iter()
        .map(|t| Replayed {
            candidate: t.candidate,
            niche: t.niche,
            measured: t.measured_m,
        })
        .collect();
    let mut observe = |event: Event<'_, 'm>| -> std::io::Result<()> {
        let Some(log) = log.as_deref_mut() else {
            return Ok(());
        };
        log.append(&match event {
            Event::Trial {
                view,
                candidate,
                measured,
                skipped,
            } => LogRecord::Trial(TrialRecord {
                trial: view.number,
                niche: view.niche,
                candidate,
                measured_m: measured,
                skipped,
                predicted_m: view.predicted,
                genome: view.genome.to_vec(),
            }),
            Event::Stopped { mboa, reason } => LogRecord::End(log::end_record(mboa, reason)),
        })
    };
    Ok(driver::drive(map, settings, &replay, runner, &mut observe)?)
}

/// The failed legs a session's header names.
fn failed_of(header: &Header) -> FailedLegs {
    FailedLegs::of(&header.failed_legs)
}

/// One session, live or resumed, then its report or how to resume it.
fn single_session(
    map: &AdaptationMap,
    header: Header,
    replay: &[TrialRecord],
    log: Option<(&mut SessionLog, &Path)>,
    args: &RunArgs,
) -> Result<()> {
    let map_flags = args.map.flags();
    let failed = failed_of(&header);
    let (log, log_path) = match log {
        Some((log, path)) => (Some(log), Some(path)),
        None => (None, None),
    };
    let (mboa, ending) = if header.evaluator == EvaluatorKind::Manual {
        let mut operator = Operator::new(
            std::io::stdin().lock(),
            std::io::stdout(),
            failed,
            header.duration_s,
        );
        logged_session(map, header.settings, replay, &mut operator, log)?
    } else {
        let sim = Simulator::new(SimSettings {
            duration: header.duration_s,
            ..SimSettings::default()
        })?;
        logged_session(
            map,
            header.settings,
            replay,
            &mut SimRunner { sim, failed },
            log,
        )?
    };
    match ending {
        Ending::Quit => {
            println!(
                "session paused after {} trials; continue with:\n  gaitmap-adapt run --resume {} {map_flags}",
                mboa.trials().len(),
                log_path.map_or_else(String::new, |p| p.display().to_string()),
            );
            Ok(())
        }
        Ending::Finished(reason) => {
            let tripod = if header.evaluator == EvaluatorKind::Sim {
                Some(tripod_performance(&header)?)
            } else {
                None
            };
            let report = SessionReport::new(&mboa, map, &reason, failed, header.duration_s, tripod);
            if let Some(path) = &args.replay {
                let sim = Simulator::new(SimSettings {
                    duration: header.duration_s,
                    ..SimSettings::default()
                })?;
                let genome = Genome::new(&report.best.genome)?;
                let title = format!("niche {}, the best gait of the session", report.best.niche);
                write_replay(path, &sim, &genome, failed, &title)?;
                eprintln!("replay of the best gait: {}", path.display());
            }
            report.print(args.json)
        }
    }
}

/// The reference tripod's performance under a session's damage (m per trial).
fn tripod_performance(header: &Header) -> Result<f64> {
    let sim = Simulator::new(SimSettings {
        duration: header.duration_s,
        ..SimSettings::default()
    })?;
    Ok(sim.trial(&ReferenceGait::Tripod.genome().0, &failed_of(header)))
}

/// One simulated session per combination of `scenario`, on all cores, and a table.
fn scenario_sessions(args: &RunArgs, scenario: Scenario) -> Result<()> {
    let map = args.map.load()?;
    let settings = args.settings.settings()?;
    let combinations = scenario.combinations();
    let threads = args.threads.unwrap_or_else(parallel::cores);
    let results =
        parallel::map_on_cores(&combinations, threads, |&failed| -> Result<SessionReport> {
            let sim = Simulator::new(SimSettings {
                duration: args.duration,
                ..SimSettings::default()
            })?;
            let mut runner = SimRunner { sim, failed };
            let (mboa, reason) = driver::simulate(&map, settings, &mut runner)?;
            let tripod = runner.sim.trial(&ReferenceGait::Tripod.genome().0, &failed);
            Ok(SessionReport::new(
                &mboa,
                &map,
                &reason,
                failed,
                args.duration,
                Some(tripod),
            ))
        });
    let reports: Vec<SessionReport> = results.into_iter().collect::<Result<_>>()?;
    if args.json {
        println!("{}", serde_json::to_string_pretty(&reports)?);
        return Ok(());
    }
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "scenario {scenario}, {} elites, M-BOA preset {}",
        map.len(),
        serde_json::to_value(args.settings.preset)?
            .as_str()
            .unwrap_or_default()
    )?;
    writeln!(
        out,
        "{:<12} {:>7} {:>14} {:>14} {:>8}  stop",
        "failed legs", "trials", "adapted m/s", "tripod m/s", "niche"
    )?;
    for (failed, r) in combinations.iter().zip(&reports) {
        writeln!(
            out,
            "{:<12} {:>7} {:>14.4} {:>14.4} {:>8}  {}",
            failed.to_string(),
            r.trials,
            r.best.speed_m_per_s,
            r.tripod_speed_m_per_s.unwrap_or_default(),
            r.best.niche,
            r.stop.kind()
        )?;
    }
    Ok(())
}
