//! Running a sweep: one point (its scenario, its plan and simulation), runs of points that
//! share one plan, and the chunked parallel loop that hands rows on in index order.

use std::sync::atomic::{AtomicBool, Ordering};

use rayon::prelude::*;

use crate::constraints::Grid;
use crate::error::Error;
use crate::plan::Plan;
use crate::sample::{within_limits, MonteCarlo};
use crate::scenario::{Method, Scenario};
use crate::simulate::{simulate, SimOptions};

use super::{point_of, point_values, total_points, Axis, Row, Status};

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
pub(super) fn point_paths<'a>(axes: &'a [Axis], mc: Option<&'a MonteCarlo>) -> Vec<&'a str> {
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
    // The grid is reused by the nominal polynomial planner; robust planning goes
    // through the one entry point.
    let planned = crate::cancel::guarded(|| match s.planner.method {
        Method::Polynomial if s.planner.robust.is_none() => {
            crate::plan::plan_polynomial_reusing(s, grid)
        }
        _ => crate::plan(s),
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
