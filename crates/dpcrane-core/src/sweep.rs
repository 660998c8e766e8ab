//! Parameter sweeps: the cartesian product of axes, planned (and optionally simulated) in
//! parallel, delivered as rows in a deterministic order.
//!
//! Point `i` of axes with lengths n₀…n_{k−1} takes value index (i / Π_{j>a} n_j) mod n_a on
//! axis a (the last axis varies fastest). Points are processed in chunks: each chunk is
//! computed in parallel (rayon) and handed to the sink in order, so memory stays bounded
//! by one chunk whatever the sweep size, and a sink that writes rows as they come keeps
//! every finished row if the process dies.

use rayon::prelude::*;

use crate::constraints::{ConstraintKind, Grid};
use crate::error::{Error, Result, Violation};
use crate::plan::PlanReport;
use crate::scenario::{Method, Scenario};
use crate::simulate::{simulate, Metrics, SimOptions, METRIC_COLUMNS};

/// One sweep axis: a scenario field path and its values.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// Dotted scenario path, e.g. `crane.payload_mass`.
    pub path: String,
    /// Values, in order.
    pub values: Vec<f64>,
}

impl Axis {
    /// Parses `KEY=START:STOP:COUNT` (COUNT evenly spaced values, both ends included) or
    /// `KEY=V1,V2,...`.
    pub fn parse(spec: &str) -> Result<Self> {
        let bad = |rule: &str| {
            Error::Invalid(vec![Violation {
                field: "vary".into(),
                value: spec.to_string(),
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
                .map_err(|_| bad(&format!("`{}` is not a number", t.trim())))?;
            if v.is_finite() {
                Ok(v)
            } else {
                Err(bad(&format!("`{}` is not finite", t.trim())))
            }
        };
        let values = if rest.contains(':') {
            let parts: Vec<&str> = rest.split(':').collect();
            if parts.len() != 3 {
                return Err(bad("a range must be START:STOP:COUNT"));
            }
            let (a, b) = (num(parts[0])?, num(parts[1])?);
            let n: usize = parts[2].trim().parse().map_err(|_| {
                bad(&format!(
                    "COUNT `{}` is not a positive integer",
                    parts[2].trim()
                ))
            })?;
            if n == 0 {
                return Err(bad("COUNT must be >= 1"));
            }
            if n == 1 {
                vec![a]
            } else {
                (0..n)
                    .map(|i| a + (b - a) * i as f64 / (n - 1) as f64)
                    .collect()
            }
        } else {
            rest.split(',').map(num).collect::<Result<Vec<f64>>>()?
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
    /// Index of the point in the cartesian product.
    pub index: usize,
    /// The axis values of the point.
    pub values: Vec<f64>,
    /// Outcome.
    pub status: Status,
    /// Error message (empty when ok).
    pub error: String,
    /// Plan summary (when planned).
    pub plan: Option<PlanReport>,
    /// Simulation metrics (when simulated).
    pub metrics: Option<Metrics>,
}

/// Sweep options. Defaults: no simulation, chunks of 4096 points.
#[derive(Debug, Clone)]
pub struct SweepOptions {
    /// Simulate each planned point with these options (metrics only).
    pub simulate: Option<SimOptions>,
    /// Points per parallel chunk (bounds memory).
    pub chunk: usize,
}

impl Default for SweepOptions {
    fn default() -> Self {
        Self {
            simulate: None,
            chunk: 4096,
        }
    }
}

/// The plan columns of a row, after the axis values, `status` and `error`.
pub fn plan_columns() -> Vec<String> {
    let mut c: Vec<String> = [
        "transport_time",
        "obstacle_time",
        "active_constraint",
        "feasibility_checks",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    for k in ConstraintKind::ALL {
        c.push(format!("usage_{}", k.name()));
    }
    c
}

/// Full header of a sweep: axis paths, `status`, `error`, plan columns and (with
/// simulation) the metric columns.
pub fn header(axes: &[Axis], simulate: bool) -> Vec<String> {
    let mut h: Vec<String> = axes.iter().map(|a| a.path.clone()).collect();
    h.push("status".into());
    h.push("error".into());
    h.extend(plan_columns());
    if simulate {
        h.extend(METRIC_COLUMNS.iter().map(|s| s.to_string()));
    }
    h
}

fn fmt_opt(v: Option<f64>) -> String {
    v.map(crate::error::format_value).unwrap_or_default()
}

impl Row {
    /// The row as text fields matching [`header`] (empty fields for missing values).
    pub fn fields(&self, simulate: bool) -> Vec<String> {
        let mut f: Vec<String> = self
            .values
            .iter()
            .map(|&v| crate::error::format_value(v))
            .collect();
        f.push(self.status.name().into());
        f.push(self.error.clone());
        match &self.plan {
            Some(p) => {
                f.push(crate::error::format_value(p.transport_time));
                f.push(fmt_opt(p.obstacle_time));
                f.push(p.active_constraint.into());
                f.push(format!("{}", p.feasibility_checks));
                for k in ConstraintKind::ALL {
                    f.push(fmt_opt(p.usage.try_get(k)));
                }
            }
            None => f.extend(std::iter::repeat_n(
                String::new(),
                4 + ConstraintKind::ALL.len(),
            )),
        }
        if simulate {
            match &self.metrics {
                Some(m) => f.extend(m.values().iter().map(|v| fmt_opt(*v))),
                None => f.extend(std::iter::repeat_n(String::new(), METRIC_COLUMNS.len())),
            }
        }
        f
    }
}

/// Number of points of the cartesian product (saturating).
pub fn point_count(axes: &[Axis]) -> usize {
    axes.iter()
        .fold(1usize, |a, x| a.saturating_mul(x.values.len()))
}

/// The axis values of point `index`.
pub fn point_values(axes: &[Axis], index: usize) -> Vec<f64> {
    let mut rem = index;
    let mut out = vec![0.0; axes.len()];
    for (a, axis) in axes.iter().enumerate().rev() {
        let n = axis.values.len();
        out[a] = axis.values[rem % n];
        rem /= n;
    }
    out
}

/// Checks that every axis names a numeric scenario field (before any point runs).
pub fn validate_axes(base: &Scenario, axes: &[Axis]) -> Result<()> {
    for axis in axes {
        let Some(&first) = axis.values.first() else {
            return Err(Error::Invalid(vec![Violation {
                field: "vary".into(),
                value: axis.path.clone(),
                rule: "an axis needs at least one value".into(),
            }]));
        };
        let mut s = base.clone();
        s.set_number(&axis.path, first)?;
    }
    Ok(())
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
    let values = point_values(axes, index);
    let mut s = base.clone();
    let mut row = Row {
        index,
        values,
        status: Status::Ok,
        error: String::new(),
        plan: None,
        metrics: None,
    };
    for (axis, v) in axes.iter().zip(row.values.iter()) {
        if let Err(e) = s.set_number(&axis.path, *v) {
            row.status = Status::Invalid;
            row.error = e.to_string();
            return row;
        }
    }
    let planned = match s.planner.method {
        Method::Polynomial => crate::plan::plan_polynomial_reusing(&s, grid),
        Method::Optimal => crate::plan(&s),
    };
    match planned {
        Err(e) => {
            row.status = if e.is_infeasible() {
                Status::Infeasible
            } else {
                Status::Invalid
            };
            row.error = e.to_string();
        }
        Ok(p) => {
            row.plan = Some(p.report());
            if let Some(sim) = &opts.simulate {
                let o = SimOptions {
                    record_every: 0,
                    ..sim.clone()
                };
                match simulate(&s, &p, &o) {
                    Ok(r) => row.metrics = Some(r.metrics),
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
    }
    row
}

thread_local! {
    /// The last grid of this worker thread (see [`run_point_reusing`]).
    static WORKER_GRID: std::cell::RefCell<Option<Grid>> = const { std::cell::RefCell::new(None) };
}

/// Runs points `start..` of the sweep in parallel chunks on the current rayon pool and
/// hands each row to `sink` in index order. `sink` may stop the sweep by returning an
/// error (which is passed through). Returns the number of rows delivered.
pub fn sweep<E>(
    base: &Scenario,
    axes: &[Axis],
    opts: &SweepOptions,
    start: usize,
    mut sink: impl FnMut(Row) -> std::result::Result<(), E>,
) -> std::result::Result<usize, E> {
    let total = point_count(axes);
    let chunk = opts.chunk.max(1);
    let mut next = start.min(total);
    let mut delivered = 0;
    while next < total {
        let end = (next + chunk).min(total);
        let rows: Vec<Row> = (next..end)
            .into_par_iter()
            .map(|i| {
                WORKER_GRID.with(|g| match g.try_borrow_mut() {
                    Ok(mut grid) => run_point_reusing(base, axes, i, opts, &mut grid),
                    // Not reached (no re-entry), but never panic on it: plan afresh.
                    Err(_) => run_point(base, axes, i, opts),
                })
            })
            .collect();
        for r in rows {
            sink(r)?;
            delivered += 1;
        }
        next = end;
    }
    Ok(delivered)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axes_parse_ranges_and_lists() {
        let a = Axis::parse("crane.payload_mass=1:5:5").unwrap();
        assert_eq!(a.values, vec![1.0, 2.0, 3.0, 4.0, 5.0]);
        let b = Axis::parse("limits.payload_swing_deg=1.5, 2,3").unwrap();
        assert_eq!(b.values, vec![1.5, 2.0, 3.0]);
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
            Axis {
                path: "a".into(),
                values: vec![1.0, 2.0],
            },
            Axis {
                path: "b".into(),
                values: vec![10.0, 20.0, 30.0],
            },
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
            assert_eq!(r.fields(false), fresh.fields(false), "point {}", r.index);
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
        assert!(rows.iter().all(|r| r.fields(false).len() == h.len()));
    }
}
