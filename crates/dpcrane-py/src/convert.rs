//! Conversions between the core's serde forms (JSON) and Python objects.

use dpcrane_core::scenario::echo;
use dpcrane_core::{Error, Violation};
use numpy::{AllowTypeChange, PyArrayLikeDyn};
use pyo3::exceptions::PyTypeError;
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};
use serde::Serialize;
use serde_json::Value;

/// Any serializable core value (scenario, metrics, reports) as plain Python objects,
/// with the keys in the order the core serializes them (struct field order; through
/// JSON text, since `serde_json::Value` maps sort their keys).
pub fn serialize_to_py<'py, T: Serialize + ?Sized>(
    py: Python<'py>,
    value: &T,
) -> PyResult<Bound<'py, PyAny>> {
    let text = serde_json::to_string(value)
        .map_err(|e| pyo3::exceptions::PyRuntimeError::new_err(format!("cannot serialize: {e}")))?;
    PyModule::import(py, "json")?.call_method1("loads", (text,))
}

fn not_json(py: Python<'_>, path: &str, what: String) -> PyErr {
    let field = if path.is_empty() { "<root>" } else { path };
    crate::errors::to_py_err(
        py,
        Error::Parse {
            format: "json",
            message: format!("{}: {what}", echo(field)),
        },
    )
}

fn join(path: &str, key: &str) -> String {
    if path.is_empty() {
        key.to_string()
    } else {
        format!("{path}.{key}")
    }
}

/// How deeply lists and dicts may nest in a value converted to JSON. A scenario nests
/// three levels (`planner.optimal.degree`, `obstacles.0.left`); the bound keeps a list
/// that contains itself, or one nested 20,000 deep, from overflowing the stack (it is
/// also below serde_json's own recursion limit of 128, so what passes here parses).
pub const MAX_DEPTH: usize = 32;

/// A Python object (dict, list, tuple, str, int, float, bool, None, NumPy scalars and
/// arrays) as a JSON value. `path` names the position for error messages. Lists and
/// dicts nested deeper than [`MAX_DEPTH`] raise `ValueError`.
pub fn py_to_json(obj: &Bound<'_, PyAny>, path: &str) -> PyResult<Value> {
    to_json(obj, path, 0)
}

fn to_json(obj: &Bound<'_, PyAny>, path: &str, depth: usize) -> PyResult<Value> {
    if obj.is_none() {
        return Ok(Value::Null);
    }
    if let Some(b) = as_bool(obj)? {
        return Ok(Value::Bool(b));
    }
    if obj.is_instance_of::<PyInt>() {
        return int_to_json(obj, path);
    }
    if let Ok(f) = obj.cast::<PyFloat>() {
        return float_to_json(obj.py(), f.value(), path);
    }
    if let Ok(s) = obj.cast::<PyString>() {
        return Ok(Value::String(s.to_cow()?.into_owned()));
    }
    let container = obj.is_instance_of::<PyDict>()
        || obj.is_instance_of::<PyList>()
        || obj.is_instance_of::<PyTuple>();
    if container && depth >= MAX_DEPTH {
        return Err(not_json(
            obj.py(),
            path,
            format!(
                "lists and dicts nest deeper than {MAX_DEPTH} levels (a list or dict that contains itself?)"
            ),
        ));
    }
    if let Ok(d) = obj.cast::<PyDict>() {
        let mut m = serde_json::Map::new();
        for (k, v) in d.iter() {
            let key: String = k.extract().map_err(|_| {
                not_json(
                    obj.py(),
                    path,
                    format!("dict key {} is not a string", repr(&k)),
                )
            })?;
            let p = join(path, &key);
            let v = to_json(&v, &p, depth + 1)?;
            m.insert(key, v);
        }
        return Ok(Value::Object(m));
    }
    if obj.is_instance_of::<PyList>() || obj.is_instance_of::<PyTuple>() {
        return seq_to_json(obj, path, depth);
    }
    // NumPy scalars and other number-likes: integers first (`__index__`), then floats.
    if obj.hasattr("__index__")? {
        return int_to_json(obj, path);
    }
    if obj.hasattr("__float__")? && !obj.hasattr("__len__")? {
        let f: f64 = obj.extract()?;
        return float_to_json(obj.py(), f, path);
    }
    if obj.hasattr("__len__")? && obj.hasattr("__iter__")? {
        if depth >= MAX_DEPTH {
            return Err(not_json(
                obj.py(),
                path,
                format!("sequences nest deeper than {MAX_DEPTH} levels"),
            ));
        }
        return seq_to_json(obj, path, depth);
    }
    Err(PyTypeError::new_err(format!(
        "cannot convert {} at `{}` to a scenario value (expected dict, list, str, number, bool or None)",
        repr(obj),
        echo(if path.is_empty() { "<root>" } else { path })
    )))
}

fn int_to_json(obj: &Bound<'_, PyAny>, path: &str) -> PyResult<Value> {
    if let Ok(i) = obj.extract::<i64>() {
        Ok(Value::from(i))
    } else if let Ok(u) = obj.extract::<u64>() {
        Ok(Value::from(u))
    } else {
        Err(not_json(
            obj.py(),
            path,
            format!("integer {} is out of range", repr(obj)),
        ))
    }
}

fn float_to_json(py: Python<'_>, f: f64, path: &str) -> PyResult<Value> {
    serde_json::Number::from_f64(f)
        .map(Value::Number)
        .ok_or_else(|| {
            not_json(
                py,
                path,
                format!(
                    "{} is not a finite number (use Scenario.replace to set non-finite values)",
                    dpcrane_core::error::format_value(f)
                ),
            )
        })
}

fn seq_to_json(obj: &Bound<'_, PyAny>, path: &str, depth: usize) -> PyResult<Value> {
    let mut out = Vec::new();
    for (i, item) in obj.try_iter()?.enumerate() {
        out.push(to_json(&item?, &join(path, &i.to_string()), depth + 1)?);
    }
    Ok(Value::Array(out))
}

/// `repr(obj)` as messages show it: escaped and cut ([`echo`]); `<object>` when it has
/// none (a list nested 100,000 deep raises RecursionError).
pub fn repr(obj: &Bound<'_, PyAny>) -> String {
    obj.repr()
        .map(|r| echo(&r.to_string()))
        .unwrap_or_else(|_| "<object>".into())
}

/// A core validation error naming one field (for argument checks made here).
pub fn invalid(field: &str, value: String, rule: &str) -> Error {
    Error::Invalid(vec![Violation {
        field: field.to_string(),
        value,
        rule: rule.to_string(),
    }])
}

/// `Some(b)` for a Python bool and for NumPy's bool scalar (`numpy.bool_`, which is
/// neither a Python bool nor an int but has `__float__`, so it would otherwise pass as the
/// number 0 or 1); `None` for anything else.
pub fn as_bool(obj: &Bound<'_, PyAny>) -> PyResult<Option<bool>> {
    if let Ok(b) = obj.cast::<PyBool>() {
        return Ok(Some(b.is_true()));
    }
    let ty = obj.get_type();
    let numpy = ty
        .module()
        .is_ok_and(|m| m.to_cow().is_ok_and(|m| m == "numpy"));
    let name = ty.name()?;
    if numpy && matches!(name.to_cow()?.as_ref(), "bool" | "bool_") {
        return Ok(Some(obj.is_truthy()?));
    }
    Ok(None)
}

/// A real-number argument (rate, step, time): any Python number, but not a bool — `True`
/// is an int to Python, but as a number of seconds or hertz it is a mistake. [`Real::get`]
/// gives the value, or the `ValueError` naming the argument.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Real {
    /// A number.
    Value(f64),
    /// A bool given where a number belongs.
    Bool(bool),
}

impl<'a, 'py> FromPyObject<'a, 'py> for Real {
    type Error = PyErr;

    fn extract(obj: pyo3::Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        if let Some(b) = as_bool(&obj)? {
            return Ok(Real::Bool(b));
        }
        Ok(Real::Value(obj.extract::<f64>()?))
    }
}

impl Real {
    /// The number, or `ValueError`: `name = True: must be a number, not a bool`.
    pub fn get(self, name: &str) -> PyResult<f64> {
        match self {
            Real::Value(v) => Ok(v),
            Real::Bool(b) => Err(pyo3::exceptions::PyValueError::new_err(format!(
                "{name} = {}: must be a number, not a bool",
                if b { "True" } else { "False" }
            ))),
        }
    }
}

/// An integer argument as given (any size; `__index__` objects such as NumPy integers
/// too), range-checked by the function that names it: PyO3's own `usize` extraction
/// raises `OverflowError` for a negative or huge value, this gives the `ValueError` that
/// names the argument and its rule.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum IntArg {
    /// A value within ±2¹²⁷.
    Value(i128),
    /// Beyond ±2¹²⁷, with its sign.
    Huge {
        /// True below −2¹²⁷.
        negative: bool,
    },
}

impl<'a, 'py> FromPyObject<'a, 'py> for IntArg {
    type Error = PyErr;

    fn extract(obj: pyo3::Borrowed<'a, 'py, PyAny>) -> PyResult<Self> {
        // `True` is an int to Python, but as a count it is a mistake.
        if as_bool(&obj)?.is_some() {
            return Err(PyTypeError::new_err("expected an int, not bool"));
        }
        match obj.extract::<i128>() {
            Ok(v) => Ok(IntArg::Value(v)),
            Err(e) if e.is_instance_of::<pyo3::exceptions::PyOverflowError>(obj.py()) => {
                Ok(IntArg::Huge {
                    negative: obj.lt(0)?,
                })
            }
            Err(e) => Err(e),
        }
    }
}

impl IntArg {
    /// The value if it is in `0..=max`, else [`Error::Invalid`] naming `name`, the value
    /// and the rule (`must be >= 0`, or `must be <= max` followed by `why`).
    pub fn in_range(self, name: &str, max: u64, why: &str) -> Result<u64, Error> {
        let text = match self {
            IntArg::Value(v) => match u64::try_from(v) {
                Ok(u) if u <= max => return Ok(u),
                _ => v.to_string(),
            },
            IntArg::Huge { negative: true } => "-(beyond 2^127)".into(),
            IntArg::Huge { negative: false } => "(beyond 2^127)".into(),
        };
        let negative = matches!(self, IntArg::Value(v) if v < 0)
            || matches!(self, IntArg::Huge { negative: true });
        let rule = if negative {
            "must be >= 0".to_string()
        } else {
            format!("must be <= {max}{why}")
        };
        Err(invalid(name, text, &rule))
    }
}

/// `obj` (a number or an array-like of real numbers) as a float64 array for the argument
/// `field`, refusing before any copy what cannot be one: more than `max` elements
/// (`ValueError` naming `field`, the count and `max` with `why`; checked on `len()` first,
/// so a zero-stride view of 10**10 elements or `range(10**13)` is refused without
/// allocating), and str, bytes, complex, bool or object values (`TypeError`: NumPy would
/// parse `'1'` and drop an imaginary part silently). `noun` names the elements (`times`).
pub fn float_array<'py>(
    obj: &Bound<'py, PyAny>,
    field: &str,
    noun: &str,
    max: usize,
    why: &str,
) -> PyResult<PyArrayLikeDyn<'py, f64, AllowTypeChange>> {
    let py = obj.py();
    let too_many = |count: String| {
        crate::errors::to_py_err(
            py,
            invalid(
                field,
                format!("an array of {count} {noun}"),
                &format!("must hold at most {max} {noun}{why}"),
            ),
        )
    };
    match obj.len() {
        Ok(n) if n > max => return Err(too_many(n.to_string())),
        Err(e) if e.is_instance_of::<pyo3::exceptions::PyOverflowError>(py) => {
            return Err(too_many(format!("more than {}", isize::MAX)))
        }
        _ => {}
    }
    let array = PyModule::import(py, "numpy")?.call_method1("asarray", (obj,))?;
    let kind: String = array.getattr("dtype")?.getattr("kind")?.extract()?;
    if !matches!(kind.as_str(), "i" | "u" | "f") {
        return Err(PyTypeError::new_err(format!(
            "{field} must be real numbers, not {} (dtype {})",
            echo(&obj.get_type().name()?.to_string()),
            echo(&array.getattr("dtype")?.str()?.to_string())
        )));
    }
    let size: usize = array.getattr("size")?.extract()?;
    if size > max {
        return Err(too_many(size.to_string()));
    }
    array.extract()
}
