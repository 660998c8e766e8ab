//! `dpcrane._dpcrane.sweep`: the core's parallel sweep, delivered as NumPy columns.

use dpcrane_core::sweep::{self as core_sweep, Axis, SweepOptions};
use dpcrane_core::{Controller, Scenario, SimOptions};
use numpy::{AllowTypeChange, PyArray1, PyArrayLikeDyn};
use pyo3::exceptions::{PyRuntimeError, PyTypeError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList};

use crate::convert::invalid;
use crate::errors::{to_py_err, OrRaise};
use crate::scenario::PyScenario;

/// Columns of the CLI's sweep CSV that hold text; every other column is numeric.
pub const TEXT_COLUMNS: [&str; 3] = ["status", "error", "active_constraint"];

enum Column {
    Number(Vec<f64>),
    Text(Vec<String>),
}

/// Runs a sweep over the cartesian product of ``axes`` (``{path: values}``, the last axis
/// varying fastest) and returns ``{column: numpy.ndarray}`` with the columns of the CLI's
/// sweep CSV: the axis paths, ``status`` (``ok``, ``infeasible``, ``invalid``,
/// ``diverged``), ``error``, ``transport_time``, ``obstacle_time``,
/// ``active_constraint``, ``feasibility_checks``, ``usage_<constraint>`` and, with
/// ``simulate=True``, the metric columns. Numeric columns are float64 with NaN where the
/// CSV field is empty (values of points that were not planned or simulated, unset
/// limits, no obstacle); ``status``, ``error`` and ``active_constraint`` are object
/// arrays of str (empty where the CSV field is empty).
///
/// ``jobs`` threads (default: one per core) run the points; the GIL is released for the
/// whole sweep. Unknown axis paths raise ``ValueError`` before any point runs.
#[pyfunction]
#[pyo3(signature = (scenario, axes, simulate=false, controller="pd", dt=1e-3, settle=5.0, jobs=None))]
#[allow(clippy::too_many_arguments)]
pub fn sweep<'py>(
    py: Python<'py>,
    scenario: Option<&Bound<'py, PyScenario>>,
    axes: &Bound<'py, PyAny>,
    simulate: bool,
    controller: &str,
    dt: f64,
    settle: f64,
    jobs: Option<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let base = match scenario {
        Some(s) => s.get().inner.clone(),
        None => Scenario::paper(),
    };
    let axes = to_axes(py, axes)?;
    core_sweep::validate_axes(&base, &axes).or_raise(py)?;
    let sim = if simulate {
        Some(SimOptions {
            controller: Controller::parse(controller).or_raise(py)?,
            dt,
            settle,
            duration: None,
            record_every: 0,
        })
    } else {
        None
    };
    if jobs == Some(0) {
        return Err(to_py_err(
            py,
            invalid("jobs", "0".into(), "must be >= 1 (or None: one per core)"),
        ));
    }
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs.unwrap_or(0))
        .build()
        .map_err(|e| PyRuntimeError::new_err(format!("cannot start {jobs:?} threads: {e}")))?;
    let header = core_sweep::header(&axes, simulate);
    let opts = SweepOptions {
        simulate: sim,
        ..Default::default()
    };
    let columns: Vec<Column> = py.detach(|| {
        let mut cols: Vec<Column> = header
            .iter()
            .map(|h| {
                if TEXT_COLUMNS.contains(&h.as_str()) {
                    Column::Text(Vec::new())
                } else {
                    Column::Number(Vec::new())
                }
            })
            .collect();
        let run = pool.install(|| {
            core_sweep::sweep(&base, &axes, &opts, 0, |row| {
                // The CLI's fields, so that columns and values match its CSV exactly
                // (`{}` of an f64 round-trips).
                for (c, f) in cols.iter_mut().zip(row.fields(simulate)) {
                    match c {
                        Column::Text(v) => v.push(f),
                        Column::Number(v) => v.push(if f.is_empty() {
                            f64::NAN
                        } else {
                            f.parse().unwrap_or(f64::NAN)
                        }),
                    }
                }
                Ok::<(), std::convert::Infallible>(())
            })
        });
        match run {
            Ok(_) => cols,
            Err(never) => match never {},
        }
    });
    let numpy = PyModule::import(py, "numpy")?;
    let object = numpy.getattr("object_")?;
    let out = PyDict::new(py);
    for (name, col) in header.iter().zip(columns) {
        match col {
            Column::Number(v) => out.set_item(name, PyArray1::from_vec(py, v))?,
            Column::Text(v) => {
                let list = PyList::new(py, v)?;
                let kwargs = PyDict::new(py);
                kwargs.set_item("dtype", &object)?;
                out.set_item(name, numpy.call_method("array", (list,), Some(&kwargs))?)?
            }
        }
    }
    Ok(out)
}

/// `{path: values}` (a dict, or a sequence of `(path, values)` pairs) as core axes.
fn to_axes(py: Python<'_>, axes: &Bound<'_, PyAny>) -> PyResult<Vec<Axis>> {
    let items: Vec<(Bound<'_, PyAny>, Bound<'_, PyAny>)> = if let Ok(d) = axes.cast::<PyDict>() {
        d.iter().collect()
    } else {
        return Err(PyTypeError::new_err(format!(
            "axes must be a dict {{path: values}}, not {}",
            axes.get_type().name()?
        )));
    };
    let mut out = Vec::with_capacity(items.len());
    for (k, v) in items {
        let path: String = k.extract().map_err(|_| {
            PyTypeError::new_err(format!(
                "axis names must be str, not {}",
                k.repr().map(|r| r.to_string()).unwrap_or_default()
            ))
        })?;
        let arr: PyArrayLikeDyn<'_, f64, AllowTypeChange> = v.extract().map_err(|e| {
            PyTypeError::new_err(format!(
                "axis `{path}`: values must be numbers or an array of numbers ({e})"
            ))
        })?;
        let values: Vec<f64> = arr.as_array().iter().copied().collect();
        if values.is_empty() {
            return Err(to_py_err(
                py,
                invalid(&path, "[]".into(), "a sweep axis needs at least one value"),
            ));
        }
        out.push(Axis { path, values });
    }
    Ok(out)
}
