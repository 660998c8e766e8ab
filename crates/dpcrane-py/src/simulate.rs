//! `dpcrane.simulate` and `dpcrane.Simulation`.

use dpcrane_core::simulate::{Metrics, SERIES_COLUMNS};
use dpcrane_core::{Controller, Scenario, SimOptions};
use numpy::PyArray1;
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{serialize_to_py, IntArg, Real};
use crate::errors::OrRaise;
use crate::plan::PyPlan;
use crate::scenario::PyScenario;

/// A closed-loop simulation of the nonlinear crane (eqs 1–4, RK4) tracking a plan.
///
/// Made by :func:`dpcrane.simulate`.
#[pyclass(frozen, module = "dpcrane", name = "Simulation")]
pub struct PySimulation {
    metrics: Metrics,
    series: Py<PyDict>,
    plan: Py<PyPlan>,
    scenario: Scenario,
    controller: Controller,
    dt: f64,
}

/// Simulates a plan on the nonlinear model with a tracking controller.
///
/// ``scenario`` is the crane that is simulated (default: the plan's scenario, or the
/// paper's); ``plan`` the motion to track (default: ``plan(scenario)`` with the
/// scenario's own ``planner.method``). Passing both simulates a plan on a crane it was
/// not made for (e.g. a heavier payload). ``controller`` is ``"pd"`` (the paper's),
/// ``"flatness_pd"``, ``"prescribed"`` or ``"lqr"``; ``dt`` the RK4 step, ``settle`` the
/// time after T* over which residual swing is measured, ``duration`` the total time (default
/// T* + settle), ``record_every`` records every n-th step into ``series`` (0: metrics
/// only). Raises ``ValueError`` for invalid input, :class:`dpcrane.InfeasibleError` if
/// planning fails, :class:`dpcrane.DivergedError` if the simulation diverges. The GIL is
/// released while planning and integrating; Ctrl-C raises ``KeyboardInterrupt``.
#[pyfunction]
#[pyo3(
    signature = (scenario=None, plan=None, controller="pd", dt=Real::Value(1e-3), settle=Real::Value(5.0), duration=None, record_every=IntArg::Value(1)),
    text_signature = "(scenario=None, plan=None, controller='pd', dt=0.001, settle=5.0, duration=None, record_every=1)"
)]
#[allow(clippy::too_many_arguments)]
pub fn simulate(
    py: Python<'_>,
    scenario: Option<&Bound<'_, PyScenario>>,
    plan: Option<&Bound<'_, PyPlan>>,
    controller: &str,
    dt: Real,
    settle: Real,
    duration: Option<Real>,
    record_every: IntArg,
) -> PyResult<PySimulation> {
    let controller = Controller::parse(controller).or_raise(py)?;
    let (dt, settle) = (dt.get("dt")?, settle.get("settle")?);
    let duration = duration.map(|d| d.get("duration")).transpose()?;
    let record_every = record_every
        .in_range("record_every", usize::MAX as u64, "")
        .or_raise(py)? as usize;
    let s = match (scenario, plan) {
        (Some(s), _) => s.get().inner.clone(),
        (None, Some(p)) => p.get().scenario.clone(),
        (None, None) => Scenario::paper(),
    };
    let opts = SimOptions {
        controller,
        dt,
        settle,
        duration,
        record_every,
    };
    let given = plan.map(|p| p.get().inner.clone());
    // The simulated time: at most search.upper + settle when the plan is made here.
    let span = duration.unwrap_or(match &given {
        Some(p) => p.transport_time + settle,
        None => s.search.upper + settle,
    });
    let quick = crate::interrupt::simulation_is_quick(span, dt)
        && (given.is_some() || crate::interrupt::plan_is_quick(&s));
    let (sim, new_plan, s) =
        crate::interrupt::run_if(py, quick, move || -> dpcrane_core::Result<_> {
            let planned_here = given.is_none();
            let p = match given {
                Some(p) => p,
                None => dpcrane_core::plan(&s)?,
            };
            let sim = dpcrane_core::simulate(&s, &p, &opts)?;
            let mut cols = vec![Vec::with_capacity(sim.rows.len()); SERIES_COLUMNS.len()];
            for row in &sim.rows {
                for (c, v) in cols.iter_mut().zip(row) {
                    c.push(*v);
                }
            }
            Ok((
                (sim.metrics, cols, sim.controller, sim.dt),
                planned_here.then_some(p),
                s,
            ))
        })?
        .or_raise(py)?;
    let (metrics, cols, controller, dt) = sim;
    let series = PyDict::new(py);
    for (name, col) in SERIES_COLUMNS.iter().zip(cols) {
        series.set_item(name, PyArray1::from_vec(py, col))?;
    }
    let plan = match (plan, new_plan) {
        (Some(p), _) => p.clone().unbind(),
        (None, new_plan) => Py::new(
            py,
            PyPlan {
                inner: new_plan.ok_or_else(|| {
                    pyo3::exceptions::PyRuntimeError::new_err("internal error: no plan was made")
                })?,
                scenario: s.clone(),
            },
        )?,
    };
    Ok(PySimulation {
        metrics,
        series: series.unbind(),
        plan,
        scenario: s,
        controller,
        dt,
    })
}

#[pymethods]
impl PySimulation {
    /// Summary metrics as a dict with the keys of the CLI's ``simulate --format json``
    /// (``final_trolley_error``, ``max_payload_swing_deg``, ``residual_payload_swing_deg``,
    /// ``min_obstacle_clearance`` (None without obstacle), ``obstacle_clearance`` (list),
    /// ``duration``, …; angles in degrees).
    #[getter]
    fn metrics<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        serialize_to_py(py, &self.metrics)
    }

    /// The recorded series as ``{column: numpy.ndarray}`` (float64) with the columns
    /// ``dpcrane.SERIES_COLUMNS`` (``t``, ``x``, ``xdot``, …, references ``*_r``, forces
    /// ``fx``, ``fl``, feedforward ``fx_ff``, ``fl_ff``; angles in degrees). The same dict
    /// on every access; empty arrays when ``record_every=0``.
    #[getter]
    fn series(&self, py: Python<'_>) -> Py<PyDict> {
        self.series.clone_ref(py)
    }

    /// The plan that was tracked.
    #[getter]
    fn plan(&self, py: Python<'_>) -> Py<PyPlan> {
        self.plan.clone_ref(py)
    }

    /// The scenario that was simulated.
    #[getter]
    fn scenario(&self) -> PyScenario {
        PyScenario {
            inner: self.scenario.clone(),
        }
    }

    /// The controller: ``"pd"``, ``"flatness_pd"``, ``"prescribed"`` or ``"lqr"``.
    #[getter]
    fn controller(&self) -> &'static str {
        self.controller.name()
    }

    /// The RK4 step, s.
    #[getter]
    fn dt(&self) -> f64 {
        self.dt
    }

    fn __repr__(&self) -> String {
        format!(
            "Simulation(controller='{}', dt={}, duration={}, max_payload_swing_deg={}, residual_payload_swing_deg={})",
            self.controller.name(),
            self.dt,
            self.metrics.duration,
            self.metrics.max_payload_swing_deg,
            self.metrics.residual_payload_swing_deg
        )
    }
}
