//! Plan files: a [`Plan`] and the [`Scenario`] it was planned for, as versioned JSON that
//! reads back to the same plan bit for bit.
//!
//! A plan is its flat outputs in normalized time (X(τ) and Y(τ), τ = t/T*) plus T* and
//! the search's report; everything else (states, forces, the reference a controller
//! tracks) follows from them and the crane's parameters, which come from the scenario.
//! The file therefore holds the scenario, T* and the profiles' defining numbers: the
//! smoothstep's k and the travel of a polynomial X, the degree, knots and coefficients of
//! a B-spline, and the moves (τa, τb, ya, yb) of a piecewise hoist. Reading rebuilds the
//! profiles through their constructors, which recompute every derived table the same
//! way, so a read plan evaluates exactly as the written one. Floats are written in
//! shortest round-trip form and parsed exactly (serde_json's `float_roundtrip`).
//!
//! ```json
//! {"format": "dpcrane-plan", "version": 1, "scenario": {…}, "plan": {…}}
//! ```
//!
//! A file of another format or version, unknown or repeated keys, or a plan that does not fit its
//! scenario (X not from the task's start to its target, the hoist not at the task's
//! depth, a usage of an unknown limit, a non-finite number) is refused with
//! [`Error::PlanFile`] naming the key and the rule.

use std::collections::BTreeMap;

use serde::{Deserialize, Serialize};

use crate::basis::bspline::{BSplineBasis, BSplineCurve};
use crate::basis::smoothstep::{Smoothstep, MAX_K};
use crate::constraints::{FlatProfile, X2Profile};
use crate::dynamics::Params;
use crate::hoist::HoistProfile;
use crate::plan::{Crossing, Plan, RobustReport, StartMethod};
use crate::quantity::{ConstraintKind, Usage};
use crate::scenario::io::{strict_json, StrictJsonError};
use crate::scenario::{Method, Scenario};
use crate::{Error, Result};

/// The `format` of a plan file.
pub const FORMAT: &str = "dpcrane-plan";
/// The plan-file version this code writes and reads.
pub const VERSION: u64 = 1;
/// The largest plan file read, bytes (a plan of the finest basis is a few hundred kB).
pub const MAX_PLAN_FILE_BYTES: usize = 64 << 20;

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct File {
    format: String,
    version: u64,
    scenario: serde_json::Value,
    plan: PlanData,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct PlanData {
    method: String,
    transport_time: f64,
    obstacle_time: Option<f64>,
    crossings: Vec<CrossingData>,
    usage: BTreeMap<String, Option<f64>>,
    active_constraint: String,
    feasibility_checks: usize,
    /// Absent in files written before the field existed: 0.
    #[serde(default)]
    solves: usize,
    /// Absent in files written before the field existed, and null: none.
    #[serde(default)]
    start_method: Option<String>,
    infeasible_below: f64,
    bracket_contains_optimum: bool,
    x2: X2Data,
    y2: HoistData,
    /// Robust planning's report; absent for a plan without one (and in files written
    /// before it existed).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    robust: Option<RobustReport>,
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct CrossingData {
    entry_time: f64,
    exit_time: f64,
}

#[derive(Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
enum X2Data {
    /// x2 = start + distance · s_k(τ) (eqs 41–43).
    Polynomial { start: f64, distance: f64, k: usize },
    /// x2 = start + a clamped B-spline in τ.
    Spline { start: f64, curve: CurveData },
}

#[derive(Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
enum HoistData {
    /// Holds joined by smoothstep moves `[τa, τb, ya, yb]`.
    Piecewise {
        depth: f64,
        k: usize,
        moves: Vec<[f64; 4]>,
    },
    /// A clamped B-spline y2(τ) (absolute depth, m).
    Spline { depth: f64, curve: CurveData },
}

#[derive(Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct CurveData {
    degree: usize,
    knots: Vec<f64>,
    coefficients: Vec<f64>,
}

fn bad(message: impl Into<String>) -> Error {
    Error::PlanFile(message.into())
}

impl CurveData {
    fn of(c: &BSplineCurve) -> Self {
        Self {
            degree: c.degree(),
            knots: c.basis().knots().to_vec(),
            coefficients: c.coefficients().to_vec(),
        }
    }

    fn curve(&self, key: &str) -> Result<BSplineCurve> {
        finite(&format!("{key}.knots"), &self.knots)?;
        finite(&format!("{key}.coefficients"), &self.coefficients)?;
        let basis = BSplineBasis::with_knots(self.degree, self.knots.clone())
            .map_err(|e| bad(format!("plan.{key}: {e}")))?;
        BSplineCurve::new(basis, self.coefficients.clone())
            .map_err(|e| bad(format!("plan.{key}: {e}")))
    }
}

fn finite(key: &str, values: &[f64]) -> Result<()> {
    match values.iter().position(|v| !v.is_finite()) {
        Some(i) => Err(bad(format!("plan.{key}[{i}]: must be a finite number"))),
        None => Ok(()),
    }
}

fn smoothstep_k(key: &str, k: usize) -> Result<usize> {
    if (1..=MAX_K).contains(&k) {
        Ok(k)
    } else {
        Err(bad(format!("plan.{key} = {k}: must be in 1..={MAX_K}")))
    }
}

/// The plan file of `plan`, planned for `scenario` (pretty JSON, ending in a newline).
pub fn to_json(plan: &Plan, scenario: &Scenario) -> String {
    let x2 = match &plan.profile.x2 {
        X2Profile::Polynomial {
            start,
            distance,
            basis,
        } => X2Data::Polynomial {
            start: *start,
            distance: *distance,
            k: basis.k(),
        },
        X2Profile::Spline { start, curve } => X2Data::Spline {
            start: *start,
            curve: CurveData::of(curve),
        },
    };
    let y = &plan.profile.y2;
    let y2 = match (y.piecewise_parts(), y.as_spline()) {
        (Some((moves, k)), _) => HoistData::Piecewise {
            depth: y.depth(),
            k,
            moves,
        },
        (None, Some(curve)) => HoistData::Spline {
            depth: y.depth(),
            curve: CurveData::of(curve),
        },
        (None, None) => unreachable!("a hoist profile is piecewise or a spline"),
    };
    let file = File {
        format: FORMAT.into(),
        version: VERSION,
        scenario: serde_json::to_value(scenario).expect("a scenario always serializes"),
        plan: PlanData {
            method: plan.method.name().into(),
            transport_time: plan.transport_time,
            obstacle_time: plan.obstacle_time,
            crossings: plan
                .crossings
                .iter()
                .map(|c| CrossingData {
                    entry_time: c.entry_time,
                    exit_time: c.exit_time,
                })
                .collect(),
            usage: ConstraintKind::ALL
                .iter()
                .map(|&k| (k.name().to_string(), plan.usage.try_get(k)))
                .collect(),
            active_constraint: plan.active_constraint.name().into(),
            feasibility_checks: plan.feasibility_checks,
            solves: plan.solves,
            start_method: plan.start_method.map(|m| m.name().to_string()),
            infeasible_below: plan.infeasible_below,
            bracket_contains_optimum: plan.bracket_contains_optimum,
            x2,
            y2,
            robust: plan.robust.clone(),
        },
    };
    let mut text = serde_json::to_string_pretty(&file).expect("a plan always serializes");
    text.push('\n');
    text
}

/// Reads a plan file ([`to_json`]): the plan and the scenario it was planned for. The
/// scenario is validated as any scenario is; the plan must fit it (module docs).
pub fn from_json(text: &str) -> Result<(Plan, Scenario)> {
    if text.len() > MAX_PLAN_FILE_BYTES {
        return Err(bad(format!(
            "{} bytes: more than the {MAX_PLAN_FILE_BYTES} bytes a plan file may have",
            text.len()
        )));
    }
    // A key given twice is refused (as in a scenario's JSON), not read as its last value.
    let value = strict_json(text).map_err(|e| match e {
        StrictJsonError::Syntax(m) => bad(format!("not JSON: {m}")),
        StrictJsonError::Repeated(m) => bad(m),
    })?;
    // Format and version first: a newer file gets that message, not a field's.
    match value.get("format").and_then(|f| f.as_str()) {
        Some(FORMAT) => {}
        Some(other) => {
            return Err(bad(format!(
                "format = {}: must be \"{FORMAT}\"",
                crate::text::echo(other)
            )))
        }
        None => {
            return Err(bad(format!(
                "format: missing (a plan file has \"format\": \"{FORMAT}\")"
            )))
        }
    }
    match value.get("version").and_then(|v| v.as_u64()) {
        Some(VERSION) => {}
        Some(v) => {
            return Err(bad(format!(
                "version = {v}: must be {VERSION} (the plan-file version this dpcrane reads)"
            )))
        }
        None => {
            return Err(bad(format!(
                "version: missing or not an integer (must be {VERSION})"
            )))
        }
    }
    let file: File = serde_path_to_error::deserialize(value)
        .map_err(|e| bad(format!("`{}`: {}", e.path(), e.inner())))?;
    let scenario_text = serde_json::to_string(&file.scenario).expect("a JSON value serializes");
    let scenario = Scenario::from_json_str(&scenario_text)?;
    scenario.validate()?;
    let plan = build(file.plan, &scenario)?;
    verify(&plan, &scenario)?;
    Ok((plan, scenario))
}

/// Relative difference between a file's usage and the dense check's beyond which the
/// file does not describe its plan.
pub const USAGE_TOLERANCE: f64 = 1e-9;

/// The dense checks of `plan` on `s` that the planners certify with: the single
/// pendulum's check, or the polished dense check ([`crate::search::dense_check`]) on the
/// scenario's grid and, for the optimal planner, also on its certification grids (the
/// file's usage must be that of one of them), polished and as sampled.
fn dense_checks(plan: &Plan, s: &Scenario) -> Vec<crate::constraints::Check> {
    use crate::constraints::{Grid, GridSpec};
    let t = plan.transport_time;
    let spec = GridSpec::from_scenario(s);
    if s.crane.model == crate::scenario::CraneModel::Single {
        return vec![crate::single::SingleGrid::new(plan.profile.clone(), &spec).check(t)];
    }
    let grid = Grid::new(plan.profile.clone(), &spec);
    let mut checks = vec![crate::search::dense_check(&grid, t, &s.search)];
    if plan.method == Method::Optimal {
        let o = &s.planner.optimal;
        let mut sizes = vec![
            s.search.grid_points,
            (o.lp_grid_points - 1) * o.certification_factor + 1,
            (o.hoist_grid_points - 1) * o.certification_factor + 1,
        ];
        sizes.retain(|&n| n >= s.search.grid_points);
        sizes.sort_unstable();
        sizes.dedup();
        for n in sizes {
            if n == s.search.grid_points {
                checks.push(grid.check(t));
                continue;
            }
            let mut fine = s.clone();
            fine.search.grid_points = n;
            let grid = Grid::new(plan.profile.clone(), &GridSpec::from_scenario(&fine));
            checks.push(grid.check(t));
            checks.push(crate::search::dense_check(&grid, t, &fine.search));
        }
    }
    checks
}

/// Re-checks a read plan against its scenario as the planner certified it: its usage is
/// the dense check's (to [`USAGE_TOLERANCE`] relative) and within every limit, and the
/// payload keeps the obstacle clearance and never hangs below the task's depth.
fn verify(plan: &Plan, s: &Scenario) -> Result<()> {
    use crate::error::format_value as v;
    let checks = dense_checks(plan, s);
    let first = &checks[0];
    if let Some(tau) = first.singular_at {
        return Err(bad(format!(
            "plan: the dense check finds the maps singular at t/T = {} (ÿ2 ≥ g): the plan is not one of this scenario",
            v(tau)
        )));
    }
    let close = |a: f64, b: f64| a == b || (a - b).abs() <= USAGE_TOLERANCE * a.abs().max(b.abs());
    for q in ConstraintKind::ALL {
        let stated = plan.usage.try_get(q);
        let found: Vec<Option<f64>> = checks.iter().map(|c| c.usage.try_get(q)).collect();
        let name = q.name();
        match (stated, found[0]) {
            (None, None) => continue,
            (Some(u), None) => {
                return Err(bad(format!(
                    "plan.usage.{name} = {}: the scenario sets no limit {name} (usage null)",
                    v(u)
                )))
            }
            (None, Some(r)) => {
                return Err(bad(format!(
                    "plan.usage.{name} = null: the scenario limits {name}, and the dense check finds usage {}",
                    v(r)
                )))
            }
            (Some(u), Some(r)) => {
                let worst = found.iter().flatten().fold(r, |a, &b| a.max(b));
                // NaN (never within a limit) is refused too.
                if worst.is_nan() || worst > 1.0 + USAGE_TOLERANCE {
                    return Err(bad(format!(
                        "plan.usage.{name} = {}: the dense check finds usage {} on this scenario, above the limit (1): the plan breaks limits.{name}",
                        v(u),
                        v(worst)
                    )));
                }
                if !found.iter().flatten().any(|&r| close(u, r)) {
                    return Err(bad(format!(
                        "plan.usage.{name} = {}: the dense check finds {} (more than {} relative apart): the file's usage is not its plan's",
                        v(u),
                        v(r),
                        v(USAGE_TOLERANCE)
                    )));
                }
            }
        }
    }
    summary(plan, s)?;
    clearance(plan, s)
}

/// The file's summary fields agree with its plan: the active constraint is the largest
/// usage, the crossings (and `obstacle_time`, the first entry) are the profile's, and
/// `infeasible_below` lies in [0, T].
fn summary(plan: &Plan, s: &Scenario) -> Result<()> {
    use crate::error::format_value as v;
    let active = plan.usage.active();
    if plan.active_constraint != active {
        return Err(bad(format!(
            "plan.active_constraint = {}: the largest usage is {}'s",
            plan.active_constraint.name(),
            active.name()
        )));
    }
    let t = plan.transport_time;
    if !(0.0..=t).contains(&plan.infeasible_below) {
        return Err(bad(format!(
            "plan.infeasible_below = {}: must be in [0, transport_time = {}]",
            v(plan.infeasible_below),
            v(t)
        )));
    }
    let want = crate::plan::crossings_of(s, &plan.profile.x2, t);
    let close = |a: f64, b: f64| (a - b).abs() <= USAGE_TOLERANCE * t;
    if want.len() != plan.crossings.len() {
        return Err(bad(format!(
            "plan.crossings: {} crossings, but the scenario's obstacles give {}",
            plan.crossings.len(),
            want.len()
        )));
    }
    for (i, (c, w)) in plan.crossings.iter().zip(&want).enumerate() {
        if !close(c.entry_time, w.entry_time) || !close(c.exit_time, w.exit_time) {
            return Err(bad(format!(
                "plan.crossings[{i}] = ({}, {}) s: the plan crosses at ({}, {}) s",
                v(c.entry_time),
                v(c.exit_time),
                v(w.entry_time),
                v(w.exit_time)
            )));
        }
    }
    let first = want.first().map(|c| c.entry_time);
    let same = match (plan.obstacle_time, first) {
        (None, None) => true,
        (Some(a), Some(b)) => close(a, b),
        _ => false,
    };
    if !same {
        let shown = |x: Option<f64>| x.map_or("null".to_string(), |x| format!("{} s", v(x)));
        return Err(bad(format!(
            "plan.obstacle_time = {}: the plan first reaches an obstacle at {}",
            shown(plan.obstacle_time),
            shown(first)
        )));
    }
    Ok(())
}

/// The payload over each obstacle span at or above its level (`task.payload_half_height`
/// plus `task.clearance` above the top), and nowhere below the task's depth (the rope
/// never longer than at rest), sampled on the check's grid with each edge crossing
/// located.
fn clearance(plan: &Plan, s: &Scenario) -> Result<()> {
    let p = &plan.profile;
    let n = s.search.grid_points.max(3);
    let at = |tau: f64| {
        let (x, y) = p.jets::<1>(tau, true);
        (x.value(), y.value())
    };
    let depth = s.task.depth;
    let tol = |level: f64| 1e-9 * (1.0 + level.abs());
    let samples: Vec<(f64, f64, f64)> = (0..n)
        .map(|i| {
            let tau = i as f64 / (n - 1) as f64;
            let (x, y) = at(tau);
            (tau, x, y)
        })
        .collect();
    for &(tau, _, y) in &samples {
        if y > depth + tol(depth) {
            return Err(bad(format!(
                "plan: the payload is at depth {} m at t/T = {}, below the task's depth {} m (a rope longer than at rest)",
                y,
                crate::error::format_rounded(tau, 6),
                depth
            )));
        }
    }
    for (k, sp) in s.obstacle_spans().iter().enumerate() {
        let (lo, hi) = (sp.entry.min(sp.exit), sp.entry.max(sp.exit));
        let mut over: Vec<f64> = samples
            .iter()
            .filter(|&&(_, x, _)| (lo..=hi).contains(&x))
            .map(|&(tau, _, _)| tau)
            .collect();
        // Where x2 crosses an edge between two samples: the crossing, by bisection.
        for w in samples.windows(2) {
            let ((ta, xa, _), (tb, xb, _)) = (w[0], w[1]);
            for edge in [lo, hi] {
                if (xa - edge) * (xb - edge) < 0.0 || xb == edge {
                    let (mut a, mut b) = (ta, tb);
                    for _ in 0..100 {
                        let m = 0.5 * (a + b);
                        if m <= a || m >= b {
                            break;
                        }
                        if (at(m).0 - edge) * (xa - edge) > 0.0 {
                            a = m;
                        } else {
                            b = m;
                        }
                    }
                    over.extend([a, b]);
                }
            }
        }
        for tau in over {
            let (x, y) = at(tau);
            if (lo - tol(lo)..=hi + tol(hi)).contains(&x) && y > sp.level + tol(sp.level) {
                return Err(bad(format!(
                    "plan: over obstacle {} (x2 = {} m at t/T = {}) the payload is at depth {} m, {} m below the {} m it must keep (obstacle top {} m): the plan breaks the obstacle clearance",
                    k + 1,
                    crate::error::format_rounded(x, 6),
                    crate::error::format_rounded(tau, 6),
                    crate::error::format_rounded(y, 9),
                    // The excess itself: the two depths may agree in every digit shown.
                    crate::error::format_rounded(y - sp.level, 3),
                    crate::error::format_rounded(sp.level, 9),
                    sp.top
                )));
            }
        }
    }
    Ok(())
}

fn build(d: PlanData, s: &Scenario) -> Result<Plan> {
    let method: Method = d
        .method
        .parse()
        .map_err(|e| bad(format!("plan.method: {e}")))?;
    let active_constraint: ConstraintKind = d
        .active_constraint
        .parse()
        .map_err(|e| bad(format!("plan.active_constraint: {e}")))?;
    let start_method = match &d.start_method {
        None => None,
        Some(name) => Some(StartMethod::from_name(name).ok_or_else(|| {
            bad(format!(
                "plan.start_method: {name:?} is not one of {}",
                StartMethod::ALL.map(StartMethod::name).join(", ")
            ))
        })?),
    };
    if let Some(r) = &d.robust {
        robust_report(r)?;
    }
    let t = d.transport_time;
    if !(t.is_finite() && t > 0.0) {
        return Err(bad(format!(
            "plan.transport_time = {}: must be a finite number > 0",
            crate::error::format_value(t)
        )));
    }
    if let Some(ts) = d.obstacle_time {
        if !(ts.is_finite() && (0.0..=t).contains(&ts)) {
            return Err(bad(format!(
                "plan.obstacle_time = {}: must be in [0, transport_time]",
                crate::error::format_value(ts)
            )));
        }
    }
    let mut usage = Usage::default();
    for (name, v) in &d.usage {
        let k: ConstraintKind = name.parse().map_err(|e| bad(format!("plan.usage: {e}")))?;
        if let Some(u) = v {
            if !(u.is_finite() || *u == f64::INFINITY) || *u < 0.0 {
                return Err(bad(format!(
                    "plan.usage.{name} = {}: must be >= 0 or null",
                    crate::error::format_value(*u)
                )));
            }
        }
        usage.set(k, *v);
    }
    let mut times = vec![t, d.infeasible_below];
    for c in &d.crossings {
        times.extend([c.entry_time, c.exit_time]);
    }
    finite("crossings/infeasible_below", &times)?;
    for (i, c) in d.crossings.iter().enumerate() {
        if !(0.0 <= c.entry_time && c.entry_time <= c.exit_time && c.exit_time <= t) {
            return Err(bad(format!(
                "plan.crossings[{i}]: entry {} s and exit {} s must satisfy 0 <= entry <= exit <= transport_time",
                c.entry_time, c.exit_time
            )));
        }
    }
    if method != s.planner.method {
        return Err(bad(format!(
            "plan.method = {}: the scenario's planner.method is {}",
            method.name(),
            s.planner.method.name()
        )));
    }
    if let Some(duration) = s.planner.duration {
        if duration != t {
            return Err(bad(format!(
                "plan.transport_time = {t}: the scenario's planner.duration is {duration}"
            )));
        }
    }

    let x2 = match d.x2 {
        X2Data::Polynomial { start, distance, k } => {
            finite("x2", &[start, distance])?;
            X2Profile::Polynomial {
                start,
                distance,
                basis: Smoothstep::new(smoothstep_k("x2.k", k)?),
            }
        }
        X2Data::Spline { start, curve } => {
            finite("x2.start", &[start])?;
            X2Profile::Spline {
                start,
                curve: curve.curve("x2.curve")?,
            }
        }
    };
    let y2 = match d.y2 {
        HoistData::Piecewise { depth, k, moves } => {
            finite("y2.depth", &[depth])?;
            for (i, m) in moves.iter().enumerate() {
                finite(&format!("y2.moves[{i}]"), m)?;
                if !(0.0 <= m[0] && m[0] < m[1] && m[1] <= 1.0) {
                    return Err(bad(format!(
                        "plan.y2.moves[{i}]: its τ interval [{}, {}] must satisfy 0 <= τa < τb <= 1",
                        m[0], m[1]
                    )));
                }
            }
            HoistProfile::from_piecewise_parts(depth, &moves, smoothstep_k("y2.k", k)?)
        }
        HoistData::Spline { depth, curve } => {
            finite("y2.depth", &[depth])?;
            HoistProfile::spline(depth, curve.curve("y2.curve")?).ok_or_else(|| {
                bad(format!(
                    "plan.y2.curve.degree: must be >= {}",
                    crate::hoist::MIN_SPLINE_DEGREE
                ))
            })?
        }
    };
    let profile = FlatProfile { x2, y2 };

    // The plan must be a plan of this scenario's task: X from start to target, Y at the
    // resting depth at both ends.
    let task = &s.task;
    let scale = 1.0 + task.start.abs().max(task.target.abs());
    let tol = 1e-9 * scale;
    let (x0, y0) = profile.jets::<1>(0.0, true);
    let (x1, y1) = profile.jets::<1>(1.0, false);
    let ends = [
        ("x2 at τ = 0", x0.value(), task.start),
        ("x2 at τ = 1", x1.value(), task.target),
        ("y2 at τ = 0", y0.value(), task.depth),
        ("y2 at τ = 1", y1.value(), task.depth),
    ];
    for (what, got, want) in ends {
        if (got - want).abs() > tol {
            return Err(bad(format!(
                "plan: {what} is {got}, but the scenario's task needs {want}: the plan is not for this scenario"
            )));
        }
    }
    Ok(Plan {
        method,
        transport_time: t,
        obstacle_time: d.obstacle_time,
        crossings: d
            .crossings
            .iter()
            .map(|c| Crossing {
                entry_time: c.entry_time,
                exit_time: c.exit_time,
            })
            .collect(),
        usage,
        active_constraint,
        feasibility_checks: d.feasibility_checks,
        solves: d.solves,
        start_method,
        infeasible_below: d.infeasible_below,
        bracket_contains_optimum: d.bracket_contains_optimum,
        profile,
        params: Params::from(&s.crane),
        robust: d.robust,
    })
}

/// A file's robust report holds numbers a report can have: the residual and the bound
/// ≥ 0 (JSON numbers are finite; the worst model is any crane's values, a single
/// pendulum's hook mass unused).
fn robust_report(r: &RobustReport) -> Result<()> {
    use crate::error::format_value as v;
    let checks = [("residual_deg", r.residual_deg), ("bound_deg", r.bound_deg)];
    match checks.iter().find(|(_, x)| !(x.is_finite() && *x >= 0.0)) {
        Some((key, x)) => Err(bad(format!(
            "plan.robust.{key} = {}: must be finite and >= 0",
            v(*x)
        ))),
        None => Ok(()),
    }
}
