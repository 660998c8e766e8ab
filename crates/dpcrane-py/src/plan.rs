//! `dpcrane.plan` and `dpcrane.Plan`.

use dpcrane_core::error::{format_value, MAX_SAMPLES};
use dpcrane_core::plan::SAMPLE_COLUMNS;
use dpcrane_core::scenario::echo;
use dpcrane_core::simulate::tracker::{reference_row, REFERENCE_COLUMNS};
use dpcrane_core::{plan_file, Method, Plan, Scenario};
use numpy::ndarray::IxDyn;
use numpy::{PyArray1, PyArrayMethods};
use pyo3::exceptions::{PyOSError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyTuple};
use std::path::PathBuf;

use crate::convert::{float_array, invalid, serialize_to_py, IntArg};
use crate::errors::OrRaise;
use crate::scenario::PyScenario;
use crate::usage::usage_to_py;

/// A planned motion: the transport time T*, the obstacle crossing, the usage of every
/// limit, and the reference trajectory at any time (:meth:`sample`).
///
/// Made by :func:`dpcrane.plan`; keeps the scenario it was planned for (``.scenario``).
#[pyclass(frozen, module = "dpcrane", name = "Plan")]
pub struct PyPlan {
    pub inner: Plan,
    pub scenario: Scenario,
}

/// Applies the `method` argument of `plan` (None keeps `planner.method`).
pub fn with_method(py: Python<'_>, s: &mut Scenario, method: Option<&str>) -> PyResult<()> {
    let Some(name) = method else { return Ok(()) };
    match name.parse::<Method>() {
        Ok(m) => {
            s.planner.method = m;
            Ok(())
        }
        // Unknown name: the core's text setter reports it as for `replace`.
        Err(_) => s.set("planner.method", name).or_raise(py),
    }
}

/// Plans a scenario (``None``: the paper's) with the paper's Algorithm 1.
///
/// ``method`` (``"polynomial"`` or ``"optimal"``) overrides ``planner.method``; the
/// default ``None`` keeps the scenario's own (as :func:`simulate` and :func:`sweep` do).
/// ``duration`` (s) sets ``planner.duration``: the plan has exactly that transport time
/// (the optimal method minimizes the peak usage at it, the polynomial method scales its
/// plan to it); ``None`` keeps the scenario's own (unset: T is searched).
/// Raises ``ValueError`` for an invalid scenario (the message lists every broken rule by
/// field path, e.g. ``planner.duration``) and :class:`dpcrane.InfeasibleError` when no
/// transport time up to ``search.upper`` keeps the limits, or the given ``duration``
/// breaks one (reason ``duration``, with its usage). The GIL is released while planning;
/// Ctrl-C raises ``KeyboardInterrupt``.
#[pyfunction]
#[pyo3(signature = (scenario=None, method=None, duration=None))]
pub fn plan(
    py: Python<'_>,
    scenario: Option<&Bound<'_, PyScenario>>,
    method: Option<&str>,
    duration: Option<&Bound<'_, PyAny>>,
) -> PyResult<PyPlan> {
    let mut s = match scenario {
        Some(b) => b.get().inner.clone(),
        None => Scenario::paper(),
    };
    with_method(py, &mut s, method)?;
    // The value goes through the scenario's own setter: `True`, a string that is not a
    // number, NaN and the rest are refused as `replace({"planner.duration": v})` refuses
    // them, naming the field.
    if let Some(v) = duration.filter(|v| !v.is_none()) {
        crate::scenario::apply(py, &mut s, "planner.duration", v)?;
    }
    let quick = crate::interrupt::plan_is_quick(&s);
    let (inner, s) =
        crate::interrupt::run_if(py, quick, move || dpcrane_core::plan(&s).map(|p| (p, s)))?
            .or_raise(py)?;
    Ok(PyPlan { inner, scenario: s })
}

/// Times per chunk of :meth:`Plan.sample` and :meth:`Plan.reference`: between chunks
/// the GIL is taken back to check for Ctrl-C (a chunk takes a few milliseconds).
const SAMPLE_CHUNK: usize = 1 << 14;

/// Empty columns (`count` of them) with room for `len` values each, or `MemoryError`
/// when they cannot be had (instead of an abort on a failed allocation).
fn empty_columns(count: usize, len: usize) -> PyResult<Vec<Vec<f64>>> {
    let mut cols = Vec::with_capacity(count);
    for _ in 0..count {
        let mut c = Vec::new();
        c.try_reserve_exact(len).map_err(|_| {
            pyo3::exceptions::PyMemoryError::new_err(format!(
                "cannot allocate {count} columns of {len} samples ({} bytes)",
                (count as u128) * (len as u128) * 8
            ))
        })?;
        cols.push(c);
    }
    Ok(cols)
}

/// The rows `row(t)` of the `len` times `times` as columns, [`SAMPLE_CHUNK`] times at a
/// time with the GIL released, checking for Ctrl-C between chunks (`KeyboardInterrupt`
/// within a chunk's few milliseconds, however many times). The first non-finite time
/// raises `ValueError` naming it (`rule` says why).
fn rows_in_chunks<R: IntoIterator<Item = f64>>(
    py: Python<'_>,
    mut times: impl Iterator<Item = f64> + Send,
    len: usize,
    count: usize,
    rule: &str,
    row: impl Fn(f64) -> R + Sync,
) -> PyResult<Vec<Vec<f64>>> {
    let mut columns = empty_columns(count, len)?;
    let mut done = 0;
    while done < len {
        let end = (done + SAMPLE_CHUNK).min(len);
        let bad = py.detach(|| {
            for t in times.by_ref().take(end - done) {
                if !t.is_finite() {
                    return Some(t);
                }
                for (c, v) in columns.iter_mut().zip(row(t)) {
                    c.push(v);
                }
            }
            None
        });
        if let Some(bad) = bad {
            return Err(crate::errors::to_py_err(
                py,
                invalid("t", format_value(bad), rule),
            ));
        }
        py.check_signals()?;
        done = end;
    }
    Ok(columns)
}

#[pymethods]
impl PyPlan {
    /// T*: the minimal transport time that keeps every limit, s.
    #[getter]
    fn transport_time(&self) -> f64 {
        self.inner.transport_time
    }

    /// ts: the time the payload reaches the (first) obstacle, s; ``None`` without obstacle.
    #[getter]
    fn obstacle_time(&self) -> Option<f64> {
        self.inner.obstacle_time
    }

    /// Name of the constraint with the largest usage at T* (e.g. ``"payload_swing"``).
    #[getter]
    fn active_constraint(&self) -> &'static str {
        self.inner.active_constraint.name()
    }

    /// Peak usage (peak / limit) of every set limit at T*: ``{name: usage}``.
    #[getter]
    fn usage<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        usage_to_py(py, &self.inner.usage)
    }

    /// Number of dense feasibility checks the time search made.
    #[getter]
    fn feasibility_checks(&self) -> usize {
        self.inner.feasibility_checks
    }

    /// LP/QP solves of the optimal planners (0 for the polynomial method).
    #[getter]
    fn solves(&self) -> usize {
        self.inner.solves
    }

    /// The co-optimizer's start plan: ``"fixed_hoist"``, ``"polynomial"``,
    /// ``"polynomial_shape"`` or ``"default_sizes"``; ``None`` for the other planners and
    /// at a fixed duration.
    #[getter]
    fn start_method(&self) -> Option<&'static str> {
        self.inner.start_method.map(|m| m.name())
    }

    /// The planner that made the plan: ``"polynomial"`` or ``"optimal"``.
    #[getter]
    fn method(&self) -> &'static str {
        self.inner.method.name()
    }

    /// Entry and exit time of every obstacle span: ``[{"entry_time": s, "exit_time": s}]``.
    #[getter]
    fn crossings<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        serialize_to_py(py, &self.inner.crossings)
    }

    /// The infeasible end of the search's final bracket, s (T* − δ ≤ this < T*).
    #[getter]
    fn infeasible_below(&self) -> f64 {
        self.inner.infeasible_below
    }

    /// Robust planning (``[planner.robust]``): the worst nonlinear residual swing over the
    /// verification grid, degrees; ``None`` for a plan without a robust report.
    #[getter]
    fn robust_residual_deg(&self) -> Option<f64> {
        self.inner.robust.as_ref().map(|r| r.residual_deg)
    }

    /// Robust planning: models in the final design set (0 for the polynomial method);
    /// ``None`` without a robust report.
    #[getter]
    fn robust_design_models(&self) -> Option<usize> {
        self.inner.robust.as_ref().map(|r| r.design_models)
    }

    /// Robust planning's report as a dict (``residual_deg``, ``worst``: ``{sling_length,
    /// hook_mass, payload_mass}``, ``design_models``, ``verification_models``,
    /// ``bound_deg``); ``None`` without one.
    #[getter]
    fn robust<'py>(&self, py: Python<'py>) -> PyResult<Option<Bound<'py, PyAny>>> {
        self.inner
            .robust
            .as_ref()
            .map(|r| serialize_to_py(py, r))
            .transpose()
    }

    /// The scenario the plan was made for.
    #[getter]
    fn scenario(&self) -> PyScenario {
        PyScenario {
            inner: self.scenario.clone(),
        }
    }

    /// The plan as an HTML table (notebooks): transport time, obstacle time, the usage
    /// of every limit (the active one marked) and what the plan asks of the hoist.
    fn _repr_html_(&self) -> String {
        use crate::html::escape;
        use dpcrane_core::error::format_rounded;
        let p = &self.inner;
        let h = p.hoist_physics();
        let mut rows = String::new();
        let mut row = |name: &str, value: String, unit: &str, note: &str| {
            rows.push_str(&format!(
                "<tr><td>{}</td><td style=\"text-align:right\">{}</td><td>{}</td><td>{}</td></tr>",
                escape(name),
                escape(&value),
                escape(unit),
                escape(note)
            ));
        };
        let what = if p.bracket_contains_optimum {
            "transport time T*"
        } else {
            "transport time T"
        };
        row(what, format_rounded(p.transport_time, 7), "s", "");
        match p.obstacle_time {
            Some(ts) => row("obstacle time ts", format_rounded(ts, 7), "s", ""),
            None => row("obstacle time ts", "-".into(), "", "no obstacle"),
        }
        if let Some(r) = &p.robust {
            row(
                "robust worst residual",
                format_rounded(r.residual_deg, 3),
                "deg",
                &format!("{} models", r.verification_models),
            );
        }
        for (k, u) in p.usage.iter() {
            let note = if k == p.active_constraint {
                "active"
            } else {
                ""
            };
            row(&format!("usage {}", k.name()), format!("{u:.6}"), "", note);
        }
        row(
            "peak rope speed",
            format_rounded(h.peak_hoist_velocity, 6),
            "m/s",
            "",
        );
        row(
            "peak rope acceleration",
            format_rounded(h.peak_hoist_acceleration, 6),
            "m/s^2",
            "",
        );
        row(
            "least rope tension",
            format_rounded(h.min_rope_tension, 6),
            "N",
            "",
        );
        format!(
            "<table><caption>dpcrane.Plan ({} method)</caption>\
             <thead><tr><th></th><th>value</th><th>unit</th><th></th></tr></thead>\
             <tbody>{rows}</tbody></table>",
            escape(p.method.name())
        )
    }

    /// The plan summary as a dict, with the keys of the CLI's ``plan --format json``
    /// (``hoist``: the peak rope speed and acceleration and the least rope tension,
    /// limited or not).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        serialize_to_py(py, &self.inner.summary())
    }

    /// The reference trajectory as ``{column: numpy.ndarray}`` (float64), with the
    /// columns of the CLI's trajectory CSV (``dpcrane.SAMPLE_COLUMNS``: ``t``, ``x_r``,
    /// ``xdot_r``, …, angles in degrees).
    ///
    /// ``t=None`` samples ``n`` points ``numpy.linspace(0, T*, n)``; a scalar or an
    /// array-like ``t`` samples those times (any finite t; the reference is held before
    /// 0 and after T*) and every column has the shape of ``numpy.asarray(t)``. At most
    /// 100,000,000 samples (the CLI's ``--sample-dt`` cap): a larger ``n`` or ``t`` raises
    /// ``ValueError``, as does a negative ``n``; times that are not real numbers (str,
    /// complex, bool) and a bool ``n`` raise ``TypeError``. Ctrl-C raises
    /// ``KeyboardInterrupt``.
    #[pyo3(signature = (t=None, n=IntArg::Value(2001)), text_signature = "($self, t=None, n=2001)")]
    fn sample<'py>(
        &self,
        py: Python<'py>,
        t: Option<&Bound<'py, PyAny>>,
        n: IntArg,
    ) -> PyResult<Bound<'py, PyDict>> {
        let why = " (dpcrane's sample cap, also that of the CLI's --sample-dt)";
        let plan = &self.inner;
        let tt = plan.transport_time;
        let rule = "sample times must be finite";
        let row = |ti: f64| plan.sample_row(ti);
        let count = SAMPLE_COLUMNS.len();
        let (columns, shape) = match t.filter(|t| !t.is_none()) {
            Some(t) => {
                let a = float_array(t, "t", "times", MAX_SAMPLES, why)?;
                let view = a.as_array();
                let cols = rows_in_chunks(py, view.iter().copied(), view.len(), count, rule, row)?;
                (cols, view.shape().to_vec())
            }
            None => {
                let n = n.in_range("n", MAX_SAMPLES as u64, why).or_raise(py)? as usize;
                // numpy.linspace(0, T*, n): the last point is T* exactly.
                let time = move |i: usize| match i {
                    _ if n == 1 => 0.0,
                    i if i + 1 == n => tt,
                    i => i as f64 * (tt / (n - 1) as f64),
                };
                let cols = rows_in_chunks(py, (0..n).map(time), n, count, rule, row)?;
                (cols, vec![n])
            }
        };
        let out = PyDict::new(py);
        for (name, col) in SAMPLE_COLUMNS.iter().zip(columns) {
            let arr = PyArray1::from_vec(py, col);
            if shape.len() == 1 {
                out.set_item(name, arr)?;
            } else {
                out.set_item(name, arr.reshape(IxDyn(&shape))?)?;
            }
        }
        Ok(out)
    }

    /// The reference a controller tracks, at any time(s) ``t`` (s): a dict with the keys
    /// ``dpcrane.REFERENCE_COLUMNS`` — ``t``, ``x_r``, ``xdot_r``, ``xddot_r``, ``l1_r``,
    /// ``l1dot_r``, ``l1ddot_r``, ``theta1_r``, ``theta1dot_r``, ``theta2_r``,
    /// ``theta2dot_r`` (rad, rad/s), ``x2_r``, ``y2_r`` (payload) and the feedforward
    /// forces ``fx_ff``, ``fl_ff`` (N) of eqs (1)–(2); the states in the order of
    /// :class:`Tracker`'s ``state``.
    ///
    /// A scalar ``t`` gives floats, an array-like ``t`` float64 arrays of its shape. Any
    /// finite t: the start state before 0, the rest state from T* on (as
    /// :func:`simulate` holds it). A non-finite t, or more than 100,000,000 times, raises
    /// ``ValueError``; times that are not real numbers (str, complex, bool) ``TypeError``.
    /// Ctrl-C raises ``KeyboardInterrupt``.
    fn reference<'py>(
        &self,
        py: Python<'py>,
        t: &Bound<'py, PyAny>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let a = float_array(t, "t", "times", MAX_SAMPLES, " (dpcrane's sample cap)")?;
        let view = a.as_array();
        let shape = view.shape().to_vec();
        let plan = &self.inner;
        let columns = rows_in_chunks(
            py,
            view.iter().copied(),
            view.len(),
            REFERENCE_COLUMNS.len(),
            "reference times must be finite",
            |ti| reference_row(&plan.reference(ti), ti),
        )?;
        let out = PyDict::new(py);
        for (name, col) in REFERENCE_COLUMNS.iter().zip(columns) {
            if shape.is_empty() {
                out.set_item(name, col[0])?;
            } else {
                out.set_item(name, PyArray1::from_vec(py, col).reshape(IxDyn(&shape))?)?;
            }
        }
        Ok(out)
    }

    /// The plan and its scenario as a plan file's JSON text (versioned; the flat outputs'
    /// defining numbers, so that :meth:`from_json` gives the same plan bit for bit).
    fn to_json(&self) -> String {
        plan_file::to_json(&self.inner, &self.scenario)
    }

    /// The plan of a plan file's JSON text (:meth:`to_json`); ``ValueError`` naming the
    /// key when the version is not this dpcrane's, a key is unknown, or the plan does not
    /// fit its scenario.
    #[staticmethod]
    fn from_json(py: Python<'_>, text: &str) -> PyResult<Self> {
        let (inner, scenario) = plan_file::from_json(text).or_raise(py)?;
        Ok(Self { inner, scenario })
    }

    /// The plan at ``rate`` Hz, as a PLC table or a trajectory message takes it:
    /// ``{EXPORT_COLUMNS[i]: float64 array}`` with rows at t = k / rate exactly, k = 0 …
    /// ceil(T* · rate) (the trolley and hoist position, velocity and acceleration and the
    /// feedforward forces; the CLI's ``dpcrane export``). ``ValueError`` for a rate that
    /// is not finite and > 0, is a bool or gives more than 10⁸ rows.
    fn sample_at_rate<'py>(
        &self,
        py: Python<'py>,
        rate: crate::convert::Real,
    ) -> PyResult<Bound<'py, PyDict>> {
        let table = dpcrane_core::export::at_rate(&self.inner, rate.get("rate")?).or_raise(py)?;
        let out = PyDict::new(py);
        for (j, name) in dpcrane_core::export::EXPORT_COLUMNS.iter().enumerate() {
            let col: Vec<f64> = table.rows.iter().map(|r| r[j]).collect();
            out.set_item(name, PyArray1::from_vec(py, col))?;
        }
        Ok(out)
    }

    /// Writes the plan file (:meth:`to_json`) to ``path`` (``dpcrane.load_plan`` and
    /// ``dpcrane simulate --plan`` read it); ``OSError`` when it cannot be written.
    fn save(&self, path: PathBuf) -> PyResult<()> {
        std::fs::write(&path, self.to_json()).map_err(|e| {
            PyOSError::new_err(format!(
                "cannot write {}: {e}",
                echo(&path.to_string_lossy())
            ))
        })
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> PyResult<Py<PyAny>> {
        let py = other.py();
        match other.cast::<PyPlan>() {
            Ok(o) => Ok(PyBool::new(py, self.to_json() == o.get().to_json())
                .to_owned()
                .into_any()
                .unbind()),
            Err(_) => Ok(py.NotImplemented()),
        }
    }

    /// Pickles as the plan file's text.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let ctor = py.get_type::<PyPlan>().getattr("from_json")?;
        let args = PyTuple::new(py, [self.to_json()])?;
        PyTuple::new(py, [ctor, args.into_any()])
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let f = |v: f64| -> PyResult<String> { Ok(PyFloat::new(py, v).repr()?.to_string()) };
        let ts = match self.inner.obstacle_time {
            Some(v) => f(v)?,
            None => "None".into(),
        };
        Ok(format!(
            "Plan(method='{}', transport_time={}, obstacle_time={}, active_constraint='{}', feasibility_checks={})",
            self.inner.method.name(),
            f(self.inner.transport_time)?,
            ts,
            self.inner.active_constraint.name(),
            self.inner.feasibility_checks
        ))
    }
}

/// Reads a plan file (:meth:`Plan.save`, ``dpcrane plan --save``): the same plan, bit for
/// bit, with the scenario it was planned for. ``ValueError`` naming the key when the file
/// is not a plan file of this version or its plan does not fit its scenario; ``OSError``
/// when it cannot be read.
#[pyfunction]
pub fn load_plan(py: Python<'_>, path: PathBuf) -> PyResult<PyPlan> {
    use std::io::Read;
    let cannot = |e: std::io::Error| {
        PyOSError::new_err(format!(
            "cannot read {}: {e}",
            echo(&path.to_string_lossy())
        ))
    };
    // At most one byte past the cap is read (`/dev/zero` is refused at once).
    let mut bytes = Vec::new();
    std::fs::File::open(&path)
        .map_err(cannot)?
        .take(plan_file::MAX_PLAN_FILE_BYTES as u64 + 1)
        .read_to_end(&mut bytes)
        .map_err(cannot)?;
    let text = String::from_utf8(bytes).map_err(|e| {
        PyValueError::new_err(format!(
            "invalid plan file: {} is not UTF-8 text ({e})",
            echo(&path.to_string_lossy())
        ))
    })?;
    PyPlan::from_json(py, &text)
}
