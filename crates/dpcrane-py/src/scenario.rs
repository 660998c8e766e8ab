//! `dpcrane.Scenario` and its read-only section views.

use std::path::{Path, PathBuf};

use dpcrane_core::scenario::{echo, TextFormat, MAX_SCENARIO_BYTES};
use dpcrane_core::Scenario;
use pyo3::exceptions::{PyAttributeError, PyKeyError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyBool, PyDict, PyFloat, PyInt, PyList, PyString, PyTuple};

use crate::convert::py_to_json;
use crate::errors::OrRaise;

/// A planning and simulation scenario (crane, task, limits, search, planner, control,
/// plant and optional ``[[obstacles]]``), in SI units with angles in degrees.
///
/// Immutable: :meth:`replace` returns a changed copy. ``Scenario()`` equals
/// :meth:`Scenario.paper`. Sections read as attributes, e.g. ``s.crane.payload_mass``,
/// ``s.limits.payload_swing_deg``, ``s.task.obstacle_position`` (``None`` when unset),
/// ``s.planner.optimal.degree``; ``s.obstacles`` is a list of sections.
/// Validation happens when the scenario is used (``plan``, ``simulate``, ``sweep``) or
/// by :meth:`validate`; it reports every broken rule with its dotted field path.
#[pyclass(frozen, module = "dpcrane", name = "Scenario")]
#[derive(Clone)]
pub struct PyScenario {
    pub inner: Scenario,
}

/// A scenario text over the paper's or over its `base` files, which are read here (at
/// most [`MAX_SCENARIO_BYTES`] each) relative to `file`'s directory, or to the working
/// directory for a text without a file.
fn over_files(
    text: &str,
    format: TextFormat,
    file: Option<&Path>,
) -> dpcrane_core::Result<Scenario> {
    use std::io::Read;
    let mut reader = |p: &Path| -> Result<(PathBuf, String), String> {
        let cannot = |e: std::io::Error| format!("cannot read {}: {e}", echo(&p.to_string_lossy()));
        // A base is a file: a FIFO would block, a device is a mistaken path.
        if std::fs::metadata(p).is_ok_and(|m| !m.is_file()) {
            return Err(format!(
                "{}: not a regular file (a device, FIFO, socket or directory)",
                echo(&p.to_string_lossy())
            ));
        }
        let mut bytes = Vec::new();
        std::fs::File::open(p)
            .map_err(cannot)?
            .take(MAX_SCENARIO_BYTES as u64 + 1)
            .read_to_end(&mut bytes)
            .map_err(cannot)?;
        let text = String::from_utf8(bytes)
            .map_err(|e| format!("{} is not UTF-8 text ({e})", echo(&p.to_string_lossy())))?;
        Ok((
            std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf()),
            text,
        ))
    };
    let dir = file.and_then(Path::parent).unwrap_or(Path::new(""));
    let origin = file.and_then(|f| std::fs::canonicalize(f).ok());
    Scenario::from_text_over_files(text, format, dir, origin, &mut reader)
}

impl PyScenario {
    fn section(&self, py: Python<'_>, name: &str) -> PyResult<Section> {
        let root = self.to_dict(py)?;
        let fields = root.get_item(name)?.cast_into::<PyDict>()?;
        Ok(Section {
            name: name.to_string(),
            fields: fields.unbind(),
        })
    }
}

/// Applies one override: numbers through the core's fast numeric setter, text, booleans
/// and `None` through its text setter (enum names, `none` unsets an optional field).
pub(crate) fn apply(
    py: Python<'_>,
    s: &mut Scenario,
    path: &str,
    value: &Bound<'_, PyAny>,
) -> PyResult<()> {
    if value.is_none() {
        return s.set(path, "none").or_raise(py);
    }
    if let Some(b) = crate::convert::as_bool(value)? {
        return s.set(path, if b { "true" } else { "false" }).or_raise(py);
    }
    if value.is_instance_of::<PyInt>()
        || (!value.is_instance_of::<PyFloat>() && value.hasattr("__index__")?)
    {
        let text = value.call_method0("__index__")?.str()?.to_string();
        // Past 30 digits no field takes the exact integer: set it as the f64 it rounds
        // to (so messages print `1e100`, not the digits), or refuse one past the f64
        // range by its number of digits.
        if text.len() > 30 {
            let digits = text.trim_start_matches('-').len();
            return match value.extract::<f64>() {
                Ok(v) if v.is_finite() => s.set_number(path, v).or_raise(py),
                _ => Err(crate::errors::to_py_err(
                    py,
                    crate::convert::invalid(
                        &echo(path),
                        format!("an integer of {digits} digits"),
                        "must be within the f64 range (magnitude below 1.8e308)",
                    ),
                )),
            };
        }
        return s.set(path, &text).or_raise(py);
    }
    if let Ok(text) = value.cast::<PyString>() {
        return s.set(path, &text.to_cow()?).or_raise(py);
    }
    if let Ok(v) = value.extract::<f64>() {
        return s.set_number(path, v).or_raise(py);
    }
    // A range `[lo, hi]` (`planner.robust.*`): a list or tuple of numbers, written as the
    // text the core reads (each number in its shortest round-trip form), so that the
    // core's setter checks its length and the field.
    if value.is_instance_of::<PyList>() || value.is_instance_of::<PyTuple>() {
        if let Ok(v) = value.extract::<Vec<f64>>() {
            let ends: Vec<String> = v.iter().map(|x| format!("{x:?}")).collect();
            return s.set(path, &format!("[{}]", ends.join(", "))).or_raise(py);
        }
    }
    // The type, not the repr: a list nested 100,000 deep has no repr (RecursionError),
    // and a long one would flood the message.
    Err(PyTypeError::new_err(format!(
        "cannot set `{}` to a {}: expected a number, str, bool, None or a [lo, hi] list",
        echo(path),
        echo(&value.get_type().name()?.to_string())
    )))
}

/// The field a dotted path names, as the core locates it: an obstacle's index as the
/// number it reads as (`obstacles.00.top` is `obstacles.0.top`).
fn field_key(path: &str) -> String {
    if let Some((i, name)) = path
        .strip_prefix("obstacles.")
        .and_then(|r| r.split_once('.'))
    {
        if let Ok(i) = i.parse::<usize>() {
            return format!("obstacles.{i}.{name}");
        }
    }
    path.to_string()
}

/// A scenario file's text: a regular file (a device, FIFO or directory is refused saying
/// so, as ValueError).
fn read_scenario_file(p: &std::path::Path) -> PyResult<String> {
    let shown = || echo(&p.to_string_lossy());
    let meta = std::fs::metadata(p)?;
    if !meta.is_file() {
        let what = if meta.is_dir() {
            "a directory"
        } else {
            "a device, FIFO or socket"
        };
        return Err(PyValueError::new_err(format!(
            "{}: {what}, not a regular file: from_toml reads a scenario file or TOML text",
            shown()
        )));
    }
    Ok(std::fs::read_to_string(p)?)
}

#[pymethods]
impl PyScenario {
    /// The paper's Section IV scenario (same as :meth:`Scenario.paper`).
    #[new]
    fn new() -> Self {
        Self {
            inner: Scenario::paper(),
        }
    }

    /// The paper's Section IV scenario (Zhang et al. 2021): m = 20 kg, m1 = 5 kg,
    /// m2 = 1 kg, l2 = 0.4 m, xi = 0, xd = 1.5 m, li = 2.6 m, obstacle at xb = 0.6 m with
    /// top lb = 0.8 m, vmax = amax = 0.5, θmax = 2 deg, ωmax = 5 deg/s, T in [0, 20] s,
    /// δ = 1e-4 s.
    #[staticmethod]
    fn paper() -> Self {
        Self::new()
    }

    /// A scenario from TOML: ``source`` is TOML text, a path (``pathlib.Path`` or any
    /// ``os.PathLike``), or a ``str`` naming an existing file. The text gives only what
    /// differs from the paper's scenario, or from the file its top-level
    /// ``base = "FILE"`` names (relative to the file's directory; to the working
    /// directory for a text); an empty file is the paper's scenario. Unknown keys raise
    /// ``ValueError`` naming the key; so does a path that is no regular file (a device
    /// such as ``/dev/null``, a FIFO, a directory), saying which; unreadable files raise
    /// ``OSError``. The scenario is not validated here.
    #[staticmethod]
    fn from_toml(py: Python<'_>, source: &Bound<'_, PyAny>) -> PyResult<Self> {
        // The file a path names (its directory resolves a relative `base`).
        let mut file: Option<PathBuf> = None;
        let text = if let Ok(s) = source.cast::<PyString>() {
            // `to_cow`: `to_str` is not in the stable ABI before Python 3.10 (abi3-py39).
            let s = s.to_cow()?;
            let s: &str = &s;
            let p = std::path::Path::new(s);
            let one_line = !s.contains('\n');
            if one_line && (p.is_file() || (!s.contains('=') && p.exists())) {
                file = Some(p.to_path_buf());
                read_scenario_file(p)?
            } else if one_line && !s.trim().is_empty() && !s.contains('=') && !s.contains('[') {
                // No TOML syntax at all: a path that does not exist.
                return Err(pyo3::exceptions::PyFileNotFoundError::new_err(format!(
                    "no such scenario file: {}",
                    echo(s)
                )));
            } else {
                s.to_string()
            }
        } else if let Ok(p) = source.extract::<PathBuf>() {
            let text = read_scenario_file(&p)?;
            file = Some(p);
            text
        } else {
            return Err(PyTypeError::new_err(format!(
                "from_toml expects TOML text, a path or a path-like object, not {}",
                source.get_type().name()?
            )));
        };
        let inner = py
            .detach(|| over_files(&text, TextFormat::Toml, file.as_deref()))
            .or_raise(py)?;
        Ok(Self { inner })
    }

    /// A scenario from a dict of sections (the form :meth:`to_dict` returns; converted
    /// through JSON). It gives only what differs from the paper's scenario, or from the
    /// file its ``"base"`` key names (relative to the working directory), as
    /// :meth:`from_toml`. Unknown keys raise ``ValueError`` naming the key. The scenario
    /// is not validated here.
    #[staticmethod]
    fn from_dict(py: Python<'_>, d: &Bound<'_, PyAny>) -> PyResult<Self> {
        if !d.is_instance_of::<PyDict>() {
            return Err(PyTypeError::new_err(format!(
                "from_dict expects a dict, not {}",
                d.get_type().name()?
            )));
        }
        let text = py_to_json(d, "")?.to_string();
        let inner = over_files(&text, TextFormat::Json, None).or_raise(py)?;
        Ok(Self { inner })
    }

    /// The scenario as a dict of sections (unset optional fields are ``None``; the
    /// ``obstacles`` list is left out when empty). ``Scenario.from_dict(s.to_dict()) == s``.
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        crate::convert::serialize_to_py(py, &self.inner)
    }

    /// The scenario as TOML text (unset optional fields are left out), as the CLI reads it.
    fn to_toml(&self) -> String {
        self.inner.to_toml_string()
    }

    /// A copy with fields overridden by dotted path, e.g.
    /// ``s.replace(**{"crane.payload_mass": 5.0, "search.algorithm": "itp"})`` or
    /// ``s.replace({"limits.hoist_velocity": None})``. Numbers, enum names (str),
    /// booleans, ``None`` (unsets an optional field) and, for a range of
    /// ``planner.robust``, a ``[lo, hi]`` list or tuple are accepted. An unknown path
    /// raises ``ValueError`` naming it. The result is not validated: invalid values are
    /// reported, with their field, when the scenario is used.
    #[pyo3(signature = (changes=None, /, **kwargs))]
    fn replace(
        &self,
        py: Python<'_>,
        changes: Option<&Bound<'_, PyDict>>,
        kwargs: Option<&Bound<'_, PyDict>>,
    ) -> PyResult<Self> {
        let mut s = self.inner.clone();
        // A field given twice (in `changes` and as a keyword, or as two spellings of one
        // obstacle index) would keep one value silently.
        let mut given: Vec<(String, String)> = Vec::new();
        for d in [changes, kwargs].into_iter().flatten() {
            for (k, v) in d.iter() {
                let path: String = k.extract()?;
                let field = field_key(&path);
                let shown = v.repr().map_or_else(|_| "?".into(), |r| r.to_string());
                if let Some((first, before)) = given.iter().find(|(f, _)| *f == field) {
                    return Err(PyValueError::new_err(format!(
                        "{} is given twice ({} and {}): give it once",
                        echo(first),
                        echo(before),
                        echo(&shown)
                    )));
                }
                given.push((field, shown));
                apply(py, &mut s, &path, &v)?;
            }
        }
        Ok(Self { inner: s })
    }

    /// Checks every validation rule; raises ``ValueError`` listing all violations
    /// (``field = value: rule``, joined by ``; ``) as ``plan`` would.
    fn validate(&self, py: Python<'_>) -> PyResult<()> {
        self.inner.validate().or_raise(py)
    }

    /// Every dotted field path that :meth:`replace` and ``sweep`` accept.
    fn field_paths(&self) -> Vec<String> {
        self.inner.field_paths()
    }

    /// Crane parameters: ``trolley_mass``, ``hook_mass``, ``payload_mass``,
    /// ``sling_length``, ``gravity``.
    #[getter]
    fn crane(&self, py: Python<'_>) -> PyResult<Section> {
        self.section(py, "crane")
    }

    /// The task: ``start``, ``target``, ``depth``, ``obstacle_position``,
    /// ``obstacle_top``, ``payload_half_height``, ``clearance``.
    #[getter]
    fn task(&self, py: Python<'_>) -> PyResult<Section> {
        self.section(py, "task")
    }

    /// Motion limits (eqs 30–32 plus optional hoist limits).
    #[getter]
    fn limits(&self, py: Python<'_>) -> PyResult<Section> {
        self.section(py, "limits")
    }

    /// Time-search settings (Algorithm 1).
    #[getter]
    fn search(&self, py: Python<'_>) -> PyResult<Section> {
        self.section(py, "search")
    }

    /// Planner settings (``method``, ``hoist_order``, ``optimal``).
    #[getter]
    fn planner(&self, py: Python<'_>) -> PyResult<Section> {
        self.section(py, "planner")
    }

    /// Controller gains and actuator limits for simulation.
    #[getter]
    fn control(&self, py: Python<'_>) -> PyResult<Section> {
        self.section(py, "control")
    }

    /// The true crane of simulations (``[plant]``): ``trolley_mass``, ``hook_mass``,
    /// ``payload_mass``, ``sling_length``, ``gravity`` (``None``: the planning crane's),
    /// ``trolley_damping``, ``hoist_damping``, ``swing_damping``, ``trolley_friction``,
    /// ``hoist_friction``, ``initial_hook_swing_deg``, ``initial_payload_swing_deg``, ``wind_force``,
    /// ``gust_intensity``, ``gust_time_constant``, ``seed``.
    #[getter]
    fn plant(&self, py: Python<'_>) -> PyResult<Section> {
        self.section(py, "plant")
    }

    /// The ``[[obstacles]]`` boxes (``left``, ``right``, ``top``), empty for the paper form.
    #[getter]
    fn obstacles(&self, py: Python<'_>) -> PyResult<Vec<Section>> {
        let root = self.to_dict(py)?.cast_into::<PyDict>()?;
        let mut out = Vec::new();
        if let Some(list) = root.get_item("obstacles")? {
            for (i, o) in list.try_iter()?.enumerate() {
                out.push(Section {
                    name: format!("obstacles.{i}"),
                    fields: o?.cast_into::<PyDict>()?.unbind(),
                });
            }
        }
        Ok(out)
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> PyResult<Py<PyAny>> {
        let py = other.py();
        match other.cast::<PyScenario>() {
            Ok(o) => Ok(PyBool::new(py, self.inner == o.get().inner)
                .to_owned()
                .into_any()
                .unbind()),
            Err(_) => Ok(py.NotImplemented()),
        }
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let d = self.to_dict(py)?;
        Ok(format!("Scenario.from_dict({})", d.repr()?))
    }

    fn __str__(&self) -> String {
        self.inner.to_toml_string()
    }

    /// Pickles as TOML text: unlike the dict form (JSON), TOML holds NaN and ±inf, which
    /// a scenario may carry until it is validated.
    fn __reduce__<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyTuple>> {
        let cls = py.get_type::<PyScenario>();
        let ctor = cls.getattr("from_toml")?;
        let args = PyTuple::new(py, [self.to_toml()])?;
        PyTuple::new(py, [ctor, args.into_any()])
    }
}

/// A read-only view of one scenario section: fields read as attributes (``s.crane.payload_mass``)
/// or items (``s.crane["payload_mass"]``), nested sections (``s.planner.optimal``) as
/// sections, unset optional fields as ``None``. Change a scenario with
/// ``Scenario.replace``.
#[pyclass(frozen, module = "dpcrane", name = "Section")]
pub struct Section {
    name: String,
    /// Never handed out: values are scalars or wrapped as sections, `to_dict` copies.
    fields: Py<PyDict>,
}

impl Section {
    fn value<'py>(&self, py: Python<'py>, key: &str) -> PyResult<Option<Bound<'py, PyAny>>> {
        let Some(v) = self.fields.bind(py).get_item(key)? else {
            return Ok(None);
        };
        if let Ok(d) = v.cast::<PyDict>() {
            let nested = Section {
                name: format!("{}.{key}", self.name),
                fields: d.clone().unbind(),
            };
            return Ok(Some(Bound::new(py, nested)?.into_any()));
        }
        Ok(Some(v))
    }

    fn unknown(&self, py: Python<'_>, key: &str) -> String {
        format!(
            "section `{}` has no field `{key}`; its fields are: {}",
            self.name,
            self.keys(py).join(", ")
        )
    }
}

#[pymethods]
impl Section {
    fn __getattr__<'py>(&self, py: Python<'py>, key: &str) -> PyResult<Bound<'py, PyAny>> {
        self.value(py, key)?
            .ok_or_else(|| PyAttributeError::new_err(self.unknown(py, key)))
    }

    fn __getitem__<'py>(&self, py: Python<'py>, key: &str) -> PyResult<Bound<'py, PyAny>> {
        self.value(py, key)?
            .ok_or_else(|| PyKeyError::new_err(self.unknown(py, key)))
    }

    fn __setattr__(&self, key: &str, _value: &Bound<'_, PyAny>) -> PyResult<()> {
        Err(PyAttributeError::new_err(format!(
            "scenario sections are read-only: use scenario.replace(**{{\"{}.{key}\": value}})",
            self.name
        )))
    }

    fn __contains__(&self, py: Python<'_>, key: &str) -> PyResult<bool> {
        self.fields.bind(py).contains(key)
    }

    fn __len__(&self, py: Python<'_>) -> usize {
        self.fields.bind(py).len()
    }

    fn __dir__(&self, py: Python<'_>) -> Vec<String> {
        let mut v = self.keys(py);
        v.extend(["keys", "name", "to_dict"].map(String::from));
        v
    }

    /// The dotted name of the section, e.g. ``crane``, ``planner.optimal`` or ``obstacles.0``.
    #[getter]
    fn name(&self) -> &str {
        &self.name
    }

    /// The field names, in the order of the scenario's struct (and its TOML form).
    fn keys(&self, py: Python<'_>) -> Vec<String> {
        self.fields
            .bind(py)
            .keys()
            .iter()
            .map(|k| k.to_string())
            .collect()
    }

    /// The section as a new plain dict (nested sections as dicts).
    fn to_dict<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyAny>> {
        PyModule::import(py, "copy")?.call_method1("deepcopy", (self.fields.bind(py),))
    }

    fn __eq__(&self, other: &Bound<'_, PyAny>) -> PyResult<Py<PyAny>> {
        let py = other.py();
        let mine = self.fields.bind(py);
        let eq = if let Ok(o) = other.cast::<Section>() {
            mine.eq(o.get().fields.bind(py))?
        } else if other.is_instance_of::<PyDict>() {
            mine.eq(other)?
        } else {
            return Ok(py.NotImplemented());
        };
        Ok(PyBool::new(py, eq).to_owned().into_any().unbind())
    }

    fn __repr__(&self, py: Python<'_>) -> PyResult<String> {
        let mut parts = Vec::new();
        for k in self.keys(py) {
            if let Some(v) = self.value(py, &k)? {
                parts.push(format!("{k}={}", v.repr()?));
            }
        }
        Ok(format!("Section('{}', {})", self.name, parts.join(", ")))
    }
}
