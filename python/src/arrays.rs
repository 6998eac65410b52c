//! Values across the boundary: numpy arrays in (any array-like numpy can convert) and out, and
//! the `ValueError` that carries the command line's message.

use gaitmap_common::hexapod::genome::Genome;
use gaitmap_common::sim::walk::WalkError;
use numpy::{AllowTypeChange, PyArray1, PyArray2, PyArrayLike2, PyArrayMethods, PyReadonlyArray2};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

/// A `ValueError` with the command line's message.
pub fn value_error(message: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(message.to_string())
}

/// A flat vector as a `(rows, columns)` array.
pub fn matrix<'py>(py: Python<'py>, flat: Vec<f64>, columns: usize) -> PyResult<Py<PyArray2<f64>>> {
    let rows = flat.len() / columns.max(1);
    Ok(PyArray1::from_vec(py, flat)
        .reshape([rows, columns])?
        .unbind())
}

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
            Genome::new(&genes).map_err(|why| value_error(WalkError::Genome { index: i, why }))
        })
        .collect()
}
