//! The report of a finished session: what `gaitmap-adapt run` prints (as text, or as JSON with
//! `--json`) and what a scenario's table is made of.

use anyhow::Result;
use gaitmap_common::hexapod::damage::FailedLegs;
use gaitmap_common::mboa::{AdaptationMap, Mboa, StopReason, Trial};
use serde::{Deserialize, Serialize};
use std::io::Write;

/// One finished session.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SessionReport {
    /// The failed legs, 1-6.
    pub failed_legs: Vec<usize>,
    /// Trials made.
    pub trials: usize,
    /// Why the search stopped.
    pub stop: StopReason,
    /// The same, in words.
    pub stop_text: String,
    /// The best trial.
    pub best: BestGait,
    /// The reference tripod under the same damage (simulated sessions).
    pub tripod_speed_m_per_s: Option<f64>,
    /// Every trial, in order.
    pub all_trials: Vec<Trial>,
}

/// The gait a session found.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct BestGait {
    /// Its niche in the map.
    pub niche: u32,
    /// The trial that measured it, from 1.
    pub trial: usize,
    /// What it walked in that trial, m.
    pub measured_m: f64,
    /// The same as a speed.
    pub speed_m_per_s: f64,
    /// What the map says it walks on the intact robot, m.
    pub map_performance_m: f64,
    /// Its genome.
    pub genome: Vec<f64>,
}

impl SessionReport {
    /// The report of `mboa`, which stopped for `reason` (it made at least one trial).
    pub fn new(
        mboa: &Mboa,
        map: &AdaptationMap,
        reason: &StopReason,
        failed: FailedLegs,
        duration: f64,
        tripod: Option<f64>,
    ) -> SessionReport {
        let trials = mboa.trials();
        let best = mboa.best().expect("a finished session has a trial");
        let index = trials.iter().position(|t| t == best).unwrap_or_default();
        SessionReport {
            failed_legs: failed.legs(),
            trials: trials.len(),
            stop: reason.clone(),
            stop_text: reason.to_string(),
            best: BestGait {
                niche: best.niche,
                trial: index + 1,
                measured_m: best.measured,
                speed_m_per_s: best.measured / duration,
                map_performance_m: map.performance[best.candidate],
                genome: map.genome(best.candidate).to_vec(),
            },
            tripod_speed_m_per_s: tripod.map(|t| t / duration),
            all_trials: trials.to_vec(),
        }
    }

    /// Prints the report: a few lines for a person, or pretty JSON.
    pub fn print(&self, json: bool) -> Result<()> {
        let mut out = std::io::stdout().lock();
        if json {
            writeln!(out, "{}", serde_json::to_string_pretty(self)?)?;
            return Ok(());
        }
        let best = &self.best;
        writeln!(
            out,
            "adaptation finished after {} trials: {}",
            self.trials, self.stop_text
        )?;
        writeln!(
            out,
            "best gait: niche {} (trial {}), {:.4} m in the trial = {:.4} m/s (the map said {:.4} m)",
            best.niche, best.trial, best.measured_m, best.speed_m_per_s, best.map_performance_m
        )?;
        if let Some(t) = self.tripod_speed_m_per_s {
            writeln!(out, "reference tripod under the same damage: {t:.4} m/s")?;
        }
        let genome: Vec<String> = best.genome.iter().map(|v| v.to_string()).collect();
        writeln!(out, "genome: {}", genome.join(","))?;
        Ok(())
    }
}
