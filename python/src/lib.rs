//! gaitmap for Python: a thin layer over `gaitmap-common`, so that Python's quality-diversity
//! libraries get this paper's hexapod, its maps, its CVT and M-BOA without a second copy of
//! any of them. Evaluations run on all cores with the GIL released (`evaluations`), or on a
//! gaitmap cluster (`cluster`); errors are Python exceptions carrying the command line's
//! messages.

mod arrays;
mod cluster;
mod cvt;
mod evaluations;
mod map;
mod mboa;

use pyo3::prelude::*;

/// The extension module behind the `gaitmap` package.
#[pymodule]
fn _gaitmap(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_function(wrap_pyfunction!(evaluations::evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(cvt::cvt, m)?)?;
    m.add_class::<evaluations::Evaluations>()?;
    m.add_class::<cluster::Cluster>()?;
    m.add_class::<map::Map>()?;
    m.add_class::<mboa::Mboa>()?;
    Ok(())
}
