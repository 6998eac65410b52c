//! One adaptation session, for one damage: simulated, or with a person measuring a real robot,
//! every trial appended to its log as it completes, and resumed from that log.

use super::log::{self, EvaluatorKind, Header, LogRecord, SessionLog, TrialRecord};
use super::report::SessionReport;
use super::request::Request;
use crate::manual::Operator;
use crate::replay::write_replay;
use anyhow::{bail, Result};
use gaitmap_common::hexapod::damage::FailedLegs;
use gaitmap_common::hexapod::gaits::ReferenceGait;
use gaitmap_common::hexapod::genome::Genome;
use gaitmap_common::mboa::driver::{self, Ending, Event, Replayed, SimRunner, TrialRunner};
use gaitmap_common::mboa::{AdaptationMap, Mboa, MboaSettings};
use gaitmap_common::sim::{SimSettings, Simulator};
use std::path::Path;

/// One session against the request's map: a new one, or the one in `--resume`'s log.
pub(super) fn run(args: &Request) -> Result<()> {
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
        let sim = simulator(header.duration_s)?;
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
                let sim = simulator(header.duration_s)?;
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
    let sim = simulator(header.duration_s)?;
    Ok(sim.trial(&ReferenceGait::Tripod.genome().0, &failed_of(header)))
}

/// The simulator of trials of `duration` seconds.
pub(super) fn simulator(duration: f64) -> Result<Simulator> {
    Ok(Simulator::new(SimSettings {
        duration,
        ..SimSettings::default()
    })?)
}
