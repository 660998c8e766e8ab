//! The one mapping from core errors to Python exceptions.
//!
//! | core [`Error`]                        | Python exception                          |
//! |---------------------------------------|-------------------------------------------|
//! | `Invalid`, `Distribution`, `Parse`, `Override` | `ValueError`                     |
//! | `Infeasible`                          | `dpcrane.InfeasibleError` (a `ValueError`) with `.usage`, `.reason`, `.upper` (`planner.duration` for reason `duration`) |
//! | `Diverged`                            | `dpcrane.DivergedError` (a `RuntimeError`) with `.time`, `.reason` |
//! | `Solver`                              | `RuntimeError`                            |
//! | `Cancelled`                           | `KeyboardInterrupt` (the stop flag of an interrupted call; its result is dropped before one is seen) |
//!
//! The message is always the core's `Display` text, i.e. what the CLI prints.

use dpcrane_core::{Error, InfeasibleReason};
use pyo3::create_exception;
use pyo3::exceptions::{PyKeyboardInterrupt, PyRuntimeError, PyValueError};
use pyo3::prelude::*;

use crate::usage::usage_to_py;

create_exception!(
    dpcrane,
    InfeasibleError,
    PyValueError,
    "No transport time in the search interval keeps every limit (or the given \
     ``planner.duration`` breaks one).\n\n\
     Attributes: ``usage`` (dict: constraint name -> peak/limit at ``search.upper``, or at \
     ``planner.duration``; ``None`` where the peak is unbounded, e.g. all of them when \
     ``reason`` is ``singular``), ``reason`` (``upper_bound_infeasible``, ``singular``, \
     ``no_feasible_program`` or ``duration``), ``upper`` (``search.upper``, s; \
     ``planner.duration`` for reason ``duration``) and ``at_fraction`` (t/T of the \
     singularity, or None)."
);

create_exception!(
    dpcrane,
    DivergedError,
    PyRuntimeError,
    "The simulation left the physical domain or produced a non-finite state.\n\n\
     Attributes: ``time`` (simulated time of the failure, s) and ``reason`` (text)."
);

/// Converts a core error into the Python exception of the table above.
pub fn to_py_err(py: Python<'_>, e: Error) -> PyErr {
    let message = e.to_string();
    match e {
        Error::Invalid(_)
        | Error::Distribution(_)
        | Error::Parse { .. }
        | Error::Override { .. }
        | Error::PlanFile(_) => PyValueError::new_err(message),
        Error::Infeasible { reason, usage } => {
            let err = InfeasibleError::new_err(message);
            let (name, upper, at_fraction) = match reason {
                InfeasibleReason::UpperBoundInfeasible { upper } => {
                    ("upper_bound_infeasible", upper, None)
                }
                InfeasibleReason::Singular { upper, at_fraction } => {
                    ("singular", upper, Some(at_fraction))
                }
                InfeasibleReason::NoFeasibleProgram { upper } => {
                    ("no_feasible_program", upper, None)
                }
                InfeasibleReason::Duration {
                    duration,
                    at_fraction,
                } => ("duration", duration, at_fraction),
            };
            let attach = || -> PyResult<()> {
                let v = err.value(py);
                v.setattr("usage", usage_to_py(py, &usage)?)?;
                v.setattr("reason", name)?;
                v.setattr("upper", upper)?;
                v.setattr("at_fraction", at_fraction)?;
                Ok(())
            };
            match attach() {
                Ok(()) => err,
                Err(other) => other,
            }
        }
        Error::Diverged { time, reason } => {
            let err = DivergedError::new_err(message);
            let attach = || -> PyResult<()> {
                let v = err.value(py);
                v.setattr("time", time)?;
                v.setattr("reason", reason)?;
                Ok(())
            };
            match attach() {
                Ok(()) => err,
                Err(other) => other,
            }
        }
        Error::Solver(_) => PyRuntimeError::new_err(message),
        Error::Cancelled => PyKeyboardInterrupt::new_err(message),
    }
}

/// `result.or_raise(py)?`: a core result as a Python result, through [`to_py_err`].
pub trait OrRaise<T> {
    /// Maps the error through [`to_py_err`].
    fn or_raise(self, py: Python<'_>) -> PyResult<T>;
}

impl<T> OrRaise<T> for Result<T, Error> {
    fn or_raise(self, py: Python<'_>) -> PyResult<T> {
        self.map_err(|e| to_py_err(py, e))
    }
}
