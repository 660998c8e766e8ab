//! `dpcrane.simulate_command`: a trolley and rope command that is not a plan, run under
//! `prescribed` on the scenario's plant (the core's [`simulate_command`]).

use dpcrane_core::error::MAX_SAMPLES;
use dpcrane_core::simulate::{simulate_command as core_simulate_command, Command};
use dpcrane_core::{Controller, Scenario, SimOptions};
use numpy::PyUntypedArrayMethods;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{float_array, invalid, serialize_to_py, IntArg, Real};
use crate::errors::OrRaise;
use crate::scenario::PyScenario;

/// One 1-D sample array of the argument `name`, owned.
fn samples(py: Python<'_>, obj: &Bound<'_, PyAny>, name: &str) -> PyResult<Vec<f64>> {
    let a = float_array(obj, name, "samples", MAX_SAMPLES, " (dpcrane's sample cap)")?;
    if a.ndim() != 1 {
        return Err(invalid(
            name,
            format!("an array of shape {:?}", a.shape()),
            "must be a 1-D array",
        ))
        .or_raise(py);
    }
    Ok(a.as_array().iter().copied().collect())
}

/// Simulates a prescribed trolley and rope command on the scenario's plant.
///
/// The command is samples at strictly increasing times ``t`` (s, from ``t[0] = 0``) of
/// the trolley position ``x``, rate ``xdot`` and acceleration ``xddot`` (m, m/s, m/s²)
/// and the rope length ``l1``, ``l1dot``, ``l1ddot``; between two samples each
/// coordinate is the quintic Hermite polynomial through the value, rate and acceleration
/// at both ends, and from ``t[-1]`` on the command holds its last position at rest. The
/// run is that of ``controller="prescribed"`` on a plan with T* = ``t[-1]``: the plant of
/// ``scenario`` (its ``[plant]``: masses, sling, damping, wind, gusts, initial swing)
/// swings from rest under the kinematic trolley and rope. ``dt``, ``settle`` (the time
/// after ``t[-1]`` over which the residual swing is measured), ``duration`` (default
/// ``t[-1] + settle``) and ``record_every`` are those of :func:`simulate`.
///
/// Returns a dict: ``metrics`` (the dict of :attr:`Simulation.metrics`), ``series``
/// (that of :attr:`Simulation.series`; the planned swing, payload path and feedforward
/// columns are 0), ``broken_limits`` (as :attr:`Simulation.broken_limits`), ``units``,
/// ``controller`` (``"prescribed"``), ``dt``. Raises ``ValueError`` naming the argument
/// for invalid samples (fewer than 2, lengths unlike ``t``'s, non-finite values,
/// ``t[0] != 0``, times not increasing, ``l1 <= 0``) or options,
/// :class:`dpcrane.DivergedError` if the simulation diverges. The GIL is released while
/// integrating; Ctrl-C raises ``KeyboardInterrupt``.
#[pyfunction]
#[pyo3(
    signature = (scenario, t, x, xdot, xddot, l1, l1dot, l1ddot, dt=Real::Value(1e-3), settle=Real::Value(5.0), duration=None, record_every=IntArg::Value(1)),
    text_signature = "(scenario, t, x, xdot, xddot, l1, l1dot, l1ddot, dt=0.001, settle=5.0, duration=None, record_every=1)"
)]
#[allow(clippy::too_many_arguments)]
pub fn simulate_command<'py>(
    py: Python<'py>,
    scenario: Option<&Bound<'py, PyScenario>>,
    t: &Bound<'py, PyAny>,
    x: &Bound<'py, PyAny>,
    xdot: &Bound<'py, PyAny>,
    xddot: &Bound<'py, PyAny>,
    l1: &Bound<'py, PyAny>,
    l1dot: &Bound<'py, PyAny>,
    l1ddot: &Bound<'py, PyAny>,
    dt: Real,
    settle: Real,
    duration: Option<Real>,
    record_every: IntArg,
) -> PyResult<Bound<'py, PyDict>> {
    let (dt, settle) = (dt.get("dt")?, settle.get("settle")?);
    let duration = duration.map(|d| d.get("duration")).transpose()?;
    let record_every = record_every
        .in_range("record_every", usize::MAX as u64, "")
        .or_raise(py)? as usize;
    let s = match scenario {
        Some(s) => s.get().inner.clone(),
        None => Scenario::paper(),
    };
    let command = Command::new(
        &samples(py, t, "t")?,
        &samples(py, x, "x")?,
        &samples(py, xdot, "xdot")?,
        &samples(py, xddot, "xddot")?,
        &samples(py, l1, "l1")?,
        &samples(py, l1dot, "l1dot")?,
        &samples(py, l1ddot, "l1ddot")?,
    )
    .or_raise(py)?;
    let opts = SimOptions {
        controller: Controller::Prescribed,
        dt,
        settle,
        duration,
        record_every,
    };
    let span = duration.unwrap_or(command.duration() + settle);
    let quick = crate::interrupt::simulation_is_quick(span, dt);
    let (sim, s) = crate::interrupt::run_if(py, quick, move || {
        let sim = core_simulate_command(&s, &command, &opts)?;
        let cols = crate::simulate::columns(&sim.rows);
        dpcrane_core::Result::Ok(((sim.metrics, cols, sim.controller, sim.dt), s))
    })?
    .or_raise(py)?;
    let (metrics, cols, controller, dt) = sim;
    let series = crate::simulate::series_dict(py, cols)?;
    let broken = PyDict::new(py);
    for b in metrics.broken_limits(&s) {
        broken.set_item(b.metric.name, b.limit)?;
    }
    let units = PyDict::new(py);
    for row in &dpcrane_core::simulate::METRICS {
        units.set_item(row.name, row.unit)?;
    }
    let out = PyDict::new(py);
    out.set_item("metrics", serialize_to_py(py, &metrics)?)?;
    out.set_item("series", series)?;
    out.set_item("broken_limits", broken)?;
    out.set_item("units", units)?;
    out.set_item("controller", controller.name())?;
    out.set_item("dt", dt)?;
    Ok(out)
}
