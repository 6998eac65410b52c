//! `gaitmap-adapt run`: an M-BOA adaptation session against a map, for one damage (with the
//! simulated robot or a person measuring a real one) or for every combination of a failure
//! scenario (simulated, on all cores). Every trial is appended to a JSON-lines log as it
//! completes, so a session interrupted by a quit, a crash or a flat battery resumes with
//! `--resume LOG` exactly where it stopped.

pub mod log;
pub mod report;

use crate::manual::Operator;
use crate::map_source::MapSource;
use crate::replay::write_replay;
use anyhow::{bail, Result};
use gaitmap_common::hexapod::damage::{FailedLegs, Scenario};
use gaitmap_common::hexapod::gaits::ReferenceGait;
use gaitmap_common::hexapod::genome::Genome;
use gaitmap_common::mboa::driver::{self, Ending, Event, Replayed, SimRunner, TrialRunner};
use gaitmap_common::mboa::{AdaptationMap, Mboa, MboaSettings, Preset};
use gaitmap_common::sim::{SimSettings, Simulator};
use gaitmap_common::util::parallel;
pub use log::EvaluatorKind;
use log::{Header, LogRecord, SessionLog, TrialRecord};
use report::SessionReport;
use std::io::Write;
use std::path::{Path, PathBuf};

/// What a session is to do: the command line's choices, checked.
#[derive(Clone, Debug)]
pub struct Request {
    /// Where the map comes from.
    pub map: MapSource,
    /// The failed legs of a single session (none: the intact robot).
    pub failed_legs: FailedLegs,
    /// Adapt to every combination of this scenario instead (simulated, on all cores).
    pub scenario: Option<Scenario>,
    /// Who measures each trial.
    pub evaluator: EvaluatorKind,
    /// The preset the settings start from (named in the scenario table).
    pub preset: Preset,
    /// M-BOA's settings (a resumed session uses its log's instead).
    pub settings: MboaSettings,
    /// Seconds per simulated trial.
    pub duration: f64,
    /// Append every trial to this JSON-lines log (manual sessions get a default one).
    pub log: Option<PathBuf>,
    /// Continue the session in this log.
    pub resume: Option<PathBuf>,
    /// Print the final report as JSON.
    pub json: bool,
    /// Write a 3-D replay of the best gait here.
    pub replay: Option<PathBuf>,
    /// Threads for a scenario.
    pub threads: usize,
}

/// Runs a session (or a scenario's sessions) and prints the report.
pub fn run(args: &Request) -> Result<()> {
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
                failed_legs: args.failed_legs.legs(),
                evaluator: args.evaluator,
                duration_s: args.duration,
                settings: args.settings,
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
    args: &Request,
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
fn scenario_sessions(args: &Request, scenario: Scenario) -> Result<()> {
    let map = args.map.load()?;
    let settings = args.settings;
    let combinations = scenario.combinations();
    let threads = args.threads;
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
        serde_json::to_value(args.preset)?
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
