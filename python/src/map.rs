//! `Map`: a behaviour-performance map read from either file format or built from another
//! library's arrays, and its elites as numpy arrays.

use crate::arrays::{self, matrix, value_error, Floats2};
use gaitmap_common::hexapod::robot::LEG_COUNT;
use gaitmap_common::mboa::AdaptationMap;
use gaitmap_common::qd::archive::Archive;
use gaitmap_common::qd::cvt::Centroids;
use gaitmap_common::qd::map_file::MapFile;
use numpy::{PyArray1, PyArray2};
use pyo3::exceptions::PyRuntimeError;
use pyo3::prelude::*;
use std::path::PathBuf;
use std::sync::Arc;

/// A behaviour-performance map: a binary gaitmap archive, or a map in the reference text
/// format (with its centroid file, its niches get their CVT numbers; without, they are
/// numbered by line and the map's CVT is the centroids its lines name).
#[pyclass(module = "gaitmap._gaitmap", frozen)]
pub struct Map {
    archive: Archive,
    /// Whether the archive's centroids are the map's whole CVT.
    whole_cvt: bool,
}

impl Map {
    /// The map's elites as M-BOA reads them.
    pub fn elites(&self) -> AdaptationMap {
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
        let opened = MapFile::open(&path, centroids, LEG_COUNT).map_err(value_error)?;
        Ok(Map {
            archive: opened.archive,
            whole_cvt: opened.whole_cvt,
        })
    }

    /// A map over the CVT `centroids` (`(k, dim)`) holding one elite per row of `performance`,
    /// `descriptors` (`(n, dim)`) and `genomes` (`(n, 32)`): in the niche `niches` gives for it
    /// or, without `niches`, the niche nearest its descriptor (the better of two for one niche
    /// kept, as a map keeps it). What another library's archive becomes for M-BOA and `save`.
    #[staticmethod]
    #[pyo3(signature = (centroids, performance, descriptors, genomes, niches = None))]
    fn from_arrays(
        centroids: Floats2<'_>,
        performance: Vec<f64>,
        descriptors: Floats2<'_>,
        genomes: Floats2<'_>,
        niches: Option<Vec<u64>>,
    ) -> PyResult<Map> {
        let (centroids, descriptors) = (centroids.as_array(), descriptors.as_array());
        let dim = centroids.ncols();
        if centroids.nrows() < 1 || dim < 1 {
            return Err(value_error(
                "centroids must be a (k, dim) array with k and dim at least 1",
            ));
        }
        let n = performance.len();
        let rows = [
            ("descriptors", descriptors.nrows()),
            ("genomes", genomes.as_array().nrows()),
        ];
        if let Some((name, r)) = rows.iter().find(|(_, r)| *r != n) {
            return Err(value_error(format!(
                "{name} has {r} rows and performance {n} values"
            )));
        }
        if descriptors.ncols() != dim {
            return Err(value_error(format!(
                "descriptors have {} columns and the centroids {dim}",
                descriptors.ncols()
            )));
        }
        if let Some(niches) = &niches {
            if niches.len() != n {
                return Err(value_error(format!(
                    "niches has {} values and performance {n}",
                    niches.len()
                )));
            }
        }
        let genomes = arrays::genomes(&genomes)?;
        let flat: Vec<f64> = centroids.iter().copied().collect();
        let centroids = Arc::new(Centroids::new(flat, dim));
        let mut archive =
            Archive::new(centroids.clone(), genomes.first().map_or(32, |g| g.0.len()));
        let mut seen = vec![false; centroids.len()];
        for (i, genome) in genomes.iter().enumerate() {
            let descriptor: Vec<f64> = descriptors.row(i).iter().copied().collect();
            if !performance[i].is_finite() || descriptor.iter().any(|v| !v.is_finite()) {
                return Err(value_error(format!(
                    "elite {i}: its performance and descriptor must be finite"
                )));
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
                        return Err(value_error(format!(
                            "elite {i}: niche {niche} is given twice"
                        )));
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
