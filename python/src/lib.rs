//! gaitmap for Python: a thin layer over `gaitmap-common`, so that Python's quality-diversity
//! libraries get this paper's hexapod, its maps, its CVT and M-BOA without a second copy of
//! any of them. Evaluations run on all cores with the GIL released (`evaluations`), or on a
//! gaitmap cluster (`cluster`); errors are Python exceptions carrying the command line's
//! messages.

mod cluster;
mod evaluations;

use gaitmap_common::mboa::{AdaptationMap, Decision, Mboa as Search, MboaSettings, Preset};
use gaitmap_common::qd::archive::{Archive, MapFile};
use gaitmap_common::qd::cvt::{Centroids, CvtParams};
use gaitmap_common::util::parallel;
use numpy::{PyArray1, PyArray2, PyArrayMethods};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use std::path::PathBuf;
use std::sync::Arc;

/// Descriptor values per elite: the six duty factors.
const DIM: usize = 6;

/// A `ValueError` with the command line's message.
fn value_error(message: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(message.to_string())
}

/// A flat vector as a `(rows, columns)` array.
fn matrix<'py>(py: Python<'py>, flat: Vec<f64>, columns: usize) -> PyResult<Py<PyArray2<f64>>> {
    let rows = flat.len() / columns.max(1);
    Ok(PyArray1::from_vec(py, flat)
        .reshape([rows, columns])?
        .unbind())
}

/// The CVT's centroids as `gaitmap-master cvt --niches K --samples N --seed S` computes them
/// (the same values): a `(k, dim)` array.
#[pyfunction]
#[pyo3(signature = (k, samples, seed, *, dim = DIM, threads = None))]
fn cvt(
    py: Python<'_>,
    k: usize,
    samples: usize,
    seed: u64,
    dim: usize,
    threads: Option<usize>,
) -> PyResult<Py<PyArray2<f64>>> {
    if k < 1 || samples < k || dim < 1 {
        return Err(value_error(format!(
            "samples ({samples}) must be at least k ({k}), k at least 1 and dim ({dim}) at least 1"
        )));
    }
    let params = CvtParams {
        k,
        dim,
        samples,
        seed,
    };
    let threads = threads.unwrap_or_else(parallel::cores).max(1);
    let centroids = py.detach(|| Centroids::compute(params, threads, &mut |_| {}));
    let flat: Vec<f64> = (0..centroids.len())
        .flat_map(|i| centroids.centroid(i).to_vec())
        .collect();
    matrix(py, flat, dim)
}

/// A behaviour-performance map: a binary gaitmap archive, or a map in the reference text
/// format (with its centroid file, its niches get their CVT numbers; without, they are
/// numbered by line and the map's CVT is the centroids its lines name).
#[pyclass(module = "gaitmap._gaitmap", frozen)]
struct Map {
    archive: Archive,
    /// Whether the archive's centroids are the map's whole CVT.
    whole_cvt: bool,
}

impl Map {
    fn elites(&self) -> AdaptationMap {
        AdaptationMap::from_archive(&self.archive)
    }
}

#[pymethods]
impl Map {
    /// Reads a map file in either format.
    #[staticmethod]
    #[pyo3(signature = (path, centroids = None))]
    fn load(path: PathBuf, centroids: Option<PathBuf>) -> PyResult<Map> {
        let centroids = centroids
            .map(|c| Centroids::load(&c).map(Arc::new))
            .transpose()
            .map_err(value_error)?;
        let dim = centroids.as_ref().map_or(DIM, |c| c.dim);
        Ok(
            match (MapFile::read(&path, dim).map_err(value_error)?, centroids) {
                (MapFile::Binary(archive), _) => Map {
                    archive,
                    whole_cvt: true,
                },
                (MapFile::Text(text), Some(centroids)) => Map {
                    archive: text.into_archive(centroids),
                    whole_cvt: true,
                },
                (MapFile::Text(text), None) => {
                    let flat: Vec<f64> = text.centroids.concat();
                    let named = Arc::new(Centroids::new(flat, text.dim));
                    Map {
                        archive: text.into_archive(named),
                        whole_cvt: false,
                    }
                }
            },
        )
    }

    /// A map over the CVT `centroids` (`(k, dim)`) holding one elite per row of `performance`,
    /// `descriptors` (`(n, dim)`) and `genomes` (`(n, 32)`): in the niche `niches` gives for it
    /// or, without `niches`, the niche nearest its descriptor (the better of two for one niche
    /// kept, as a map keeps it). What another library's archive becomes for M-BOA and `save`.
    #[staticmethod]
    #[pyo3(signature = (centroids, performance, descriptors, genomes, niches = None))]
    fn from_arrays(
        centroids: evaluations::Floats2<'_>,
        performance: Vec<f64>,
        descriptors: evaluations::Floats2<'_>,
        genomes: evaluations::Floats2<'_>,
        niches: Option<Vec<u64>>,
    ) -> PyResult<Map> {
        let (centroids, descriptors) = (centroids.as_array(), descriptors.as_array());
        let dim = centroids.ncols();
        if centroids.nrows() < 1 || dim < 1 {
            return Err(value_error("centroids must be a (k, dim) array with k and dim at least 1"));
        }
        let n = performance.len();
        let rows = [("descriptors", descriptors.nrows()), ("genomes", genomes.as_array().nrows())];
        if let Some((name, r)) = rows.iter().find(|(_, r)| *r != n) {
            return Err(value_error(format!("{name} has {r} rows and performance {n} values")));
        }
        if descriptors.ncols() != dim {
            return Err(value_error(format!(
                "descriptors have {} columns and the centroids {dim}",
                descriptors.ncols()
            )));
        }
        if let Some(niches) = &niches {
            if niches.len() != n {
                return Err(value_error(format!("niches has {} values and performance {n}", niches.len())));
            }
        }
        let genomes = evaluations::genomes(&genomes)?;
        let flat: Vec<f64> = centroids.iter().copied().collect();
        let centroids = Arc::new(Centroids::new(flat, dim));
        let mut archive = Archive::new(centroids.clone(), genomes.first().map_or(32, |g| g.0.len()));
        let mut seen = vec![false; centroids.len()];
        for (i, genome) in genomes.iter().enumerate() {
            let descriptor: Vec<f64> = descriptors.row(i).iter().copied().collect();
            if !performance[i].is_finite() || descriptor.iter().any(|v| !v.is_finite()) {
                return Err(value_error(format!("elite {i}: its performance and descriptor must be finite")));
            }
            let niche = match &niches {
                Some(niches) => {
                    let niche = niches[i] as usize;
                    if niche >= centroids.len() {
                        return Err(value_error(format!(
                            "elite {i}: niche {niche} is not one of the {} centroids",
                            centroids.len()
                        )));
                    }
                    if std::mem::replace(&mut seen[niche], true) {
                        return Err(value_error(format!("elite {i}: niche {niche} is given twice")));
                    }
                    niche
                }
                None => centroids.niche_of(&descriptor),
            };
            archive.insert_in(niche, &genome.0, performance[i], &descriptor);
        }
        Ok(Map {
            archive,
            whole_cvt: true,
        })
    }

    /// Writes the map: `format` "text" (the reference 45-column format) or "binary" (the
    /// gaitmap archive, which needs the whole CVT), atomically.
    #[pyo3(signature = (path, format = "text"))]
    fn save(&self, path: PathBuf, format: &str) -> PyResult<()> {
        let written =
            match format {
                "text" => self.archive.save_text(&path),
                "binary" if self.whole_cvt => self.archive.save_binary(&path),
                "binary" => return Err(value_error(
                    "a text map loaded without its centroid file has no CVT to save in a binary \
                     archive: load it with centroids=",
                )),
                other => {
                    return Err(value_error(format!(
                        "format {other:?}: it is \"text\" or \"binary\""
                    )))
                }
            };
        written
            .map_err(|e| PyRuntimeError::new_err(format!("cannot write {}: {e}", path.display())))
    }

    fn __len__(&self) -> usize {
        self.archive.len()
    }

    /// Niches of the CVT (filled or not).
    #[getter]
    fn niche_count(&self) -> usize {
        self.archive.niches()
    }

    /// The filled niches' numbers, ascending; every other array follows this order.
    #[getter]
    fn niches<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<u32>> {
        PyArray1::from_vec(py, self.elites().niches)
    }

    /// Each elite's performance (m walked in its evaluation).
    #[getter]
    fn performance<'py>(&self, py: Python<'py>) -> Bound<'py, PyArray1<f64>> {
        PyArray1::from_vec(py, self.elites().performance)
    }

    /// `(n, 6)`: each elite's niche centroid.
    #[getter]
    fn centroids(&self, py: Python<'_>) -> PyResult<Py<PyArray2<f64>>> {
        matrix(py, self.elites().centroids, self.archive.centroids().dim)
    }

    /// `(n, 6)`: each elite's measured descriptor (duty factors).
    #[getter]
    fn descriptors(&self, py: Python<'_>) -> PyResult<Py<PyArray2<f64>>> {
        matrix(py, self.elites().descriptors, self.archive.centroids().dim)
    }

    /// `(n, 32)`: each elite's genome.
    #[getter]
    fn genomes(&self, py: Python<'_>) -> PyResult<Py<PyArray2<f64>>> {
        matrix(py, self.elites().genomes, self.archive.genome_len())
    }

    /// `(niche_count, 6)`: every centroid of the CVT, or None for a text map loaded without
    /// its centroid file.
    #[getter]
    fn cvt_centroids(&self, py: Python<'_>) -> PyResult<Option<Py<PyArray2<f64>>>> {
        if !self.whole_cvt {
            return Ok(None);
        }
        let c = self.archive.centroids();
        let flat: Vec<f64> = (0..c.len()).flat_map(|i| c.centroid(i).to_vec()).collect();
        matrix(py, flat, c.dim).map(Some)
    }
}

/// M-BOA over a map, asked for one trial at a time and told what it measured: the decisions
/// of `gaitmap-adapt run`, for a notebook driving a real robot or a simulation of its own.
#[pyclass(module = "gaitmap._gaitmap")]
struct Mboa {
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

/// The extension module behind the `gaitmap` package.
#[pymodule]
fn _gaitmap(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(evaluations::evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(cvt, m)?)?;
    m.add_class::<evaluations::Evaluations>()?;
    m.add_class::<cluster::Cluster>()?;
    m.add_class::<Map>()?;
    m.add_class::<Mboa>()?;
    Ok(())
}
