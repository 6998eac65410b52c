//! `cvt`: the CVT of the behaviour space, as the master computes it.

use crate::arrays::{matrix, value_error};
use gaitmap_common::hexapod::robot::LEG_COUNT;
use gaitmap_common::qd::cvt::{Centroids, CvtParams};
use gaitmap_common::util::parallel;
use numpy::PyArray2;
use pyo3::prelude::*;

/// The CVT's centroids as `gaitmap-master cvt --niches K --samples N --seed S` computes them
/// (the same values): a `(k, dim)` array.
#[pyfunction]
#[pyo3(signature = (k, samples, seed, *, dim = LEG_COUNT, threads = None))]
pub fn cvt(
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
