//! The one column schema of a sweep (the CLI's CSV, the Python binding's arrays and
//! `dpcrane.distributed`): a row, its status, its typed cells, the columns and header, and
//! the CSV writer.

use crate::constraints::ConstraintKind;
use crate::plan::PlanReport;
use crate::sample::MonteCarlo;
use crate::simulate::{Metrics, METRIC_COLUMNS};

use super::Axis;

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
    ///
    /// [`point_of`]: super::point_of
    pub index: usize,
    /// The axis values of the point.
    pub values: Vec<f64>,
    /// The sample index (with a Monte Carlo).
    pub sample: Option<usize>,
    /// The sampled values, in key order (empty without a Monte Carlo).
    pub sampled: Vec<f64>,
    /// Whether the simulated run kept every limit ([`within_limits`]; `None` when not
    /// simulated).
    ///
    /// [`within_limits`]: crate::sample::within_limits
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
///
/// [`within_limits`]: crate::sample::within_limits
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
