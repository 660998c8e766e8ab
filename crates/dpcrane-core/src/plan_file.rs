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
//! A file of another format or version, unknown keys, or a plan that does not fit its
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
use crate::plan::{Crossing, Plan};
use crate::quantity::{ConstraintKind, Usage};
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
    infeasible_below: f64,
    bracket_contains_optimum: bool,
    x2: X2Data,
    y2: HoistData,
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
            infeasible_below: plan.infeasible_below,
            bracket_contains_optimum: plan.bracket_contains_optimum,
            x2,
            y2,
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
    let value: serde_json::Value =
        serde_json::from_str(text).map_err(|e| bad(format!("not JSON: {e}")))?;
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
    Ok((plan, scenario))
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
        infeasible_below: d.infeasible_below,
        bracket_contains_optimum: d.bracket_contains_optimum,
        profile,
        params: Params::from(&s.crane),
    })
}
