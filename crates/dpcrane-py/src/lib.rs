//! Python bindings of dpcrane (module `dpcrane._dpcrane`).
use pyo3::prelude::*;

/// The native module.
#[pymodule]
fn _dpcrane(_m: &Bound<'_, PyModule>) -> PyResult<()> {
    Ok(())
}
