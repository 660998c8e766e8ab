//! `dpcrane.simulate` and `dpcrane.Simulation`.

use dpcrane_core::error::format_rounded;
use dpcrane_core::simulate::{MetricKind, Metrics, METRICS, SERIES_COLUMNS};
use dpcrane_core::{Controller, Scenario, SimOptions};
use numpy::{PyArray1, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyTuple};

use crate::convert::{serialize_to_py, IntArg, Real};
use crate::errors::OrRaise;
use crate::html::escape;
use crate::plan::PyPlan;
use crate::scenario::PyScenario;

/// A closed-loop simulation of the nonlinear crane (eqs 1–4, RK4) tracking a plan.
///
/// Made by :func:`dpcrane.simulate`. Pickles (and compares with ``==``) bit for bit; in
/// a notebook it shows its metrics as a table with units, marking each metric that
/// breaks a limit (:attr:`broken_limits`).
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
            let cols = columns(&sim.rows);
            Ok((
                (sim.metrics, cols, sim.controller, sim.dt),
                planned_here.then_some(p),
                s,
            ))
        })?
        .or_raise(py)?;
    let (metrics, cols, controller, dt) = sim;
    let series = series_dict(py, cols)?;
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
    /// ``duration``, ``min_rope_clearance`` and ``min_hook_clearance`` (None without
    /// obstacle), …; angles in degrees).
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

    /// The unit of each metric, ``{name: unit}`` with the keys of :attr:`metrics` in
    /// their order (``deg``, ``deg/s``, ``m``, ``m/s``, ``m/s²``, ``m/s³``, ``N``, ``s``).
    #[getter]
    fn units<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for row in &METRICS {
            d.set_item(row.name, row.unit)?;
        }
        Ok(d)
    }

    /// The metrics that break a limit of :attr:`scenario`, ``{name: limit}`` (the limit in
    /// the metric's unit), in the order of :attr:`metrics`: a peak above its
    /// ``limits.*`` field (``min_rope_length`` below it), or a negative
    /// ``min_obstacle_clearance`` (limit 0, a collision). No tolerance; limits the
    /// scenario does not set, and a single pendulum's hook limits, are not checked.
    /// Empty when the run kept every limit.
    #[getter]
    fn broken_limits<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        for b in self.metrics.broken_limits(&self.scenario) {
            d.set_item(b.metric.name, b.limit)?;
        }
        Ok(d)
    }

    /// The metrics as an HTML table (Jupyter): value, unit and the limit each one breaks.
    fn _repr_html_(&self) -> String {
        metrics_html(&self.scenario, self.controller, self.dt, &self.metrics)
    }

    /// Equal when the controller, step, metrics, scenario, plan and series are equal, bit
    /// for bit (a pickled and unpickled run equals the original).
    fn __eq__(&self, other: &Bound<'_, PyAny>) -> PyResult<Py<PyAny>> {
        let py = other.py();
        let Ok(o) = other.cast::<PySimulation>() else {
            return Ok(py.NotImplemented());
        };
        let o = o.get();
        let same = self.controller == o.controller
            && self.dt.to_bits() == o.dt.to_bits()
            && self.metrics == o.metrics
            && self.scenario == o.scenario
            && plan_json(self.plan.get()) == plan_json(o.plan.get())
            && same_series(self.series.bind(py), o.series.bind(py))?;
        Ok(PyBool::new(py, same).to_owned().into_any().unbind())
    }

    /// Pickles as the plan, the scenario, the controller, the step, the metrics (their
    /// JSON text, exact) and the series arrays.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let ctor = py.get_type::<PySimulation>().getattr("_from_state")?;
        let metrics = serde_json::to_string(&self.metrics)
            .map_err(|e| PyValueError::new_err(format!("cannot pickle the metrics: {e}")))?;
        let args = PyTuple::new(
            py,
            [
                self.plan.clone_ref(py).into_any().into_bound(py),
                Bound::new(
                    py,
                    PyScenario {
                        inner: self.scenario.clone(),
                    },
                )?
                .into_any(),
                self.controller.name().into_pyobject(py)?.into_any(),
                self.dt.into_pyobject(py)?.into_any(),
                metrics.into_pyobject(py)?.into_any(),
                self.series.bind(py).clone().into_any(),
            ],
        )?;
        PyTuple::new(py, [ctor, args.into_any()])
    }

    /// The run of a pickled state (:meth:`__reduce__`'s arguments).
    #[staticmethod]
    fn _from_state(
        py: Python<'_>,
        plan: &Bound<'_, PyPlan>,
        scenario: &Bound<'_, PyScenario>,
        controller: &str,
        dt: f64,
        metrics: &str,
        series: &Bound<'_, PyDict>,
    ) -> PyResult<PySimulation> {
        let controller = Controller::parse(controller).or_raise(py)?;
        let metrics: Metrics = serde_json::from_str(metrics)
            .map_err(|e| PyValueError::new_err(format!("metrics: not a pickled run's: {e}")))?;
        let d = PyDict::new(py);
        let mut len = None;
        for name in SERIES_COLUMNS {
            let col = series
                .get_item(name)?
                .ok_or_else(|| PyValueError::new_err(format!("series: no column {name}")))?;
            let col = col.cast_into::<PyArray1<f64>>().map_err(|_| {
                PyValueError::new_err(format!("series.{name}: not a float64 array"))
            })?;
            if *len.get_or_insert(col.len()) != col.len() {
                return Err(PyValueError::new_err(format!(
                    "series.{name}: {} values, not {} as the other columns",
                    col.len(),
                    len.unwrap_or(0)
                )));
            }
            d.set_item(name, col)?;
        }
        Ok(PySimulation {
            metrics,
            series: d.unbind(),
            plan: plan.clone().unbind(),
            scenario: scenario.get().inner.clone(),
            controller,
            dt,
        })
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

/// Whether two series dicts hold the same columns with the same bits.
fn same_series(a: &Bound<'_, PyDict>, b: &Bound<'_, PyDict>) -> PyResult<bool> {
    if a.len() != b.len() {
        return Ok(false);
    }
    for (k, va) in a.iter() {
        let Some(vb) = b.get_item(&k)? else {
            return Ok(false);
        };
        let (Ok(va), Ok(vb)) = (
            va.cast_into::<PyArray1<f64>>(),
            vb.cast_into::<PyArray1<f64>>(),
        ) else {
            return Ok(false);
        };
        let (ra, rb) = (va.readonly(), vb.readonly());
        let (ra, rb) = (ra.as_array(), rb.as_array());
        if ra.len() != rb.len()
            || ra
                .iter()
                .zip(rb.iter())
                .any(|(x, y)| x.to_bits() != y.to_bits())
        {
            return Ok(false);
        }
    }
    Ok(true)
}

/// The metrics as an HTML table: one row per metric of the core's table (per obstacle
/// when there are several), its value (6 significant digits), unit and broken limit.
fn metrics_html(s: &Scenario, controller: Controller, dt: f64, m: &Metrics) -> String {
    let broken = m.broken_limits(s);
    let mut rows = String::new();
    let mut row = |name: &str, v: Option<f64>, absent: &str, unit: &str, mark: Option<String>| {
        let (v, unit) = match v {
            Some(v) => (format_rounded(v, 6), unit),
            None => (absent.to_string(), ""),
        };
        let mark = match mark {
            Some(mark) => format!("<td style=\"color:#c00\">{}</td>", escape(&mark)),
            None => "<td></td>".to_string(),
        };
        rows.push_str(&format!(
            "<tr><td>{}</td><td style=\"text-align:right\">{}</td><td>{}</td>{mark}</tr>",
            escape(name),
            escape(&v),
            escape(unit)
        ));
    };
    for spec in &METRICS {
        let mark = broken
            .iter()
            .find(|b| b.metric.name == spec.name)
            .map(ToString::to_string);
        match spec.kind {
            MetricKind::Scalar => row(spec.name, (spec.get)(m), "- (no obstacle)", spec.unit, mark),
            MetricKind::PerObstacle if m.obstacle_clearance.len() > 1 => {
                for (i, c) in m.obstacle_clearance.iter().enumerate() {
                    let name = format!("{}[{i}]", spec.name);
                    row(&name, *c, "- (not reached)", spec.unit, None);
                }
            }
            MetricKind::PerObstacle => {}
        }
    }
    format!(
        "<table><caption>dpcrane.Simulation (controller {}, dt {} s)</caption>\
         <thead><tr><th>metric</th><th>value</th><th>unit</th><th>limit</th></tr></thead>\
         <tbody>{rows}</tbody></table>",
        controller.name(),
        dt
    )
}

/// A plan's plan-file text (its bits and its scenario's).
fn plan_json(p: &PyPlan) -> String {
    dpcrane_core::plan_file::to_json(&p.inner, &p.scenario)
}

/// The series rows as one vector per column of [`SERIES_COLUMNS`] (built off the GIL).
pub(crate) fn columns(rows: &[[f64; SERIES_COLUMNS.len()]]) -> Vec<Vec<f64>> {
    let mut cols = vec![Vec::with_capacity(rows.len()); SERIES_COLUMNS.len()];
    for row in rows {
        for (c, v) in cols.iter_mut().zip(row) {
            c.push(*v);
        }
    }
    cols
}

/// The columns as a dict of NumPy arrays by [`SERIES_COLUMNS`] name.
pub(crate) fn series_dict<'py>(
    py: Python<'py>,
    cols: Vec<Vec<f64>>,
) -> PyResult<Bound<'py, PyDict>> {
    let series = PyDict::new(py);
    for (name, col) in SERIES_COLUMNS.iter().zip(cols) {
        series.set_item(name, PyArray1::from_vec(py, col))?;
    }
    Ok(series)
}
