//! The one loop that runs an M-BOA search against a robot, for every caller: the adapt client
//! (simulated or with an operator, live or resumed from a log) and the experiments. It replays
//! trials already made, then asks the runner for each new one and tells an observer (a session
//! log) what happened, so that those stay outside the algorithm.

use super::{AdaptationMap, Decision, Mboa, MboaError, MboaSettings, StopReason};
use crate::hexapod::damage::FailedLegs;
use crate::sim::Simulator;

/// What a trial runner is told about the gait to run.
pub struct TrialView<'a> {
    /// The trial's number, from 1.
    pub number: usize,
    /// The most trials the search makes.
    pub limit: usize,
    /// The elite's niche in its map.
    pub niche: u32,
    /// The gait.
    pub genome: &'a [f64],
    /// What the map says it does on the intact robot, m per trial.
    pub map_performance: f64,
    /// What M-BOA predicts it does now, m per trial.
    pub predicted: f64,
}

/// What running a trial gave.
pub enum Measurement {
    /// Metres walked along the walking direction in one trial.
    Distance(f64),
    /// The operator did not run it (unsafe, or the robot cannot); recorded as 0 m.
    Skipped,
    /// The operator stops for now; the session can be resumed from its log.
    Quit,
}

/// Who runs trials: the simulator or a person with the real robot.
pub trait TrialRunner {
    /// Runs the gait of `trial` once.
    fn run(&mut self, trial: &TrialView) -> std::io::Result<Measurement>;
}

/// Any closure from a trial to its measurement runs trials (tests, scripted robots).
impl<F> TrialRunner for F
where
    F: FnMut(&TrialView) -> std::io::Result<Measurement>,
{
    fn run(&mut self, trial: &TrialView) -> std::io::Result<Measurement> {
        self(trial)
    }
}

/// The damaged robot in the simulator.
pub struct SimRunner {
    /// The simulator (its duration is the trial's).
    pub sim: Simulator,
    /// The legs that failed.
    pub failed: FailedLegs,
}

impl TrialRunner for SimRunner {
    fn run(&mut self, trial: &TrialView) -> std::io::Result<Measurement> {
        Ok(Measurement::Distance(
            self.sim.trial(trial.genome, &self.failed),
        ))
    }
}

/// A trial made earlier (from a session log), to be replayed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Replayed {
    /// The candidate it tried.
    pub candidate: usize,
    /// That candidate's niche (checked against the map).
    pub niche: u32,
    /// What it measured.
    pub measured: f64,
}

/// What the observer hears.
pub enum Event<'a, 'm> {
    /// A new trial was measured.
    Trial {
        /// The trial as the runner saw it.
        view: &'a TrialView<'a>,
        /// Its candidate.
        candidate: usize,
        /// The measurement recorded (0 when skipped).
        measured: f64,
        /// Whether the operator skipped it.
        skipped: bool,
    },
    /// The search stopped.
    Stopped {
        /// The search, with every trial.
        mboa: &'a Mboa<'m>,
        /// Why.
        reason: &'a StopReason,
    },
}

/// How a session ended.
pub enum Ending {
    /// The search finished.
    Finished(StopReason),
    /// The operator quit; the trials so far stand.
    Quit,
}

/// Why a session cannot go on.
#[derive(Debug, thiserror::Error)]
pub enum DriveError {
    /// M-BOA refused a setting or a measurement.
    #[error(transparent)]
    Mboa(#[from] MboaError),
    /// The runner or the observer could not read or write.
    #[error(transparent)]
    Io(#[from] std::io::Error),
    /// A replayed trial is not what this map and these settings choose now.
    #[error("trial {trial} of the log (niche {niche}) is not what this map and these settings choose ({chosen}): resume with the map the session started with")]
    Diverged {
        /// The trial, from 1.
        trial: usize,
        /// Its niche in the log.
        niche: u32,
        /// What the search chooses instead.
        chosen: String,
    },
}

/// Runs (or continues) a search: `replay` holds trials made before, which must be exactly what
/// this map and these settings choose; then every new trial goes to `runner`, and `observe`
/// hears each one and the end.
pub fn drive<'m>(
    map: &'m AdaptationMap,
    settings: MboaSettings,
    replay: &[Replayed],
    runner: &mut dyn TrialRunner,
    observe: &mut dyn FnMut(Event<'_, 'm>) -> std::io::Result<()>,
) -> Result<(Mboa<'m>, Ending), DriveError> {
    let mut mboa = Mboa::new(map, settings)?;
    for (i, t) in replay.iter().enumerate() {
        match mboa.decide()? {
            Decision::Try(c) if c == t.candidate && map.niches[c] == t.niche => {
                mboa.record(c, t.measured)?
            }
            other => {
                return Err(DriveError::Diverged {
                    trial: i + 1,
                    niche: t.niche,
                    chosen: match other {
                        Decision::Try(c) => format!("niche {}", map.niches[c]),
                        Decision::Stop(why) => format!("stop: {why}"),
                    },
                })
            }
        }
    }
    loop {
        let candidate = match mboa.decide()? {
            Decision::Try(c) => c,
            Decision::Stop(reason) => {
                observe(Event::Stopped {
                    mboa: &mboa,
                    reason: &reason,
                })?;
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
        observe(Event::Trial {
            view: &view,
            candidate,
            measured,
            skipped,
        })?;
    }
}

/// A whole simulated search with nothing replayed and nobody listening: why it stopped.
pub fn simulate<'m>(
    map: &'m AdaptationMap,
    settings: MboaSettings,
    runner: &mut SimRunner,
) -> Result<(Mboa<'m>, StopReason), DriveError> {
    match drive(map, settings, &[], runner, &mut |_| Ok(()))? {
        (mboa, Ending::Finished(reason)) => Ok((mboa, reason)),
        (_, Ending::Quit) => unreachable!("the simulator never quits"),
    }
}
