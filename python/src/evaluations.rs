//! Walking genomes in-process: the checks a batch of genomes and its walk settings pass (the
//! same for a cluster's batches), `evaluate` on all cores with the GIL released (with one
//! simulator per walk length for the life of the process), and the `Evaluations` both return.

use crate::arrays::{self, matrix, value_error, Floats2};
use gaitmap_common::hexapod::robot::LEG_COUNT;
use gaitmap_common::sim::walk::{Walk, Walkers, Walks};
use gaitmap_common::sim::OUTCOMES;
use gaitmap_common::util::parallel;
use numpy::{PyArray1, PyArray2};
use pyo3::prelude::*;
use std::sync::LazyLock;

/// The simulators of the walk lengths asked for so far: loading the robot and its hulls costs
/// milliseconds, as much as a hundred infeasible genomes.
static WALKERS: LazyLock<Walkers> = LazyLock::new(Walkers::default);

/// The walk with `legs` failed for `duration` seconds, refused with the command line's
/// messages (a leg 7, a leg twice, a duration of 0).
pub fn checked_walk(legs: &[usize], duration: f64) -> PyResult<Walk> {
    Walk::checked(legs, duration).map_err(value_error)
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

/// The arrays Python sees of `walks` of `duration` seconds (walked here or on a cluster).
pub fn evaluations(py: Python<'_>, walks: Walks, duration: f64) -> PyResult<Evaluations> {
    let speed: Vec<f64> = walks.performance.iter().map(|p| p / duration).collect();
    Ok(Evaluations {
        speed: PyArray1::from_vec(py, speed).unbind(),
        performance: PyArray1::from_vec(py, walks.performance).unbind(),
        duty_factors: matrix(py, walks.descriptors, LEG_COUNT)?,
        outcome: walks
            .endings
            .iter()
            .map(|&e| OUTCOMES[e].to_string())
            .collect(),
        step: PyArray1::from_vec(py, walks.stop_steps).unbind(),
    })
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
    let genomes = arrays::genomes(&genomes)?;
    let walk = checked_walk(&failed_legs, duration)?;
    let threads = threads.unwrap_or_else(parallel::cores).max(1);
    let walks = py
        .detach(|| WALKERS.walk(&genomes, &walk, threads))
        .map_err(value_error)?;
    evaluations(py, walks, duration)
}
