//! `gaitmap-adapt eval`: one simulated evaluation of a gait (JSON out, optional per-step trace),
//! or every damage combination of a scenario (a table), run on all cores.

use crate::cli::gait::{GaitChoice, InfeasibleGait};
use crate::replay::Recorder;
use anyhow::{Context, Result};
use clap::Args;
use gaitmap_common::hexapod::damage::{FailedLegs, Scenario};
use gaitmap_common::hexapod::genome::Genome;
use gaitmap_common::sim::{trace, Evaluation, Mode, SimSettings, Simulator, Termination};
use gaitmap_common::util::files::AtomicFile;
use std::io::{BufWriter, Write};
use std::path::PathBuf;
use std::time::Instant;

/// Flags of `gaitmap-adapt eval`.
#[derive(Args)]
pub struct EvalArgs {
    #[command(flatten)]
    gait: GaitChoice,
    /// Failed legs, e.g. `1,4` (legs 1-6 counter-clockwise from the left front).
    #[arg(long, conflicts_with = "scenario")]
    failed_legs: Option<FailedLegs>,
    /// Run every leg combination of a failure scenario: S0 (none) to S4 (two adjacent legs).
    #[arg(long)]
    scenario: Option<Scenario>,
    /// Evaluation length in seconds.
    #[arg(long, default_value_t = 5.0, value_parser = evaluation_seconds)]
    duration: f64,
    /// Write a per-step CSV trace of the evaluation here (not with --scenario).
    #[arg(long, conflicts_with = "scenario")]
    trace: Option<PathBuf>,
    /// Write a self-contained HTML page here that replays the walk in 3-D (not with --scenario).
    #[arg(long, conflicts_with = "scenario")]
    replay: Option<PathBuf>,
}

/// A clap parser for an evaluation's length: up to an hour of simulated walking.
fn evaluation_seconds(text: &str) -> Result<f64, String> {
    match text.parse::<f64>() {
        Ok(s) if s.is_finite() && s > 0.0 && s <= 3600.0 => Ok(s),
        _ => Err(format!(
            "{text:?} is not a duration in seconds between 0 and 3600"
        )),
    }
}

/// Evaluates the gait (or a scenario's combinations) and prints the result.
pub fn run(args: &EvalArgs) -> Result<()> {
    let genome = args.gait.genome()?;
    let settings = SimSettings {
        duration: args.duration,
        ..SimSettings::default()
    };
    let sim = Simulator::new(settings)?;
    if let Some(scenario) = args.scenario {
        return scenario_table(&sim, &genome, scenario);
    }
    let mode = Mode::with_failed(args.failed_legs.unwrap_or_default());
    let start = Instant::now();
    let evaluation = if args.trace.is_none() && args.replay.is_none() {
        sim.evaluate(&genome, mode)
    } else {
        recorded(args, &sim, &genome, mode)?
    };
    let wall = start.elapsed().as_secs_f64();
    if let Termination::Infeasible(why) = evaluation.termination {
        return Err(InfeasibleGait(why).into());
    }
    let failed = args.failed_legs.unwrap_or_default();
    let report = report(
        &args.gait.label(),
        failed,
        mode,
        &sim.settings,
        &evaluation,
        wall,
    );
    println!("{}", serde_json::to_string_pretty(&report)?);
    Ok(())
}

/// One evaluation with its CSV trace and/or its replay page written as asked.
fn recorded(args: &EvalArgs, sim: &Simulator, genome: &Genome, mode: Mode) -> Result<Evaluation> {
    let mut csv = match &args.trace {
        Some(path) => {
            let mut file = AtomicFile::create(path)?;
            trace::write_header(&mut file)
                .with_context(|| format!("cannot write the trace {}", path.display()))?;
            Some((BufWriter::new(file), path))
        }
        None => None,
    };
    let mut replay = args.replay.as_ref().map(|_| Recorder::default());
    let mut error = None;
    let evaluation = sim.evaluate_traced(genome, mode, |record| {
        if let Some((out, _)) = csv.as_mut() {
            if error.is_none() {
                error = trace::write_row(out, record).err();
            }
        }
        if let Some(replay) = replay.as_mut() {
            replay.record(record);
        }
    });
    if let Some((out, path)) = csv {
        let written = match error {
            Some(e) => Err(e),
            None => out.into_inner().map_err(|e| e.into_error()),
        };
        let file = written.with_context(|| format!("cannot write the trace {}", path.display()))?;
        file.commit()?;
    }
    if let (Some(replay), Some(path)) = (replay, &args.replay) {
        let failed = args.failed_legs.unwrap_or_default();
        replay.write(path, sim, &args.gait.label(), failed, &evaluation)?;
    }
    Ok(evaluation)
}

fn report(
    gait: &str,
    failed: FailedLegs,
    mode: Mode,
    settings: &SimSettings,
    e: &Evaluation,
    wall: f64,
) -> serde_json::Value {
    serde_json::json!({
        "gait": gait,
        "mode": match mode { Mode::MapBuilding => "map-building", Mode::Damaged { .. } => "damaged" },
        "failed_legs": failed.legs(),
        "duration_s": settings.duration,
        "performance_m": e.performance,
        "speed_m_per_s": e.performance / settings.duration,
        "descriptor": e.descriptor,
        "termination": e.termination.to_string(),
        "valid": e.termination.is_valid(),
        "wall_seconds": wall,
    })
}

/// Evaluates every combination of `scenario` on all cores and prints one row per combination.
fn scenario_table(sim: &Simulator, genome: &Genome, scenario: Scenario) -> Result<()> {
    let combinations = scenario.combinations();
    let results = gaitmap_common::util::parallel::map_on_cores(
        &combinations,
        gaitmap_common::util::parallel::cores(),
        |failed| {
            let start = Instant::now();
            let e = sim.evaluate(genome, Mode::Damaged { failed: failed.0 });
            (e, start.elapsed().as_secs_f64())
        },
    );
    let mut out = std::io::stdout().lock();
    writeln!(
        out,
        "scenario {scenario}, {} s damaged-robot evaluations",
        sim.settings.duration
    )?;
    writeln!(
        out,
        "{:<12} {:>12} {:>14}  {:>8}  termination",
        "failed legs", "speed m/s", "performance m", "wall s"
    )?;
    for (failed, result) in combinations.iter().zip(results) {
        let (e, wall) = result;
        if let Termination::Infeasible(why) = e.termination {
            return Err(InfeasibleGait(why).into());
        }
        writeln!(
            out,
            "{:<12} {:>12.4} {:>14.4}  {:>8.3}  {}",
            failed.to_string(),
            e.performance / sim.settings.duration,
            e.performance,
            wall,
            e.termination
        )?;
    }
    Ok(())
}
