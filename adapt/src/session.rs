//! `gaitmap-adapt run`: an M-BOA adaptation session against a map, for one damage (with the
//! simulated robot or a person measuring a real one) or for every combination of a failure
//! scenario (simulated, on all cores). Every trial is appended to a JSON-lines log as it
//! completes, so a session interrupted by a quit, a crash or a flat battery resumes with
//! `--resume LOG` exactly where it stopped.

use crate::manual::Operator;
use crate::map_source::MapArgs;
use crate::session_log::{self, Header, LogRecord, SessionLog, TrialRecord};
use anyhow::{bail, Result};
use clap::{Args, ValueEnum};
use gaitmap_common::damage::{FailedLegs, Scenario};
use gaitmap_common::gaits::ReferenceGait;
use gaitmap_common::mboa::{
    AdaptationMap, Bonus, Decision, GpInputs, Mboa, MboaSettings, Preset, StopReason, StopTest,
};
use gaitmap_common::parallel;
use gaitmap_common::sim::{SimSettings, Simulator};
use serde::de::DeserializeOwned;
use std::io::Write;
use std::path::{Path, PathBuf};

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum EvaluatorKind {
    /// The damaged robot in the simulator (5-s runs).
    Sim,
    /// A person runs each gait on the real robot and types the distance walked.
    Manual,
}

impl EvaluatorKind {
    fn name(self) -> &'static str {
        match self {
            EvaluatorKind::Sim => "sim",
            EvaluatorKind::Manual => "manual",
        }
    }
}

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
        s.validate().map_err(anyhow::Error::msg)?;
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
    /// Threads for --scenario (default: all cores).
    #[arg(long)]
    threads: Option<usize>,
}

/// Runs a trial and says what happened.
pub enum Measurement {
    /// Metres walked along the walking direction in one trial.
    Distance(f64),
    /// The operator did not run it (unsafe, or the robot cannot); recorded as 0 m.
    Skipped,
    /// The operator stops for now; the log keeps the session.
    Quit,
}

/// What a trial runner is told about the gait to run.
pub struct TrialView<'a> {
    pub number: usize,
    pub limit: usize,
    pub niche: u32,
    pub genome: &'a [f64],
    pub map_performance: f64,
    pub predicted: f64,
}

/// Who runs trials: the simulator or an operator.
pub trait TrialRunner {
    fn run(&mut self, trial: &TrialView) -> Result<Measurement>;
}

/// The damaged robot in the simulator.
pub struct SimRunner {
    pub sim: Simulator,
    pub failed: FailedLegs,
}

impl TrialRunner for SimRunner {
    fn run(&mut self, trial: &TrialView) -> Result<Measurement> {
        Ok(Measurement::Distance(
            self.sim.trial(trial.genome, &self.failed),
        ))
    }
}

/// How a session ended.
pub enum Ending {
    Finished(StopReason),
    Quit,
}

/// Runs (or continues) a session: `replay` holds trials from a log, which must be exactly what
/// this map and these settings choose.
pub fn drive<'m>(
    map: &'m AdaptationMap,
    settings: MboaSettings,
    replay: &[TrialRecord],
    runner: &mut dyn TrialRunner,
    log: Option<&mut SessionLog>,
) -> Result<(Mboa<'m>, Ending)> {
    let mut mboa = Mboa::new(map, settings)?;
    for (i, t) in replay.iter().enumerate() {
        match mboa.decide()? {
            Decision::Try(c) if c == t.candidate && map.niches[c] == t.niche => {
                mboa.record(c, t.measured_m)?
            }
            other => bail!(
                "trial {} of the log (niche {}) is not what this map and these settings choose ({}): \
                 resume with the map the session started with",
                i + 1,
                t.niche,
                match other {
                    Decision::Try(c) => format!("niche {}", map.niches[c]),
                    Decision::Stop(why) => format!("stop: {why}"),
                }
            ),
        }
    }
    let mut log = log;
    loop {
        let candidate = match mboa.decide()? {
            Decision::Try(c) => c,
            Decision::Stop(reason) => {
                if let Some(log) = log.as_deref_mut() {
                    log.append(&LogRecord::End(session_log::end_record(&mboa, &reason)))?;
                }
                return Ok((mboa, Ending::Finished(reason)));
            }
        };
        let view = TrialView {
            number: mboa.trials().len() + 1,
            limit: settings.trial_limit,
            niche: map.niches[candidate],
            genome: map.genome(candidate),
            map_performance: map.performance[candidate],
            predicted: mboa.prediction(candidate),
        };
        let (measured, skipped) = match runner.run(&view)? {
            Measurement::Distance(d) => (d, false),
            Measurement::Skipped => (0.0, true),
            Measurement::Quit => return Ok((mboa, Ending::Quit)),
        };
        mboa.record(candidate, measured)?;
        if let Some(log) = log.as_deref_mut() {
            log.append(&LogRecord::Trial(TrialRecord {
                trial: view.number,
                niche: view.niche,
                candidate,
                measured_m: measured,
                skipped,
                predicted_m: view.predicted,
                genome: view.genome.to_vec(),
            }))?;
        }
    }
}

/// The final report of one session.
fn report(
    mboa: &Mboa,
    map: &AdaptationMap,
    reason: &StopReason,
    failed: FailedLegs,
    duration: f64,
    tripod: Option<f64>,
) -> serde_json::Value {
    let best = mboa.best().expect("a finished session has a trial");
    serde_json::json!({
        "failed_legs": failed.legs(),
        "trials": mboa.trials().len(),
        "stop": reason,
        "stop_text": reason.to_string(),
        "best": {
            "niche": best.niche,
            "trial": mboa.trials().iter().position(|t| t == best).map(|i| i + 1),
            "measured_m": best.measured,
            "speed_m_per_s": best.measured / duration,
            "map_performance_m": map.performance[best.candidate],
            "genome": map.genome(best.candidate),
        },
        "tripod_speed_m_per_s": tripod.map(|t| t / duration),
        "all_trials": mboa.trials(),
    })
}

fn print_report(report: &serde_json::Value, json: bool) -> Result<()> {
    let mut out = std::io::stdout().lock();
    if json {
        writeln!(out, "{}", serde_json::to_string_pretty(report)?)?;
        return Ok(());
    }
    let best = &report["best"];
    writeln!(
        out,
        "adaptation finished after {} trials: {}",
        report["trials"],
        report["stop_text"].as_str().unwrap_or_default()
    )?;
    writeln!(
        out,
        "best gait: niche {} (trial {}), {:.4} m in the trial = {:.4} m/s (the map said {:.4} m)",
        best["niche"],
        best["trial"],
        best["measured_m"].as_f64().unwrap_or_default(),
        best["speed_m_per_s"].as_f64().unwrap_or_default(),
        best["map_performance_m"].as_f64().unwrap_or_default()
    )?;
    if let Some(t) = report["tripod_speed_m_per_s"].as_f64() {
        writeln!(out, "reference tripod under the same damage: {t:.4} m/s")?;
    }
    let genome: Vec<String> = best["genome"]
        .as_array()
        .map(|g| g.iter().map(|v| v.to_string()).collect())
        .unwrap_or_default();
    writeln!(out, "genome: {}", genome.join(","))?;
    Ok(())
}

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
            let (header, records, finished) = session_log::read(path)?;
            if header.map_hash != session_log::hex(map.hash()) {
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
                version: session_log::VERSION,
                map: args.map.label(),
                map_hash: session_log::hex(map.hash()),
                elites: map.len(),
                failed_legs: args.failed_legs.unwrap_or_default().legs(),
                evaluator: args.evaluator.name().to_string(),
                duration_s: args.duration,
                settings: args.settings.settings()?,
            };
            let path = match (&args.log, args.evaluator) {
                (Some(p), _) => Some(p.clone()),
                (None, EvaluatorKind::Manual) => Some(session_log::default_path()),
                (None, EvaluatorKind::Sim) => None,
            };
            match path {
                Some(p) => (header, Vec::new(), p),
                None => {
                    return single_session(&map, header, &[], None, &args.map.flags(), args.json)
                }
            }
        }
    };
    let mut log = if args.resume.is_some() {
        SessionLog::reopen(&log_path)?
    } else {
        SessionLog::create(&log_path, &header)?
    };
    eprintln!("session log: {}", log_path.display());
    single_session(
        &map,
        header,
        &replay,
        Some((&mut log, &log_path)),
        &args.map.flags(),
        args.json,
    )
}

fn failed_of(header: &Header) -> FailedLegs {
    FailedLegs::of(&header.failed_legs)
}

fn single_session(
    map: &AdaptationMap,
    header: Header,
    replay: &[TrialRecord],
    log: Option<(&mut SessionLog, &Path)>,
    map_flags: &str,
    json: bool,
) -> Result<()> {
    let failed = failed_of(&header);
    let (log, log_path) = match log {
        Some((log, path)) => (Some(log), Some(path)),
        None => (None, None),
    };
    let (mboa, ending) = if header.evaluator == EvaluatorKind::Manual.name() {
        let mut operator = Operator::new(
            std::io::stdin().lock(),
            std::io::stdout(),
            failed,
            header.duration_s,
        );
        drive(map, header.settings, replay, &mut operator, log)?
    } else {
        let sim = Simulator::new(SimSettings {
            duration: header.duration_s,
            ..SimSettings::default()
        })?;
        drive(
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
            let tripod = if header.evaluator == EvaluatorKind::Sim.name() {
                Some(tripod_performance(&header)?)
            } else {
                None
            };
            let report = report(&mboa, map, &reason, failed, header.duration_s, tripod);
            print_report(&report, json)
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
    let results = parallel::map_on_cores(
        &combinations,
        threads,
        |&failed| -> Result<serde_json::Value> {
            let sim = Simulator::new(SimSettings {
                duration: args.duration,
                ..SimSettings::default()
            })?;
            let mut runner = SimRunner { sim, failed };
            let (mboa, ending) = drive(&map, settings, &[], &mut runner, None)?;
            let Ending::Finished(reason) = ending else {
                bail!("a simulated session cannot quit");
            };
            let tripod = runner.sim.trial(&ReferenceGait::Tripod.genome().0, &failed);
            Ok(report(
                &mboa,
                &map,
                &reason,
                failed,
                args.duration,
                Some(tripod),
            ))
        },
    );
    let reports: Vec<serde_json::Value> = results.into_iter().collect::<Result<_>>()?;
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
            r["trials"],
            r["best"]["speed_m_per_s"].as_f64().unwrap_or_default(),
            r["tripod_speed_m_per_s"].as_f64().unwrap_or_default(),
            r["best"]["niche"],
            r["stop"]["reason"].as_str().unwrap_or_default()
        )?;
    }
    Ok(())
}
