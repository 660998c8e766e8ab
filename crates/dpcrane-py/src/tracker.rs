//! `dpcrane.Tracker`: a plan as a controller for another simulator (thin over
//! [`dpcrane_core::Tracker`]).

use dpcrane_core::simulate::tracker::STATE_NAMES;
use dpcrane_core::{Controller, Tracker};
use numpy::{PyArray1, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyList, PyTuple};

use crate::errors::OrRaise;
use crate::plan::PyPlan;

/// A plan as a controller: ``tracker(t, state) -> (fx, fl)`` for any simulator.
///
/// ``controller`` is ``"flatness_pd"`` (PD plus the feedforward forces of eqs 1–2 along
/// the plan), ``"pd"`` (the paper's PD with static gravity compensation, using the
/// plan's crane) or ``"lqr"`` (the feedforward plus LQR feedback on all eight states,
/// the angles included, with gains K(l1) from the Riccati equation of the crane
/// linearized at the reference's rope length) — the laws of :func:`dpcrane.simulate`, from the
/// same Rust code.
/// ``gains`` overrides fields of the plan's ``scenario.control`` (what
/// :func:`dpcrane.simulate` uses by default): a mapping with any of ``kp1``, ``kd1``,
/// ``kp2``, ``kd2``, ``max_trolley_force``, ``max_hoist_force``, the ``lqr_*`` weights
/// (``None`` unsets a saturation); a :class:`Section` such as ``scenario.control`` works
/// too.
///
/// ``state = (x, ẋ, l1, l̇1, θ1, θ̇1, θ2, θ̇2)`` in m, m/s, rad, rad/s (a sequence or a
/// 1-D float64 array of 8); the reference used at t is :meth:`Plan.reference` (the rest
/// state from T* on). The tracker is stateless; :meth:`reset` exists for harnesses that
/// call it between runs. Raises ``ValueError`` naming the argument for an unknown
/// controller, bad gains, a non-finite t or state, or a state of the wrong length.
#[pyclass(frozen, module = "dpcrane", name = "Tracker")]
pub struct PyTracker {
    inner: Tracker,
    plan: Py<PyPlan>,
}

/// `gains` applied over `control`: each key `k` is set as the scenario field `control.k`.
fn with_gains(
    py: Python<'_>,
    plan: &PyPlan,
    gains: Option<&Bound<'_, PyAny>>,
) -> PyResult<dpcrane_core::scenario::Control> {
    let mut s = plan.scenario.clone();
    if let Some(g) = gains {
        let d = match g.cast::<PyDict>() {
            Ok(d) => d.clone(),
            Err(_) => {
                let made = PyModule::import(py, "builtins")?
                    .getattr("dict")?
                    .call1((g,))
                    .map_err(|_| {
                        PyValueError::new_err(format!(
                            "gains = {}: must be None or a mapping of control fields (kp1, kd1, kp2, kd2, max_trolley_force, max_hoist_force, lqr_*)",
                            crate::convert::repr(g)
                        ))
                    })?;
                made.cast_into::<PyDict>()?
            }
        };
        for (k, v) in d.iter() {
            let key: String = k.extract().map_err(|_| {
                PyValueError::new_err(format!(
                    "gains: key {} is not a string",
                    crate::convert::repr(&k)
                ))
            })?;
            crate::scenario::apply(py, &mut s, &format!("control.{key}"), &v)?;
        }
    }
    Ok(s.control)
}

/// The state as 8 floats: a float64 array's data directly, else any sequence of numbers.
fn extract_state(obj: &Bound<'_, PyAny>) -> PyResult<[f64; 8]> {
    let wrong_len = |n: usize| {
        PyValueError::new_err(format!(
            "state has {n} components: must have 8 ({})",
            STATE_NAMES.join(", ")
        ))
    };
    if let Ok(a) = obj.cast::<PyArray1<f64>>() {
        if a.len() != 8 {
            return Err(wrong_len(a.len()));
        }
        let mut out = [0.0; 8];
        // Element copies (any strides), without the cost of a borrow-checked view.
        for (i, o) in out.iter_mut().enumerate() {
            *o = a.get_owned([i]).unwrap_or(f64::NAN);
        }
        return Ok(out);
    }
    let items = |n: usize, it: &mut dyn Iterator<Item = Bound<'_, PyAny>>| {
        if n != 8 {
            return Err(wrong_len(n));
        }
        let mut out = [0.0; 8];
        for (i, v) in it.enumerate() {
            out[i] = v.extract::<f64>().map_err(|_| {
                PyValueError::new_err(format!(
                    "state[{i}] ({}) = {}: must be a number",
                    STATE_NAMES[i],
                    crate::convert::repr(&v)
                ))
            })?;
        }
        Ok(out)
    };
    if let Ok(t) = obj.cast::<PyTuple>() {
        return items(t.len(), &mut t.iter());
    }
    if let Ok(l) = obj.cast::<PyList>() {
        return items(l.len(), &mut l.iter());
    }
    // Any other sequence (or array of another dtype) through numpy's conversion.
    let arr = PyModule::import(obj.py(), "numpy")?
        .getattr("asarray")?
        .call1((obj, "float64"))
        .map_err(|_| {
            PyValueError::new_err(format!(
                "state = {}: must be a sequence of 8 numbers",
                crate::convert::repr(obj)
            ))
        })?;
    let a = arr.cast::<PyArray1<f64>>().map_err(|_| {
        PyValueError::new_err(format!(
            "state has shape {:?}: must be a sequence of 8 numbers",
            arr.getattr("shape")
                .and_then(|s| s.extract::<Vec<usize>>())
                .unwrap_or_default()
        ))
    })?;
    extract_state(a.as_any())
}

#[pymethods]
impl PyTracker {
    #[new]
    #[pyo3(signature = (plan, controller="flatness_pd", gains=None))]
    fn new(
        py: Python<'_>,
        plan: &Bound<'_, PyPlan>,
        controller: &str,
        gains: Option<&Bound<'_, PyAny>>,
    ) -> PyResult<Self> {
        let p = plan.get();
        let controller = Controller::parse(controller).or_raise(py)?;
        let control = with_gains(py, p, gains)?;
        let inner = Tracker::new(&p.inner, controller, &control).or_raise(py)?;
        Ok(Self {
            inner,
            plan: plan.clone().unbind(),
        })
    }

    /// The forces ``(fx, fl)`` in N at time ``t`` (s) and ``state`` (see the class).
    fn __call__(
        &self,
        py: Python<'_>,
        t: crate::convert::Real,
        state: &Bound<'_, PyAny>,
    ) -> PyResult<(f64, f64)> {
        let t = t.get("t")?;
        let z = extract_state(state)?;
        self.inner.control(t, &z).or_raise(py)
    }

    /// Does nothing (the tracker keeps no state between calls); accepts and ignores an
    /// argument, for harnesses that call ``reset(plant)``.
    #[pyo3(signature = (plant=None))]
    fn reset(&self, plant: Option<&Bound<'_, PyAny>>) {
        let _ = plant;
    }

    /// The plan tracked.
    #[getter]
    fn plan(&self, py: Python<'_>) -> Py<PyPlan> {
        self.plan.clone_ref(py)
    }

    /// The controller: ``"pd"``, ``"flatness_pd"`` or ``"lqr"``.
    #[getter]
    fn controller(&self) -> &'static str {
        self.inner.controller().name()
    }

    /// The gains and saturations used, as a dict with the keys of ``scenario.control``.
    #[getter]
    fn gains<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::convert::serialize_to_py(py, self.inner.gains())
    }

    fn __repr__(&self) -> String {
        let g = self.inner.gains();
        format!(
            "Tracker(controller='{}', kp1={}, kd1={}, kp2={}, kd2={}, transport_time={})",
            self.inner.controller().name(),
            g.kp1,
            g.kd1,
            g.kp2,
            g.kd2,
            self.inner.plan().transport_time
        )
    }
}
