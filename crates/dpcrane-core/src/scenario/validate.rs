//! Validation: [`Scenario::violations`] checks each field's own rule (in [`FIELDS`]
//! order) and, after the last field they read, the rules that relate fields — one
//! function per section, called in file order, so the list of violations (and so the
//! first one) is the same for every entry point.

use super::fields::{Field, FIELDS, MIN_TRANSPORT_TIME, MIN_TRANSPORT_TIME_RULE};
use super::{
    CraneModel, Method, OptimalOptions, Scenario, GRID_POINT_BYTES, MAX_COEFFICIENTS,
    MAX_GRID_POINTS, MIN_GRID_POINTS, MIN_JERK_HOIST_ORDER, MIN_SINGLE_HOIST_JERK_ORDER,
    MIN_SINGLE_HOIST_ORDER, SINGLE_UNUSED_FIELDS,
};
use crate::error::{format_value, Error, Result, Violation};
use crate::obstacle::obstacle_violations;
use crate::quantity::SPECS;

impl OptimalOptions {
    /// Whether the rules that relate the B-spline sizes hold (a planner that plans
    /// with other sizes than the scenario's checks them).
    pub(crate) fn sizes_valid(&self) -> bool {
        let mut v = Vec::new();
        self.size_violations(&mut v);
        v.is_empty()
    }

    /// Appends the violations of the rules that relate the B-spline sizes (field paths
    /// under `planner.optimal`; each option's own rule is in [`FIELDS`]).
    fn size_violations(&self, v: &mut Vec<Violation>) {
        let f = |name: &str| format!("planner.optimal.{name}");
        if !(20..=MAX_COEFFICIENTS).contains(&self.coefficients) {
            v.push(Violation::number(
                f("coefficients"),
                self.coefficients as f64,
                format!(
                    "must be in 20..={} (16 are fixed by the rest conditions; with more, clarabel cannot solve the LP reliably)",
                    MAX_COEFFICIENTS
                ),
            ));
        } else if self.coefficients < self.degree + 1 {
            v.push(Violation::number(
                f("coefficients"),
                self.coefficients as f64,
                format!(
                    "must be >= planner.optimal.degree + 1 = {}",
                    self.degree + 1
                ),
            ));
        }
        // The lower end follows coefficients only while that is in its own range (an
        // out-of-range coefficients is reported above and would give an empty range).
        let min_grid = if self.coefficients <= MAX_COEFFICIENTS {
            3 * self.coefficients
        } else {
            0
        };
        if min_grid == 0 && self.lp_grid_points > 20_000 {
            v.push(Violation::number(
                f("lp_grid_points"),
                self.lp_grid_points as f64,
                "must be at most 20000",
            ));
        } else if min_grid > 0 && !(min_grid..=20_000).contains(&self.lp_grid_points) {
            v.push(Violation::number(
                f("lp_grid_points"),
                self.lp_grid_points as f64,
                format!("must be in 3 × planner.optimal.coefficients = {min_grid}..=20000"),
            ));
        }
    }

    /// Appends the violations of the rules of the τs search interval.
    fn tau_violations(&self, v: &mut Vec<Violation>) {
        let f = |name: &str| format!("planner.optimal.{name}");
        let (a, b) = (self.tau_min, self.tau_max);
        let a_ok = a.is_finite() && a > 0.0 && a < 1.0;
        let b_ok = b.is_finite() && b > 0.0 && b < 1.0;
        if !a_ok {
            v.push(Violation::number(
                f("tau_min"),
                a,
                "must be finite and in (0, 1)",
            ));
        }
        if !b_ok {
            v.push(Violation::number(
                f("tau_max"),
                b,
                "must be finite and in (0, 1)",
            ));
        }
        if a_ok && b_ok && a >= b {
            v.push(Violation::number(
                f("tau_min"),
                a,
                format!("must be < planner.optimal.tau_max = {}", format_value(b)),
            ));
        }
        let tol = self.tau_tolerance;
        if !(tol.is_finite() && tol >= 1e-9) {
            v.push(Violation::number(
                f("tau_tolerance"),
                tol,
                "must be finite and >= 1e-9",
            ));
        } else if a_ok && b_ok && a < b && tol > b - a {
            v.push(Violation::number(
                f("tau_tolerance"),
                tol,
                format!(
                    "must be <= planner.optimal.tau_max − tau_min = {}",
                    format_value(b - a)
                ),
            ));
        }
    }
}

impl Scenario {
    /// Runs every validation rule and returns all violations (empty when valid): the
    /// rule of each field of [`FIELDS`], in table order, with the rules that relate
    /// fields after the last field they read.
    pub fn violations(&self) -> Vec<Violation> {
        self.violations_as(self.planner.method)
    }

    /// [`Scenario::violations`] as if `planner.method` were `method`.
    fn violations_as(&self, method: Method) -> Vec<Violation> {
        let mut rows = Rows::new(self);
        // Each section's rules follow the per-field rules of the last row they read.
        rows.through("control.max_hoist_force");
        self.limit_violations(&mut rows.v);
        self.crane_violations(&mut rows.v);
        rows.through("task.depth");
        self.task_violations(&mut rows.v);
        rows.through("task.clearance");
        self.wall_and_box_violations(&mut rows.v);
        self.search_violations(&mut rows.v);
        self.planner_violations(method, &mut rows.v);
        rows.through("planner.optimal.degree");
        self.planner.optimal.size_violations(&mut rows.v);
        rows.through("planner.optimal.hoist_order");
        self.planner.optimal.tau_violations(&mut rows.v);
        rows.through("planner.optimal.max_refinements");
        rows.through("planner.duration");
        self.duration_violations(&mut rows.v);
        rows.through("planner.optimal.hoist");
        rows.through("planner.robust.verification_models");
        self.robust_violations(&mut rows.v);
        rows.through("plant.initial_payload_swing_deg");
        self.plant_violations(&mut rows.v);
        rows.through("plant.seed");
        rows.finish()
    }

    /// `[limits]`: angle limits that underflow in radians.
    fn limit_violations(&self, v: &mut Vec<Violation>) {
        // Angle limits so small that they underflow to 0 rad would divide 0 by 0 (the
        // limits given in degrees, in field order).
        for f in FIELDS {
            if !SPECS.iter().any(|q| q.degrees && q.limit_field == f.path) {
                continue;
            }
            let x = f.number(self).unwrap_or(f64::NAN);
            if x.is_finite() && x > 0.0 && x * (std::f64::consts::PI / 180.0) == 0.0 {
                v.push(Violation::number(f.path, x, "underflows to 0 in radians"));
            }
        }
    }

    /// `[crane]`: a weight that overflows.
    fn crane_violations(&self, v: &mut Vec<Violation>) {
        let single = self.single();
        let c = &self.crane;
        // Finite inputs whose products overflow would give ±inf / NaN forces in the plan.
        let hook_mass = if single { 0.0 } else { c.hook_mass };
        let crane_ok = [c.trolley_mass, c.payload_mass, c.gravity]
            .iter()
            .all(|x| x.is_finite() && *x > 0.0)
            && hook_mass.is_finite()
            && hook_mass >= 0.0
            && (single || hook_mass > 0.0);
        let weight = (c.trolley_mass + hook_mass + c.payload_mass) * c.gravity;
        if crane_ok && !weight.is_finite() {
            v.push(Violation::number(
                "crane.gravity",
                c.gravity,
                "(trolley_mass + hook_mass + payload_mass) × gravity overflows double precision",
            ));
        }
    }

    /// `[task]`: start, target and the rope length at rest.
    fn task_violations(&self, v: &mut Vec<Violation>) {
        let single = self.single();
        let l = &self.limits;
        let t = &self.task;
        let (ok_start, ok_target, ok_depth) = (
            t.start.is_finite(),
            t.target.is_finite(),
            t.depth.is_finite(),
        );
        if ok_start && ok_target && t.start == t.target {
            v.push(Violation::number(
                "task.target",
                t.target,
                "must differ from task.start",
            ));
        }
        if ok_start && ok_target && !(t.target - t.start).is_finite() {
            v.push(Violation::number(
                "task.target",
                t.target,
                format!(
                    "target − start overflows double precision (task.start = {})",
                    format_value(t.start)
                ),
            ));
        }
        // The rope length is the depth less the sling (double), the depth itself (single).
        let (l2, l2_ok) = self.rest_sling();
        if ok_depth && l2_ok && t.depth <= l2 {
            v.push(Violation::number(
                "task.depth",
                t.depth,
                if single {
                    "must be > 0 (the rope length of a single-pendulum crane is the payload depth)".into()
                } else {
                    format!("must be > crane.sling_length = {} (rope length depth − sling_length must stay > 0)", format_value(l2))
                },
            ));
        }
        if let (Some(minr), true, true) = (l.min_rope_length, ok_depth, l2_ok) {
            if minr.is_finite() && t.depth - l2 < minr {
                v.push(Violation::number(
                    "task.depth",
                    t.depth,
                    format!(
                        "rope length at rest {} = {} is below limits.min_rope_length = {}",
                        if single {
                            "depth"
                        } else {
                            "depth − sling_length"
                        },
                        format_value(t.depth - l2),
                        format_value(minr)
                    ),
                ));
            }
        }
    }

    /// The paper-form obstacle (`task.obstacle_position`, `task.obstacle_top`) and the
    /// `[[obstacles]]` boxes.
    fn wall_and_box_violations(&self, v: &mut Vec<Violation>) {
        let single = self.single();
        let (l2, l2_ok) = self.rest_sling();
        let (t, l) = (&self.task, &self.limits);
        let ok_depth = t.depth.is_finite();
        match (t.obstacle_position, t.obstacle_top) {
            (Some(_), None) => v.push(Violation {
                field: "task.obstacle_top".into(),
                value: "missing".into(),
                rule: "must be given together with task.obstacle_position".into(),
            }),
            (None, Some(_)) => v.push(Violation {
                field: "task.obstacle_position".into(),
                value: "missing".into(),
                rule: "must be given together with task.obstacle_top".into(),
            }),
            (Some(xb), Some(lb)) => {
                if !self.obstacles.is_empty() {
                    v.push(Violation::number(
                        "task.obstacle_position",
                        xb,
                        "give either the paper form (task.obstacle_position/obstacle_top) or [[obstacles]], not both",
                    ));
                }
                let (lo, hi) = (t.start.min(t.target), t.start.max(t.target));
                if !(xb.is_finite() && xb > lo && xb < hi) {
                    v.push(Violation::number(
                        "task.obstacle_position",
                        xb,
                        format!(
                            "must lie strictly between task.start = {} and task.target = {}",
                            format_value(t.start),
                            format_value(t.target)
                        ),
                    ));
                }
                if !lb.is_finite() {
                    v.push(Violation::number("task.obstacle_top", lb, "must be finite"));
                } else {
                    if ok_depth && lb >= t.depth {
                        v.push(Violation::number(
                            "task.obstacle_top",
                            lb,
                            format!(
                                "must be above (less deep than) task.depth = {}",
                                format_value(t.depth)
                            ),
                        ));
                    }
                    if l2_ok && lb <= l2 {
                        v.push(Violation::number(
                            "task.obstacle_top",
                            lb,
                            if single {
                                "must be > 0: the rope length over the obstacle would vanish".into()
                            } else {
                                format!("must be > crane.sling_length = {}: the rope length obstacle_top − sling_length would vanish", format_value(l2))
                            },
                        ));
                    }
                    // Over the top l1 ≥ y2 − l2·cos θ2 ≥ lb − l2, with equality only
                    // without any swing: at lb − l2 = min_rope_length the limit could only
                    // be met exactly, which no planner can certify (issue 26 item 5).
                    if let Some(minr) = l.min_rope_length {
                        if minr.is_finite() && l2_ok && lb - l2 <= minr {
                            v.push(Violation::number(
                                "task.obstacle_top",
                                lb,
                                format!("{} = {} must be > limits.min_rope_length = {} (the rope over the top)", if single { "obstacle_top" } else { "obstacle_top − sling_length" }, format_value(lb - l2), format_value(minr)),
                            ));
                        }
                    }
                }
            }
            (None, None) => {}
        }
        obstacle_violations(&self.corridor(), l2, l.min_rope_length, &self.obstacles, v);
    }

    /// `[search]`: the interval, the tolerance and the grid.
    fn search_violations(&self, v: &mut Vec<Violation>) {
        let s = &self.search;
        if !(s.lower.is_finite() && s.lower >= 0.0) {
            v.push(Violation::number(
                "search.lower",
                s.lower,
                "must be finite and >= 0",
            ));
        }
        if !(s.upper.is_finite() && s.upper > 0.0) {
            v.push(Violation::number(
                "search.upper",
                s.upper,
                "must be finite and > 0",
            ));
        } else if s.upper < MIN_TRANSPORT_TIME {
            v.push(Violation::number(
                "search.upper",
                s.upper,
                MIN_TRANSPORT_TIME_RULE,
            ));
        } else if s.lower.is_finite() && s.lower >= s.upper {
            v.push(Violation::number(
                "search.lower",
                s.lower,
                format!("must be < search.upper = {}", format_value(s.upper)),
            ));
        }
        if !(s.tolerance.is_finite() && s.tolerance > 0.0) {
            v.push(Violation::number(
                "search.tolerance",
                s.tolerance,
                "must be finite and > 0",
            ));
        } else if s.upper.is_finite() && s.tolerance < s.upper * 1e-14 {
            v.push(Violation::number(
                "search.tolerance",
                s.tolerance,
                format!(
                    "must be >= 1e-14 × search.upper = {} (below double precision)",
                    format_value(s.upper * 1e-14)
                ),
            ));
        }
        if !(MIN_GRID_POINTS..=MAX_GRID_POINTS).contains(&s.grid_points) {
            v.push(Violation::number(
                "search.grid_points",
                s.grid_points as f64,
                format!(
                    "must be in {}..={MAX_GRID_POINTS} (a coarser grid does not resolve the peaks of the flat outputs; a plan holds about {GRID_POINT_BYTES} bytes a point, {} MB at the most, and every sweep job its own)",
                    MIN_GRID_POINTS,
                    MAX_GRID_POINTS * GRID_POINT_BYTES / 1_000_000
                ),
            ));
        }
    }

    /// `[planner]`: the hoist order and method each crane model and limit needs.
    fn planner_violations(&self, method: Method, v: &mut Vec<Violation>) {
        let single = self.single();
        // x⁽³⁾ involves y2⁽⁷⁾ ((11) through θ1″, (21)): a hoist of order below 15 is not
        // C7 at its breakpoints, where ẍ then jumps (an unbounded trolley jerk).
        if self.limits.trolley_jerk.is_some()
            && method == Method::Polynomial
            && self.planner.hoist_order < MIN_JERK_HOIST_ORDER
        {
            v.push(Violation::number(
                "planner.hoist_order",
                self.planner.hoist_order as f64,
                format!("must be at least {MIN_JERK_HOIST_ORDER} with limits.trolley_jerk (x⁽³⁾ involves y2⁽⁷⁾, continuous only for a hoist of order 15 or more)"),
            ));
        }
        if single && method == Method::Optimal {
            v.push(Violation {
                field: "planner.method".into(),
                value: Method::Optimal.name().into(),
                rule: "must be polynomial with crane.model = single (the optimal planner models the double pendulum only)".into(),
            });
        }
        // A single pendulum's θ̇, ẋ and l̇ involve tan θ′, hence y2‴: a hoist of order
        // below 7 is not C3 at its breakpoints, where they then jump.
        if single
            && method == Method::Polynomial
            && self.planner.hoist_order < MIN_SINGLE_HOIST_ORDER
        {
            v.push(Violation::number(
                "planner.hoist_order",
                self.planner.hoist_order as f64,
                format!("must be at least {MIN_SINGLE_HOIST_ORDER} with crane.model = single (the swing rate and the trolley and hoist velocities involve y2‴, continuous only for a hoist of order 7 or more)"),
            ));
        }
        // A single pendulum's l⁽³⁾ = (y2 / cos θ)⁽³⁾ involves tan θ‴, hence y2⁽⁵⁾: a hoist
        // of order below 11 is not C5 at its breakpoints, where l̈ then jumps.
        if single
            && self.limits.hoist_jerk.is_some()
            && method == Method::Polynomial
            && self.planner.hoist_order < MIN_SINGLE_HOIST_JERK_ORDER
        {
            v.push(Violation::number(
                "planner.hoist_order",
                self.planner.hoist_order as f64,
                format!("must be at least {MIN_SINGLE_HOIST_JERK_ORDER} with limits.hoist_jerk and crane.model = single (l⁽³⁾ involves y2⁽⁵⁾, continuous only for a hoist of order 11 or more)"),
            ));
        }
    }

    /// `planner.duration`: not below the shortest transport time.
    fn duration_violations(&self, v: &mut Vec<Violation>) {
        if let Some(d) = self.planner.duration.filter(|d| d.is_finite() && *d > 0.0) {
            if d < MIN_TRANSPORT_TIME {
                v.push(Violation::number(
                    "planner.duration",
                    d,
                    MIN_TRANSPORT_TIME_RULE,
                ));
            }
        }
    }

    /// `[planner.robust]`: each range's ends finite and > 0 with lo <= hi, the crane's own
    /// value inside it, no sling or hook range for a single pendulum (it has neither), and
    /// a residual bound that does not underflow in radians. A section without ranges is
    /// valid (it verifies the crane's own model only).
    fn robust_violations(&self, v: &mut Vec<Violation>) {
        let Some(r) = &self.planner.robust else {
            return;
        };
        let c = &self.crane;
        let ranges = [
            (
                "sling_length",
                r.sling_length,
                c.sling_length,
                Some("sling"),
            ),
            ("payload_mass", r.payload_mass, c.payload_mass, None),
            ("hook_mass", r.hook_mass, c.hook_mass, Some("hook")),
        ];
        for (name, range, nominal, part) in ranges {
            let Some([lo, hi]) = range else { continue };
            let field = format!("planner.robust.{name}");
            let shown = format!("[{}, {}]", format_value(lo), format_value(hi));
            let broken = |rule: String| Violation {
                field: field.clone(),
                value: shown.clone(),
                rule,
            };
            if let (true, Some(part)) = (self.single(), part) {
                v.push(broken(format!(
                    "must be unset with crane.model = single (a single pendulum has no {part})"
                )));
            } else if !(lo.is_finite() && lo > 0.0 && hi.is_finite() && hi > 0.0) {
                v.push(broken("lo and hi must be finite and > 0".into()));
            } else if lo > hi {
                v.push(broken("lo must be <= hi".into()));
            } else if nominal.is_finite() && nominal > 0.0 && !(lo..=hi).contains(&nominal) {
                v.push(Violation::number(
                    format!("crane.{name}"),
                    nominal,
                    format!("is outside {field} = {shown} (the range must contain the crane's own value)"),
                ));
            }
        }
        let x = r.residual_swing_deg;
        if x.is_finite() && x > 0.0 && x * (std::f64::consts::PI / 180.0) == 0.0 {
            v.push(Violation::number(
                "planner.robust.residual_swing_deg",
                x,
                "underflows to 0 in radians",
            ));
        }
    }

    /// `[plant]`: the initial swing angles below 90°.
    fn plant_violations(&self, v: &mut Vec<Violation>) {
        let p = &self.plant;
        for (path, a) in [
            ("plant.initial_hook_swing_deg", p.initial_hook_swing_deg),
            (
                "plant.initial_payload_swing_deg",
                p.initial_payload_swing_deg,
            ),
        ] {
            if a.is_finite() && a.abs() >= 90.0 {
                v.push(Violation::number(path, a, "must be in (-90, 90)"));
            }
        }
    }

    /// Whether the crane is a single pendulum (no hook: its hook and sling fields are not
    /// validated).
    fn single(&self) -> bool {
        self.crane.model == CraneModel::Single
    }

    /// The length the rope at rest and over an obstacle is shorter than the payload's
    /// depth by (the sling; 0 for a single pendulum, whose rope reaches the payload), and
    /// whether it is usable (a double pendulum's sling finite and > 0).
    fn rest_sling(&self) -> (f64, bool) {
        let single = self.single();
        let l2 = if single { 0.0 } else { self.crane.sling_length };
        (l2, single || (l2.is_finite() && l2 > 0.0))
    }

    /// Validates the scenario: `Ok(())` or [`Error::Invalid`] listing every violation.
    pub fn validate(&self) -> Result<()> {
        self.validate_as(self.planner.method)
    }

    /// [`Scenario::validate`] as if `planner.method` were `method` (a planner that calls
    /// another one checks the scenario for it).
    pub(crate) fn validate_as(&self, method: Method) -> Result<()> {
        let v = self.violations_as(method);
        if v.is_empty() {
            Ok(())
        } else {
            Err(Error::Invalid(v))
        }
    }
}

/// The per-field rules of [`FIELDS`], checked in table order a stretch at a time, and the
/// violations found so far.
struct Rows<'a> {
    scenario: &'a Scenario,
    rows: std::slice::Iter<'static, Field>,
    v: Vec<Violation>,
}

impl<'a> Rows<'a> {
    fn new(scenario: &'a Scenario) -> Self {
        Rows {
            scenario,
            rows: FIELDS.iter(),
            v: Vec::new(),
        }
    }

    /// The per-field rules of the rows up to and including `last` (a single pendulum has
    /// no hook: its hook and sling fields are not validated).
    fn through(&mut self, last: &str) {
        let single = self.scenario.single();
        for f in self.rows.by_ref() {
            if !(single && SINGLE_UNUSED_FIELDS.contains(&f.path)) {
                f.check(self.scenario, &mut self.v);
            }
            if f.path == last {
                return;
            }
        }
        unreachable!("`{last}` is a row of FIELDS");
    }

    /// The violations, every row checked.
    fn finish(mut self) -> Vec<Violation> {
        debug_assert!(self.rows.next().is_none(), "every row is checked");
        self.v
    }
}
