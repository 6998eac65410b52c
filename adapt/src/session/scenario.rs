//! A failure scenario's sessions: one simulated session per combination of failed legs, on all
//! cores, and their table.

use super::report::SessionReport;
use super::request::Request;
use super::single::simulator;
use anyhow::Result;
use gaitmap_common::hexapod::damage::Scenario;
use gaitmap_common::hexapod::gaits::ReferenceGait;
use gaitmap_common::mboa::driver::{self, SimRunner};
use gaitmap_common::util::parallel;
use std::io::Write;

/// One simulated session per combination of `scenario`, on all cores, and a table.
pub(super) fn run(args: &Request, scenario: Scenario) -> Result<()> {
    let map = args.map.load()?;
    let settings = args.settings;
    let combinations = scenario.combinations();
    let threads = args.threads;
    let results =
        parallel::map_on_cores(&combinations, threads, |&failed| -> Result<SessionReport> {
            let sim = simulator(args.duration)?;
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
