//! Walking genomes in-process: the checks a batch of genomes and its walk settings pass (the
//! same for a cluster's batches), `evaluate` on all cores with the GIL released (with one
//! simulator per walk length for the life of the process), and the `Evaluations` both return.

use crate::{matrix, value_error, DIM};
use gaitmap_common::hexapod::damage::FailedLegs;
use gaitmap_common::hexapod::genome::Genome;
use gaitmap_common::sim::{Mode, SimSettings, Walkers, OUTCOMES};
use gaitmap_common::util::parallel;
use numpy::{AllowTypeChange, PyArray1, PyArray2, PyArrayLike2, PyReadonlyArray2};
use pyo3::prelude::*;
use std::sync::LazyLock;

/// The simulators of the walk lengths asked for so far: loading the robot and its hulls costs
/// milliseconds, as much as a hundred infeasible genomes.
static WALKERS: LazyLock<Walkers> = LazyLock::new(Walkers::default);

/// A 2-D array of floats as Python hands it over: any array-like (a list of lists, float32) is
/// converted by numpy, as the stub's `ArrayLike` promises.
pub type Floats2<'py> = PyArrayLike2<'py, f64, AllowTypeChange>;

/// The rows of an `(n, 32)` array as genomes, refused with the command line's messages.
pub fn genomes(array: &PyReadonlyArray2<'_, f64>) -> PyResult<Vec<Genome>> {
    array
        .as_array()
        .rows()
        .into_iter()
        .enumerate()
        .map(|(i, row)| {
            let genes: Vec<f64> = row.iter().copied().collect();
            Genome::new(&genes).map_err(|e| value_error(format!("genome {i}: {e}")))
        })
        .collect()
}

/// The failed legs of a walk of `duration` seconds, both refused with the command line's
/// messages (a leg 7, a leg twice, a duration of 0).
pub fn failed_legs(legs: &[usize], duration: f64) -> PyResult<FailedLegs> {
    SimSettings::walking(duration).map_err(value_error)?;
    FailedLegs::checked(legs).map_err(value_error)
}

/// The results of `evaluate` and `Cluster.evaluate`, one entry per genome, in the genomes'
/// order.
#[pyclass(module = "gaitmap._gaitmap", frozen, get_all)]
pub struct Evaluations {
    /// Metres per second walked along x (0 unless the walk completed).
    speed: Py<PyArray1<f64>>,
    /// Metres walked along x in the evaluation (the map's performance).
    performance: Py<PyArray1<f64>>,
    /// `(n, 6)`: the share of steps each foot touched the ground (zeros unless completed).
    duty_factors: Py<PyArray2<f64>>,
    /// How each walk ended: completed, collided, infeasible or non-finite.
    outcome: Vec<String>,
    /// The physics step (from 0) after which a walk stopped; -1 for one that did not.
    step: Py<PyArray1<i64>>,
}

#[pymethods]
impl Evaluations {
    fn __len__(&self) -> usize {
        self.outcome.len()
    }
}

/// Walks as they come back, from this process's simulator or a cluster's workers.
pub struct Walks {
    /// Metres walked per genome.
    pub performance: Vec<f64>,
    /// Flat: the six duty factors per genome.
    pub descriptors: Vec<f64>,
    /// Each walk's ending, as its position in [`OUTCOMES`].
    pub endings: Vec<usize>,
    /// The step after which each walk stopped; -1 when it did not.
    pub steps: Vec<i64>,
}

impl Walks {
    /// The arrays Python sees, for walks of `duration` seconds.
    pub fn into_python(self, py: Python<'_>, duration: f64) -> PyResult<Evaluations> {
        let speed: Vec<f64> = self.performance.iter().map(|p| p / duration).collect();
        Ok(Evaluations {
            speed: PyArray1::from_vec(py, speed).unbind(),
            performance: PyArray1::from_vec(py, self.performance).unbind(),
            duty_factors: matrix(py, self.descriptors, DIM)?,
            outcome: self
                .endings
                .iter()
                .map(|&e| OUTCOMES[e].to_string())
                .collect(),
            step: PyArray1::from_vec(py, self.steps).unbind(),
        })
    }
}

/// Evaluates genomes (an `(n, 32)` array of genes in [0, 1]) on the simulated hexapod: the
/// map-building evaluation without failed legs, the damaged robot with them, as
/// `gaitmap-adapt eval` does.
#[pyfunction]
#[pyo3(signature = (genomes, *, failed_legs = Vec::new(), duration = 5.0, threads = None))]
pub fn evaluate(
    py: Python<'_>,
    genomes: Floats2<'_>,
    failed_legs: Vec<usize>,
    duration: f64,
    threads: Option<usize>,
) -> PyResult<Evaluations> {
    let genomes = self::genomes(&genomes)?;
    let mode = Mode::with_failed(self::failed_legs(&failed_legs, duration)?);
    let sim = WALKERS.get(duration).map_err(value_error)?;
    let threads = threads.unwrap_or_else(parallel::cores).max(1);
    let results = py
        .detach(|| parallel::map_on_cores(&genomes, threads, |genome| sim.evaluate(genome, mode)));
    let mut walks = Walks {
        performance: Vec::with_capacity(results.len()),
        descriptors: Vec::with_capacity(results.len() * DIM),
        endings: Vec::with_capacity(results.len()),
        steps: Vec::with_capacity(results.len()),
    };
    for e in results {
        let (ending, stopped) = e.termination.outcome_index();
        walks.performance.push(e.performance);
        walks.descriptors.extend(e.descriptor);
        walks.endings.push(ending);
        walks.steps.push(stopped.map_or(-1, |s| s as i64));
    }
    walks.into_python(py, duration)
}
