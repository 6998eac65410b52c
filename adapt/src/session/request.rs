//! What a session is to do, as the command line asked it.

use super::log::EvaluatorKind;
use crate::map_source::MapSource;
use gaitmap_common::hexapod::damage::{FailedLegs, Scenario};
use gaitmap_common::mboa::{MboaSettings, Preset};
use std::path::PathBuf;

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
