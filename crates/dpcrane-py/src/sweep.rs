//! `dpcrane._dpcrane.sweep`: the core's parallel sweep, delivered as NumPy columns or
//! streamed to the CLI's sweep CSV.

use std::fs::File;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::mpsc;
use std::time::Duration;

use dpcrane_core::sample::{self, Distribution, MonteCarlo, Sampled};
use dpcrane_core::scenario::echo;
use dpcrane_core::sweep::{self as core_sweep, Axis, Cell, Kind, Row, SweepOptions, MAX_JOBS};
use dpcrane_core::{Controller, Scenario, SimOptions};
use numpy::{PyArray1, PyUntypedArrayMethods};
use pyo3::exceptions::{PyOSError, PyRuntimeError, PyTypeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::{PyDict, PyInt, PyList, PyTuple};

use crate::convert::{float_array, invalid, IntArg, Real};
use crate::errors::{to_py_err, OrRaise};
use crate::scenario::PyScenario;

/// How often the waiting caller checks for Ctrl-C (with the GIL taken back briefly).
const SIGNAL_POLL: Duration = Duration::from_millis(20);

/// Adds the sweep functions and constants to the native module: `sweep`,
/// `validate_axes`, the helpers of `dpcrane.distributed` (`_sweep_check`,
/// `_sweep_csv_rows`, `_sweep_columns`, `_sweep_csv_start`), `TEXT_COLUMNS` (the text columns of the core's schema),
/// `CHUNK_PER_JOB`, and the simulation defaults `DEFAULT_DT`, `DEFAULT_SETTLE`.
pub fn register(m: &Bound<'_, PyModule>) -> PyResult<()> {
    let py = m.py();
    m.add_function(wrap_pyfunction!(sweep, m)?)?;
    m.add_function(wrap_pyfunction!(validate_axes, m)?)?;
    m.add_function(wrap_pyfunction!(sweep_csv_rows, m)?)?;
    m.add_function(wrap_pyfunction!(sweep_columns, m)?)?;
    m.add_function(wrap_pyfunction!(sweep_csv_start, m)?)?;
    m.add_function(wrap_pyfunction!(sweep_check, m)?)?;
    m.add_function(wrap_pyfunction!(summary, m)?)?;
    let text = core_sweep::columns(&[], true)
        .into_iter()
        .filter(|c| c.kind == Kind::Text)
        .map(|c| c.name)
        .collect::<Vec<_>>();
    m.add("TEXT_COLUMNS", PyTuple::new(py, text)?)?;
    m.add("CHUNK_PER_JOB", core_sweep::CHUNK_PER_JOB)?;
    let d = SimOptions::default();
    m.add("DEFAULT_DT", d.dt)?;
    m.add("DEFAULT_SETTLE", d.settle)?;
    Ok(())
}

enum Column {
    Number(Vec<f64>),
    Text(Vec<String>),
}

/// What a sweep call was given, checked: the base scenario, the axes (every value
/// accepted by its field) and the simulation options.
struct Request {
    base: Scenario,
    axes: Vec<Axis>,
    total: usize,
    opts: SweepOptions,
}

impl Request {
    fn new(
        py: Python<'_>,
        scenario: Option<&Bound<'_, PyScenario>>,
        axes: &Bound<'_, PyAny>,
        simulate: Option<(&str, f64, f64)>,
        mc: Option<MonteCarlo>,
    ) -> PyResult<Self> {
        let base = match scenario {
            Some(s) => s.get().inner.clone(),
            None => Scenario::paper(),
        };
        let axes = to_axes(py, axes)?;
        let total = core_sweep::validate_sweep(&base, &axes, mc.as_ref()).or_raise(py)?;
        let simulate = match simulate {
            Some((controller, dt, settle)) => Some(SimOptions {
                controller: Controller::parse(controller).or_raise(py)?,
                dt,
                settle,
                duration: None,
                record_every: 0,
            }),
            None => None,
        };
        let opts = SweepOptions {
            simulate,
            monte_carlo: mc,
            ..Default::default()
        };
        Ok(Self {
            base,
            axes,
            total,
            opts,
        })
    }

    fn simulate(&self) -> bool {
        self.opts.simulate.is_some()
    }

    fn header(&self) -> Vec<String> {
        core_sweep::header_of(&self.axes, self.opts.monte_carlo.as_ref(), self.simulate())
    }

    fn fingerprint(&self) -> String {
        core_sweep::fingerprint_of(
            &self.base,
            &self.axes,
            self.opts.monte_carlo.as_ref(),
            self.opts.simulate.as_ref(),
        )
    }

    /// The rows `start..stop` of the sweep (all of them for `None`), checked; the core's
    /// chunk becomes the range's length, so that exactly those rows are run.
    fn restrict(&mut self, rows: Option<(usize, usize)>) -> PyResult<std::ops::Range<usize>> {
        let (start, stop) = rows.unwrap_or((0, self.total));
        if start > stop || stop > self.total {
            return Err(PyValueError::new_err(format!(
                "rows = ({start}, {stop}): must satisfy start <= stop <= {} (the rows of the sweep)",
                self.total
            )));
        }
        if rows.is_some() {
            self.opts.chunk = (stop - start).max(1);
        }
        Ok(start..stop)
    }

    /// Runs rows `range` of the sweep on the current rayon pool, handing each to `sink`
    /// in order (fewer when `stop` is set).
    fn rows(&self, range: std::ops::Range<usize>, stop: &AtomicBool, mut sink: impl FnMut(Row)) {
        if range.is_empty() {
            return;
        }
        let mut left = range.len();
        // The sink's "error" ends the sweep after the range's last row.
        let _ = core_sweep::sweep_until(
            &self.base,
            &self.axes,
            &self.opts,
            range.start,
            stop,
            |row| {
                sink(row);
                left -= 1;
                if left == 0 {
                    Err(())
                } else {
                    Ok(())
                }
            },
        );
    }

    /// A pool of `jobs` threads (None: one per core), never more than the points.
    fn pool(&self, py: Python<'_>, jobs: Option<&Bound<'_, PyAny>>) -> PyResult<rayon::ThreadPool> {
        let jobs = to_jobs(py, jobs)?;
        let threads = jobs
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
            .min(self.total.max(1));
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .map_err(|e| PyRuntimeError::new_err(format!("cannot start {threads} threads: {e}")))
    }
}

/// The simulation options of a call, when it simulates.
/// `dt` and `settle` are read (a bool refused, naming it) whether or not it simulates.
fn sim_args(
    simulate: bool,
    controller: &str,
    dt: Real,
    settle: Real,
) -> PyResult<Option<(&str, f64, f64)>> {
    let (dt, settle) = (dt.get("dt")?, settle.get("settle")?);
    Ok(simulate.then_some((controller, dt, settle)))
}

/// Runs a sweep over the cartesian product of ``axes`` (``{path: values}`` or a sequence
/// of ``(path, values)`` pairs, each path once, values a number or a 1-D array; the last
/// axis varies fastest) and returns ``{column: numpy.ndarray}`` with the columns of the
/// CLI's sweep CSV: the axis paths, ``status`` (``ok``, ``infeasible``, ``invalid``,
/// ``diverged``), ``error``, ``transport_time``, ``obstacle_time``,
/// ``active_constraint``, ``feasibility_checks``, ``usage_<constraint>`` and, with
/// ``simulate=True``, the metric columns. Numeric columns are float64 with NaN where the
/// CSV field is empty (values of points that were not planned or simulated, unset
/// limits, no obstacle); ``status``, ``error`` and ``active_constraint`` are object
/// arrays of str (empty where the CSV field is empty).
///
/// With ``out=PATH`` the rows are streamed to that CSV file instead (the CLI's header,
/// rows and number format, written row by row by the core's CSV writer; memory stays at
/// one chunk) with its fingerprint file ``PATH.sweep.json`` as ``dpcrane sweep`` writes
/// it, and the number of rows is returned.
///
/// ``jobs`` threads (1 to 1024, default one per core, never more than the points) run
/// the points; the GIL is released for the whole sweep, and Ctrl-C stops it with
/// KeyboardInterrupt: the points in flight stop at their next planner or simulation
/// iteration (the core's stop flag), their rows dropped. Unknown axis paths, values a field does not
/// accept (a fraction for a count), non-finite values and an axis of more than
/// 100,000,000 values raise ``ValueError`` before any point runs (:func:`validate_axes`);
/// values that are not real numbers (str, complex, bool) ``TypeError``. With ``out``
/// naming a symbolic link, the fingerprint file goes beside the file the link names.
#[pyfunction]
// The defaults are the core's (`DEFAULT_DT`, `DEFAULT_SETTLE`); the text signature shows
// their values, which tests/python/test_sweep.py checks against them.
#[pyo3(
    signature = (scenario, axes, simulate=false, controller="pd", dt=Real::Value(SimOptions::default().dt), settle=Real::Value(SimOptions::default().settle), jobs=None, out=None, samples=None, seed=None, distributions=None),
    text_signature = "(scenario, axes, simulate=False, controller='pd', dt=0.001, settle=5.0, jobs=None, out=None, samples=None, seed=None, distributions=None)"
)]
#[allow(clippy::too_many_arguments)]
pub fn sweep<'py>(
    py: Python<'py>,
    scenario: Option<&Bound<'py, PyScenario>>,
    axes: &Bound<'py, PyAny>,
    simulate: bool,
    controller: &str,
    dt: Real,
    settle: Real,
    jobs: Option<&Bound<'py, PyAny>>,
    out: Option<PathBuf>,
    samples: Option<IntArg>,
    seed: Option<IntArg>,
    distributions: Option<&Bound<'py, PyAny>>,
) -> PyResult<Bound<'py, PyAny>> {
    let mc = to_monte_carlo(py, samples, seed, distributions)?;
    let req = Request::new(
        py,
        scenario,
        axes,
        sim_args(simulate, controller, dt, settle)?,
        mc,
    )?;
    let pool = req.pool(py, jobs)?;
    match out {
        Some(path) => {
            let mut file = start_csv(&req, &path)?;
            let n = run_interruptible(py, |stop| {
                pool.install(|| {
                    core_sweep::sweep_until(&req.base, &req.axes, &req.opts, 0, stop, |row: Row| {
                        file.write_all(row.csv(req.simulate()).as_bytes())
                    })
                })
            })?
            .map_err(|e| io_error(&path, e))?;
            Ok(n.into_pyobject(py)?.into_any())
        }
        None => Ok(collect_columns(py, &pool, &req, 0..req.total)?.into_any()),
    }
}

/// Checks a sweep's axes as :func:`sweep` does before any point runs (each path a
/// numeric scenario field given once, every value finite and accepted by its field, at
/// most 10¹² points) and raises its ``ValueError`` or ``TypeError``; returns None.
#[pyfunction]
pub fn validate_axes(
    py: Python<'_>,
    scenario: Option<&Bound<'_, PyScenario>>,
    axes: &Bound<'_, PyAny>,
) -> PyResult<()> {
    Request::new(py, scenario, axes, None, None).map(|_| ())
}

/// Checks every argument of :func:`sweep` as it does before any point runs (the axes as
/// :func:`validate_axes`, the controller when simulating, ``jobs``, the Monte Carlo) and
/// raises its exception; returns the number of rows. What ``dpcrane.distributed`` checks
/// on the client.
#[pyfunction]
#[pyo3(name = "_sweep_check", signature = (scenario, axes, simulate, controller, dt, settle, jobs=None, samples=None, seed=None, distributions=None))]
#[allow(clippy::too_many_arguments)]
pub fn sweep_check(
    py: Python<'_>,
    scenario: Option<&Bound<'_, PyScenario>>,
    axes: &Bound<'_, PyAny>,
    simulate: bool,
    controller: &str,
    dt: Real,
    settle: Real,
    jobs: Option<&Bound<'_, PyAny>>,
    samples: Option<IntArg>,
    seed: Option<IntArg>,
    distributions: Option<&Bound<'_, PyAny>>,
) -> PyResult<usize> {
    let mc = to_monte_carlo(py, samples, seed, distributions)?;
    let req = Request::new(
        py,
        scenario,
        axes,
        sim_args(simulate, controller, dt, settle)?,
        mc,
    )?;
    to_jobs(py, jobs)?;
    Ok(req.total)
}

/// The rows of :func:`sweep` as the lines of its CSV file (no header), written by the
/// core's CSV writer: what ``dpcrane.distributed`` appends for one chunk. ``rows =
/// (start, stop)`` runs only rows ``start..stop`` of the sweep (a Monte Carlo chunk: the
/// rows, and the sample streams they draw from, are those of the whole sweep).
#[pyfunction]
#[pyo3(name = "_sweep_csv_rows", signature = (scenario, axes, simulate, controller, dt, settle, jobs=None, samples=None, seed=None, distributions=None, rows=None))]
#[allow(clippy::too_many_arguments)]
pub fn sweep_csv_rows(
    py: Python<'_>,
    scenario: Option<&Bound<'_, PyScenario>>,
    axes: &Bound<'_, PyAny>,
    simulate: bool,
    controller: &str,
    dt: Real,
    settle: Real,
    jobs: Option<&Bound<'_, PyAny>>,
    samples: Option<IntArg>,
    seed: Option<IntArg>,
    distributions: Option<&Bound<'_, PyAny>>,
    rows: Option<(usize, usize)>,
) -> PyResult<String> {
    let mc = to_monte_carlo(py, samples, seed, distributions)?;
    let mut req = Request::new(
        py,
        scenario,
        axes,
        sim_args(simulate, controller, dt, settle)?,
        mc,
    )?;
    let range = req.restrict(rows)?;
    let pool = req.pool(py, jobs)?;
    let text = run_interruptible(py, |stop| {
        let mut text = String::new();
        pool.install(|| {
            req.rows(range.clone(), stop, |row: Row| {
                text.push_str(&row.csv(req.simulate()))
            })
        });
        text
    })?;
    Ok(text)
}

/// Rows ``rows = (start, stop)`` of :func:`sweep` (all rows for ``None``) as its
/// ``{column: numpy.ndarray}``: what ``dpcrane.distributed`` runs for one Monte Carlo
/// chunk (the rows, and the sample streams they draw from, are the whole sweep's).
#[pyfunction]
#[pyo3(name = "_sweep_columns", signature = (scenario, axes, simulate, controller, dt, settle, jobs=None, samples=None, seed=None, distributions=None, rows=None))]
#[allow(clippy::too_many_arguments)]
pub fn sweep_columns<'py>(
    py: Python<'py>,
    scenario: Option<&Bound<'py, PyScenario>>,
    axes: &Bound<'py, PyAny>,
    simulate: bool,
    controller: &str,
    dt: Real,
    settle: Real,
    jobs: Option<&Bound<'py, PyAny>>,
    samples: Option<IntArg>,
    seed: Option<IntArg>,
    distributions: Option<&Bound<'py, PyAny>>,
    rows: Option<(usize, usize)>,
) -> PyResult<Bound<'py, PyDict>> {
    let mc = to_monte_carlo(py, samples, seed, distributions)?;
    let mut req = Request::new(
        py,
        scenario,
        axes,
        sim_args(simulate, controller, dt, settle)?,
        mc,
    )?;
    let range = req.restrict(rows)?;
    let pool = req.pool(py, jobs)?;
    collect_columns(py, &pool, &req, range)
}

/// Starts the CSV file of :func:`sweep` with ``out=path`` without running a point: the
/// header, then the fingerprint file beside it (as ``dpcrane sweep`` writes them), for
/// ``dpcrane.distributed`` to append the rows to.
#[pyfunction]
#[pyo3(name = "_sweep_csv_start", signature = (scenario, axes, out, simulate, controller, dt, settle, samples=None, seed=None, distributions=None))]
#[allow(clippy::too_many_arguments)]
pub fn sweep_csv_start(
    py: Python<'_>,
    scenario: Option<&Bound<'_, PyScenario>>,
    axes: &Bound<'_, PyAny>,
    out: PathBuf,
    simulate: bool,
    controller: &str,
    dt: Real,
    settle: Real,
    samples: Option<IntArg>,
    seed: Option<IntArg>,
    distributions: Option<&Bound<'_, PyAny>>,
) -> PyResult<()> {
    let mc = to_monte_carlo(py, samples, seed, distributions)?;
    let req = Request::new(
        py,
        scenario,
        axes,
        sim_args(simulate, controller, dt, settle)?,
        mc,
    )?;
    start_csv(&req, &out).map(|_| ())
}

fn io_error(path: &Path, e: std::io::Error) -> PyErr {
    PyOSError::new_err(format!(
        "cannot write {}: {e}",
        echo(&path.to_string_lossy())
    ))
}

/// Runs `work` (the sweep, handed the stop flag) on a scoped thread while this thread
/// waits without the GIL, taking it back every [`SIGNAL_POLL`] to check for signals: on
/// KeyboardInterrupt (or any exception of a signal handler) the sweep is stopped and the
/// exception raised.
fn run_interruptible<T: Send>(
    py: Python<'_>,
    work: impl FnOnce(&AtomicBool) -> T + Send,
) -> PyResult<T> {
    let stop = AtomicBool::new(false);
    std::thread::scope(|s| {
        let (tx, rx) = mpsc::channel();
        // Only this thread receives; the mutex makes the receiver shareable with detach.
        let rx = std::sync::Mutex::new(rx);
        let stop = &stop;
        let handle = s.spawn(move || {
            let r = work(stop);
            let _ = tx.send(());
            r
        });
        loop {
            let done = py.detach(|| {
                let rx = rx.lock().unwrap_or_else(|e| e.into_inner());
                !matches!(
                    rx.recv_timeout(SIGNAL_POLL),
                    Err(mpsc::RecvTimeoutError::Timeout)
                )
            });
            if done {
                break;
            }
            if let Err(e) = py.check_signals() {
                stop.store(true, Ordering::Relaxed);
                py.detach(|| {
                    let _ = handle.join();
                });
                return Err(e);
            }
        }
        handle
            .join()
            .map_err(|_| PyRuntimeError::new_err("dpcrane.sweep: a worker thread panicked"))
    })
}

fn collect_columns<'py>(
    py: Python<'py>,
    pool: &rayon::ThreadPool,
    req: &Request,
    range: std::ops::Range<usize>,
) -> PyResult<Bound<'py, PyDict>> {
    let simulate = req.simulate();
    let schema = core_sweep::columns_of(&req.axes, req.opts.monte_carlo.as_ref(), simulate);
    let columns: Vec<Column> = run_interruptible(py, |stop| {
        let mut cols: Vec<Column> = schema
            .iter()
            .map(|c| match c.kind {
                Kind::Text => Column::Text(Vec::new()),
                Kind::Number | Kind::Integer => Column::Number(Vec::new()),
            })
            .collect();
        pool.install(|| {
            req.rows(range, stop, |row| {
                // The typed cells of the CLI's CSV fields: NaN or "" where its field is
                // empty, counts as float64 (exact below 2^53).
                for (c, cell) in cols.iter_mut().zip(row.cells(simulate)) {
                    match (c, cell) {
                        (Column::Text(v), Cell::Text(t)) => v.push(t.to_string()),
                        (Column::Text(v), _) => v.push(String::new()),
                        (Column::Number(v), Cell::Number(x)) => v.push(x),
                        (Column::Number(v), Cell::Integer(n)) => v.push(n as f64),
                        (Column::Number(v), _) => v.push(f64::NAN),
                    }
                }
            })
        });
        cols
    })?;
    let numpy = PyModule::import(py, "numpy")?;
    let object = numpy.getattr("object_")?;
    let out = PyDict::new(py);
    for (col, data) in schema.iter().zip(columns) {
        match data {
            Column::Number(v) => out.set_item(&col.name, PyArray1::from_vec(py, v))?,
            Column::Text(v) => {
                let list = PyList::new(py, v)?;
                let kwargs = PyDict::new(py);
                kwargs.set_item("dtype", &object)?;
                out.set_item(
                    &col.name,
                    numpy.call_method("array", (list,), Some(&kwargs))?,
                )?
            }
        }
    }
    Ok(out)
}

/// Creates the CSV file of a sweep at `path` with its header and writes the fingerprint
/// file beside a regular file; returns the CSV file, for the rows to be appended.
fn start_csv(req: &Request, path: &Path) -> PyResult<File> {
    let io_err = |e: std::io::Error| io_error(path, e);
    // The fingerprint file goes beside a regular file (beside the file a link names, as
    // the CLI writes it); it is ours only if it is a regular file or absent, which is
    // checked before the CSV is touched (a FIFO would block, a link would be followed).
    let regular = match std::fs::metadata(path) {
        Ok(m) => m.is_file(),
        Err(_) => true, // created below as a regular file
    };
    let side = if regular {
        let target = std::fs::canonicalize(path).unwrap_or_else(|_| path.to_path_buf());
        let mut side = target.into_os_string();
        side.push(".sweep.json");
        let side = PathBuf::from(side);
        if let Ok(m) = std::fs::symlink_metadata(&side) {
            if !m.file_type().is_file() {
                return Err(PyValueError::new_err(format!(
                    "out = {}: its fingerprint file {} must be a regular file or absent",
                    echo(&path.to_string_lossy()),
                    echo(&side.to_string_lossy())
                )));
            }
        }
        Some(side)
    } else {
        None
    };
    // The CSV first (a kill before the fingerprint is written leaves a file that
    // --resume refuses, never rows that it would take for another sweep's).
    let mut file = File::create(path).map_err(io_err)?;
    file.write_all(core_sweep::csv_line(req.header()).as_bytes())
        .map_err(io_err)?;
    if let Some(side) = side {
        std::fs::write(side, req.fingerprint()).map_err(io_err)?;
    }
    Ok(file)
}

/// The Monte Carlo of a call: `samples` (N), `seed` (default 0) and `distributions`
/// (`{path: "uniform(A,B)" | "normal(MU,SIGMA)" | "choice(V1,...)"}`, parsed by the
/// core's one parser), all absent or `samples` and `distributions` both given.
fn to_monte_carlo(
    py: Python<'_>,
    samples: Option<IntArg>,
    seed: Option<IntArg>,
    distributions: Option<&Bound<'_, PyAny>>,
) -> PyResult<Option<MonteCarlo>> {
    let distributions = distributions.filter(|d| !d.is_none());
    let bad = |field: &str, value: String, rule: &str| to_py_err(py, invalid(field, value, rule));
    let (samples, distributions) = match (samples, distributions) {
        (None, None) => {
            return match seed {
                None => Ok(None),
                Some(_) => Err(bad(
                    "seed",
                    "given".into(),
                    "needs samples= and distributions=",
                )),
            }
        }
        (Some(n), Some(d)) => (n, d),
        (Some(_), None) => {
            return Err(bad(
                "samples",
                "given".into(),
                "needs distributions= ({path: distribution})",
            ))
        }
        (None, Some(_)) => return Err(bad("distributions", "given".into(), "needs samples=N")),
    };
    let samples = match samples {
        IntArg::Value(v) if (1..=core_sweep::MAX_POINTS as i128).contains(&v) => v as usize,
        IntArg::Value(v) => {
            return Err(bad(
                "samples",
                v.to_string(),
                &format!("must be in 1..={}", core_sweep::MAX_POINTS),
            ))
        }
        IntArg::Huge { .. } => {
            return Err(bad(
                "samples",
                "beyond 2^127".into(),
                &format!("must be in 1..={}", core_sweep::MAX_POINTS),
            ))
        }
    };
    let seed = match seed {
        None => 0,
        Some(IntArg::Value(v)) if (0..=u64::MAX as i128).contains(&v) => v as u64,
        Some(IntArg::Value(v)) => {
            return Err(bad(
                "seed",
                v.to_string(),
                "must be an integer from 0 to 2^64 - 1",
            ))
        }
        Some(IntArg::Huge { .. }) => {
            return Err(bad(
                "seed",
                "beyond 2^127".into(),
                "must be an integer from 0 to 2^64 - 1",
            ))
        }
    };
    let d = distributions
        .cast::<PyDict>()
        .map_err(|_| PyTypeError::new_err("distributions must be a dict {path: distribution}"))?;
    let mut keys = Vec::with_capacity(d.len());
    for (k, v) in d.iter() {
        let path: String = k.extract().map_err(|_| {
            PyTypeError::new_err(format!(
                "distribution names must be str, not {}",
                crate::convert::repr(&k)
            ))
        })?;
        let text: String = v.extract().map_err(|_| {
            PyTypeError::new_err(format!(
                "distributions[{}] must be a str such as 'uniform(A,B)', not {}",
                echo(&path),
                crate::convert::repr(&v)
            ))
        })?;
        let distribution = Distribution::parse(&path, &text).or_raise(py)?;
        keys.push(Sampled { path, distribution });
    }
    Ok(Some(MonteCarlo {
        samples,
        seed,
        keys,
    }))
}

/// The statistics of a sweep table's metric columns (`columns`: name → float64 values,
/// NaN where a point has none) and the share of its points within every limit
/// (`within`: one bool per point), by the core: ``{"points", "within_limits",
/// "within_share", "columns": {name: {"count", "mean", "p50", "p95", "p99", "max"}}}``.
#[pyfunction]
#[pyo3(name = "_summary")]
pub fn summary<'py>(
    py: Python<'py>,
    columns: Vec<(String, Vec<f64>)>,
    within: Vec<bool>,
) -> PyResult<Bound<'py, PyDict>> {
    for (name, v) in &columns {
        if v.len() != within.len() {
            return Err(to_py_err(
                py,
                invalid(
                    &echo(name),
                    format!("{} values", v.len()),
                    &format!("every column needs one value per point ({})", within.len()),
                ),
            ));
        }
    }
    let cols: Vec<(&str, &[f64])> = columns
        .iter()
        .map(|(n, v)| (n.as_str(), v.as_slice()))
        .collect();
    let s = sample::summarize(&cols, &within);
    let out = PyDict::new(py);
    out.set_item("points", s.points)?;
    out.set_item("within_limits", s.within_limits)?;
    out.set_item("within_share", s.within_share())?;
    let per = PyDict::new(py);
    for c in &s.columns {
        let d = PyDict::new(py);
        d.set_item("count", c.count)?;
        d.set_item("mean", c.mean)?;
        d.set_item("p50", c.p50)?;
        d.set_item("p95", c.p95)?;
        d.set_item("p99", c.p99)?;
        d.set_item("max", c.max)?;
        per.set_item(&c.name, d)?;
    }
    out.set_item("columns", per)?;
    Ok(out)
}

/// `jobs`: None, or an int from 1 to [`MAX_JOBS`] (ValueError naming it otherwise,
/// TypeError for a non-int).
fn to_jobs(py: Python<'_>, jobs: Option<&Bound<'_, PyAny>>) -> PyResult<Option<usize>> {
    let Some(j) = jobs.filter(|j| !j.is_none()) else {
        return Ok(None);
    };
    if !j.is_instance_of::<PyInt>() || j.is_instance_of::<pyo3::types::PyBool>() {
        return Err(PyTypeError::new_err(format!(
            "jobs must be an int or None, not {}",
            j.get_type().name()?
        )));
    }
    let text = j.str()?.to_string();
    match j.extract::<i64>() {
        Ok(n) if (1..=MAX_JOBS as i64).contains(&n) => Ok(Some(n as usize)),
        _ => Err(to_py_err(
            py,
            invalid(
                "jobs",
                echo(&text),
                &format!("must be from 1 to {MAX_JOBS} (or None: one per core)"),
            ),
        )),
    }
}

/// `{path: values}` (a dict, or a sequence of `(path, values)` pairs) as core axes. A
/// path given twice and values that are not 0-D or 1-D are ValueErrors.
fn to_axes(py: Python<'_>, axes: &Bound<'_, PyAny>) -> PyResult<Vec<Axis>> {
    let items: Vec<(Bound<'_, PyAny>, Bound<'_, PyAny>)> = if let Ok(d) = axes.cast::<PyDict>() {
        d.iter().collect()
    } else if axes.is_instance_of::<pyo3::types::PyString>() || !axes.hasattr("__iter__")? {
        return Err(PyTypeError::new_err(format!(
            "axes must be a dict {{path: values}} or a sequence of (path, values) pairs, not {}",
            axes.get_type().name()?
        )));
    } else {
        let mut v = Vec::new();
        for item in axes.try_iter()? {
            let item = item?;
            let pair: (Bound<'_, PyAny>, Bound<'_, PyAny>) = item.extract().map_err(|_| {
                PyTypeError::new_err(format!(
                    "axes pairs must be (path, values), not {}",
                    crate::convert::repr(&item)
                ))
            })?;
            v.push(pair);
        }
        v
    };
    let mut out: Vec<Axis> = Vec::with_capacity(items.len());
    for (k, v) in items {
        let path: String = k.extract().map_err(|_| {
            PyTypeError::new_err(format!(
                "axis names must be str, not {}",
                crate::convert::repr(&k)
            ))
        })?;
        if out.iter().any(|a| a.path == path) {
            return Err(to_py_err(
                py,
                invalid(
                    &echo(&path),
                    "(repeated)".into(),
                    "an axis may be given only once",
                ),
            ));
        }
        if let Some(text) = inexact_integer(&v) {
            return Err(to_py_err(
                py,
                invalid(
                    &echo(&path),
                    text,
                    "is an integer past 2^53 = 9007199254740992 that a sweep value (f64) cannot hold exactly",
                ),
            ));
        }
        let arr = float_array(
            &v,
            &echo(&path),
            "values",
            core_sweep::MAX_LIST_VALUES,
            " (use a range axis, or out=PATH for many points)",
        )?;
        let ndim = arr.ndim();
        if ndim > 1 {
            return Err(to_py_err(
                py,
                invalid(
                    &echo(&path),
                    format!("an array of shape {:?}", arr.shape()),
                    "axis values must be a number or a 1-D array",
                ),
            ));
        }
        let values: Vec<f64> = arr.as_array().iter().copied().collect();
        if values.is_empty() {
            return Err(to_py_err(
                py,
                invalid(
                    &echo(&path),
                    "[]".into(),
                    "a sweep axis needs at least one value",
                ),
            ));
        }
        out.push(Axis::list(path, values));
    }
    Ok(out)
}

/// The first Python `int` of an axis (the value, or an element of its list or tuple) that
/// its f64 would round, as written: the CLI's `--vary` refuses the same integers, so an
/// integer field never runs a neighbour of the value asked for.
fn inexact_integer(v: &Bound<'_, PyAny>) -> Option<String> {
    let check = |x: &Bound<'_, PyAny>| -> Option<String> {
        if !x.is_instance_of::<PyInt>() || x.is_instance_of::<pyo3::types::PyBool>() {
            return None;
        }
        let exact = x.extract::<i128>().is_ok_and(|i| (i as f64) as i128 == i);
        (!exact).then(|| x.str().map(|t| t.to_string()).unwrap_or_default())
    };
    if let Ok(l) = v.cast::<PyList>() {
        return l.iter().find_map(|x| check(&x));
    }
    if let Ok(t) = v.cast::<PyTuple>() {
        return t.iter().find_map(|x| check(&x));
    }
    check(v)
}
