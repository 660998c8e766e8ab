//! The scenario: crane, task, limits, search and controller settings, in SI units.
//!
//! Read from TOML or JSON (unknown keys are rejected by name), overridden by dotted paths
//! ([`Scenario::set`]), and checked by one validation pass ([`Scenario::validate`]) that
//! every entry point runs and that lists every broken rule, not only the first.
//!
//! [`Scenario::paper`] holds the numbers of the paper's Section IV and is the default
//! everywhere: a file gives only what differs from it, or from the file its `base` names
//! ([`io`] holds the merge rules).

use serde::{Deserialize, Serialize};

use crate::error::{format_value, Error, Result, Violation};
pub use crate::obstacle::Obstacle;
use crate::obstacle::ObstacleField;
use crate::obstacle::{
    obstacle_spans, obstacle_violations, Corridor, ObstacleSpan, OBSTACLE_FIELDS,
};
use crate::quantity::{Quantity, SPECS};
pub use crate::text::{echo, echo_within, MAX_ECHO_CHARS, MAX_MESSAGE_CHARS};

pub mod io;
pub use io::{BaseReader, TextFormat, BASE_KEY, MAX_BASE_DEPTH};
pub mod template;
pub use template::{OptionalField, OPTIONAL_FIELDS};

/// Largest scenario text (TOML or JSON) accepted, bytes: a scenario is a few KiB, so a
/// larger input is a mistake (`--scenario /dev/zero`) and is refused before parsing.
pub const MAX_SCENARIO_BYTES: usize = 1 << 20;

/// Most points of `search.grid_points`: a plan holds about [`GRID_POINT_BYTES`] bytes a
/// grid point (10^6 points: about 180 MB; a sweep holds one plan per job).
pub const MAX_GRID_POINTS: usize = 1_000_000;

/// Fewest `search.grid_points` accepted. Coarser grids hardly sample the x2 polynomial's
/// peaks (a grid of 3 points sees the trolley acceleration only at 0, ½ and 1, where it
/// vanishes), so the peaks a check refines need not be the highest. With the polish of
/// [`crate::search::dense_check`], 149 random plans (paper-like cranes, tasks and
/// limits) on 11, 51 and 101 points each had the T* of 4001 points to a relative 1e-4,
/// and none exceeded usage 1 + 1e-9 on a 32001-point reference check; 101 leaves a
/// factor 10 over the coarsest of those.
pub const MIN_GRID_POINTS: usize = 101;

/// Most B-spline coefficients (`planner.optimal.coefficients`) accepted. On the paper's
/// scenario T* falls with the coefficients up to 250 (5.5405 s at 40, 5.3897 s at 200,
/// 5.3821 s at 250); at 300 and 400 clarabel stops with `InsufficientProgress` on the LPs
/// near T*, also with iterative refinement, and the plan fails with [`Error::Solver`]:
/// the rows grow like n⁶ (X⁽⁶⁾ of the trolley acceleration) and the interior-point
/// method no longer converges. 200 keeps a margin.
pub const MAX_COEFFICIENTS: usize = 200;

/// Memory of a plan per point of `search.grid_points`, bytes (measured: 10^7 points took
/// about 1.8 GB for one plan).
pub const GRID_POINT_BYTES: usize = 180;

/// Which pendulum hangs from the trolley.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum CraneModel {
    /// Hoist rope, hook, sling and payload: the paper's double pendulum.
    #[default]
    Double,
    /// The payload hangs on the hoist rope directly ([`crate::single`]): `hook_mass` and
    /// `sling_length` are unused.
    Single,
}

crate::names::named_enum!(CraneModel {
    Double => "double": "Hook and payload: the paper's double pendulum",
    Single => "single": "The payload on the hoist rope directly; hook_mass and sling_length unused",
});

/// The scenario fields a single-pendulum crane does not use: they keep their values
/// and are not validated.
pub const SINGLE_UNUSED_FIELDS: [&str; 4] = [
    "crane.hook_mass",
    "crane.sling_length",
    "plant.hook_mass",
    "plant.sling_length",
];

/// Physical parameters of the crane (a double pendulum unless `model = "single"`).
/// A file gives only the fields that differ from the paper's crane (20 kg trolley, 5 kg
/// hook, 1 kg payload, 0.4 m sling, g = 9.8 m/s², a double pendulum).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(from = "CraneFields")]
pub struct Crane {
    /// `double` (default) or `single` (no hook: `hook_mass` and `sling_length` unused).
    pub model: CraneModel,
    /// Trolley mass m, kg. Paper: 20.
    pub trolley_mass: f64,
    /// Hook mass m1, kg. Paper: 5.
    pub hook_mass: f64,
    /// Payload mass m2, kg. Paper: 1.
    pub payload_mass: f64,
    /// Sling length l2 (hook centre to payload centre), m. Paper: 0.4.
    pub sling_length: f64,
    /// Gravitational acceleration g, m/s². Paper: 9.8.
    pub gravity: f64,
}

/// [`Crane`] as a file gives it: a missing field is the paper's.
#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct CraneFields {
    #[serde(default)]
    model: CraneModel,
    #[serde(default, deserialize_with = "present_f64")]
    trolley_mass: Option<f64>,
    #[serde(default, deserialize_with = "present_f64")]
    hook_mass: Option<f64>,
    #[serde(default, deserialize_with = "present_f64")]
    payload_mass: Option<f64>,
    #[serde(default, deserialize_with = "present_f64")]
    sling_length: Option<f64>,
    #[serde(default, deserialize_with = "present_f64")]
    gravity: Option<f64>,
}

/// A field that may be missing but, when given, is a number (`null` is refused as for any
/// number field): `None` only when absent.
fn present_f64<'de, D: serde::Deserializer<'de>>(
    d: D,
) -> std::result::Result<Option<f64>, D::Error> {
    f64::deserialize(d).map(Some)
}

impl From<CraneFields> for Crane {
    fn from(c: CraneFields) -> Self {
        let paper = paper_crane();
        Crane {
            model: c.model,
            trolley_mass: c.trolley_mass.unwrap_or(paper.trolley_mass),
            hook_mass: c.hook_mass.unwrap_or(paper.hook_mass),
            payload_mass: c.payload_mass.unwrap_or(paper.payload_mass),
            sling_length: c.sling_length.unwrap_or(paper.sling_length),
            gravity: c.gravity.unwrap_or(paper.gravity),
        }
    }
}

/// The transport task. Depths are measured downward from the trolley rail. A file gives
/// only the fields that differ from its base's task, except the paper's wall: over the
/// paper's scenario a file that writes a `[task]` (or `[[obstacles]]`) has the wall only
/// if it writes `obstacle_position` and `obstacle_top` itself ([`crate::scenario::io`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default = "paper_task")]
pub struct Task {
    /// Start position xi of trolley and payload, m. Paper: 0.
    pub start: f64,
    /// Target position xd of trolley and payload, m. Paper: 1.5.
    pub target: f64,
    /// Payload depth li below the rail at rest (start and end), m. Paper: 2.6.
    pub depth: f64,
    /// Paper form of the obstacle: horizontal position xb of a zero-width wall, m
    /// (strictly between start and target). Paper: 0.6. Give it together with
    /// `obstacle_top`; leave both out for a transport without obstacle.
    #[serde(default)]
    pub obstacle_position: Option<f64>,
    /// Paper form of the obstacle: payload-centre depth lb over the obstacle top, m
    /// (above `depth`, below `sling_length`). Paper: 0.8.
    #[serde(default)]
    pub obstacle_top: Option<f64>,
    /// Half height of the payload box (centre to bottom), m, used with `[[obstacles]]`.
    /// Default 0 (a point payload, as in the paper).
    #[serde(default)]
    pub payload_half_height: f64,
    /// Safety margin between payload bottom and each obstacle top, m, used with
    /// `[[obstacles]]`. Default 0.
    #[serde(default)]
    pub clearance: f64,
}

/// Limits of the motion, eqs (30)–(32), plus optional hoist limits. A file gives only
/// the limits that differ from the paper's.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default = "paper_limits")]
pub struct Limits {
    /// vmax: bound on |ẋ|, m/s. Paper: 0.5.
    pub trolley_velocity: f64,
    /// amax: bound on |ẍ|, m/s². Paper: 0.5.
    pub trolley_acceleration: f64,
    /// θ1max: bound on |θ1|, degrees. Paper: 2.
    pub hook_swing_deg: f64,
    /// θ2max: bound on |θ2|, degrees. Paper: 2.
    pub payload_swing_deg: f64,
    /// ω1max: bound on |θ̇1|, degrees/s. Paper: 5.
    pub hook_swing_rate_deg: f64,
    /// ω2max: bound on |θ̇2|, degrees/s. Paper: 5.
    pub payload_swing_rate_deg: f64,
    /// Optional bound on the rope speed |l̇1|, m/s. Default: none.
    #[serde(default)]
    pub hoist_velocity: Option<f64>,
    /// Optional bound on the rope acceleration |l̈1|, m/s². Default: none.
    #[serde(default)]
    pub hoist_acceleration: Option<f64>,
    /// Optional lower bound on the rope length l1, m. Default: none.
    #[serde(default)]
    pub min_rope_length: Option<f64>,
    /// Optional bound on the trolley jerk |x⁽³⁾|, m/s³. Default: none.
    #[serde(default)]
    pub trolley_jerk: Option<f64>,
    /// Optional bound on the rope jerk |l1⁽³⁾|, m/s³. Default: none.
    #[serde(default)]
    pub hoist_jerk: Option<f64>,
}

impl Limits {
    /// The limit of `q` as the scenario gives it (degrees for angles; see
    /// [`QuantitySpec::unit`](crate::quantity::QuantitySpec::unit)), `None` when it is
    /// not set.
    pub fn get(&self, q: Quantity) -> Option<f64> {
        match q {
            Quantity::TrolleyVelocity => Some(self.trolley_velocity),
            Quantity::TrolleyAcceleration => Some(self.trolley_acceleration),
            Quantity::HookSwing => Some(self.hook_swing_deg),
            Quantity::HookSwingRate => Some(self.hook_swing_rate_deg),
            Quantity::PayloadSwing => Some(self.payload_swing_deg),
            Quantity::PayloadSwingRate => Some(self.payload_swing_rate_deg),
            Quantity::HoistVelocity => self.hoist_velocity,
            Quantity::HoistAcceleration => self.hoist_acceleration,
            Quantity::MinRopeLength => self.min_rope_length,
            Quantity::TrolleyJerk => self.trolley_jerk,
            Quantity::HoistJerk => self.hoist_jerk,
        }
    }
}

/// How the transport time is searched (Algorithm 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum SearchAlgorithm {
    /// The paper's bisection: halve [T1, T2] until T2 − T1 ≤ δ, return T2.
    #[default]
    Bisection,
    /// ITP (interpolate–truncate–project) bracketing on peak usage − 1: same bracket
    /// guarantee (T* feasible, T* − δ infeasible under monotonicity), fewer checks.
    Itp,
}

crate::names::named_enum!(SearchAlgorithm {
    Bisection => "bisection",
    Itp => "itp",
});

/// Time-search settings. Defaults (the paper's): `lower = 0`, `upper = 20`,
/// `tolerance = 1e-4`, `grid_points = 4001`, `algorithm = "bisection"`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Search {
    /// T1: lower end of the transport-time search, s. Paper: 0.
    pub lower: f64,
    /// T2: upper end of the search, s; must itself be feasible. Paper: 20.
    pub upper: f64,
    /// δ: width of the final bracket, s. Paper: 1e-4.
    pub tolerance: f64,
    /// Number of uniformly spaced points in t/T ∈ [0, 1] at which the constraints are
    /// checked (plus piece boundaries, plus a refinement around each sampled peak); at
    /// least 101 ([`MIN_GRID_POINTS`]), at most [`MAX_GRID_POINTS`]
    /// (a plan holds about [`GRID_POINT_BYTES`] bytes a point).
    #[serde(deserialize_with = "integer")]
    pub grid_points: usize,
    /// Bracketing algorithm.
    pub algorithm: SearchAlgorithm,
}

impl Default for Search {
    fn default() -> Self {
        Self {
            lower: 0.0,
            upper: 20.0,
            tolerance: 1e-4,
            grid_points: 4001,
            algorithm: SearchAlgorithm::Bisection,
        }
    }
}

/// Which planner shapes the flat outputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Method {
    /// The paper's method: x2 is the order-15 smoothstep, T is the only freedom.
    #[default]
    Polynomial,
    /// Free-form x2 (B-spline) optimized by linear programming for each T.
    Optimal,
}

crate::names::named_enum!(Method {
    Polynomial => "polynomial",
    Optimal => "optimal",
});

/// The lowest `planner.hoist_order` with which the polynomial planner takes a trolley
/// jerk limit: the hoist must be C7 for x⁽³⁾ to be continuous.
pub const MIN_JERK_HOIST_ORDER: usize = 15;

/// The lowest `planner.hoist_order` with which a single pendulum's polynomial plan takes
/// a hoist jerk limit: l⁽³⁾ of the exact rope length needs a C5 hoist.
pub const MIN_SINGLE_HOIST_JERK_ORDER: usize = 11;

/// The lowest `planner.hoist_order` of a single pendulum's polynomial plan: θ̇, ẋ and l̇
/// of the exact maps involve y2‴ (through tan θ′), so the hoist must be C3, else they
/// jump at its breakpoints (an unbounded trolley and hoist acceleration and swing
/// acceleration that the two-sided dense check cannot see).
pub const MIN_SINGLE_HOIST_ORDER: usize = 7;

/// Planner settings. Defaults: `method = "polynomial"`, `hoist_order = 7` (the paper's),
/// `optimal` = [`OptimalOptions::default`], no `duration` (T is searched).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Planner {
    /// Which planner.
    pub method: Method,
    /// Odd polynomial order 2k+1 of each hoist piece of y2 (eq 44) for the polynomial
    /// method. The paper's 7 is only C3 at the obstacle crossing; 15 makes y2 C7, so
    /// every map is continuous. The optimal method uses `optimal.hoist_order` instead.
    #[serde(deserialize_with = "integer")]
    pub hoist_order: usize,
    /// Settings of the optimal (B-spline + LP) planner, used when `method = "optimal"`.
    #[serde(default)]
    pub optimal: OptimalOptions,
    /// A fixed transport time T, s (finite and > 0). Unset (the default): T is searched
    /// (the time-optimal plan). Set: the plan has exactly this T; the optimal method
    /// minimizes the peak usage at it, the polynomial method scales its plan to it, and a
    /// T at which a limit is broken is refused with the usage
    /// ([`crate::InfeasibleReason::Duration`]).
    #[serde(default)]
    pub duration: Option<f64>,
}

impl Default for Planner {
    fn default() -> Self {
        Self {
            method: Method::Polynomial,
            hoist_order: 7,
            optimal: OptimalOptions::default(),
            duration: None,
        }
    }
}

/// How the optimal planner treats the hoist profile y2 (`planner.optimal.hoist`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum HoistMode {
    /// y2 co-optimized with x2: both flat outputs are B-splines chosen by sequential
    /// linear programming ([`crate::optimal`]). The default.
    #[default]
    Optimized,
    /// y2 is the fixed hoist profile of eq (44) (pieces of `planner.optimal.hoist_order`
    /// through the obstacle spans, timed by the crossing parameter); only x2 is
    /// optimized.
    Fixed,
}

crate::names::named_enum!(HoistMode {
    Optimized => "optimized" : "co-optimize y2 with x2 (both flat outputs B-splines, sequential linear programming)",
    Fixed => "fixed" : "the fixed hoist profile of eq (44); only x2 is optimized",
});

/// Settings of the optimal planner ([`crate::optimal`]): x2 is a clamped B-spline whose
/// coefficients a linear program chooses for each transport time T.
///
/// Defaults: `degree = 11`, `coefficients = 40`, `lp_grid_points = 121`, `hoist_order = 15`,
/// `tau_min = 0.2`, `tau_max = 0.8`, `tau_tolerance = 1e-3`, `certification_factor = 10`,
/// `max_refinements = 10`, `hoist = "optimized"`, `hoist_degree = 9`, `hoist_coefficients = 40`,
/// `hoist_grid_points = 401`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OptimalOptions {
    /// Degree p of the B-spline x2 (9…15). The trolley acceleration needs x2⁽⁶⁾ and the
    /// trolley jerk of the reference x2⁽⁷⁾, both continuous for p ≥ 9 (simple knots give
    /// C^{p−1}). Default 11: on the paper's scenario it gives a 1.5 % shorter T* than 9
    /// at about the same solve time; higher degrees gain a little more and cost more.
    #[serde(deserialize_with = "integer")]
    pub degree: usize,
    /// Number n of B-spline coefficients. Default 40. The rest conditions (33) fix the
    /// first 8 and the last 8, so n − 16 are free; n must be in 20..=200 and ≥ degree + 1.
    #[serde(deserialize_with = "integer")]
    pub coefficients: usize,
    /// Uniformly spaced points in t/T ∈ [0, 1] at which the LP imposes the limits (plus
    /// the obstacle crossing times, and points added by certification). Default 121
    /// (certification refines where needed); must be in 3·coefficients..=20000.
    #[serde(deserialize_with = "integer")]
    pub lp_grid_points: usize,
    /// Odd order 2k+1 of each hoist piece of y2 for this planner. Default 15 (y2 is C7,
    /// so the maps do not jump at the crossing); must be odd and in 15..=31.
    #[serde(deserialize_with = "integer")]
    pub hoist_order: usize,
    /// Lower end of the search for τs = ts/T, the fraction of T at which the payload
    /// reaches the (first) obstacle edge. Default 0.2; 0 < tau_min < tau_max < 1.
    pub tau_min: f64,
    /// Upper end of the τs search. Default 0.8.
    pub tau_max: f64,
    /// Width of the final τs bracket of the τs search (values and slopes from the LP
    /// duals, tangent intersection with bisection safeguard). Default 1e-3; must be in
    /// [1e-9, tau_max − tau_min].
    pub tau_tolerance: f64,
    /// Certification factor: each candidate plan is checked on a grid this many times
    /// denser than the LP's ((lp_grid_points − 1)·factor + 1 points, so it contains the
    /// uniform LP grid), with exact location of every peak; the final plan keeps every
    /// limit there to within 1e-6. Default 10; must be in 2..=1000.
    #[serde(deserialize_with = "integer")]
    pub certification_factor: usize,
    /// Certification rounds (each adds the τ of every excess above 0.5 % to the LP grid,
    /// or scales a limit by its measured overshoot, and solves again) before the planner
    /// gives up with a solver error. Default 10; must be ≤ 100.
    #[serde(deserialize_with = "integer")]
    pub max_refinements: usize,
    /// The hoist profile: `optimized` (the default: y2 a B-spline co-optimized with x2,
    /// [`crate::optimal`]; with `planner.duration` set, the peak usage at that duration
    /// is minimized over both flat outputs) or `fixed` (eq 44's profile; only x2 is
    /// optimized).
    #[serde(default)]
    pub hoist: HoistMode,
    /// Degree of the B-spline y2 of the co-optimizer (`hoist = "optimized"`). Default 9
    /// (y2 is then C8: every Taylor order the maps and the jerks use is continuous);
    /// must be in 9..=15.
    #[serde(deserialize_with = "integer")]
    pub hoist_degree: usize,
    /// Number of B-spline coefficients of the co-optimizer's y2. Default 40; the rest
    /// conditions fix the first 3 and the last 3; must be in 20..=100.
    #[serde(deserialize_with = "integer")]
    pub hoist_coefficients: usize,
    /// Uniform points in t/T ∈ [0, 1] at which the co-optimizer's LPs impose the limits.
    /// Default 401; must be in 101..=4001. Its plans are certified on a grid
    /// `certification_factor` times denser.
    #[serde(deserialize_with = "integer")]
    pub hoist_grid_points: usize,
}

impl Default for OptimalOptions {
    fn default() -> Self {
        Self {
            degree: 11,
            coefficients: 40,
            lp_grid_points: 121,
            hoist_order: 15,
            tau_min: 0.2,
            tau_max: 0.8,
            tau_tolerance: 1e-3,
            certification_factor: 10,
            max_refinements: 10,
            hoist: HoistMode::Optimized,
            hoist_degree: 9,
            hoist_coefficients: 40,
            hoist_grid_points: 401,
        }
    }
}

impl OptimalOptions {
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

/// Tracking-controller gains and actuator limits. Defaults: the paper's gains
/// `kp1 = 200`, `kd1 = 100`, `kp2 = 1000`, `kd2 = 100`, no saturation, and the `lqr`
/// weights of docs/lqr.md.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Control {
    /// kp1: trolley position gain, N/m.
    pub kp1: f64,
    /// kd1: trolley velocity gain, N·s/m.
    pub kd1: f64,
    /// kp2: rope length gain, N/m.
    pub kp2: f64,
    /// kd2: rope speed gain, N·s/m.
    pub kd2: f64,
    /// Optional actuator saturation |fx| ≤ max_trolley_force, N. Default: none.
    pub max_trolley_force: Option<f64>,
    /// Optional actuator saturation |fl| ≤ max_hoist_force, N. Default: none.
    pub max_hoist_force: Option<f64>,
    /// `lqr` state weight on (x − x_r)², 1/m² (the cost is ∫ eᵀQe + uᵀRu with u in N).
    pub lqr_q_trolley: f64,
    /// `lqr` state weight on (ẋ − ẋ_r)², s²/m².
    pub lqr_q_trolley_rate: f64,
    /// `lqr` state weight on (l1 − l1_r)², 1/m².
    pub lqr_q_rope: f64,
    /// `lqr` state weight on (l̇1 − l̇1_r)², s²/m².
    pub lqr_q_rope_rate: f64,
    /// `lqr` state weight on (θ1 − θ1_r)², 1/rad².
    pub lqr_q_hook_swing: f64,
    /// `lqr` state weight on (θ̇1 − θ̇1_r)², s²/rad².
    pub lqr_q_hook_swing_rate: f64,
    /// `lqr` state weight on (θ2 − θ2_r)², 1/rad².
    pub lqr_q_payload_swing: f64,
    /// `lqr` state weight on (θ̇2 − θ̇2_r)², s²/rad².
    pub lqr_q_payload_swing_rate: f64,
    /// `lqr` input weight on (fx − fx_ff)², 1/N².
    pub lqr_r_trolley: f64,
    /// `lqr` input weight on (fl − fl_ff)², 1/N².
    pub lqr_r_hoist: f64,
}

impl Default for Control {
    fn default() -> Self {
        Self {
            kp1: 200.0,
            kd1: 100.0,
            kp2: 1000.0,
            kd2: 100.0,
            max_trolley_force: None,
            max_hoist_force: None,
            lqr_q_trolley: 1e4,
            lqr_q_trolley_rate: 1e3,
            lqr_q_rope: 1e5,
            lqr_q_rope_rate: 1e3,
            lqr_q_hook_swing: 1e4,
            lqr_q_hook_swing_rate: 1e2,
            lqr_q_payload_swing: 1e4,
            lqr_q_payload_swing_rate: 1e2,
            lqr_r_trolley: 0.1,
            lqr_r_hoist: 1e-3,
        }
    }
}

/// The true crane that `simulate` and `sweep --simulate` integrate (the `[plant]`
/// section, optional): the planner and the controllers' models never see it. Each mass,
/// the sling length and gravity default to the planning [`Crane`]'s value
/// ([`Plant::crane`] resolves them, the one place); damping, the initial swing, the wind
/// and the gusts default to 0, `gust_time_constant` to 1 s and `seed` to 0. Damping and
/// the disturbance are generalized forces of eqs (1)–(4) ([`crate::dynamics`]).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Plant {
    /// Trolley mass m of the plant, kg. Default: `crane.trolley_mass`.
    pub trolley_mass: Option<f64>,
    /// Hook mass m1 of the plant, kg. Default: `crane.hook_mass`.
    pub hook_mass: Option<f64>,
    /// Payload mass m2 of the plant, kg. Default: `crane.payload_mass`.
    pub payload_mass: Option<f64>,
    /// Sling length l2 of the plant, m. Default: `crane.sling_length`.
    pub sling_length: Option<f64>,
    /// Gravity g of the plant, m/s². Default: `crane.gravity`.
    pub gravity: Option<f64>,
    /// Viscous friction of the trolley drive, force −c ẋ, N·s/m. Default 0.
    pub trolley_damping: f64,
    /// Viscous friction of the hoist, force −c l̇1 on the rope, N·s/m. Default 0.
    pub hoist_damping: f64,
    /// Viscous damping of each joint, N·m·s/rad: torque −c θ̇1 at the trolley joint and
    /// −c (θ̇2 − θ̇1) at the hook joint. Default 0.
    pub swing_damping: f64,
    /// Hook swing θ1 at t = 0, degrees (the plan starts at rest). Default 0.
    pub initial_hook_swing_deg: f64,
    /// Payload swing θ2 at t = 0, degrees. Default 0.
    pub initial_payload_swing_deg: f64,
    /// Constant horizontal force on the payload (wind), N, positive along +x. Default 0.
    pub wind_force: f64,
    /// Standard deviation of the gusts added to `wind_force`, N: a stationary
    /// first-order filtered white noise (Ornstein–Uhlenbeck). Default 0 (no gusts).
    pub gust_intensity: f64,
    /// Correlation time of the gusts, s. Default 1.
    pub gust_time_constant: f64,
    /// Seed of the gust record ([`crate::random::Stream`]): the same seed gives the same
    /// gusts on every platform. Default 0.
    #[serde(deserialize_with = "integer")]
    pub seed: u64,
}

impl Default for Plant {
    fn default() -> Self {
        Self {
            trolley_mass: None,
            hook_mass: None,
            payload_mass: None,
            sling_length: None,
            gravity: None,
            trolley_damping: 0.0,
            hoist_damping: 0.0,
            swing_damping: 0.0,
            initial_hook_swing_deg: 0.0,
            initial_payload_swing_deg: 0.0,
            wind_force: 0.0,
            gust_intensity: 0.0,
            gust_time_constant: 1.0,
            seed: 0,
        }
    }
}

impl Plant {
    /// The plant's masses, sling length and gravity: each given value, else the planning
    /// crane's.
    pub fn crane(&self, planning: &Crane) -> Crane {
        Crane {
            model: planning.model,
            trolley_mass: self.trolley_mass.unwrap_or(planning.trolley_mass),
            hook_mass: self.hook_mass.unwrap_or(planning.hook_mass),
            payload_mass: self.payload_mass.unwrap_or(planning.payload_mass),
            sling_length: self.sling_length.unwrap_or(planning.sling_length),
            gravity: self.gravity.unwrap_or(planning.gravity),
        }
    }

    /// Whether any generalized force beyond the actuators acts (damping, wind, gusts):
    /// without, the simulator runs the ideal model's step loop.
    pub fn loaded(&self) -> bool {
        [
            self.trolley_damping,
            self.hoist_damping,
            self.swing_damping,
            self.wind_force,
            self.gust_intensity,
        ]
        .iter()
        .any(|&c| c != 0.0)
    }
}

/// A complete planning (and simulation) scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Crane parameters.
    #[serde(default = "paper_crane")]
    pub crane: Crane,
    /// Transport task (start, target, depth, paper-form obstacle).
    #[serde(default = "paper_task")]
    pub task: Task,
    /// Motion limits.
    #[serde(default = "paper_limits")]
    pub limits: Limits,
    /// Time search.
    #[serde(default)]
    pub search: Search,
    /// Planner choice.
    #[serde(default)]
    pub planner: Planner,
    /// Controller gains for simulation.
    #[serde(default)]
    pub control: Control,
    /// The true crane of simulations (defaults: the planning crane, no damping, no
    /// disturbance).
    #[serde(default)]
    pub plant: Plant,
    /// General obstacles (boxes); empty for the paper form.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub obstacles: Vec<Obstacle>,
}

/// What kind of value a scenario field holds (and how [`Scenario::set`] reads its text).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FieldKind {
    /// A number (`f64`).
    Number,
    /// An optional number: `none` unsets it.
    OptionalNumber,
    /// A non-negative integer.
    Integer,
    /// One of these names.
    Choice(&'static [&'static str]),
}

/// The rule a field's value keeps by itself (the rules that relate fields are in
/// [`Scenario::violations`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rule {
    /// No rule of its own.
    Free,
    /// Finite and > 0 (an unset optional field is not checked).
    Positive,
    /// Finite and >= 0.
    NonNegative,
    /// Finite.
    Finite,
    /// An integer in `lo..=hi`, odd when `odd`; `why` follows the rule in the message.
    Integer {
        /// Smallest value.
        lo: usize,
        /// Largest value.
        hi: usize,
        /// Whether the value must be odd.
        odd: bool,
        /// The reason, appended to the rule (empty or ` (…)`).
        why: &'static str,
    },
}

/// How a field is read (and a number written without text) by its place in the scenario.
#[derive(Clone, Copy)]
enum Access {
    Number(fn(&Scenario) -> f64, fn(&mut Scenario) -> &mut f64),
    OptionalNumber(
        fn(&Scenario) -> Option<f64>,
        fn(&mut Scenario) -> &mut Option<f64>,
    ),
    Integer(fn(&Scenario) -> usize),
    Choice(&'static [&'static str]),
}

/// One scenario field: its dotted path, its rule and its place. [`FIELDS`] lists them.
#[derive(Clone, Copy)]
pub struct Field {
    /// The dotted path, e.g. `crane.payload_mass` (the serde names of the sections and
    /// the field).
    pub path: &'static str,
    /// The rule its value keeps by itself.
    pub rule: Rule,
    access: Access,
    /// Writes a value read by the field's own serde type.
    set: fn(&mut Scenario, serde_json::Value) -> serde_json::Result<()>,
    /// Copies the field's value from the first scenario to the second (a partial file
    /// over a base, [`io`]).
    copy: fn(&Scenario, &mut Scenario),
}

impl std::fmt::Debug for Field {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Field")
            .field("path", &self.path)
            .field("kind", &self.kind())
            .field("rule", &self.rule)
            .finish()
    }
}

impl Field {
    /// The kind of value the field holds.
    pub fn kind(&self) -> FieldKind {
        match self.access {
            Access::Number(..) => FieldKind::Number,
            Access::OptionalNumber(..) => FieldKind::OptionalNumber,
            Access::Integer(_) => FieldKind::Integer,
            Access::Choice(names) => FieldKind::Choice(names),
        }
    }

    /// The field's value in `s` as a number (`None` for a choice or an unset optional
    /// number; integers as `f64`).
    pub fn number(&self, s: &Scenario) -> Option<f64> {
        match self.access {
            Access::Number(get, _) => Some(get(s)),
            Access::OptionalNumber(get, _) => get(s),
            Access::Integer(get) => Some(get(s) as f64),
            Access::Choice(_) => None,
        }
    }

    /// Appends the violation of the field's own rule in `s`, if it breaks it.
    fn check(&self, s: &Scenario, v: &mut Vec<Violation>) {
        let rule: String = match (self.rule, self.access) {
            (Rule::Free, _) | (_, Access::Choice(_)) => return,
            (Rule::Integer { lo, hi, odd, why }, Access::Integer(get)) => {
                let n = get(s);
                if (odd && n.is_multiple_of(2)) || !(lo..=hi).contains(&n) {
                    let rule = match (lo, odd) {
                        (0, false) => format!("must be <= {hi}{why}"),
                        (_, false) => format!("must be in {lo}..={hi}{why}"),
                        (_, true) => format!("must be odd and in {lo}..={hi}{why}"),
                    };
                    // The integer itself (as f64 it would round past 2^53 and the
                    // message could show a value that keeps the rule).
                    v.push(Violation {
                        field: self.path.to_string(),
                        value: n.to_string(),
                        rule,
                    });
                }
                return;
            }
            (Rule::Integer { .. }, _) | (_, Access::Integer(_)) => {
                unreachable!("FIELDS pairs integer rules with integer fields")
            }
            (rule, _) => {
                let Some(x) = self.number(s) else { return };
                let (ok, text) = match rule {
                    Rule::Positive => (x > 0.0, "must be finite and > 0"),
                    Rule::NonNegative => (x >= 0.0, "must be finite and >= 0"),
                    _ => (true, "must be finite"),
                };
                if x.is_finite() && ok {
                    return;
                }
                text.into()
            }
        };
        let x = self.number(s).unwrap_or(f64::NAN);
        v.push(Violation::number(self.path, x, rule));
    }
}

/// A field of [`FIELDS`]: `field!(Kind, rule, section.name)`; the path is the
/// place's own dotted name.
macro_rules! field {
    (@path $first:ident $(. $rest:ident)*) => {
        concat!(stringify!($first) $(, ".", stringify!($rest))*)
    };
    (@set $($f:ident).+) => {
        |s: &mut Scenario, v: serde_json::Value| {
            s.$($f).+ = serde_json::from_value(v)?;
            Ok(())
        }
    };
    (Number, $rule:expr, $($f:ident).+) => {
        Field {
            path: field!(@path $($f).+),
            rule: $rule,
            access: Access::Number(|s| s.$($f).+, |s| &mut s.$($f).+),
            set: field!(@set $($f).+),
            copy: |from, to| to.$($f).+ = from.$($f).+,
        }
    };
    (OptionalNumber, $rule:expr, $($f:ident).+) => {
        Field {
            path: field!(@path $($f).+),
            rule: $rule,
            access: Access::OptionalNumber(|s| s.$($f).+, |s| &mut s.$($f).+),
            set: field!(@set $($f).+),
            copy: |from, to| to.$($f).+ = from.$($f).+,
        }
    };
    (@set_integer $($f:ident).+) => {
        |s: &mut Scenario, v: serde_json::Value| {
            s.$($f).+ = integer(v)?;
            Ok(())
        }
    };
    (Integer, $rule:expr, $($f:ident).+) => {
        Field {
            path: field!(@path $($f).+),
            rule: $rule,
            access: Access::Integer(|s| s.$($f).+),
            set: field!(@set_integer $($f).+),
            copy: |from, to| to.$($f).+ = from.$($f).+,
        }
    };
    (Integer64, $rule:expr, $($f:ident).+) => {
        Field {
            path: field!(@path $($f).+),
            rule: $rule,
            access: Access::Integer(|s| usize::try_from(s.$($f).+).unwrap_or(usize::MAX)),
            set: field!(@set_integer $($f).+),
            copy: |from, to| to.$($f).+ = from.$($f).+,
        }
    };
    (Choice($ty:ty), $($f:ident).+) => {
        Field {
            path: field!(@path $($f).+),
            rule: Rule::Free,
            access: Access::Choice(<$ty as crate::names::Named>::NAMES),
            set: field!(@set $($f).+),
            copy: |from, to| to.$($f).+ = from.$($f).+,
        }
    };
}

/// Reads an integer field from a file, a dict or an override: an integer, or a number
/// with an integral value (`1e3`, `2.0`, as JSON writers and Python floats give them),
/// read exactly; a fraction, a negative number or one past the field's type is refused
/// naming the value. The field's range is its rule ([`FIELDS`]), checked by validation.
fn integer<'de, D, T>(d: D) -> std::result::Result<T, D::Error>
where
    D: serde::Deserializer<'de>,
    T: TryFrom<u64>,
{
    use serde::de::{Unexpected, Visitor};
    struct Integer<T>(std::marker::PhantomData<T>);
    impl<T: TryFrom<u64>> Visitor<'_> for Integer<T> {
        type Value = T;
        fn expecting(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
            f.write_str("a non-negative integer")
        }
        fn visit_u64<E: serde::de::Error>(self, v: u64) -> std::result::Result<T, E> {
            T::try_from(v).map_err(|_| E::invalid_value(Unexpected::Unsigned(v), &self))
        }
        fn visit_i64<E: serde::de::Error>(self, v: i64) -> std::result::Result<T, E> {
            match u64::try_from(v) {
                Ok(u) => self.visit_u64(u),
                Err(_) => Err(E::invalid_value(Unexpected::Signed(v), &self)),
            }
        }
        fn visit_f64<E: serde::de::Error>(self, v: f64) -> std::result::Result<T, E> {
            // From 2^53 on a float is not every integer (9007199254740993.0 and
            // 9007199254740991.5 both read as 9007199254740992): refused in the float's
            // own shortest form (`1e16` as written, not the integer it rounds to), to be
            // written as an integer.
            if v.fract() == 0.0 && v >= 9_007_199_254_740_992.0 {
                return Err(E::invalid_value(
                    Unexpected::Other(&format!("number {v:e}")),
                    &"digits, not a float past 2^53",
                ));
            }
            if v.fract() == 0.0 && v >= 0.0 {
                self.visit_u64(v as u64)
            } else {
                Err(E::invalid_value(
                    Unexpected::Other(&format!("number {}", format_value(v))),
                    &self,
                ))
            }
        }
    }
    d.deserialize_any(Integer(std::marker::PhantomData))
}

/// Why a dotted path names no field ([`Scenario::unknown_field`] adds the nearest one).
const UNKNOWN_FIELD: &str = "unknown scenario field (`dpcrane scenario --fields` lists them)";

/// An odd integer rule.
const fn odd_in(lo: usize, hi: usize, why: &'static str) -> Rule {
    Rule::Integer {
        lo,
        hi,
        odd: true,
        why,
    }
}

/// An integer range rule.
const fn int_in(lo: usize, hi: usize, why: &'static str) -> Rule {
    Rule::Integer {
        lo,
        hi,
        odd: false,
        why,
    }
}

/// The shortest transport time a scenario may give (`search.upper`,
/// `planner.duration`), s.
pub const MIN_TRANSPORT_TIME: f64 = 1e-9;

/// The rule of [`MIN_TRANSPORT_TIME`].
const MIN_TRANSPORT_TIME_RULE: &str =
    "must be >= 1e-9 s (T² of shorter times underflows in the limit checks)";

/// Every field of a scenario but the `[[obstacles]]` list
/// ([`crate::obstacle::OBSTACLE_FIELDS`]): the one list from which [`Scenario::set`],
/// [`Scenario::set_number`], [`Scenario::field_paths`] (the CLI's `--fields`) and the
/// per-field rules of [`Scenario::violations`] come. The rules are checked in this
/// order, before the rules that relate fields.
pub static FIELDS: &[Field] = {
    use Rule::{Finite, Free, NonNegative, Positive};
    &[
        field!(Number, Positive, crane.trolley_mass),
        field!(Number, Positive, crane.hook_mass),
        field!(Number, Positive, crane.payload_mass),
        field!(Number, Positive, crane.sling_length),
        field!(Number, Positive, crane.gravity),
        field!(Choice(CraneModel), crane.model),
        field!(Number, Positive, limits.trolley_velocity),
        field!(Number, Positive, limits.trolley_acceleration),
        field!(Number, Positive, limits.hook_swing_deg),
        field!(Number, Positive, limits.payload_swing_deg),
        field!(Number, Positive, limits.hook_swing_rate_deg),
        field!(Number, Positive, limits.payload_swing_rate_deg),
        field!(OptionalNumber, Positive, limits.hoist_velocity),
        field!(OptionalNumber, Positive, limits.hoist_acceleration),
        field!(OptionalNumber, Positive, limits.min_rope_length),
        field!(OptionalNumber, Positive, limits.trolley_jerk),
        field!(OptionalNumber, Positive, limits.hoist_jerk),
        field!(OptionalNumber, Positive, control.max_trolley_force),
        field!(OptionalNumber, Positive, control.max_hoist_force),
        field!(Number, NonNegative, control.kp1),
        field!(Number, NonNegative, control.kd1),
        field!(Number, NonNegative, control.kp2),
        field!(Number, NonNegative, control.kd2),
        field!(Number, Positive, control.lqr_q_trolley),
        field!(Number, Positive, control.lqr_q_trolley_rate),
        field!(Number, Positive, control.lqr_q_rope),
        field!(Number, Positive, control.lqr_q_rope_rate),
        field!(Number, Positive, control.lqr_q_hook_swing),
        field!(Number, Positive, control.lqr_q_hook_swing_rate),
        field!(Number, Positive, control.lqr_q_payload_swing),
        field!(Number, Positive, control.lqr_q_payload_swing_rate),
        field!(Number, Positive, control.lqr_r_trolley),
        field!(Number, Positive, control.lqr_r_hoist),
        field!(Number, Finite, task.start),
        field!(Number, Finite, task.target),
        field!(Number, Finite, task.depth),
        field!(Number, NonNegative, task.payload_half_height),
        field!(Number, NonNegative, task.clearance),
        // The paper-form obstacle, the search interval, the grid and the B-spline sizes
        // have rules that relate fields (in `Scenario::violations`).
        field!(OptionalNumber, Free, task.obstacle_position),
        field!(OptionalNumber, Free, task.obstacle_top),
        field!(Number, Free, search.lower),
        field!(Number, Free, search.upper),
        field!(Number, Free, search.tolerance),
        field!(Integer, Free, search.grid_points),
        field!(Choice(SearchAlgorithm), search.algorithm),
        field!(Choice(Method), planner.method),
        field!(Integer, odd_in(3, 31, ""), planner.hoist_order),
        field!(
            Integer,
            int_in(
                9,
                15,
                " (the trolley acceleration needs a continuous x2⁽⁶⁾)"
            ),
            planner.optimal.degree
        ),
        field!(Integer, Free, planner.optimal.coefficients),
        field!(Integer, Free, planner.optimal.lp_grid_points),
        field!(
            Integer,
            odd_in(15, 31, " (y2 must be C7 for the optimal planner)"),
            planner.optimal.hoist_order
        ),
        field!(Number, Free, planner.optimal.tau_min),
        field!(Number, Free, planner.optimal.tau_max),
        field!(Number, Free, planner.optimal.tau_tolerance),
        field!(
            Integer,
            int_in(2, 1000, ""),
            planner.optimal.certification_factor
        ),
        field!(Integer, int_in(0, 100, ""), planner.optimal.max_refinements),
        field!(OptionalNumber, Positive, planner.duration),
        field!(Choice(HoistMode), planner.optimal.hoist),
        field!(
            Integer,
            int_in(9, 15, " (y2 must be C8)"),
            planner.optimal.hoist_degree
        ),
        field!(
            Integer,
            int_in(20, 100, ""),
            planner.optimal.hoist_coefficients
        ),
        field!(
            Integer,
            int_in(101, 4001, ""),
            planner.optimal.hoist_grid_points
        ),
        field!(OptionalNumber, Positive, plant.trolley_mass),
        field!(OptionalNumber, Positive, plant.hook_mass),
        field!(OptionalNumber, Positive, plant.payload_mass),
        field!(OptionalNumber, Positive, plant.sling_length),
        field!(OptionalNumber, Positive, plant.gravity),
        field!(Number, NonNegative, plant.trolley_damping),
        field!(Number, NonNegative, plant.hoist_damping),
        field!(Number, NonNegative, plant.swing_damping),
        // The initial swing angles also stay below 90° (in `Scenario::violations`).
        field!(Number, Finite, plant.initial_hook_swing_deg),
        field!(Number, Finite, plant.initial_payload_swing_deg),
        field!(Number, Finite, plant.wind_force),
        field!(Number, NonNegative, plant.gust_intensity),
        field!(Number, Positive, plant.gust_time_constant),
        field!(
            Integer64,
            int_in(
                0,
                1 << 53,
                " (so that JSON, Python floats and sweep axes hold it exactly)"
            ),
            plant.seed
        ),
    ]
};

/// What a dotted path names.
#[derive(Clone, Copy)]
enum Slot {
    Field(&'static Field),
    Obstacle(usize, ObstacleField),
}

/// True for a non-empty run of ASCII digits.
fn digits(s: &str) -> bool {
    !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit())
}

/// The JSON value of an override's text, as a file would hold it: `none`/`null` for an
/// unset optional field, a string for a name (`choice`), else an integer, a finite
/// number or a boolean, in that order.
fn leaf_value(text: &str, choice: bool) -> std::result::Result<serde_json::Value, String> {
    use serde_json::Value;
    Ok(
        if text.eq_ignore_ascii_case("none") || text.eq_ignore_ascii_case("null") {
            Value::Null
        } else if choice {
            Value::String(text.to_string())
        } else if let Ok(i) = text.parse::<i64>() {
            Value::from(i)
        } else if let Ok(u) = text.parse::<u64>() {
            // Above i64::MAX: still an integer (a usize field reports its own range).
            Value::from(u)
        } else if let Ok(x) = text.parse::<f64>() {
            match serde_json::Number::from_f64(x) {
                Some(n) => Value::Number(n),
                None => return Err(format!("value `{}` must be a finite number", echo(text))),
            }
        } else if let Ok(b) = text.parse::<bool>() {
            Value::Bool(b)
        } else {
            return Err(format!("value `{}` is not a number", echo(text)));
        },
    )
}

/// The paper's crane (Section IV): what a scenario file leaves out of `[crane]`.
fn paper_crane() -> Crane {
    Crane {
        model: CraneModel::Double,
        trolley_mass: 20.0,
        hook_mass: 5.0,
        payload_mass: 1.0,
        sling_length: 0.4,
        gravity: 9.8,
    }
}

/// The paper's task with its wall: what a scenario file without `[task]` has.
fn paper_task() -> Task {
    Task {
        start: 0.0,
        target: 1.5,
        depth: 2.6,
        obstacle_position: Some(0.6),
        obstacle_top: Some(0.8),
        payload_half_height: 0.0,
        clearance: 0.0,
    }
}

/// The paper's limits (30)–(32), no hoist limit: what a scenario file leaves out.
fn paper_limits() -> Limits {
    Limits {
        trolley_velocity: 0.5,
        trolley_acceleration: 0.5,
        hook_swing_deg: 2.0,
        payload_swing_deg: 2.0,
        hook_swing_rate_deg: 5.0,
        payload_swing_rate_deg: 5.0,
        hoist_velocity: None,
        hoist_acceleration: None,
        min_rope_length: None,
        trolley_jerk: None,
        hoist_jerk: None,
    }
}

impl Default for Scenario {
    fn default() -> Self {
        Self::paper()
    }
}

impl Scenario {
    /// The paper's Section IV scenario (Zhang et al. 2021).
    pub fn paper() -> Self {
        Self {
            crane: paper_crane(),
            task: paper_task(),
            limits: paper_limits(),
            search: Search::default(),
            planner: Planner::default(),
            control: Control::default(),
            plant: Plant::default(),
            obstacles: Vec::new(),
        }
    }

    /// What the obstacle spans and rules read of the task.
    pub fn corridor(&self) -> Corridor {
        let t = &self.task;
        Corridor {
            start: t.start,
            target: t.target,
            depth: t.depth,
            margin: t.payload_half_height + t.clearance,
        }
    }

    /// The obstacles in the direction of travel, with required levels, merged where they
    /// touch ([`crate::obstacle::obstacle_spans`]); the paper form gives one zero-width
    /// span at `task.obstacle_position` with level `task.obstacle_top`.
    pub fn obstacle_spans(&self) -> Vec<ObstacleSpan> {
        let t = &self.task;
        let paper = t.obstacle_position.zip(t.obstacle_top);
        obstacle_spans(&self.corridor(), paper, &self.obstacles)
    }

    /// The scenario as TOML text (optional fields that are unset are left out).
    pub fn to_toml_string(&self) -> String {
        toml::to_string(self).expect("a scenario always serializes to TOML")
    }

    /// The scenario as pretty JSON (unset optional fields are `null`).
    pub fn to_json_string(&self) -> String {
        serde_json::to_string_pretty(self).expect("a scenario always serializes to JSON")
    }

    /// All dotted field paths that [`Scenario::set`] accepts (for help texts): the
    /// [`FIELDS`] and `obstacles.<i>.<name>` for every obstacle, in sorted order (each
    /// level by name, obstacles by index).
    pub fn field_paths(&self) -> Vec<String> {
        let mut out: Vec<String> = FIELDS.iter().map(|f| f.path.to_string()).collect();
        out.sort();
        let mut names: Vec<&str> = OBSTACLE_FIELDS.iter().map(|f| f.name).collect();
        names.sort();
        let boxes = (0..self.obstacles.len())
            .flat_map(|i| names.iter().map(move |n| format!("obstacles.{i}.{n}")));
        let at = out.partition_point(|p| p.as_str() < "obstacles");
        out.splice(at..at, boxes);
        out
    }

    /// The message of a path that names no field: where the list is, and the nearest
    /// field path when one is close ([`Scenario::did_you_mean`]).
    pub fn unknown_field(&self, path: &str) -> String {
        format!("{UNKNOWN_FIELD}{}", self.did_you_mean(path))
    }

    /// `; did you mean `P`?` for the field path P nearest to `path`, empty when none is
    /// close (clap's rule for its "similar" tip: Jaro similarity above 0.7; the first of
    /// equally near paths in sorted order).
    pub fn did_you_mean(&self, path: &str) -> String {
        let mut near: Option<(f64, String)> = None;
        for p in self.field_paths() {
            let c = strsim::jaro(path, &p);
            if c > 0.7 && near.as_ref().is_none_or(|(b, _)| c > *b) {
                near = Some((c, p));
            }
        }
        match near {
            Some((_, p)) => format!("; did you mean `{}`?", echo(&p)),
            None => String::new(),
        }
    }

    /// The field `path` names, or why it names none.
    fn locate(&self, path: &str) -> std::result::Result<Slot, &'static str> {
        if let Some(f) = FIELDS.iter().find(|f| f.path == path) {
            return Ok(Slot::Field(f));
        }
        const UNKNOWN: &str = UNKNOWN_FIELD;
        const SECTION: &str = "names a section, not a field";
        // An index as a list index reads it (`+0` and `00` are 0).
        let index = |i: &str| {
            i.parse::<usize>()
                .ok()
                .filter(|&i| i < self.obstacles.len())
        };
        if let Some(rest) = path.strip_prefix("obstacles.") {
            let mut parts = rest.split('.');
            let (i, name, extra) = (parts.next(), parts.next(), parts.next());
            return match (i.and_then(index), name, extra) {
                (Some(_), None, _) => Err(SECTION),
                (Some(i), Some(name), None) => OBSTACLE_FIELDS
                    .iter()
                    .find(|f| f.name == name)
                    .map(|&f| Slot::Obstacle(i, f))
                    .ok_or(UNKNOWN),
                _ => Err(UNKNOWN),
            };
        }
        let section = if path == "obstacles" {
            !self.obstacles.is_empty()
        } else {
            FIELDS.iter().any(|f| {
                f.path
                    .strip_prefix(path)
                    .is_some_and(|r| r.starts_with('.'))
            })
        };
        Err(if section { SECTION } else { UNKNOWN })
    }

    /// Overrides one field by its dotted path, e.g. `crane.payload_mass` = `"5"`, or
    /// `obstacles.0.top`. Numbers, `none` (unsets an optional field) and enum names are
    /// accepted. An unknown path or an unparsable value is an [`Error::Override`].
    /// Does not validate the result; no other field changes.
    pub fn set(&mut self, path: &str, value: &str) -> Result<()> {
        let err = |message: String| Error::Override {
            path: echo(path),
            message,
        };
        let slot = self.locate(path).map_err(|m| {
            err(if m == UNKNOWN_FIELD {
                self.unknown_field(path)
            } else {
                m.into()
            })
        })?;
        let choice = matches!(slot, Slot::Field(f) if matches!(f.access, Access::Choice(_)));
        let leaf = leaf_value(value.trim(), choice).map_err(err)?;
        // The field's own serde type reads the value (so `2.5` for an integer and an
        // unknown enum name are refused in serde's words, as in a file).
        let set = match slot {
            Slot::Field(f) => (f.set)(self, leaf),
            Slot::Obstacle(i, f) => {
                serde_json::from_value(leaf).map(|x| *(f.place)(&mut self.obstacles[i]) = x)
            }
        };
        set.map_err(|e| {
            err(format!(
                "value `{}` is not accepted: {}",
                echo(value.trim()),
                echo(&e.to_string())
            ))
        })
    }

    /// Sets a numeric field by its dotted path without a text round trip (the fast path
    /// of sweeps); any other path falls back to [`Scenario::set`]. Non-finite values are
    /// stored as given so that validation reports them by name.
    pub fn set_number(&mut self, path: &str, v: f64) -> Result<()> {
        let fast = match self.locate(path) {
            Ok(Slot::Field(f)) => match f.access {
                Access::Number(_, place) => {
                    *place(self) = v;
                    true
                }
                Access::OptionalNumber(_, place) => {
                    *place(self) = Some(v);
                    true
                }
                Access::Integer(_) | Access::Choice(_) => false,
            },
            // Only a plain index (digits) takes the fast path.
            Ok(Slot::Obstacle(i, f)) if path.split('.').nth(1).is_some_and(digits) => {
                *(f.place)(&mut self.obstacles[i]) = v;
                true
            }
            _ => false,
        };
        if fast {
            return Ok(());
        }
        if !v.is_finite() {
            return Err(Error::Override {
                path: echo(path),
                message: format!("value `{}` must be a finite number", format_value(v)),
            });
        }
        // The message format (exponents for extremes) parses back to the same value, and
        // an error that echoes it stays short.
        let text = if v.fract() == 0.0 && v.abs() < 1e15 {
            format!("{}", v as i64)
        } else {
            format_value(v)
        };
        self.set(path, &text)
    }

    /// Runs every validation rule and returns all violations (empty when valid): the
    /// rule of each field of [`FIELDS`], in table order, with the rules that relate
    /// fields after the last field they read.
    pub fn violations(&self) -> Vec<Violation> {
        let mut v = Vec::new();
        let mut rows = FIELDS.iter();
        // A single pendulum has no hook: its hook and sling fields are not validated.
        let single = self.crane.model == CraneModel::Single;
        // The per-field rules of the rows up to and including `last`.
        let mut rules_through = |last: &str, v: &mut Vec<Violation>| {
            for f in rows.by_ref() {
                if !(single && SINGLE_UNUSED_FIELDS.contains(&f.path)) {
                    f.check(self, v);
                }
                if f.path == last {
                    return;
                }
            }
            unreachable!("`{last}` is a row of FIELDS");
        };
        rules_through("control.max_hoist_force", &mut v);
        let (c, l) = (&self.crane, &self.limits);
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
        rules_through("task.depth", &mut v);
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
        let l2 = if single { 0.0 } else { c.sling_length };
        let l2_ok = single || (l2.is_finite() && l2 > 0.0);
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
        rules_through("task.clearance", &mut v);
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
        obstacle_violations(
            &self.corridor(),
            l2,
            l.min_rope_length,
            &self.obstacles,
            &mut v,
        );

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
        // x⁽³⁾ involves y2⁽⁷⁾ ((11) through θ1″, (21)): a hoist of order below 15 is not
        // C7 at its breakpoints, where ẍ then jumps (an unbounded trolley jerk).
        if self.limits.trolley_jerk.is_some()
            && self.planner.method == Method::Polynomial
            && self.planner.hoist_order < MIN_JERK_HOIST_ORDER
        {
            v.push(Violation::number(
                "planner.hoist_order",
                self.planner.hoist_order as f64,
                format!("must be at least {MIN_JERK_HOIST_ORDER} with limits.trolley_jerk (x⁽³⁾ involves y2⁽⁷⁾, continuous only for a hoist of order 15 or more)"),
            ));
        }
        if single && self.planner.method == Method::Optimal {
            v.push(Violation {
                field: "planner.method".into(),
                value: Method::Optimal.name().into(),
                rule: "must be polynomial with crane.model = single (the optimal planner models the double pendulum only)".into(),
            });
        }
        // A single pendulum's θ̇, ẋ and l̇ involve tan θ′, hence y2‴: a hoist of order
        // below 7 is not C3 at its breakpoints, where they then jump.
        if single
            && self.planner.method == Method::Polynomial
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
            && self.planner.method == Method::Polynomial
            && self.planner.hoist_order < MIN_SINGLE_HOIST_JERK_ORDER
        {
            v.push(Violation::number(
                "planner.hoist_order",
                self.planner.hoist_order as f64,
                format!("must be at least {MIN_SINGLE_HOIST_JERK_ORDER} with limits.hoist_jerk and crane.model = single (l⁽³⁾ involves y2⁽⁵⁾, continuous only for a hoist of order 11 or more)"),
            ));
        }
        rules_through("planner.optimal.degree", &mut v);
        let o = &self.planner.optimal;
        o.size_violations(&mut v);
        rules_through("planner.optimal.hoist_order", &mut v);
        o.tau_violations(&mut v);
        rules_through("planner.optimal.max_refinements", &mut v);
        rules_through("planner.duration", &mut v);
        if let Some(d) = self.planner.duration.filter(|d| d.is_finite() && *d > 0.0) {
            if d < MIN_TRANSPORT_TIME {
                v.push(Violation::number(
                    "planner.duration",
                    d,
                    MIN_TRANSPORT_TIME_RULE,
                ));
            }
        }
        rules_through("planner.optimal.hoist", &mut v);
        rules_through("plant.initial_payload_swing_deg", &mut v);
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
        rules_through("plant.seed", &mut v);
        debug_assert!(rows.next().is_none(), "every row is checked");
        v
    }

    /// Validates the scenario: `Ok(())` or [`Error::Invalid`] listing every violation.
    pub fn validate(&self) -> Result<()> {
        let v = self.violations();
        if v.is_empty() {
            Ok(())
        } else {
            Err(Error::Invalid(v))
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_is_valid_and_round_trips() {
        let s = Scenario::paper();
        s.validate().unwrap();
        let t = s.to_toml_string();
        assert_eq!(Scenario::from_toml_str(&t).unwrap(), s);
        let j = s.to_json_string();
        assert_eq!(Scenario::from_json_str(&j).unwrap(), s);
    }

    #[test]
    fn unknown_keys_are_rejected_by_name() {
        let t = Scenario::paper()
            .to_toml_string()
            .replace("payload_mass", "payload_mas");
        let e = Scenario::from_toml_str(&t).unwrap_err().to_string();
        assert!(e.contains("payload_mas"), "{e}");
    }

    #[test]
    fn set_overrides_and_rejects_unknown_paths() {
        let mut s = Scenario::paper();
        s.set("crane.payload_mass", "5").unwrap();
        assert_eq!(s.crane.payload_mass, 5.0);
        s.set("limits.hoist_velocity", "1.5").unwrap();
        assert_eq!(s.limits.hoist_velocity, Some(1.5));
        s.set("limits.hoist_velocity", "none").unwrap();
        assert_eq!(s.limits.hoist_velocity, None);
        s.set("search.algorithm", "itp").unwrap();
        assert_eq!(s.search.algorithm, SearchAlgorithm::Itp);
        let e = s.set("crane.payload_mas", "5").unwrap_err().to_string();
        assert!(
            e.contains("crane.payload_mas") && e.contains("unknown"),
            "{e}"
        );
        let e = s
            .set("crane.payload_mass", "heavy")
            .unwrap_err()
            .to_string();
        assert!(e.contains("heavy"), "{e}");
        let e = s.set("search.grid_points", "2.5").unwrap_err().to_string();
        assert!(e.contains("search.grid_points"), "{e}");
        let e = s.set("crane.payload_mass", "nan").unwrap_err().to_string();
        assert!(e.contains("finite"), "{e}");
        // Issue 16 item 10: an integer above i64::MAX stays an integer, so the field's
        // range rule answers, not a float-vs-usize type error.
        let mut big = Scenario::paper();
        big.set("search.grid_points", &u64::MAX.to_string())
            .unwrap();
        assert_eq!(big.search.grid_points as u64, u64::MAX);
        let e = messages(&big);
        assert!(
            e.contains(&format!("must be in 101..={MAX_GRID_POINTS}")) && e.contains("MB"),
            "{e}"
        );
        // An out-of-range coefficients count is reported once, and lp_grid_points does
        // not get an empty range built from it.
        let mut c = Scenario::paper();
        c.set("planner.optimal.coefficients", "100000000").unwrap();
        let e = messages(&c);
        assert!(e.contains("coefficients = 100000000"), "{e}");
        assert!(!e.contains("lp_grid_points"), "{e}");
        c.planner.optimal.lp_grid_points = 30_000;
        assert!(messages(&c).contains("lp_grid_points = 30000: must be at most 20000"));
    }

    /// The leaves of the scenario's JSON tree (unset optional fields are `null` leaves):
    /// an independent route to the field paths.
    fn json_leaves(s: &Scenario) -> Vec<String> {
        fn walk(prefix: &str, v: &serde_json::Value, out: &mut Vec<String>) {
            let join = |k: &str| {
                if prefix.is_empty() {
                    k.to_string()
                } else {
                    format!("{prefix}.{k}")
                }
            };
            match v {
                serde_json::Value::Object(m) => m.iter().for_each(|(k, x)| walk(&join(k), x, out)),
                serde_json::Value::Array(a) => a
                    .iter()
                    .enumerate()
                    .for_each(|(i, x)| walk(&join(&i.to_string()), x, out)),
                _ => out.push(prefix.to_string()),
            }
        }
        let mut out = Vec::new();
        walk("", &serde_json::to_value(s).unwrap(), &mut out);
        out
    }

    /// `set` through the whole scenario's JSON tree, re-parsed (valid for scenarios whose
    /// numbers are all finite): the independent route `set` is checked against.
    fn set_by_reparse(s: &Scenario, path: &str, value: &str) -> Result<Scenario> {
        let err = |message: String| Error::Override {
            path: echo(path),
            message,
        };
        let mut root = serde_json::to_value(s).unwrap();
        let mut node = &mut root;
        for part in path.split('.') {
            node = match node {
                serde_json::Value::Object(m) => m.get_mut(part),
                serde_json::Value::Array(a) => {
                    part.parse::<usize>().ok().and_then(|i| a.get_mut(i))
                }
                _ => None,
            }
            .ok_or_else(|| err(s.unknown_field(path)))?;
        }
        if node.is_object() || node.is_array() {
            return Err(err("names a section, not a field".into()));
        }
        *node = leaf_value(value.trim(), node.is_string()).map_err(err)?;
        serde_json::from_value(root).map_err(|e| {
            err(format!(
                "value `{}` is not accepted: {}",
                echo(value.trim()),
                echo(&e.to_string())
            ))
        })
    }

    /// Scenarios with every optional field unset and set, and with 0, 1 and 12 obstacles.
    fn shapes() -> Vec<Scenario> {
        let mut full = Scenario::paper();
        full.limits.hoist_velocity = Some(1.0);
        full.limits.hoist_acceleration = Some(2.0);
        full.limits.min_rope_length = Some(0.3);
        full.control.max_trolley_force = Some(100.0);
        full.control.max_hoist_force = Some(200.0);
        let mut boxes = Scenario::paper();
        boxes.task.obstacle_position = None;
        boxes.task.obstacle_top = None;
        boxes.obstacles = (0..12)
            .map(|i| Obstacle {
                left: 0.1 * i as f64,
                right: 0.1 * i as f64 + 0.05,
                top: 1.0 + 0.01 * i as f64,
            })
            .collect();
        let mut one = boxes.clone();
        one.obstacles.truncate(1);
        vec![Scenario::paper(), full, boxes, one]
    }

    #[test]
    fn field_paths_are_the_serialized_leaves() {
        for s in shapes() {
            assert_eq!(s.field_paths(), json_leaves(&s));
        }
        // Every field of the table is a distinct leaf, and its kind is its JSON form.
        let s = &shapes()[1];
        let tree = serde_json::to_value(s).unwrap();
        for f in FIELDS {
            assert_eq!(FIELDS.iter().filter(|g| g.path == f.path).count(), 1);
            let leaf = f.path.split('.').fold(&tree, |n, k| &n[k]);
            let ok = match f.kind() {
                FieldKind::Number | FieldKind::OptionalNumber => {
                    leaf.as_f64() == f.number(s) && !leaf.is_u64()
                }
                FieldKind::Integer => leaf.is_u64() && leaf.as_f64() == f.number(s),
                FieldKind::Choice(names) => names.contains(&leaf.as_str().unwrap()),
            };
            assert!(ok, "{}: {leaf}", f.path);
        }
    }

    /// `set` gives what the whole-tree route gives (same scenario or same message), for
    /// every path (and paths that name none) and values of every kind.
    #[test]
    fn set_agrees_with_setting_the_json_tree() {
        let values = [
            "5",
            " 2.5 ",
            "-1",
            "-0",
            "0",
            "1e400",
            "1e-400",
            "nan",
            "-inf",
            "none",
            "NULL",
            "true",
            "heavy",
            "itp",
            "optimal",
            "bisection",
            "18446744073709551616",
            "9223372036854775808",
            "1e7",
            "0x10",
            "",
            "4001",
            "15",
            "1_000",
        ];
        let mut checked = 0;
        for base in shapes() {
            let mut paths = json_leaves(&base);
            paths.extend(
                [
                    "",
                    ".",
                    "crane",
                    "crane.",
                    "planner",
                    "planner.optimal",
                    "planner.optimal.",
                    "obstacles",
                    "obstacles.0",
                    "obstacles.+0.left",
                    "obstacles.00.top",
                    "obstacles.12.left",
                    "obstacles.0.left.x",
                    "obstacles.0.width",
                    "crane.payload_mass.x",
                    "crane..payload_mass",
                    "nope",
                    "search.algorithm.x",
                ]
                .map(String::from),
            );
            for path in &paths {
                for value in values {
                    let mut s = base.clone();
                    let got = s.set(path, value).map(|()| s);
                    assert_eq!(got, set_by_reparse(&base, path, value), "{path} = {value}");
                    checked += 1;
                }
            }
        }
        assert!(checked > 4000, "{checked}");
    }

    /// Each field's own rule gives the message the validation gave field by field.
    #[test]
    fn integer_rules_state_their_range() {
        let cases = [
            ("planner.hoist_order", "33", "planner.hoist_order = 33: must be odd and in 3..=31"),
            ("planner.optimal.degree", "8", "planner.optimal.degree = 8: must be in 9..=15 (the trolley acceleration needs a continuous x2⁽⁶⁾)"),
            ("planner.optimal.hoist_order", "16", "planner.optimal.hoist_order = 16: must be odd and in 15..=31 (y2 must be C7 for the optimal planner)"),
            ("planner.optimal.certification_factor", "1", "planner.optimal.certification_factor = 1: must be in 2..=1000"),
            ("planner.optimal.max_refinements", "101", "planner.optimal.max_refinements = 101: must be <= 100"),
            ("control.kd2", "-1", "control.kd2 = -1: must be finite and >= 0"),
            ("task.clearance", "-0.5", "task.clearance = -0.5: must be finite and >= 0"),
            ("task.start", "1e400", ""),
            ("limits.min_rope_length", "0", "limits.min_rope_length = 0: must be finite and > 0"),
        ];
        for (path, value, want) in cases {
            let mut s = Scenario::paper();
            match s.set(path, value) {
                Ok(()) => assert_eq!(messages(&s), want, "{path}"),
                Err(e) => assert!(e.to_string().contains("finite number"), "{e}"),
            }
        }
        let mut s = Scenario::paper();
        s.task.start = f64::NAN;
        assert!(messages(&s).starts_with("task.start = NaN: must be finite\n"));
        for value in ["31", "3", "9", "15"] {
            let mut s = Scenario::paper();
            s.set("planner.hoist_order", value).unwrap();
            assert_eq!(messages(&s), "", "{value}");
        }
    }

    /// `Limits::get` (a match) reads the field each quantity's table row names.
    #[test]
    fn limits_get_reads_the_named_field() {
        for s in shapes() {
            for spec in SPECS.iter() {
                let f = FIELDS.iter().find(|f| f.path == spec.limit_field).unwrap();
                assert_eq!(s.limits.get(spec.quantity), f.number(&s), "{}", f.path);
            }
        }
    }

    fn messages(s: &Scenario) -> String {
        s.violations()
            .iter()
            .map(|v| v.to_string())
            .collect::<Vec<_>>()
            .join("\n")
    }

    #[test]
    fn every_rule_names_field_value_and_rule() {
        let cases: Vec<(&str, &str, &str)> = vec![
            (
                "crane.payload_mass",
                "-1",
                "crane.payload_mass = -1: must be finite and > 0",
            ),
            (
                "crane.hook_mass",
                "0",
                "crane.hook_mass = 0: must be finite and > 0",
            ),
            (
                "limits.trolley_velocity",
                "0",
                "limits.trolley_velocity = 0: must be finite and > 0",
            ),
            (
                "task.obstacle_position",
                "1.5",
                "task.obstacle_position = 1.5: must lie strictly between",
            ),
            (
                "task.obstacle_position",
                "-0.1",
                "task.obstacle_position = -0.1: must lie strictly between",
            ),
            (
                "task.obstacle_top",
                "2.6",
                "task.obstacle_top = 2.6: must be above",
            ),
            (
                "task.obstacle_top",
                "0.4",
                "task.obstacle_top = 0.4: must be > crane.sling_length",
            ),
            (
                "search.lower",
                "20",
                "search.lower = 20: must be < search.upper",
            ),
            (
                "search.tolerance",
                "0",
                "search.tolerance = 0: must be finite and > 0",
            ),
            (
                "search.tolerance",
                "-1",
                "search.tolerance = -1: must be finite and > 0",
            ),
            (
                "planner.hoist_order",
                "8",
                "planner.hoist_order = 8: must be odd",
            ),
        ];
        for (path, value, expect) in cases {
            let mut s = Scenario::paper();
            s.set(path, value).unwrap();
            let m = messages(&s);
            assert!(m.contains(expect), "{path}={value}: {m}");
            assert!(s
                .validate()
                .unwrap_err()
                .to_string()
                .starts_with("invalid scenario: "));
        }
    }

    #[test]
    fn set_number_agrees_with_set_for_every_numeric_path() {
        let base = Scenario::paper();
        for path in base.field_paths() {
            let mut a = base.clone();
            let mut b = base.clone();
            let ra = a.set_number(&path, 3.0);
            let rb = b.set(&path, "3");
            assert_eq!(ra.is_ok(), rb.is_ok(), "{path}");
            assert_eq!(a, b, "{path}");
        }
        let mut s = base.clone();
        assert!(s.set_number("crane.nope", 1.0).is_err());
        s.set_number("crane.payload_mass", f64::NAN).unwrap();
        assert!(s
            .validate()
            .unwrap_err()
            .to_string()
            .contains("crane.payload_mass = NaN"));
    }

    #[test]
    fn non_finite_values_are_rejected() {
        let mut s = Scenario::paper();
        s.crane.payload_mass = f64::NAN;
        s.limits.payload_swing_deg = f64::INFINITY;
        s.search.upper = f64::NEG_INFINITY;
        let m = messages(&s);
        assert!(m.contains("crane.payload_mass = NaN"), "{m}");
        assert!(m.contains("limits.payload_swing_deg = inf"), "{m}");
        assert!(m.contains("search.upper = -inf"), "{m}");
    }

    #[test]
    fn all_violations_are_collected() {
        let mut s = Scenario::paper();
        s.crane.payload_mass = -1.0;
        s.crane.trolley_mass = 0.0;
        s.search.tolerance = 0.0;
        assert_eq!(s.violations().len(), 3);
    }

    /// Issue 16.18: user text is escaped and cut in one place.
    #[test]
    fn echo_escapes_control_characters_and_cuts() {
        assert_eq!(
            echo("a\u{1b}[31mb\nc\u{202e}"),
            "a\\u{1b}[31mb\\nc\\u{202e}"
        );
        let long = "é".repeat(1000);
        let e = echo(&long);
        assert!(e.starts_with(&"é".repeat(MAX_ECHO_CHARS)));
        assert!(e.ends_with("… (1840 more bytes)"), "{e}");
        // Escaped first, then cut: 1000 ESC sequences give at most MAX_ECHO_CHARS
        // characters of escapes (never a cut inside one), not six times as many.
        let esc = "\u{1b}[2J".repeat(1000);
        let e = echo(&esc);
        let (head, tail) = e.split_once('…').unwrap();
        assert!(head.chars().count() <= MAX_ECHO_CHARS, "{e}");
        assert_eq!(
            head.matches('\\').count(),
            head.matches("\\u{1b}").count(),
            "{e}"
        );
        assert!(
            !e.contains('\u{1b}') && e.len() < MAX_ECHO_CHARS + 30,
            "{e}"
        );
        assert!(tail.ends_with("more bytes)"), "{e}");
        let key = "x\u{1b}[31m".repeat(1000);
        let err = Scenario::from_toml_str(&format!("[crane]\n\"{key}\" = 1\n"))
            .unwrap_err()
            .to_string();
        assert!(
            err.len() < 300 && !err.contains('\u{1b}'),
            "{} {err}",
            err.len()
        );
        let err = Scenario::paper()
            .set("x\u{1b}\ny", "1")
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("`x\\u{1b}\\ny`") && !err.contains('\u{1b}'),
            "{err}"
        );
    }

    /// Issue 16.8 and 16.20: a size cap before parsing; type errors name the dotted
    /// field path (TOML with line and column); a TOML datetime is named as one.
    #[test]
    fn parse_errors_name_the_field_path_and_texts_are_capped() {
        let big = " ".repeat(MAX_SCENARIO_BYTES + 1);
        for e in [Scenario::from_toml_str(&big), Scenario::from_json_str(&big)] {
            assert!(e.unwrap_err().to_string().contains("more than the 1048576"));
        }
        let toml = Scenario::paper().to_toml_string();
        let bad = toml.replace("payload_mass = 1.0", "payload_mass = \"heavy\"");
        let e = Scenario::from_toml_str(&bad).unwrap_err().to_string();
        assert!(
            e.contains("`crane.payload_mass`: invalid type: string") && e.contains("(line "),
            "{e}"
        );
        let bad = toml.replace("payload_mass = 1.0", "payload_mass = 1979-05-27");
        let e = Scenario::from_toml_str(&bad).unwrap_err().to_string();
        assert!(
            e.contains("`crane.payload_mass`: a TOML datetime (1979-05-27)"),
            "{e}"
        );
        let bad = format!("{toml}\n[[obstacles]]\nleft = 1\nright = 2\ntop = true\n");
        let e = Scenario::from_toml_str(&bad).unwrap_err().to_string();
        assert!(
            e.contains("`obstacles.0.top`: invalid type: boolean"),
            "{e}"
        );
        let json = Scenario::paper().to_json_string().replacen(
            "\"gravity\": 9.8",
            "\"gravity\": \"g\"",
            1,
        );
        let e = Scenario::from_json_str(&json).unwrap_err().to_string();
        assert!(e.contains("`crane.gravity`: invalid type: string"), "{e}");
        // Trailing text after the JSON document is still an error.
        let e = Scenario::from_json_str(&format!("{} x", Scenario::paper().to_json_string()));
        assert!(e.is_err());
    }
}
