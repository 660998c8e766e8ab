//! The sections of a scenario file — `[crane]`, `[task]`, `[limits]`, `[search]`,
//! `[planner]` (with `[planner.optimal]` and the optional `[planner.robust]`),
//! `[control]`, `[plant]` — as typed values with their serde rules and defaults (the
//! paper's numbers where the paper gives them).
//!
//! Each section's own validation rules live with the field table ([`super::FIELDS`]) and
//! in [`Scenario::violations`](super::Scenario::violations) (the rules that relate fields).

use serde::{Deserialize, Serialize};

use crate::error::format_value;
use crate::quantity::Quantity;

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

    /// The field of an optional limit (`None` for the paper's six, which every scenario
    /// sets).
    pub fn optional_mut(&mut self, q: Quantity) -> Option<&mut Option<f64>> {
        match q {
            Quantity::HoistVelocity => Some(&mut self.hoist_velocity),
            Quantity::HoistAcceleration => Some(&mut self.hoist_acceleration),
            Quantity::MinRopeLength => Some(&mut self.min_rope_length),
            Quantity::TrolleyJerk => Some(&mut self.trolley_jerk),
            Quantity::HoistJerk => Some(&mut self.hoist_jerk),
            _ => None,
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
    /// least 101 ([`MIN_GRID_POINTS`](super::MIN_GRID_POINTS)), at most [`MAX_GRID_POINTS`](super::MAX_GRID_POINTS)
    /// (a plan holds about [`GRID_POINT_BYTES`](super::GRID_POINT_BYTES) bytes a point).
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
    /// Robust planning (`[planner.robust]`, [`RobustOptions`]): the plan keeps its
    /// residual swing bound for every crane in the given parameter ranges. Unset (the
    /// default): the plan is for the crane's own values only. Left out of the TOML and
    /// JSON texts when unset.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub robust: Option<RobustOptions>,
}

impl Default for Planner {
    fn default() -> Self {
        Self {
            method: Method::Polynomial,
            hoist_order: 7,
            optimal: OptimalOptions::default(),
            duration: None,
            robust: None,
        }
    }
}

/// The most grid points per range of `planner.robust.models` and
/// `planner.robust.verification_models`: with three ranges the grid has up to 33³ =
/// 35,937 models, each a nonlinear simulation (and, in the design set, LP rows).
pub const MAX_ROBUST_MODELS: usize = 33;

/// The most models of either robust grid (points per range to the power of the ranges):
/// 33 × 33. A plan with 1,089 design models takes about a minute and 200 MB; 33³ took
/// over 6 GB.
pub const MAX_ROBUST_GRID: usize = 1089;

/// Settings of robust planning (`[planner.robust]`, optional): ranges `[lo, hi]` of the
/// crane's sling length and masses that the plan must hold for, and the bound on the
/// residual swing it keeps on all of them. Each range contains the crane's own value
/// (`crane.sling_length`, …); a range left out is the crane's value only, and a section
/// without any range only verifies the crane's own model.
///
/// Defaults: no ranges, `residual_swing_deg = 0.05`, `models = 5`,
/// `verification_models = 9`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RobustOptions {
    /// Range `[lo, hi]` of the sling length l2, m (0 < lo ≤ hi, containing
    /// `crane.sling_length`). Default: none (the crane's value only). Refused with
    /// `crane.model = "single"` (no sling).
    #[serde(deserialize_with = "range")]
    pub sling_length: Option<[f64; 2]>,
    /// Range `[lo, hi]` of the payload mass m2, kg (containing `crane.payload_mass`).
    /// Default: none.
    #[serde(deserialize_with = "range")]
    pub payload_mass: Option<[f64; 2]>,
    /// Range `[lo, hi]` of the hook mass m1, kg (containing `crane.hook_mass`). Default:
    /// none. Refused with `crane.model = "single"` (no hook).
    #[serde(deserialize_with = "range")]
    pub hook_mass: Option<[f64; 2]>,
    /// Bound on the residual swing amplitude of both angles (hook and payload) after the
    /// move, for every crane in the ranges, degrees. Default 0.05; finite and > 0.
    pub residual_swing_deg: f64,
    /// Points per range of the design grid whose models the planner's program holds
    /// (the corners always included). Default 5; must be in 2..=[`MAX_ROBUST_MODELS`].
    #[serde(deserialize_with = "integer")]
    pub models: usize,
    /// Points per range of the verification grid on which the plan's nonlinear residual
    /// is checked. Default 9; must be in 2..=[`MAX_ROBUST_MODELS`].
    #[serde(deserialize_with = "integer")]
    pub verification_models: usize,
}

impl Default for RobustOptions {
    fn default() -> Self {
        Self {
            sling_length: None,
            payload_mass: None,
            hook_mass: None,
            residual_swing_deg: 0.05,
            models: 5,
            verification_models: 9,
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
    /// Friction feedforward: `flatness_pd` and `lqr` add to their feedforward (fx_ff,
    /// fl_ff) the Coulomb friction of the planned velocities, Fc tanh(ẋ_r / v_s) and
    /// Fc tanh(l̇1_r / v_s), with the plant's `trolley_friction` and `hoist_friction` as
    /// the estimate of Fc (the model of [`Plant::trolley_friction`]). `pd` and
    /// `prescribed` have no feedforward and ignore it. Default false.
    pub friction_compensation: bool,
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
            friction_compensation: false,
        }
    }
}

/// The true crane that `simulate` and `sweep --simulate` integrate (the `[plant]`
/// section, optional): the planner and the controllers' models never see it. Each mass,
/// the sling length and gravity default to the planning [`Crane`]'s value
/// ([`Plant::crane`] resolves them, the one place); damping, friction, the initial swing,
/// the wind and the gusts default to 0, `gust_time_constant` to 1 s and `seed` to 0. Damping and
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
    /// Coulomb (dry) friction of the trolley drive, N: the force
    /// −Fc tanh(ẋ / v_s) with v_s = [`crate::model::FRICTION_VELOCITY`] (0.01 m/s), a
    /// smooth model that the fixed-step integrator steps through the reversals of ẋ.
    /// Default 0.
    pub trolley_friction: f64,
    /// Coulomb friction of the hoist, N: the force −Fc tanh(l̇1 / v_s) on the rope, the
    /// model of `trolley_friction`. Default 0.
    pub hoist_friction: f64,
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
            trolley_friction: 0.0,
            hoist_friction: 0.0,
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

    /// Whether any generalized force beyond the actuators acts (damping, friction, wind,
    /// gusts): without, the simulator runs the ideal model's step loop.
    pub fn loaded(&self) -> bool {
        [
            self.trolley_damping,
            self.hoist_damping,
            self.swing_damping,
            self.trolley_friction,
            self.hoist_friction,
            self.wind_force,
            self.gust_intensity,
        ]
        .iter()
        .any(|&c| c != 0.0)
    }
}

/// The paper's crane (Section IV): what a scenario file leaves out of `[crane]`.
pub(super) fn paper_crane() -> Crane {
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
pub(super) fn paper_task() -> Task {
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
pub(super) fn paper_limits() -> Limits {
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

/// Reads a range `[lo, hi]` of `[planner.robust]` (`null`: unset): exactly two numbers
/// (the TOML reader, unlike JSON's, would drop a third one silently for `[f64; 2]`).
fn range<'de, D: serde::Deserializer<'de>>(
    d: D,
) -> std::result::Result<Option<[f64; 2]>, D::Error> {
    use serde::de::Error;
    match Option::<Vec<f64>>::deserialize(d)? {
        None => Ok(None),
        Some(v) => match v[..] {
            [lo, hi] => Ok(Some([lo, hi])),
            _ => Err(D::Error::invalid_length(
                v.len(),
                &"a range [lo, hi] of two numbers",
            )),
        },
    }
}

/// Reads an integer field from a file, a dict or an override: an integer, or a number
/// with an integral value (`1e3`, `2.0`, as JSON writers and Python floats give them),
/// read exactly; a fraction, a negative number or one past the field's type is refused
/// naming the value. The field's range is its rule ([`FIELDS`](super::FIELDS)), checked
/// by validation.
pub(super) fn integer<'de, D, T>(d: D) -> std::result::Result<T, D::Error>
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
