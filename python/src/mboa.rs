//! `Mboa`: M-BOA over a map, one trial at a time (ask, then tell what was measured).

use crate::arrays::value_error;
use crate::map::Map;
use gaitmap_common::mboa::{AdaptationMap, Decision, Mboa as Search, MboaSettings, Preset};
use numpy::PyArray1;
use pyo3::prelude::*;

/// M-BOA over a map, asked for one trial at a time and told what it measured: the decisions
/// of `gaitmap-adapt run`, for a notebook driving a real robot or a simulation of its own.
#[pyclass(module = "gaitmap._gaitmap")]
pub struct Mboa {
    map: AdaptationMap,
    settings: MboaSettings,
    /// (candidate, metres measured) of every trial told so far.
    told: Vec<(usize, f64)>,
    /// The candidate asked for and not yet told.
    asked: Option<usize>,
    stop: Option<String>,
}

impl Mboa {
    /// The search with every trial told so far, each decided and then recorded in turn as
    /// `gaitmap-adapt run` does (a decision sees the trials the one before it had seen).
    fn search(&self) -> PyResult<Search<'_>> {
        let mut search = Search::new(&self.map, self.settings).map_err(value_error)?;
        for &(candidate, measured) in &self.told {
            search.decide().map_err(value_error)?;
            search.record(candidate, measured).map_err(value_error)?;
        }
        Ok(search)
    }
}

#[pymethods]
impl Mboa {
    #[new]
    #[pyo3(signature = (map, preset = "mailer2021"))]
    fn new(map: &Map, preset: &str) -> PyResult<Mboa> {
        let preset: Preset = serde_json::from_value(serde_json::Value::String(preset.to_string()))
            .map_err(|e| value_error(format!("preset {preset:?}: {e}")))?;
        let mboa = Mboa {
            map: map.elites(),
            settings: MboaSettings::preset(preset),
            told: Vec::new(),
            asked: None,
            stop: None,
        };
        mboa.search()?;
        Ok(mboa)
    }

    /// The next trial as a dict (candidate, niche, genome, predicted metres), or None once the
    /// search has stopped (see `stop_reason`). Asking again before telling gives the same trial.
    fn ask<'py>(&mut self, py: Python<'py>) -> PyResult<Option<Bound<'py, pyo3::types::PyDict>>> {
        if self.stop.is_some() {
            return Ok(None);
        }
        let mut search = self.search()?;
        match search.decide().map_err(value_error)? {
            Decision::Try(candidate) => {
                let trial = pyo3::types::PyDict::new(py);
                trial.set_item("candidate", candidate)?;
                trial.set_item("niche", self.map.niches[candidate])?;
                trial.set_item(
                    "genome",
                    PyArray1::from_slice(py, self.map.genome(candidate)),
                )?;
                trial.set_item("predicted", search.prediction(candidate))?;
                self.asked = Some(candidate);
                Ok(Some(trial))
            }
            Decision::Stop(reason) => {
                self.stop = Some(reason.to_string());
                Ok(None)
            }
        }
    }

    /// Records what the trial asked for measured: metres walked in a trial as long as the
    /// map's evaluations.
    fn tell(&mut self, measured: f64) -> PyResult<()> {
        let Some(candidate) = self.asked else {
            return Err(value_error("no trial is waiting: call ask() first"));
        };
        // The search refuses what it cannot record (a NaN, say) with its own message.
        let mut search = self.search()?;
        search.decide().map_err(value_error)?;
        search.record(candidate, measured).map_err(value_error)?;
        self.told.push((candidate, measured));
        self.asked = None;
        Ok(())
    }

    /// Whether the search has stopped.
    #[getter]
    fn stopped(&self) -> bool {
        self.stop.is_some()
    }

    /// Why the search stopped, as `gaitmap-adapt run` says it; None while it goes on.
    #[getter]
    fn stop_reason(&self) -> Option<String> {
        self.stop.clone()
    }

    /// Every trial told so far: (candidate, niche, metres measured).
    #[getter]
    fn trials(&self) -> Vec<(usize, u32, f64)> {
        self.told
            .iter()
            .map(|&(c, m)| (c, self.map.niches[c], m))
            .collect()
    }

    /// The best trial so far (the earliest of equals) as (candidate, niche, metres), or None.
    fn best(&self) -> PyResult<Option<(usize, u32, f64)>> {
        let search = self.search()?;
        Ok(search.best().map(|t| (t.candidate, t.niche, t.measured)))
    }
}
