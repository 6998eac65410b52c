//! Which kind of session a request starts: a scenario's simulated sessions, or one session.

use super::log::EvaluatorKind;
use super::request::Request;
use super::scenario;
use super::single;
use anyhow::{bail, Result};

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
        return scenario::run(args, scenario);
    }
    single::run(args)
}
