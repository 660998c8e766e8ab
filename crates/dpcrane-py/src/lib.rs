//! Python bindings of dpcrane (module `dpcrane._dpcrane`).
//!
//! Thin over `dpcrane-core`: arguments become owned Rust values, the heavy calls (plan,
//! simulate, sweep, sampling) run with the GIL released (plan, simulate and sampling
//! react to Ctrl-C: [`interrupt`]), and every core error goes through
//! [`errors::to_py_err`]. The Python package `dpcrane` re-exports this module and
//! adds `dpcrane.sweep(..., as_frame=True)` and `dpcrane.plot`.

use pyo3::prelude::*;
use pyo3::types::PyTuple;

pub mod command;
pub mod convert;
pub mod errors;
pub mod html;
pub mod interrupt;
pub mod plan;
pub mod scenario;
pub mod simulate;
pub mod sweep;
pub mod tracker;
pub mod usage;

/// The native module.
#[pymodule]
fn _dpcrane(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    // Load NumPy's C API now, while importing: loading it later, on the first array a call
    // returns, runs Python code that a pending Ctrl-C would break (a panic in rust-numpy).
    numpy::PyArray1::<f64>::zeros(py, 0, false);
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    // A DPCRANE_SIMD the process does not honour (unknown name, or a path the CPU lacks):
    // one warning at import (the core prints nothing; the choice is made once).
    if let Some(note) = dpcrane_core::simd::choice().note() {
        let category = py.get_type::<pyo3::exceptions::PyRuntimeWarning>();
        py.import("warnings")?
            .call_method1("warn", (note, category))?;
    }
    m.add_class::<scenario::PyScenario>()?;
    m.add_class::<scenario::Section>()?;
    m.add_class::<plan::PyPlan>()?;
    m.add_class::<simulate::PySimulation>()?;
    m.add_class::<tracker::PyTracker>()?;
    m.add_function(wrap_pyfunction!(plan::plan, m)?)?;
    m.add_function(wrap_pyfunction!(plan::load_plan, m)?)?;
    m.add_function(wrap_pyfunction!(simulate::simulate, m)?)?;
    m.add_function(wrap_pyfunction!(command::simulate_command, m)?)?;
    sweep::register(m)?;
    m.add("InfeasibleError", py.get_type::<errors::InfeasibleError>())?;
    m.add("DivergedError", py.get_type::<errors::DivergedError>())?;
    m.add(
        "SAMPLE_COLUMNS",
        PyTuple::new(py, dpcrane_core::plan::SAMPLE_COLUMNS)?,
    )?;
    m.add(
        "EXPORT_COLUMNS",
        PyTuple::new(py, dpcrane_core::export::EXPORT_COLUMNS)?,
    )?;
    m.add(
        "SERIES_COLUMNS",
        PyTuple::new(py, dpcrane_core::simulate::SERIES_COLUMNS)?,
    )?;
    m.add(
        "REFERENCE_COLUMNS",
        PyTuple::new(py, dpcrane_core::simulate::REFERENCE_COLUMNS)?,
    )?;
    m.add(
        "METRIC_COLUMNS",
        PyTuple::new(py, dpcrane_core::simulate::METRIC_COLUMNS)?,
    )?;
    m.add(
        "CONSTRAINTS",
        PyTuple::new(
            py,
            dpcrane_core::ConstraintKind::ALL.iter().map(|k| k.name()),
        )?,
    )?;
    m.add(
        "CONTROLLERS",
        PyTuple::new(
            py,
            <dpcrane_core::Controller as dpcrane_core::names::Named>::NAMES,
        )?,
    )?;
    Ok(())
}
