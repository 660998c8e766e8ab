//! Parameter sweeps: the cartesian product of axes, planned (and optionally simulated) in
//! parallel, delivered as rows in a deterministic order.
//!
//! Point `i` of axes with lengths n₀…n_{k−1} takes value index (i / Π_{j>a} n_j) mod n_a on
//! axis a (the last axis varies fastest). With a Monte Carlo ([`MonteCarlo`], N samples),
//! point `i` is sample `i mod N` of grid point `⌊i / N⌋` ([`point_of`]), its sampled values
//! drawn by [`MonteCarlo::values`]. Points are processed in chunks: each chunk is
//! computed in parallel (rayon) and handed to the sink in order, so memory stays bounded
//! by one chunk whatever the sweep size, and a sink that writes rows as they come keeps
//! every finished row if the process dies.

use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;

use crate::constraints::{ConstraintKind, Grid};
use crate::error::{Error, Result, Violation};
use crate::plan::{Plan, PlanReport};
use crate::sample::{within_limits, MonteCarlo};
use crate::scenario::{echo, Method, Scenario};
use crate::simulate::{simulate, Metrics, SimOptions, METRIC_COLUMNS};

/// Most points a sweep may have: a sweep of 10¹² points runs for years at any speed this
/// planner reaches, so a larger count is a typo or an attack; the bound also keeps every
/// point index and the range formula `a + (b − a)·i/(n − 1)` exact in f64 (< 2⁵³).
pub const MAX_POINTS: usize = 1_000_000_000_000;

/// Most points computed in parallel before their rows are handed on (memory per chunk is
/// about 1 KiB per point, so this is about 1 GiB at most).
pub const MAX_CHUNK: usize = 1 << 20;

/// Points per parallel chunk and worker thread when no chunk size is given (the CLI's
/// `--chunk` is this times the threads; a `dpcrane.distributed` task is this many
/// points): large enough that handing a chunk on costs little beside planning it, small
/// enough that a killed sweep loses little and a progress bar moves.
pub const CHUNK_PER_JOB: usize = 256;

/// Most worker threads of a sweep (and never more than the sweep has points).
pub const MAX_JOBS: usize = 1024;

/// Most values one listed axis ([`Values::List`]) may hold: 800 MB as `f64`. A longer
/// list is a mistake (a zero-stride view or `range(10**13)` in Python) that would exhaust
/// memory before any point runs; a range axis ([`Values::Range`]) holds no values.
pub const MAX_LIST_VALUES: usize = 100_000_000;

/// The values of an axis: a list, or an evenly spaced range generated on demand (a range
/// of 10¹² values takes no memory).
#[derive(Debug, Clone, PartialEq)]
pub enum Values {
    /// These values, in order.
    List(Vec<f64>),
    /// `count` evenly spaced values from `start` to `stop`, both included.
    Range {
        /// First value.
        start: f64,
        /// Last value (when `count` > 1).
        stop: f64,
        /// Number of values, 1..=[`MAX_POINTS`].
        count: usize,
    },
}

impl From<Vec<f64>> for Values {
    fn from(v: Vec<f64>) -> Self {
        Values::List(v)
    }
}

impl Values {
    /// Number of values.
    pub fn len(&self) -> usize {
        match self {
            Values::List(v) => v.len(),
            Values::Range { count, .. } => *count,
        }
    }

    /// True when there are no values.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Value `i` (`i < len()`). A range's values are `numpy.linspace(start, stop, count)`
    /// bit for bit (numpy's operations in numpy's order: `i * step + start` with `step =
    /// (stop − start) / (count − 1)`, `(i / (count − 1)) * (stop − start) + start` when
    /// that step is 0, and `stop` itself last), so that a CLI sweep and a Python sweep
    /// over `np.linspace` have the same rows.
    pub fn get(&self, i: usize) -> f64 {
        match self {
            Values::List(v) => v[i],
            Values::Range {
                start, count: 1, ..
            } => *start,
            Values::Range { stop, count, .. } if i + 1 == *count => *stop,
            Values::Range { start, stop, count } => {
                let div = (count - 1) as f64;
                let delta = stop - start;
                let step = delta / div;
                if step == 0.0 {
                    (i as f64 / div) * delta + start
                } else {
                    i as f64 * step + start
                }
            }
        }
    }
}

/// One sweep axis: a scenario field path and its values.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// Dotted scenario path, e.g. `crane.payload_mass`.
    pub path: String,
    /// Values, in order.
    pub values: Values,
}

impl Axis {
    /// An axis of listed values.
    pub fn list(path: impl Into<String>, values: Vec<f64>) -> Self {
        Self {
            path: path.into(),
            values: Values::List(values),
        }
    }

    /// Parses `KEY=START:STOP:COUNT` (COUNT evenly spaced values, both ends included,
    /// at most [`MAX_POINTS`], every one finite) or `KEY=V1,V2,...`.
    pub fn parse(spec: &str) -> Result<Self> {
        let bad = |rule: &str| {
            Error::Invalid(vec![Violation {
                field: "vary".into(),
                value: echo(spec),
                rule: rule.to_string(),
            }])
        };
        let (path, rest) = spec
            .split_once('=')
            .ok_or_else(|| bad("must be KEY=START:STOP:COUNT or KEY=V1,V2,..."))?;
        let path = path.trim();
        if path.is_empty() {
            return Err(bad("names no field"));
        }
        let num = |t: &str| -> Result<f64> {
            let v: f64 = t
                .trim()
                .parse()
                .map_err(|_| bad(&format!("`{}` is not a number", echo(t.trim()))))?;
            // An integer the f64 of a sweep value would round (past 2^53): refused as
            // written, so that an integer field never runs a neighbour of what was asked.
            let exact = t.trim().parse::<i128>().map_or(true, |i| v as i128 == i);
            if !exact {
                Err(bad(&format!(
                    "`{}` is an integer past 2^53 = 9007199254740992 that a sweep value (f64) cannot hold exactly",
                    echo(t.trim())
                )))
            } else if v.is_finite() {
                Ok(v)
            } else {
                Err(bad(&format!("`{}` is not finite", echo(t.trim()))))
            }
        };
        let values = if rest.contains(':') {
            let parts: Vec<&str> = rest.split(':').collect();
            if parts.len() != 3 {
                return Err(bad("a range must be START:STOP:COUNT"));
            }
            let (start, stop) = (num(parts[0])?, num(parts[1])?);
            let count_text = parts[2].trim();
            let count: u128 = count_text.parse().map_err(|_| {
                bad(&format!(
                    "COUNT `{}` is not a positive integer",
                    echo(count_text)
                ))
            })?;
            if count == 0 {
                return Err(bad("COUNT must be >= 1"));
            }
            let count = usize::try_from(count)
                .ok()
                .filter(|&n| n <= MAX_POINTS)
                .ok_or_else(|| {
                    bad(&format!(
                        "COUNT {count} is more than the {MAX_POINTS} points a sweep may have"
                    ))
                })?;
            let values = Values::Range { start, stop, count };
            // The points are monotone in i, so the ends bound them all; STOP − START
            // overflows for ends of opposite sign near ±f64::MAX.
            if !(stop - start).is_finite() || !values.get(count - 1).is_finite() {
                return Err(bad(
                    "the range's points are not all finite (STOP − START overflows)",
                ));
            }
            values
        } else {
            Values::List(rest.split(',').map(num).collect::<Result<Vec<f64>>>()?)
        };
        if values.is_empty() {
            return Err(bad("has no values"));
        }
        Ok(Self {
            path: path.to_string(),
            values,
        })
    }
}

/// Outcome of one point.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Status {
    /// Planned (and simulated, if asked).
    Ok,
    /// Valid scenario but no feasible transport time.
    Infeasible,
    /// The scenario at this point breaks a validation rule.
    Invalid,
    /// Planned, but the simulation diverged.
    Diverged,
}

impl Status {
    /// `ok`, `infeasible`, `invalid` or `diverged`.
    pub fn name(self) -> &'static str {
        match self {
            Status::Ok => "ok",
            Status::Infeasible => "infeasible",
            Status::Invalid => "invalid",
            Status::Diverged => "diverged",
        }
    }
}

/// One row of a sweep.
#[derive(Debug, Clone)]
pub struct Row {
    /// Index of the point: in the cartesian product, or with a Monte Carlo, grid point
    /// `index / N` and sample `index % N` ([`point_of`]).
    pub index: usize,
    /// The axis values of the point.
    pub values: Vec<f64>,
    /// The sample index (with a Monte Carlo).
    pub sample: Option<usize>,
    /// The sampled values, in key order (empty without a Monte Carlo).
    pub sampled: Vec<f64>,
    /// Whether the simulated run kept every limit ([`within_limits`]; `None` when not
    /// simulated).
    pub within_limits: Option<bool>,
    /// Outcome.
    pub status: Status,
    /// Error message (empty when ok).
    pub error: String,
    /// Plan summary (when planned).
    pub plan: Option<PlanReport>,
    /// Simulation metrics (when simulated).
    pub metrics: Option<Metrics>,
}

/// Sweep options. Defaults: no simulation, chunks of 4096 points, no Monte Carlo.
#[derive(Debug, Clone)]
pub struct SweepOptions {
    /// Simulate each planned point with these options (metrics only).
    pub simulate: Option<SimOptions>,
    /// Points per parallel chunk (bounds memory).
    pub chunk: usize,
    /// N random samples at every grid point (samples varying fastest).
    pub monte_carlo: Option<MonteCarlo>,
}

impl Default for SweepOptions {
    fn default() -> Self {
        Self {
            simulate: None,
            chunk: 4096,
            monte_carlo: None,
        }
    }
}

/// What a sweep column holds: the one column schema of the CLI's CSV, the Python
/// binding's arrays and `dpcrane.distributed`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// A real number ([`Cell::Number`] or [`Cell::Empty`]).
    Number,
    /// A count ([`Cell::Integer`] or [`Cell::Empty`]).
    Integer,
    /// Text ([`Cell::Text`] or [`Cell::Empty`]).
    Text,
}

impl Kind {
    /// `number`, `integer` or `text`.
    pub fn name(self) -> &'static str {
        match self {
            Kind::Number => "number",
            Kind::Integer => "integer",
            Kind::Text => "text",
        }
    }
}

/// One column of a sweep: its header name and what its cells hold.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Column {
    /// Header name (an axis path, `status`, `transport_time`, ...).
    pub name: String,
    /// What its cells hold.
    pub kind: Kind,
}

impl Column {
    fn new(name: impl Into<String>, kind: Kind) -> Self {
        Self {
            name: name.into(),
            kind,
        }
    }
}

/// One field of a sweep row, typed (text borrowed from the row).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Cell<'a> {
    /// A real number (written as [`crate::error::format_value`] writes it, which parses
    /// back to the same f64).
    Number(f64),
    /// A count.
    Integer(u64),
    /// Text.
    Text(&'a str),
    /// No value (a point not planned or not simulated, an unset limit, no obstacle): an
    /// empty CSV field, NaN or an empty str in Python.
    Empty,
}

impl Cell<'_> {
    fn number(v: Option<f64>) -> Self {
        v.map_or(Cell::Empty, Cell::Number)
    }
}

/// The columns of a sweep without a Monte Carlo ([`columns_of`]).
pub fn columns(axes: &[Axis], simulate: bool) -> Vec<Column> {
    columns_of(axes, None, simulate)
}

/// The columns of a sweep: the axis paths (numbers); with a Monte Carlo, `sample` (a
/// count) and the sampled paths (numbers); `status` and `error` (text), the plan columns
/// (`transport_time`, `obstacle_time`, `active_constraint`, `feasibility_checks`,
/// `usage_<constraint>`); with simulation, the metric columns, and with both,
/// `within_limits` (1 when the point kept every limit, [`within_limits`], else 0).
/// [`Row::cells`] gives a row's cells in this order.
pub fn columns_of(axes: &[Axis], mc: Option<&MonteCarlo>, simulate: bool) -> Vec<Column> {
    let mut c: Vec<Column> = axes
        .iter()
        .map(|a| Column::new(a.path.clone(), Kind::Number))
        .collect();
    if let Some(mc) = mc {
        c.push(Column::new("sample", Kind::Integer));
        c.extend(
            mc.keys
                .iter()
                .map(|k| Column::new(k.path.clone(), Kind::Number)),
        );
    }
    c.push(Column::new("status", Kind::Text));
    c.push(Column::new("error", Kind::Text));
    c.push(Column::new("transport_time", Kind::Number));
    c.push(Column::new("obstacle_time", Kind::Number));
    c.push(Column::new("active_constraint", Kind::Text));
    c.push(Column::new("feasibility_checks", Kind::Integer));
    for k in ConstraintKind::ALL {
        c.push(Column::new(format!("usage_{}", k.name()), Kind::Number));
    }
    if simulate {
        c.extend(METRIC_COLUMNS.iter().map(|m| Column::new(*m, Kind::Number)));
        if mc.is_some() {
            c.push(Column::new(WITHIN_LIMITS, Kind::Integer));
        }
    }
    c
}

/// The name of the column that says whether a simulated Monte Carlo point kept every
/// limit.
pub const WITHIN_LIMITS: &str = "within_limits";

/// Header of a sweep without a Monte Carlo: the names of its [`columns`].
pub fn header(axes: &[Axis], simulate: bool) -> Vec<String> {
    header_of(axes, None, simulate)
}

/// Header of a sweep: the names of its [`columns_of`].
pub fn header_of(axes: &[Axis], mc: Option<&MonteCarlo>, simulate: bool) -> Vec<String> {
    columns_of(axes, mc, simulate)
        .into_iter()
        .map(|c| c.name)
        .collect()
}

/// Number of plan columns (those [`Row::cells`] leaves empty for a point not planned).
const PLAN_COLUMNS: usize = 4 + ConstraintKind::ALL.len();

impl Row {
    /// The row's cells, in the order of [`columns_of`] (with `simulate` as given there,
    /// and the Monte Carlo columns when the row has a sample).
    pub fn cells(&self, simulate: bool) -> Vec<Cell<'_>> {
        let mut c: Vec<Cell<'_>> = self.values.iter().map(|&v| Cell::Number(v)).collect();
        if let Some(i) = self.sample {
            c.push(Cell::Integer(i as u64));
            c.extend(self.sampled.iter().map(|&v| Cell::Number(v)));
        }
        c.push(Cell::Text(self.status.name()));
        c.push(Cell::Text(&self.error));
        match &self.plan {
            Some(p) => {
                c.push(Cell::Number(p.transport_time));
                c.push(Cell::number(p.obstacle_time));
                c.push(Cell::Text(p.active_constraint));
                c.push(Cell::Integer(p.feasibility_checks as u64));
                for k in ConstraintKind::ALL {
                    c.push(Cell::number(p.usage.try_get(k)));
                }
            }
            None => c.extend(std::iter::repeat_n(Cell::Empty, PLAN_COLUMNS)),
        }
        if simulate {
            match &self.metrics {
                Some(m) => c.extend(m.values().iter().map(|v| Cell::number(*v))),
                None => c.extend(std::iter::repeat_n(Cell::Empty, METRIC_COLUMNS.len())),
            }
            if self.sample.is_some() {
                c.push(Cell::Integer(u64::from(self.within_limits == Some(true))));
            }
        }
        c
    }

    /// The row as one CSV line of [`csv_cells`].
    pub fn csv(&self, simulate: bool) -> String {
        csv_cells(&self.cells(simulate))
    }
}

/// Number of points of the cartesian product (saturating; [`checked_point_count`] refuses
/// more than [`MAX_POINTS`]).
pub fn point_count(axes: &[Axis]) -> usize {
    axes.iter()
        .fold(1usize, |a, x| a.saturating_mul(x.values.len()))
}

/// Number of points of the cartesian product, or [`Error::Invalid`] (field `vary`) when it
/// exceeds [`MAX_POINTS`].
pub fn checked_point_count(axes: &[Axis]) -> Result<usize> {
    let mut n: u128 = 1;
    for a in axes {
        n = n.saturating_mul(a.values.len() as u128);
    }
    match usize::try_from(n) {
        Ok(n) if n <= MAX_POINTS => Ok(n),
        _ => Err(Error::Invalid(vec![Violation {
            field: "vary".into(),
            value: axes
                .iter()
                .map(|a| a.values.len().to_string())
                .collect::<Vec<_>>()
                .join(" × "),
            rule: format!(
                "the sweep has {} points, more than the {MAX_POINTS} a sweep may have",
                if n == u128::MAX {
                    "over 2^128".to_string()
                } else {
                    n.to_string()
                }
            ),
        }])),
    }
}

/// The axis values of point `index`.
pub fn point_values(axes: &[Axis], index: usize) -> Vec<f64> {
    let mut rem = index;
    let mut out = vec![0.0; axes.len()];
    for (a, axis) in axes.iter().enumerate().rev() {
        let n = axis.values.len();
        out[a] = axis.values.get(rem % n);
        rem /= n;
    }
    out
}

/// Checks that every axis has values, names a numeric scenario field that accepts every
/// one of its values, and that the product has at most [`MAX_POINTS`] points (before any
/// point runs): a sweep that passes has no point whose values cannot be set.
pub fn validate_axes(base: &Scenario, axes: &[Axis]) -> Result<()> {
    for axis in axes {
        if axis.values.is_empty() {
            return Err(Error::Invalid(vec![Violation {
                field: "vary".into(),
                value: echo(&axis.path),
                rule: "an axis needs at least one value".into(),
            }]));
        }
        if let Values::List(v) = &axis.values {
            if v.len() > MAX_LIST_VALUES {
                return Err(Error::Invalid(vec![Violation {
                    field: echo(&axis.path),
                    value: format!("{} listed values", v.len()),
                    rule: format!(
                        "an axis may list at most {MAX_LIST_VALUES} values (use a range axis)"
                    ),
                }]));
            }
            // As `Axis::parse` refuses them: a NaN or infinite value makes only invalid rows.
            if let Some(bad) = v.iter().find(|x| !x.is_finite()) {
                return Err(Error::Invalid(vec![Violation::number(
                    echo(&axis.path),
                    *bad,
                    "axis values must be finite",
                )]));
            }
        }
        check_values(base, axis)?;
    }
    checked_point_count(axes)?;
    Ok(())
}

/// Checks that the axis' field accepts every value of the axis
/// ([`Scenario::set_number`]; the first value it refuses is the error).
///
/// The real-valued fields accept every finite number, and only the count and choice
/// fields refuse some (a fraction, a negative count); those are the fields that refuse
/// 0.5. A range on a field that takes 0.5 and both of the range's ends therefore has
/// every value accepted (its values are finite, checked when it was made) and is not
/// walked: a range of 10¹² values is checked at once. Every other axis is checked value
/// by value (a list holds at most [`MAX_LIST_VALUES`]; a range over a count field stops
/// at its first fraction, and one of integers is walked at well under the time its
/// points take to plan).
fn check_values(base: &Scenario, axis: &Axis) -> Result<()> {
    let mut s = base.clone();
    let n = axis.values.len();
    if let Values::Range { .. } = axis.values {
        let real = [0.5, axis.values.get(0), axis.values.get(n - 1)]
            .iter()
            .all(|&v| s.set_number(&axis.path, v).is_ok());
        if real {
            return Ok(());
        }
    }
    for i in 0..n {
        s.set_number(&axis.path, axis.values.get(i))?;
    }
    Ok(())
}

/// Number of points of a sweep: the grid's times N with a Monte Carlo (saturating).
pub fn total_points(axes: &[Axis], mc: Option<&MonteCarlo>) -> usize {
    point_count(axes).saturating_mul(mc.map_or(1, |m| m.samples))
}

/// The grid point and sample of point `index`: the samples vary fastest, so point
/// `index` is sample `index % N` of grid point `index / N` (without a Monte Carlo, the
/// grid point `index` and no sample).
pub fn point_of(mc: Option<&MonteCarlo>, index: usize) -> (usize, Option<usize>) {
    match mc {
        Some(m) => (index / m.samples, Some(index % m.samples)),
        None => (index, None),
    }
}

/// Checks the axes ([`validate_axes`]), the Monte Carlo ([`MonteCarlo::validate`]: no
/// key both sampled and varied) and that the sweep has at most [`MAX_POINTS`] points;
/// returns that number.
pub fn validate_sweep(base: &Scenario, axes: &[Axis], mc: Option<&MonteCarlo>) -> Result<usize> {
    validate_axes(base, axes)?;
    let grid = checked_point_count(axes)?;
    let Some(mc) = mc else {
        return Ok(grid);
    };
    let varied: Vec<&str> = axes.iter().map(|a| a.path.as_str()).collect();
    mc.validate(base, &varied)?;
    grid.checked_mul(mc.samples)
        .filter(|&n| n <= MAX_POINTS)
        .ok_or_else(|| {
            Error::Invalid(vec![Violation {
                field: "samples".into(),
                value: mc.samples.to_string(),
                rule: format!(
                    "{grid} grid points × {} samples is more than the {MAX_POINTS} points a sweep may have",
                    mc.samples
                ),
            }])
        })
}

/// The path prefix of the fields that describe the true crane of the simulation only
/// (the `[plant]` section): the planner never reads them.
pub const PLANT_PREFIX: &str = "plant.";

/// Whether a field can change the plan: every field but those under [`PLANT_PREFIX`].
pub fn changes_plan(path: &str) -> bool {
    !path.starts_with(PLANT_PREFIX)
}

/// Splits consecutive points (each the values of `paths`, in order) into runs that share
/// one plan: a point joins the run of the point before it when every path that
/// [`changes_plan`] has the same value (bit for bit) in both.
pub fn plan_runs(paths: &[&str], points: &[Vec<f64>]) -> Vec<std::ops::Range<usize>> {
    let mut runs: Vec<std::ops::Range<usize>> = Vec::new();
    for (i, p) in points.iter().enumerate() {
        let same = i > 0
            && paths
                .iter()
                .zip(p.iter().zip(&points[i - 1]))
                .all(|(path, (a, b))| !changes_plan(path) || a.to_bits() == b.to_bits());
        match runs.last_mut() {
            Some(r) if same => r.end = i + 1,
            _ => runs.push(i..i + 1),
        }
    }
    runs
}

/// The paths of a sweep's points in value order: the axes, then the sampled keys.
fn point_paths<'a>(axes: &'a [Axis], mc: Option<&'a MonteCarlo>) -> Vec<&'a str> {
    axes.iter()
        .map(|a| a.path.as_str())
        .chain(
            mc.into_iter()
                .flat_map(|m| m.keys.iter().map(|k| k.path.as_str())),
        )
        .collect()
}

/// The row of point `index` before planning and its scenario (`None` when a value
/// cannot be set: the row is then `invalid` and complete).
fn point_scenario(
    base: &Scenario,
    axes: &[Axis],
    mc: Option<&MonteCarlo>,
    index: usize,
) -> (Row, Option<Scenario>) {
    let (grid_index, sample) = point_of(mc, index);
    let mut row = Row {
        index,
        values: point_values(axes, grid_index),
        sample,
        sampled: match (mc, sample) {
            (Some(m), Some(i)) => m.values(i),
            _ => Vec::new(),
        },
        within_limits: None,
        status: Status::Ok,
        error: String::new(),
        plan: None,
        metrics: None,
    };
    let mut s = base.clone();
    let keys = mc.map_or(&[][..], |m| &m.keys[..]);
    let paths = axes
        .iter()
        .map(|a| &a.path)
        .chain(keys.iter().map(|k| &k.path));
    let mut seeded = false;
    for (path, v) in paths.zip(row.values.iter().chain(&row.sampled)) {
        seeded |= path == PLANT_SEED;
        if let Err(e) = s.set_number(path, *v) {
            row.status = Status::Invalid;
            row.error = e.to_string();
            return (row, None);
        }
    }
    // Each sample its own gust record, unless the seed is an axis or sampled itself.
    if let (Some(m), Some(i), false) = (mc, sample, seeded) {
        s.plant.seed = m.plant_seed(i);
    }
    (row, Some(s))
}

/// The path of the gust record's seed, which a Monte Carlo sets per sample
/// ([`MonteCarlo::plant_seed`]) unless it is an axis or a sampled key.
const PLANT_SEED: &str = "plant.seed";

/// A plan, or the status and message of the row when planning failed.
type Planned = std::result::Result<Plan, (Status, String)>;

fn plan_point(s: &Scenario, grid: &mut Option<Grid>) -> Planned {
    let planned = crate::cancel::guarded(|| match s.planner.method {
        Method::Polynomial => crate::plan::plan_polynomial_reusing(s, grid),
        Method::Optimal => crate::plan(s),
    });
    planned.map_err(|e| {
        let status = if e.is_infeasible() {
            Status::Infeasible
        } else {
            Status::Invalid
        };
        (status, e.to_string())
    })
}

/// Completes a row from its plan: the plan columns and, if asked, the simulation on the
/// row's own scenario `s`.
fn finish(row: &mut Row, s: &Scenario, planned: &Planned, opts: &SweepOptions) {
    let p = match planned {
        Err((status, error)) => {
            row.status = *status;
            row.error.clone_from(error);
            return;
        }
        Ok(p) => p,
    };
    row.plan = Some(p.report());
    if let Some(sim) = &opts.simulate {
        let o = SimOptions {
            record_every: 0,
            ..sim.clone()
        };
        match simulate(s, p, &o) {
            Ok(r) => {
                row.within_limits = Some(within_limits(s, &r.metrics));
                row.metrics = Some(r.metrics);
            }
            Err(e) => {
                row.status = if matches!(e, Error::Diverged { .. }) {
                    Status::Diverged
                } else {
                    Status::Invalid
                };
                row.error = e.to_string();
            }
        }
    }
}

/// Plans (and simulates) one point.
pub fn run_point(base: &Scenario, axes: &[Axis], index: usize, opts: &SweepOptions) -> Row {
    run_point_reusing(base, axes, index, opts, &mut None)
}

/// [`run_point`] with a grid kept between the points of one worker: the polynomial
/// planner reuses it when only masses, gravity or limits changed
/// ([`crate::plan::plan_polynomial_reusing`]); the same row, bit for bit.
pub fn run_point_reusing(
    base: &Scenario,
    axes: &[Axis],
    index: usize,
    opts: &SweepOptions,
    grid: &mut Option<Grid>,
) -> Row {
    let (mut row, s) = point_scenario(base, axes, opts.monte_carlo.as_ref(), index);
    if let Some(s) = s {
        let planned = plan_point(&s, grid);
        finish(&mut row, &s, &planned, opts);
    }
    row
}

thread_local! {
    /// The last grid of this worker thread (see [`run_point_reusing`]).
    static WORKER_GRID: std::cell::RefCell<Option<Grid>> = const { std::cell::RefCell::new(None) };
}

/// [`run_point_reusing`] with this worker thread's grid.
fn run_point_on_worker(base: &Scenario, axes: &[Axis], index: usize, opts: &SweepOptions) -> Row {
    WORKER_GRID.with(|g| match g.try_borrow_mut() {
        Ok(mut grid) => run_point_reusing(base, axes, index, opts, &mut grid),
        // Not reached (no re-entry), but never panic on it: plan afresh.
        Err(_) => run_point(base, axes, index, opts),
    })
}

/// The rows of a run of points that share one plan ([`plan_runs`]): each point's
/// scenario is validated on its own (a point whose own values break a rule is
/// `invalid`, as planning it would make it), the first valid one is planned, and every
/// valid point is finished (simulated) with that plan, in parallel. The rows are those
/// of [`run_point`], bit for bit, because the plan reads no field that differs in the run.
fn run_shared(
    base: &Scenario,
    axes: &[Axis],
    opts: &SweepOptions,
    run: std::ops::Range<usize>,
    stop: &AtomicBool,
) -> Vec<Option<Row>> {
    let mc = opts.monte_carlo.as_ref();
    let items: Vec<(Row, Option<Scenario>)> = run
        .map(|i| {
            let (mut row, s) = point_scenario(base, axes, mc, i);
            let s = s.and_then(|s| match s.validate() {
                Ok(()) => Some(s),
                Err(e) => {
                    row.status = Status::Invalid;
                    row.error = e.to_string();
                    None
                }
            });
            (row, s)
        })
        .collect();
    let planned = items.iter().find_map(|(_, s)| s.as_ref()).map(|s| {
        crate::cancel::scoped(stop, || {
            WORKER_GRID.with(|g| match g.try_borrow_mut() {
                Ok(mut grid) => plan_point(s, &mut grid),
                Err(_) => plan_point(s, &mut None),
            })
        })
    });
    items
        .into_par_iter()
        .map(|(mut row, s)| {
            if stop.load(Ordering::Relaxed) {
                return None;
            }
            if let (Some(s), Some(p)) = (s, &planned) {
                crate::cancel::scoped(stop, || finish(&mut row, &s, p, opts));
            }
            Some(row)
        })
        .collect()
}

/// Runs points `start..` of the sweep in parallel chunks on the current rayon pool and
/// hands each row to `sink` in index order. `sink` may stop the sweep by returning an
/// error (which is passed through). Returns the number of rows delivered.
pub fn sweep<E>(
    base: &Scenario,
    axes: &[Axis],
    opts: &SweepOptions,
    start: usize,
    sink: impl FnMut(Row) -> std::result::Result<(), E>,
) -> std::result::Result<usize, E> {
    sweep_until(base, axes, opts, start, &AtomicBool::new(false), sink)
}

/// [`sweep`] that stops early once `stop` is set (by another thread, e.g. on Ctrl-C): no
/// point starts after that, and the rows of the chunk under way are not delivered.
/// Returns the number of rows delivered (fewer than the sweep's when stopped).
///
/// Consecutive points of a chunk whose values differ only in fields that do not change
/// the plan ([`changes_plan`]) are planned once and each simulated with that plan
/// ([`plan_runs`]).
pub fn sweep_until<E>(
    base: &Scenario,
    axes: &[Axis],
    opts: &SweepOptions,
    start: usize,
    stop: &AtomicBool,
    mut sink: impl FnMut(Row) -> std::result::Result<(), E>,
) -> std::result::Result<usize, E> {
    let mc = opts.monte_carlo.as_ref();
    let total = total_points(axes, mc);
    let chunk = opts.chunk.clamp(1, MAX_CHUNK);
    let paths = point_paths(axes, mc);
    let shares_plans = paths.iter().any(|p| !changes_plan(p));
    let mut next = start.min(total);
    let mut delivered = 0usize;
    while next < total {
        // Checked: `next + chunk` cannot pass `total`, whatever `chunk` and `start` are.
        let end = next.saturating_add(chunk).min(total);
        let runs: Vec<std::ops::Range<usize>> = if shares_plans {
            let points: Vec<Vec<f64>> = (next..end)
                .map(|i| {
                    let (g, sample) = point_of(mc, i);
                    let mut v = point_values(axes, g);
                    if let (Some(m), Some(k)) = (mc, sample) {
                        v.extend(m.values(k));
                    }
                    v
                })
                .collect();
            plan_runs(&paths, &points)
                .into_iter()
                .map(|r| next + r.start..next + r.end)
                .collect()
        } else {
            (next..end).map(|i| i..i + 1).collect()
        };
        let rows: Vec<Vec<Option<Row>>> = runs
            .into_par_iter()
            .map(|run| {
                if run.len() > 1 {
                    return run_shared(base, axes, opts, run, stop);
                }
                if stop.load(Ordering::Relaxed) {
                    return vec![None];
                }
                // The stop flag also cuts the point's own planning and simulation short
                // (crate::cancel); its row is then dropped with the chunk's.
                let row = crate::cancel::scoped(stop, || {
                    run_point_on_worker(base, axes, run.start, opts)
                });
                vec![Some(row)]
            })
            .collect();
        if stop.load(Ordering::Relaxed) {
            break;
        }
        for r in rows.into_iter().flatten().flatten() {
            sink(r)?;
            delivered += 1;
        }
        next = end;
    }
    Ok(delivered)
}

/// Appends one CSV field, quoted when it must be (RFC 4180).
fn push_field(line: &mut String, field: &str) {
    if field.contains([',', '"', '\n', '\r']) {
        line.push('"');
        line.push_str(&field.replace('"', "\"\""));
        line.push('"');
    } else {
        line.push_str(field);
    }
}

/// One complete CSV line (terminated by `\n`) of text fields: the one CSV writer of the
/// CLI's files and of `dpcrane.sweep(out=...)` ([`csv_cells`] for typed cells).
pub fn csv_line<S: AsRef<str>>(fields: impl IntoIterator<Item = S>) -> String {
    let mut line = String::new();
    for (i, f) in fields.into_iter().enumerate() {
        if i > 0 {
            line.push(',');
        }
        push_field(&mut line, f.as_ref());
    }
    line.push('\n');
    line
}

/// One complete CSV line of typed cells: numbers as [`crate::error::format_value`]
/// writes them (they parse back to the same f64), counts in decimal, text quoted when it
/// must be, [`Cell::Empty`] as an empty field.
pub fn csv_cells(cells: &[Cell<'_>]) -> String {
    use std::fmt::Write as _;
    let mut line = String::new();
    for (i, c) in cells.iter().enumerate() {
        if i > 0 {
            line.push(',');
        }
        match c {
            Cell::Number(v) => line.push_str(&crate::error::format_value(*v)),
            // Writing to a String cannot fail.
            Cell::Integer(n) => {
                let _ = write!(line, "{n}");
            }
            Cell::Text(t) => push_field(&mut line, t),
            Cell::Empty => {}
        }
    }
    line.push('\n');
    line
}

/// Everything that determines the rows of a sweep besides the point index, as one JSON
/// object: the crate version, the base scenario (after overrides, with its planner
/// method), the simulation options and the axes. A sweep file carries it so that
/// resuming refuses the rows of another sweep ([`fingerprint_difference`]).
pub fn fingerprint(base: &Scenario, axes: &[Axis], simulate: Option<&SimOptions>) -> String {
    fingerprint_of(base, axes, None, simulate)
}

/// [`fingerprint`] of a sweep that may have a Monte Carlo: its samples, seed and
/// distributions are the object's `monte_carlo` (absent without one, so that the
/// fingerprint of a grid sweep is the same as without this field).
pub fn fingerprint_of(
    base: &Scenario,
    axes: &[Axis],
    mc: Option<&MonteCarlo>,
    simulate: Option<&SimOptions>,
) -> String {
    use serde_json::{json, Value};
    let axes: Vec<Value> = axes
        .iter()
        .map(|a| match &a.values {
            Values::List(v) => json!({ "path": a.path, "values": v }),
            Values::Range { start, stop, count } => {
                json!({ "path": a.path, "start": start, "stop": stop, "count": count })
            }
        })
        .collect();
    let simulate = simulate.map_or(
        Value::Null,
        |o| json!({ "controller": o.controller.name(), "dt": o.dt, "settle": o.settle }),
    );
    let scenario: Value = serde_json::from_str(&base.to_json_string()).unwrap_or(Value::Null);
    let mut v = json!({
        "dpcrane_sweep": 1,
        "version": env!("CARGO_PKG_VERSION"),
        "scenario": scenario,
        "simulate": simulate,
        "axes": axes,
    });
    if let (Some(mc), Value::Object(o)) = (mc, &mut v) {
        let keys: Vec<String> = mc.keys.iter().map(|k| k.text()).collect();
        o.insert(
            "monte_carlo".into(),
            // "plant_seed": each sample's gust seed is derived ([`MonteCarlo::plant_seed`]),
            // so a file written before that rule is not resumed with it.
            json!({ "samples": mc.samples, "seed": mc.seed, "keys": keys, "plant_seed": "per_sample" }),
        );
    }
    format!("{v}\n")
}

/// How two [`fingerprint`]s differ, naming up to three differing dotted paths with both
/// values (`None`: they describe the same sweep).
pub fn fingerprint_difference(found: &str, want: &str) -> Option<String> {
    use serde_json::Value;
    fn walk(path: &str, a: &Value, b: &Value, out: &mut Vec<String>) {
        match (a, b) {
            (Value::Object(x), Value::Object(y)) => {
                let mut keys: Vec<&String> = x.keys().chain(y.keys()).collect();
                keys.sort();
                keys.dedup();
                for k in keys {
                    let p = if path.is_empty() {
                        k.clone()
                    } else {
                        format!("{path}.{k}")
                    };
                    walk(
                        &p,
                        x.get(k).unwrap_or(&Value::Null),
                        y.get(k).unwrap_or(&Value::Null),
                        out,
                    );
                }
            }
            (Value::Array(x), Value::Array(y)) if x.len() == y.len() => {
                for (i, (u, v)) in x.iter().zip(y).enumerate() {
                    walk(&format!("{path}.{i}"), u, v, out);
                }
            }
            _ if a == b => {}
            _ => out.push(format!(
                "{} is {} in the file but {} here",
                if path.is_empty() {
                    "the fingerprint".to_string()
                } else {
                    echo(path)
                },
                echo(&a.to_string()),
                echo(&b.to_string())
            )),
        }
    }
    let found: Value = match serde_json::from_str(found) {
        Ok(v) => v,
        Err(e) => {
            return Some(format!(
                "the fingerprint does not parse ({})",
                echo(&e.to_string())
            ))
        }
    };
    let want: Value = serde_json::from_str(want).unwrap_or(Value::Null);
    let mut diffs = Vec::new();
    walk("", &found, &want, &mut diffs);
    if diffs.is_empty() {
        return None;
    }
    let more = diffs.len().saturating_sub(3);
    diffs.truncate(3);
    let mut text = diffs.join("; ");
    if more > 0 {
        text.push_str(&format!("; and {more} more"));
    }
    Some(text)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_fingerprint_of_another_shape_is_named_and_escaped() {
        let want = r#"{"dpcrane_sweep":1,"scenario":{"crane":{"g":1}}}"#;
        let d = fingerprint_difference("[]", want).unwrap();
        assert!(d.starts_with("the fingerprint is [] in the file"), "{d}");
        let d = fingerprint_difference(
            r#"{"dpcrane_sweep":1,"scenario":{"crane":{"g\u001b[31m":1}}}"#,
            want,
        )
        .unwrap();
        assert!(!d.contains('\u{1b}') && d.contains("g\\u{1b}[31m"), "{d}");
    }

    #[test]
    fn listed_axis_values_must_be_finite() {
        let base = Scenario::paper();
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let axes = [Axis::list("crane.payload_mass", vec![1.0, bad])];
            let e = validate_axes(&base, &axes).unwrap_err().to_string();
            assert!(
                e.contains("crane.payload_mass = ") && e.contains("axis values must be finite"),
                "{e}"
            );
        }
        let ok = [Axis::list("crane.payload_mass", vec![1.0, 2.0])];
        assert!(validate_axes(&base, &ok).is_ok());
    }

    /// Every value of every axis is checked, not only the first: a fraction anywhere in a
    /// list or a range over a count field is refused, naming it; a range of integers over
    /// a count field passes.
    #[test]
    fn every_axis_value_is_checked() {
        let base = Scenario::paper();
        for (spec, bad) in [
            ("search.grid_points=401,4001,100.5", "100.5"),
            ("search.grid_points=401:402:3", "401.5"),
            (
                "crane.payload_mass=1,2;search.grid_points=401,100.5",
                "100.5",
            ),
        ] {
            let axes: Vec<Axis> = spec.split(';').map(|a| Axis::parse(a).unwrap()).collect();
            let e = validate_axes(&base, &axes).unwrap_err().to_string();
            assert!(
                e.contains("search.grid_points") && e.contains(bad),
                "{spec}: {e}"
            );
        }
        for ok in [
            "search.grid_points=401:403:3",
            "search.grid_points=401,4001",
        ] {
            assert!(
                validate_axes(&base, &[Axis::parse(ok).unwrap()]).is_ok(),
                "{ok}"
            );
        }
    }

    /// Splits one CSV line as RFC 4180 reads it (quotes doubled inside quoted fields).
    fn split_csv(line: &str) -> Vec<String> {
        let line = line.strip_suffix('\n').unwrap();
        let (mut out, mut cur, mut quoted) = (Vec::new(), String::new(), false);
        let mut chars = line.chars().peekable();
        while let Some(c) = chars.next() {
            match c {
                '"' if quoted && chars.peek() == Some(&'"') => {
                    cur.push('"');
                    chars.next();
                }
                '"' => quoted = !quoted,
                ',' if !quoted => out.push(std::mem::take(&mut cur)),
                _ => cur.push(c),
            }
        }
        out.push(cur);
        out
    }

    /// A row's cells have the kinds of the schema's columns, one per column, and its CSV
    /// line reads back to them: numbers to the same bits, counts and text as written,
    /// empty cells as empty fields (rows ok, invalid, infeasible and diverged; errors
    /// with commas and quotes).
    #[test]
    fn cells_follow_the_schema_and_read_back_from_csv() {
        let base = Scenario::paper();
        let axes = vec![
            Axis::parse("crane.payload_mass=-1,1").unwrap(),
            Axis::parse("search.upper=1,20").unwrap(),
        ];
        let schema = columns(&axes, true);
        assert_eq!(
            schema.iter().map(|c| c.name.clone()).collect::<Vec<_>>(),
            header(&axes, true)
        );
        let mut statuses = std::collections::BTreeSet::new();
        // A step of 0.5 s makes the simulation diverge (behind force caps that never bind,
        // which switch off the step check that refuses it up front).
        let mut capped = base.clone();
        capped.control.max_trolley_force = Some(1e300);
        capped.control.max_hoist_force = Some(1e300);
        for (base, dt) in [(&base, SimOptions::default().dt), (&capped, 0.5)] {
            let opts = SweepOptions {
                simulate: Some(SimOptions {
                    dt,
                    ..Default::default()
                }),
                ..Default::default()
            };
            for i in 0..point_count(&axes) {
                let row = run_point(base, &axes, i, &opts);
                statuses.insert(row.status.name());
                let cells = row.cells(true);
                assert_eq!(cells.len(), schema.len());
                let fields = split_csv(&row.csv(true));
                assert_eq!(fields.len(), schema.len(), "{fields:?}");
                for ((col, cell), field) in schema.iter().zip(&cells).zip(&fields) {
                    match (col.kind, cell) {
                        (Kind::Number, Cell::Number(v)) => {
                            assert_eq!(field.parse::<f64>().unwrap().to_bits(), v.to_bits())
                        }
                        (Kind::Integer, Cell::Integer(n)) => assert_eq!(field, &n.to_string()),
                        (Kind::Text, Cell::Text(t)) => assert_eq!(field, t),
                        (_, Cell::Empty) => assert_eq!(field, ""),
                        (k, c) => panic!("column {} ({}) holds {c:?}", col.name, k.name()),
                    }
                }
            }
        }
        assert_eq!(statuses.len(), 4, "{statuses:?}");
    }

    #[test]
    fn axes_parse_ranges_and_lists() {
        let a = Axis::parse("crane.payload_mass=1:5:5").unwrap();
        let got: Vec<f64> = (0..a.values.len()).map(|i| a.values.get(i)).collect();
        assert_eq!(got, vec![1.0, 2.0, 3.0, 4.0, 5.0]);
        let b = Axis::parse("limits.payload_swing_deg=1.5, 2,3").unwrap();
        assert_eq!(b.values, Values::List(vec![1.5, 2.0, 3.0]));
        for bad in [
            "crane.payload_mass",
            "=1,2",
            "x=1:2",
            "x=1:2:0",
            "x=a,b",
            "x=1:2:z",
            "x=nan",
        ] {
            assert!(Axis::parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn product_order_is_last_axis_fastest() {
        let axes = vec![
            Axis::list("a", vec![1.0, 2.0]),
            Axis::list("b", vec![10.0, 20.0, 30.0]),
        ];
        assert_eq!(point_count(&axes), 6);
        assert_eq!(point_values(&axes, 0), vec![1.0, 10.0]);
        assert_eq!(point_values(&axes, 2), vec![1.0, 30.0]);
        assert_eq!(point_values(&axes, 3), vec![2.0, 10.0]);
    }

    /// Rows computed with the worker's reused grid equal rows planned afresh, field for
    /// field, over axes that keep the grid (masses, gravity, limits) and axes that change
    /// it (sling length, obstacle height, grid size), including invalid and infeasible
    /// points between them.
    #[test]
    fn reused_grid_gives_the_rows_of_fresh_plans() {
        let base = Scenario::paper();
        let axes = vec![
            Axis::parse("crane.sling_length=0.3,0.4").unwrap(),
            Axis::parse("task.obstacle_top=1.1,1.2").unwrap(),
            Axis::parse("search.grid_points=401,4001").unwrap(),
            Axis::parse("crane.payload_mass=-1,1,2").unwrap(),
            Axis::parse("crane.gravity=9.79,9.81").unwrap(),
            Axis::parse("limits.payload_swing_deg=0.2,1.5,2").unwrap(),
        ];
        let opts = SweepOptions {
            chunk: 7,
            ..Default::default()
        };
        let mut rows = Vec::new();
        sweep(&base, &axes, &opts, 0, |r| {
            rows.push(r);
            Ok::<(), ()>(())
        })
        .unwrap();
        assert_eq!(rows.len(), point_count(&axes));
        let mut statuses = std::collections::BTreeSet::new();
        for r in &rows {
            let fresh = run_point(&base, &axes, r.index, &opts);
            assert_eq!(r.csv(false), fresh.csv(false), "point {}", r.index);
            statuses.insert(r.status.name());
        }
        assert_eq!(statuses.len(), 3, "{statuses:?}");
    }

    #[test]
    fn sweep_rows_come_in_order_with_statuses() {
        let base = Scenario::paper();
        let axes = vec![
            Axis::parse("crane.payload_mass=-1,1,2").unwrap(),
            Axis::parse("search.upper=1,20").unwrap(),
        ];
        let mut rows = Vec::new();
        let n = sweep(
            &base,
            &axes,
            &SweepOptions {
                chunk: 4,
                ..Default::default()
            },
            0,
            |r| {
                rows.push(r);
                Ok::<(), ()>(())
            },
        )
        .unwrap();
        assert_eq!(n, 6);
        let st: Vec<&str> = rows.iter().map(|r| r.status.name()).collect();
        assert_eq!(
            st,
            vec!["invalid", "invalid", "infeasible", "ok", "infeasible", "ok"]
        );
        assert!(rows.iter().enumerate().all(|(i, r)| r.index == i));
        assert!(rows[0].error.contains("crane.payload_mass = -1"));
        let h = header(&axes, false);
        assert!(rows.iter().all(|r| r.cells(false).len() == h.len()));
    }

    /// Ranges are generated on demand (a 10¹²-point axis takes no memory and gives the
    /// values of the formula), counts past [`MAX_POINTS`] and products past it are
    /// refused, and so are ranges whose points overflow (issue 16.3, 16.12).
    /// Ranges are `numpy.linspace` bit for bit (issue 30 item 8): the bits below are
    /// numpy 2's `np.linspace(START, STOP, COUNT)[i]` (each case has values that the
    /// formula `start + (stop − start) · i / (count − 1)` rounds differently).
    #[test]
    fn ranges_are_numpy_linspace_bit_for_bit() {
        let cases: [(&str, &[(usize, u64)]); 4] = [
            (
                "0.5:5.0:20",
                &[
                    (0, 0x3fe0000000000000),
                    (1, 0x3fe79435e50d7943),
                    (2, 0x3fef286bca1af286),
                    (3, 0x3ff35e50d79435e5),
                    (4, 0x3ff7286bca1af286),
                    (5, 0x3ffaf286bca1af28),
                    (6, 0x3ffebca1af286bca),
                    (7, 0x4001435e50d79436),
                    (8, 0x4003286bca1af286),
                    (9, 0x40050d79435e50d7),
                    (10, 0x4006f286bca1af28),
                    (11, 0x4008d79435e50d79),
                    (12, 0x400abca1af286bca),
                    (13, 0x400ca1af286bca1b),
                    (14, 0x400e86bca1af286b),
                    (15, 0x401035e50d79435e),
                    (16, 0x4011286bca1af286),
                    (17, 0x40121af286bca1af),
                    (18, 0x40130d79435e50d7),
                    (19, 0x4014000000000000),
                ],
            ),
            (
                "1.0:2.0:100",
                &[
                    (19, 0x3ff31219dbcc4868),
                    (33, 0x3ff5555555555556),
                    (46, 0x3ff76f31219dbcc5),
                    (98, 0x3fffd6a052bf5a82),
                    (99, 0x4000000000000000),
                ],
            ),
            (
                "0.001:1.0:1000",
                &[
                    (9, 0x3f847ae147ae147c),
                    (13, 0x3f8cac083126e97a),
                    (18, 0x3f9374bc6a7ef9dc),
                    (500, 0x3fe0083126e978d5),
                    (998, 0x3feff7ced916872b),
                    (999, 0x3ff0000000000000),
                ],
            ),
            (
                "0.3:0.3:4",
                &[(1, 0x3fd3333333333333), (3, 0x3fd3333333333333)],
            ),
        ];
        for (range, want) in cases {
            let a = Axis::parse(&format!("crane.payload_mass={range}")).unwrap();
            for &(i, bits) in want {
                let got = a.values.get(i);
                assert_eq!(
                    got.to_bits(),
                    bits,
                    "{range}[{i}] = {got:e}, numpy {:e}",
                    f64::from_bits(bits)
                );
            }
        }
    }

    #[test]
    fn huge_and_non_finite_ranges() {
        let a = Axis::parse("crane.payload_mass=1:2:1000000000000").unwrap();
        assert_eq!(a.values.len(), 1_000_000_000_000);
        assert_eq!(a.values.get(0), 1.0);
        assert_eq!(a.values.get(999_999_999_999), 2.0);
        let base = Scenario::paper();
        validate_axes(&base, std::slice::from_ref(&a)).unwrap();
        for bad in [
            "crane.payload_mass=1:2:1000000000001",
            "crane.payload_mass=1:2:18446744073709551615",
            "crane.payload_mass=1:2:99999999999999999999999999",
            "crane.payload_mass=1e308:-1e308:3",
            "crane.payload_mass=-1.7e308:1.7e308:2",
        ] {
            let e = Axis::parse(bad).unwrap_err().to_string();
            assert!(e.contains("vary") && e.contains(bad), "{bad}: {e}");
        }
        // Wide ends of opposite sign are fine while STOP − START is finite: numpy's
        // i · step + start never forms (STOP − START) · i.
        let wide = Axis::parse("crane.payload_mass=1e300:-1e300:1000000000000").unwrap();
        assert_eq!(
            wide.values.get(999_999_999_998),
            1e300 - 999_999_999_998.0 * (2e300 / 999_999_999_999.0)
        );
        assert!(wide.values.get(999_999_999_998).is_finite());
        // Two axes of 2^32 points: the product passes the cap.
        let two = vec![
            Axis::parse("crane.payload_mass=1:2:4294967296").unwrap(),
            Axis::parse("crane.hook_mass=1:2:4294967296").unwrap(),
        ];
        let e = validate_axes(&base, &two).unwrap_err().to_string();
        assert!(e.contains("18446744073709551616 points"), "{e}");
        assert_eq!(point_count(&two), usize::MAX);
    }

    /// A chunk of usize::MAX with a start past 0 delivers exactly the remaining points
    /// once each (issue 16.5: `next + chunk` overflowed).
    #[test]
    fn chunk_and_start_arithmetic_is_checked() {
        let base = Scenario::paper();
        let axes = vec![Axis::parse("crane.payload_mass=-1:-2:10").unwrap()];
        for (start, chunk) in [
            (3, usize::MAX),
            (9, usize::MAX - 1),
            (usize::MAX, 1),
            (0, 0),
        ] {
            let mut idx = Vec::new();
            let n = sweep(
                &base,
                &axes,
                &SweepOptions {
                    chunk,
                    ..Default::default()
                },
                start,
                |r| {
                    idx.push(r.index);
                    Ok::<(), ()>(())
                },
            )
            .unwrap();
            let want: Vec<usize> = (start.min(10)..10).collect();
            assert_eq!(idx, want, "start {start} chunk {chunk}");
            assert_eq!(n, want.len());
        }
    }

    /// A set stop flag ends the sweep before the next chunk: rows already delivered stay,
    /// no later row comes.
    #[test]
    fn stop_flag_ends_the_sweep() {
        let base = Scenario::paper();
        let axes = vec![Axis::parse("crane.payload_mass=-1:-2:100").unwrap()];
        let stop = AtomicBool::new(false);
        let opts = SweepOptions {
            chunk: 10,
            ..Default::default()
        };
        let mut seen = 0;
        let n = sweep_until(&base, &axes, &opts, 0, &stop, |_| {
            seen += 1;
            if seen == 25 {
                stop.store(true, Ordering::Relaxed);
            }
            Ok::<(), ()>(())
        })
        .unwrap();
        assert_eq!((n, seen), (30, 30));
    }

    fn monte_carlo(samples: usize, seed: u64, keys: &[&str]) -> MonteCarlo {
        MonteCarlo {
            samples,
            seed,
            keys: keys
                .iter()
                .map(|k| crate::sample::Sampled::parse(k).unwrap())
                .collect(),
        }
    }

    fn collect(base: &Scenario, axes: &[Axis], opts: &SweepOptions, start: usize) -> Vec<Row> {
        let mut rows = Vec::new();
        sweep(base, axes, opts, start, |r| {
            rows.push(r);
            Ok::<(), ()>(())
        })
        .unwrap();
        rows
    }

    /// A Monte Carlo mixed with a grid axis: grid point `i / N`, sample `i % N`; each
    /// row equals the point planned afresh, and the rows are the same for every chunk
    /// size, thread count and start (the values depend on seed, index and distributions
    /// only); the columns follow the schema.
    #[test]
    fn monte_carlo_rows_are_reproducible_and_ordered() {
        let base = Scenario::paper();
        let axes = vec![Axis::parse("limits.payload_swing_deg=1.5,2").unwrap()];
        let mc = monte_carlo(
            3,
            11,
            &[
                "crane.sling_length=uniform(0.3,0.5)",
                "crane.payload_mass=choice(0.5,1,5)",
            ],
        );
        assert_eq!(validate_sweep(&base, &axes, Some(&mc)).unwrap(), 6);
        let opts = SweepOptions {
            simulate: Some(SimOptions::default()),
            chunk: 4,
            monte_carlo: Some(mc.clone()),
        };
        let rows = collect(&base, &axes, &opts, 0);
        assert_eq!(rows.len(), 6);
        let h = header_of(&axes, Some(&mc), true);
        assert_eq!(
            &h[..4],
            [
                "limits.payload_swing_deg",
                "sample",
                "crane.sling_length",
                "crane.payload_mass"
            ]
        );
        assert_eq!(h.last().map(String::as_str), Some(WITHIN_LIMITS));
        for (i, r) in rows.iter().enumerate() {
            assert_eq!((r.index, r.sample), (i, Some(i % 3)));
            assert_eq!(r.values, vec![[1.5, 2.0][i / 3]]);
            assert_eq!(r.sampled, mc.values(i % 3));
            assert_eq!(r.status, Status::Ok, "{}", r.error);
            assert_eq!(r.cells(true).len(), h.len());
            let fresh = run_point(&base, &axes, i, &opts);
            assert_eq!(r.csv(true), fresh.csv(true));
        }
        // Common random numbers: both grid points see the same samples.
        assert_eq!(rows[0].sampled, rows[3].sampled);
        assert_ne!(rows[0].sampled, rows[1].sampled);
        for (threads, chunk, start) in [(1, 1, 0), (3, 5, 2), (2, 1 << 20, 5)] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let o = SweepOptions {
                chunk,
                ..opts.clone()
            };
            let again = pool.install(|| collect(&base, &axes, &o, start));
            let want: Vec<String> = rows[start..].iter().map(|r| r.csv(true)).collect();
            let got: Vec<String> = again.iter().map(|r| r.csv(true)).collect();
            assert_eq!(got, want, "{threads} threads, chunk {chunk}, start {start}");
        }
        let other = SweepOptions {
            monte_carlo: Some(MonteCarlo {
                seed: 12,
                ..mc.clone()
            }),
            ..opts.clone()
        };
        assert_ne!(collect(&base, &axes, &other, 0)[0].sampled, rows[0].sampled);
    }

    /// The reuse rule on its own: consecutive points share a plan exactly when they
    /// differ only under `plant.`; a `crane.` or `limits.` change starts a new run.
    #[test]
    fn plan_runs_join_points_that_differ_only_in_the_plant() {
        assert!(changes_plan("crane.sling_length") && changes_plan("limits.plant"));
        assert!(!changes_plan("plant.sling_length"));
        let paths = [
            "crane.payload_mass",
            "plant.sling_length",
            "plant.wind_force",
        ];
        let points = vec![
            vec![1.0, 0.3, 0.0],
            vec![1.0, 0.4, 0.5],
            vec![1.0, 0.5, 1.0],
            vec![2.0, 0.5, 1.0],
            vec![2.0, 0.3, 1.0],
            vec![1.0, 0.3, 1.0],
            vec![-0.0, 0.3, 1.0],
            vec![0.0, 0.3, 1.0],
        ];
        assert_eq!(
            plan_runs(&paths, &points),
            vec![0..3, 3..5, 5..6, 6..7, 7..8]
        );
        assert_eq!(plan_runs(&paths, &[]), Vec::<std::ops::Range<usize>>::new());
        let crane_only = ["crane.payload_mass", "crane.sling_length"];
        let pts = vec![vec![1.0, 0.3], vec![1.0, 0.4], vec![1.0, 0.4]];
        assert_eq!(plan_runs(&crane_only, &pts), vec![0..1, 1..3]);
    }

    /// Points that share a plan (here: equal values, a one-value choice) are planned once
    /// and simulated each, and give the rows of fresh plans, invalid points included.
    #[test]
    fn a_shared_plan_gives_the_rows_of_fresh_plans() {
        let base = Scenario::paper();
        let axes = vec![Axis::parse("crane.payload_mass=-1,1").unwrap()];
        let mc = monte_carlo(4, 3, &["crane.sling_length=choice(0.4)"]);
        let paths = point_paths(&axes, Some(&mc));
        let points: Vec<Vec<f64>> = (0..8)
            .map(|i| {
                let mut v = point_values(&axes, i / 4);
                v.extend(mc.values(i % 4));
                v
            })
            .collect();
        assert_eq!(plan_runs(&paths, &points), vec![0..4, 4..8]);
        let opts = SweepOptions {
            simulate: Some(SimOptions::default()),
            chunk: 8,
            monte_carlo: Some(mc),
        };
        let rows = collect(&base, &axes, &opts, 0);
        let st: Vec<&str> = rows.iter().map(|r| r.status.name()).collect();
        assert_eq!(
            st,
            ["invalid", "invalid", "invalid", "invalid", "ok", "ok", "ok", "ok"]
        );
        for r in &rows {
            assert_eq!(
                r.csv(true),
                run_point(&base, &axes, r.index, &opts).csv(true)
            );
        }
        assert!(rows[4].within_limits.is_some());
    }

    /// The Monte Carlo is part of the fingerprint (samples, seed, distributions); a grid
    /// sweep's fingerprint has no `monte_carlo` key.
    #[test]
    fn fingerprints_cover_the_monte_carlo() {
        let base = Scenario::paper();
        let axes = vec![];
        let mc = monte_carlo(10, 1, &["crane.sling_length=uniform(0.3,0.5)"]);
        let a = fingerprint_of(&base, &axes, Some(&mc), None);
        assert_eq!(
            fingerprint_of(&base, &axes, None, None),
            fingerprint(&base, &axes, None)
        );
        assert!(!fingerprint(&base, &axes, None).contains("monte_carlo"));
        for (other, want) in [
            (
                MonteCarlo {
                    samples: 11,
                    ..mc.clone()
                },
                "monte_carlo.samples is 10 in the file but 11",
            ),
            (
                MonteCarlo {
                    seed: 2,
                    ..mc.clone()
                },
                "monte_carlo.seed is 1 in the file but 2",
            ),
            (
                monte_carlo(10, 1, &["crane.sling_length=uniform(0.3,0.6)"]),
                "monte_carlo.keys.0 is \"crane.sling_length=uniform(0.3,0.5)\" in the file",
            ),
        ] {
            let d = fingerprint_difference(&a, &fingerprint_of(&base, &axes, Some(&other), None))
                .unwrap();
            assert!(d.contains(want), "{d}");
        }
        let d = fingerprint_difference(&fingerprint(&base, &axes, None), &a).unwrap();
        assert!(d.contains("monte_carlo is null in the file"), "{d}");
    }

    /// The fingerprint names what differs: base field, simulation option, axis.
    #[test]
    fn fingerprints_name_the_difference() {
        let base = Scenario::paper();
        let axes = vec![Axis::parse("crane.payload_mass=1:2:3").unwrap()];
        let a = fingerprint(&base, &axes, None);
        assert_eq!(fingerprint_difference(&a, &a), None);
        let mut g = base.clone();
        g.crane.gravity = 3.0;
        let d = fingerprint_difference(&a, &fingerprint(&g, &axes, None)).unwrap();
        assert!(
            d.contains("scenario.crane.gravity is 9.8 in the file but 3"),
            "{d}"
        );
        let o = SimOptions::default();
        let d = fingerprint_difference(&a, &fingerprint(&base, &axes, Some(&o))).unwrap();
        assert!(d.starts_with("simulate is null in the file"), "{d}");
        let other = vec![Axis::parse("crane.payload_mass=1:2:4").unwrap()];
        let d = fingerprint_difference(&a, &fingerprint(&base, &other, None)).unwrap();
        assert!(d.contains("axes.0.count is 3 in the file but 4"), "{d}");
    }
    /// Each Monte Carlo sample runs in its own gust record, `plant.seed` =
    /// [`MonteCarlo::plant_seed`]: the samples of a gusty sweep differ although no key
    /// moves the plant, a sample equals the plain run at its derived seed bit for bit, the
    /// rows are the same for any chunk size, and a `plant.seed` axis is used as given.
    #[test]
    fn monte_carlo_samples_get_their_own_gust_records() {
        let mut base = Scenario::paper();
        base.plant.gust_intensity = 1.0;
        let mc = MonteCarlo {
            samples: 3,
            seed: 11,
            keys: vec![crate::sample::Sampled::parse("plant.wind_force=uniform(0,0)").unwrap()],
        };
        let sim = SimOptions {
            record_every: 0,
            ..SimOptions::default()
        };
        let opts = |chunk| SweepOptions {
            simulate: Some(sim.clone()),
            chunk,
            monte_carlo: Some(mc.clone()),
        };
        let rows = |axes: &[Axis], chunk| {
            let mut rows = Vec::new();
            sweep::<()>(&base, axes, &opts(chunk), 0, |r| {
                rows.push(r);
                Ok(())
            })
            .unwrap();
            rows
        };
        let swing = |r: &Row| r.metrics.as_ref().unwrap().max_payload_swing_deg;
        let a = rows(&[], 4096);
        assert_eq!(a.len(), 3);
        assert!(swing(&a[0]) != swing(&a[1]) && swing(&a[1]) != swing(&a[2]));
        let seeds: Vec<u64> = (0..3).map(|i| mc.plant_seed(i)).collect();
        assert!(seeds[0] != seeds[1] && seeds.iter().all(|s| *s < 1 << 53));
        let p = crate::plan(&base).unwrap();
        for (i, r) in a.iter().enumerate() {
            let mut s = base.clone();
            s.plant.seed = seeds[i];
            let m = simulate(&s, &p, &sim).unwrap().metrics;
            assert_eq!(r.metrics.as_ref(), Some(&m), "sample {i}");
        }
        let b = rows(&[], 1);
        assert_eq!(
            a.iter().map(|r| r.csv(true)).collect::<Vec<_>>(),
            b.iter().map(|r| r.csv(true)).collect::<Vec<_>>()
        );
        // A `plant.seed` axis is used as given: the samples of one seed share its record.
        let axes = [Axis::list("plant.seed", vec![5.0, 6.0])];
        let c = rows(&axes, 4096);
        assert_eq!(c.len(), 6);
        assert!(swing(&c[0]) == swing(&c[1]) && swing(&c[1]) == swing(&c[2]));
        assert!(swing(&c[0]) != swing(&c[3]));
        let mut s = base.clone();
        s.plant.seed = 5;
        let m = simulate(&s, &p, &sim).unwrap().metrics;
        assert_eq!(c[0].metrics.as_ref(), Some(&m));
    }
}
