//! The scenario: crane, task, limits, search and controller settings, in SI units.
//!
//! Read from TOML or JSON (unknown keys are rejected by name), overridden by dotted paths
//! ([`Scenario::set`]), and checked by one validation pass ([`Scenario::validate`]) that
//! every entry point runs and that lists every broken rule, not only the first.
//!
//! [`Scenario::paper`] holds the numbers of the paper's Section IV and is the default
//! everywhere. Sections `crane`, `task` and `limits` are required in files; `search`,
//! `planner` and `control` default to the paper's values field by field.

use serde::{Deserialize, Serialize};

use crate::error::{format_value, Error, Result, Violation};
use crate::quantity::Quantity;

/// Largest scenario text (TOML or JSON) accepted, bytes: a scenario is a few KiB, so a
/// larger input is a mistake (`--scenario /dev/zero`) and is refused before parsing.
pub const MAX_SCENARIO_BYTES: usize = 1 << 20;

/// Most points of `search.grid_points`: a plan holds about [`GRID_POINT_BYTES`] bytes a
/// grid point (10^6 points: about 180 MB; a sweep holds one plan per job).
pub const MAX_GRID_POINTS: usize = 1_000_000;

/// Memory of a plan per point of `search.grid_points`, bytes (measured: 10^7 points took
/// about 1.8 GB for one plan).
pub const GRID_POINT_BYTES: usize = 180;

/// Most characters of one piece of user text echoed in a message ([`echo`]), counted
/// after escaping, so that a message holding one or two echoes stays one short line.
pub const MAX_ECHO_CHARS: usize = 80;

/// Most characters of a whole message that is itself built from user text (a parser's
/// message, which quotes the input), counted after escaping.
pub const MAX_MESSAGE_CHARS: usize = 200;

/// User text as every message echoes it (field paths, values, file names, axis specs):
/// control characters (ESC, newlines, ...) and invisible direction overrides escaped as
/// `\u{1b}`, `\n`, ..., so that a message is one line and cannot drive the terminal,
/// then cut after [`MAX_ECHO_CHARS`] characters of the escaped text with the size of the
/// rest.
pub fn echo(text: &str) -> String {
    echo_within(text, MAX_ECHO_CHARS)
}

/// [`echo`] with another length limit (for a whole message that holds user text): the
/// escaped text is at most `max_chars` characters, then `… (N more bytes)` (N counts the
/// bytes of `text` not shown).
pub fn echo_within(text: &str, max_chars: usize) -> String {
    let mut out = String::new();
    let mut shown = 0usize;
    for (i, c) in text.char_indices() {
        let invisible = matches!(c, '\u{200b}'..='\u{200f}' | '\u{202a}'..='\u{202e}' | '\u{2066}'..='\u{2069}' | '\u{feff}');
        let piece: String = if c.is_control() || invisible {
            c.escape_default().collect()
        } else {
            c.into()
        };
        let n = piece.chars().count();
        if shown + n > max_chars {
            out.push_str(&format!("… ({} more bytes)", text.len() - i));
            break;
        }
        shown += n;
        out.push_str(&piece);
    }
    out
}

/// A message of a scenario text that cannot be used, as [`Error::Parse`].
fn parse_error(format: &'static str, message: String) -> Error {
    Error::Parse {
        format,
        message: echo_within(&message, MAX_MESSAGE_CHARS),
    }
}

/// The dotted path (`obstacles.0.top`) of a `serde_path_to_error` path; empty at the root.
fn dotted(path: &serde_path_to_error::Path) -> String {
    use serde_path_to_error::Segment;
    let parts: Vec<String> = path
        .iter()
        .filter_map(|s| match s {
            Segment::Seq { index } => Some(index.to_string()),
            Segment::Map { key } | Segment::Enum { variant: key } => Some(echo(key)),
            Segment::Unknown => None,
        })
        .collect();
    parts.join(".")
}

/// Line and column (1-based) of byte `offset` of `text`.
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let head = &text.as_bytes()[..offset.min(text.len())];
    let line = head.iter().filter(|&&b| b == b'\n').count() + 1;
    let start = head.iter().rposition(|&b| b == b'\n').map_or(0, |i| i + 1);
    let column = String::from_utf8_lossy(&head[start..]).chars().count() + 1;
    (line, column)
}

/// The first TOML datetime in `v` (no scenario field holds one), with its dotted path.
fn find_datetime(prefix: &str, v: &toml::Value) -> Option<(String, String)> {
    let join = |k: &str| {
        if prefix.is_empty() {
            k.to_string()
        } else {
            format!("{prefix}.{k}")
        }
    };
    match v {
        toml::Value::Datetime(d) => Some((prefix.to_string(), d.to_string())),
        toml::Value::Table(t) => t.iter().find_map(|(k, x)| find_datetime(&join(k), x)),
        toml::Value::Array(a) => a
            .iter()
            .enumerate()
            .find_map(|(i, x)| find_datetime(&join(&i.to_string()), x)),
        _ => None,
    }
}

/// Refuses a scenario text over [`MAX_SCENARIO_BYTES`].
fn check_size(format: &'static str, len: usize) -> Result<()> {
    if len > MAX_SCENARIO_BYTES {
        return Err(parse_error(
            format,
            format!(
                "the text has {len} bytes, more than the {MAX_SCENARIO_BYTES} a scenario may have"
            ),
        ));
    }
    Ok(())
}

/// Physical parameters of the double-pendulum crane.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Crane {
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

/// The transport task. Depths are measured downward from the trolley rail.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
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

/// A box-shaped obstacle on the floor (general form, `[[obstacles]]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Obstacle {
    /// Left edge of the obstacle, m.
    pub left: f64,
    /// Right edge of the obstacle, m (≥ left).
    pub right: f64,
    /// Depth of the obstacle top below the rail, m.
    pub top: f64,
}

/// Limits of the motion, eqs (30)–(32), plus optional hoist limits.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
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
    /// least 101 ([`crate::search::MIN_GRID_POINTS`]), at most [`MAX_GRID_POINTS`]
    /// (a plan holds about [`GRID_POINT_BYTES`] bytes a point).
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

impl Method {
    /// Every planner method.
    pub const ALL: [Method; 2] = [Method::Polynomial, Method::Optimal];

    /// The name used in files, JSON and the CLI.
    pub fn name(self) -> &'static str {
        match self {
            Method::Polynomial => "polynomial",
            Method::Optimal => "optimal",
        }
    }
}

/// Planner settings. Defaults: `method = "polynomial"`, `hoist_order = 7` (the paper's),
/// `optimal` = [`OptimalOptions::default`].
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Planner {
    /// Which planner.
    pub method: Method,
    /// Odd polynomial order 2k+1 of each hoist piece of y2 (eq 44) for the polynomial
    /// method. The paper's 7 is only C3 at the obstacle crossing; 15 makes y2 C7, so
    /// every map is continuous. The optimal method uses `optimal.hoist_order` instead.
    pub hoist_order: usize,
    /// Settings of the optimal (B-spline + LP) planner, used when `method = "optimal"`.
    #[serde(default)]
    pub optimal: OptimalOptions,
}

impl Default for Planner {
    fn default() -> Self {
        Self {
            method: Method::Polynomial,
            hoist_order: 7,
            optimal: OptimalOptions::default(),
        }
    }
}

/// Settings of the optimal planner ([`crate::optimal`]): x2 is a clamped B-spline whose
/// coefficients a linear program chooses for each transport time T.
///
/// Defaults: `degree = 11`, `coefficients = 40`, `lp_grid_points = 121`, `hoist_order = 15`,
/// `tau_min = 0.2`, `tau_max = 0.8`, `tau_tolerance = 1e-3`, `certification_factor = 10`,
/// `max_refinements = 10`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct OptimalOptions {
    /// Degree p of the B-spline x2 (9…15). The trolley acceleration needs x2⁽⁶⁾ and the
    /// trolley jerk of the reference x2⁽⁷⁾, both continuous for p ≥ 9 (simple knots give
    /// C^{p−1}). Default 11: on the paper's scenario it gives a 1.5 % shorter T* than 9
    /// at about the same solve time; higher degrees gain a little more and cost more.
    pub degree: usize,
    /// Number n of B-spline coefficients. Default 40. The rest conditions (33) fix the
    /// first 8 and the last 8, so n − 16 are free; n must be in 20..=200 and ≥ degree + 1.
    pub coefficients: usize,
    /// Uniformly spaced points in t/T ∈ [0, 1] at which the LP imposes the limits (plus
    /// the obstacle crossing times, and points added by certification). Default 121
    /// (certification refines where needed); must be in 3·coefficients..=20000.
    pub lp_grid_points: usize,
    /// Odd order 2k+1 of each hoist piece of y2 for this planner. Default 15 (y2 is C7,
    /// so the maps do not jump at the crossing); must be odd and in 15..=31.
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
    pub certification_factor: usize,
    /// Certification rounds (each adds the τ of every excess above 0.5 % to the LP grid,
    /// or scales a limit by its measured overshoot, and solves again) before the planner
    /// gives up with a solver error. Default 10; must be ≤ 100.
    pub max_refinements: usize,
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
        }
    }
}

impl OptimalOptions {
    /// Appends the violations of these options (field paths under `planner.optimal`).
    pub fn violations(&self, v: &mut Vec<Violation>) {
        let f = |name: &str| format!("planner.optimal.{name}");
        if !(9..=15).contains(&self.degree) {
            v.push(Violation::number(
                f("degree"),
                self.degree as f64,
                "must be in 9..=15 (the trolley acceleration needs a continuous x2⁽⁶⁾)",
            ));
        }
        if !(20..=crate::optimal::MAX_COEFFICIENTS).contains(&self.coefficients) {
            v.push(Violation::number(
                f("coefficients"),
                self.coefficients as f64,
                format!(
                    "must be in 20..={} (16 are fixed by the rest conditions; with more, clarabel cannot solve the LP reliably)",
                    crate::optimal::MAX_COEFFICIENTS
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
        let min_grid = if self.coefficients <= crate::optimal::MAX_COEFFICIENTS {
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
        let ho = self.hoist_order;
        if ho.is_multiple_of(2) || !(15..=31).contains(&ho) {
            v.push(Violation::number(
                f("hoist_order"),
                ho as f64,
                "must be odd and in 15..=31 (y2 must be C7 for the optimal planner)",
            ));
        }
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
        if !(2..=1000).contains(&self.certification_factor) {
            v.push(Violation::number(
                f("certification_factor"),
                self.certification_factor as f64,
                "must be in 2..=1000",
            ));
        }
        if self.max_refinements > 100 {
            v.push(Violation::number(
                f("max_refinements"),
                self.max_refinements as f64,
                "must be <= 100",
            ));
        }
    }
}

/// Tracking-controller gains and actuator limits. Defaults: the paper's gains
/// `kp1 = 200`, `kd1 = 100`, `kp2 = 1000`, `kd2 = 100`, no saturation.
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
        }
    }
}

/// A complete planning (and simulation) scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Crane parameters.
    pub crane: Crane,
    /// Transport task (start, target, depth, paper-form obstacle).
    pub task: Task,
    /// Motion limits.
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
    /// General obstacles (boxes); empty for the paper form.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub obstacles: Vec<Obstacle>,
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
            crane: Crane {
                trolley_mass: 20.0,
                hook_mass: 5.0,
                payload_mass: 1.0,
                sling_length: 0.4,
                gravity: 9.8,
            },
            task: Task {
                start: 0.0,
                target: 1.5,
                depth: 2.6,
                obstacle_position: Some(0.6),
                obstacle_top: Some(0.8),
                payload_half_height: 0.0,
                clearance: 0.0,
            },
            limits: Limits {
                trolley_velocity: 0.5,
                trolley_acceleration: 0.5,
                hook_swing_deg: 2.0,
                payload_swing_deg: 2.0,
                hook_swing_rate_deg: 5.0,
                payload_swing_rate_deg: 5.0,
                hoist_velocity: None,
                hoist_acceleration: None,
                min_rope_length: None,
            },
            search: Search::default(),
            planner: Planner::default(),
            control: Control::default(),
            obstacles: Vec::new(),
        }
    }

    /// Parses a TOML scenario (unknown keys are errors). Does not validate. Errors name
    /// the dotted field path and the line and column; texts over [`MAX_SCENARIO_BYTES`]
    /// are refused.
    pub fn from_toml_str(text: &str) -> Result<Self> {
        check_size("toml", text.len())?;
        let at = |e: &toml::de::Error| match e.span() {
            Some(span) => {
                let (l, c) = line_column(text, span.start);
                format!(" (line {l}, column {c})")
            }
            None => String::new(),
        };
        let de = toml::Deserializer::parse(text)
            .map_err(|e| parse_error("toml", format!("{}{}", e.message().trim(), at(&e))))?;
        // A datetime deserializes as a private map; name it for what it is.
        if let Ok(v) = toml::from_str::<toml::Value>(text) {
            if let Some((path, d)) = find_datetime("", &v) {
                return Err(parse_error(
                    "toml",
                    format!("`{path}`: a TOML datetime ({d}) is not a value of any scenario field"),
                ));
            }
        }
        serde_path_to_error::deserialize(de).map_err(|e| {
            let path = dotted(e.path());
            let inner = e.inner();
            let field = if path.is_empty() {
                String::new()
            } else {
                format!("`{path}`: ")
            };
            parse_error(
                "toml",
                format!("{field}{}{}", inner.message().trim(), at(inner)),
            )
        })
    }

    /// Parses a JSON scenario (unknown keys are errors). Does not validate. Errors name
    /// the dotted field path; texts over [`MAX_SCENARIO_BYTES`] are refused.
    pub fn from_json_str(text: &str) -> Result<Self> {
        check_size("json", text.len())?;
        let mut de = serde_json::Deserializer::from_str(text);
        let parsed: Self = serde_path_to_error::deserialize(&mut de).map_err(|e| {
            let path = dotted(e.path());
            let field = if path.is_empty() {
                String::new()
            } else {
                format!("`{path}`: ")
            };
            parse_error("json", format!("{field}{}", e.inner()))
        })?;
        de.end().map_err(|e| parse_error("json", e.to_string()))?;
        Ok(parsed)
    }

    /// The scenario as TOML text (optional fields that are unset are left out).
    pub fn to_toml_string(&self) -> String {
        toml::to_string(self).expect("a scenario always serializes to TOML")
    }

    /// The scenario as pretty JSON (unset optional fields are `null`).
    pub fn to_json_string(&self) -> String {
        serde_json::to_string_pretty(self).expect("a scenario always serializes to JSON")
    }

    /// All dotted field paths that [`Scenario::set`] accepts (for help texts).
    pub fn field_paths(&self) -> Vec<String> {
        fn walk(prefix: &str, v: &serde_json::Value, out: &mut Vec<String>) {
            match v {
                serde_json::Value::Object(m) => {
                    for (k, x) in m {
                        let p = if prefix.is_empty() {
                            k.clone()
                        } else {
                            format!("{prefix}.{k}")
                        };
                        walk(&p, x, out);
                    }
                }
                serde_json::Value::Array(a) => {
                    for (i, x) in a.iter().enumerate() {
                        walk(&format!("{prefix}.{i}"), x, out);
                    }
                }
                _ => out.push(prefix.to_string()),
            }
        }
        let mut out = Vec::new();
        walk(
            "",
            &serde_json::to_value(self).expect("serializable"),
            &mut out,
        );
        out
    }

    /// Overrides one field by its dotted path, e.g. `crane.payload_mass` = `"5"`, or
    /// `obstacles.0.top`. Numbers, `none` (unsets an optional field) and enum names are
    /// accepted. An unknown path or an unparsable value is an [`Error::Override`].
    /// Does not validate the result.
    pub fn set(&mut self, path: &str, value: &str) -> Result<()> {
        let err = |message: String| Error::Override {
            path: echo(path),
            message,
        };
        // JSON has no NaN/inf (they become null): stand non-finite values in by 0 for the
        // round trip and restore them after, so that setting one field neither fails on nor
        // silently drops (an optional limit := None) a non-finite value elsewhere.
        let mut clean = self.clone();
        let mut held = Vec::new();
        for (p, x) in clean.f64_slots() {
            if !x.is_finite() && p != path {
                held.push((p, *x));
                *x = 0.0;
            }
        }
        let mut root = serde_json::to_value(&clean).expect("serializable");
        {
            let mut node = &mut root;
            for part in path.split('.') {
                node = match node {
                    serde_json::Value::Object(m) => m.get_mut(part),
                    serde_json::Value::Array(a) => {
                        part.parse::<usize>().ok().and_then(|i| a.get_mut(i))
                    }
                    _ => None,
                }
                .ok_or_else(|| {
                    err("unknown scenario field (see `dpcrane scenario` for the fields)".into())
                })?;
            }
            if node.is_object() || node.is_array() {
                return Err(err("names a section, not a field".into()));
            }
            let text = value.trim();
            let new = if text.eq_ignore_ascii_case("none") || text.eq_ignore_ascii_case("null") {
                serde_json::Value::Null
            } else if node.is_string() {
                serde_json::Value::String(text.to_string())
            } else if let Ok(i) = text.parse::<i64>() {
                serde_json::Value::from(i)
            } else if let Ok(u) = text.parse::<u64>() {
                // Above i64::MAX: still an integer (a usize field reports its own range).
                serde_json::Value::from(u)
            } else if let Ok(x) = text.parse::<f64>() {
                match serde_json::Number::from_f64(x) {
                    Some(n) => serde_json::Value::Number(n),
                    None => {
                        return Err(err(format!(
                            "value `{}` must be a finite number",
                            echo(text)
                        )))
                    }
                }
            } else if let Ok(b) = text.parse::<bool>() {
                serde_json::Value::Bool(b)
            } else {
                return Err(err(format!("value `{}` is not a number", echo(text))));
            };
            *node = new;
        }
        let mut parsed: Scenario = serde_json::from_value(root).map_err(|e| {
            err(format!(
                "value `{}` is not accepted: {}",
                echo(value.trim()),
                echo(&e.to_string())
            ))
        })?;
        for (p, x) in parsed.f64_slots() {
            if let Some(&(_, v)) = held.iter().find(|(q, _)| *q == p) {
                *x = v;
            }
        }
        *self = parsed;
        Ok(())
    }

    /// Every f64 field (and every set optional f64 field) with its dotted path.
    fn f64_slots(&mut self) -> Vec<(String, &mut f64)> {
        let (c, t, l) = (&mut self.crane, &mut self.task, &mut self.limits);
        let (k, o) = (&mut self.control, &mut self.planner.optimal);
        let mut out: Vec<(&str, &mut f64)> = vec![
            ("crane.trolley_mass", &mut c.trolley_mass),
            ("crane.hook_mass", &mut c.hook_mass),
            ("crane.payload_mass", &mut c.payload_mass),
            ("crane.sling_length", &mut c.sling_length),
            ("crane.gravity", &mut c.gravity),
            ("task.start", &mut t.start),
            ("task.target", &mut t.target),
            ("task.depth", &mut t.depth),
            ("task.payload_half_height", &mut t.payload_half_height),
            ("task.clearance", &mut t.clearance),
            ("limits.trolley_velocity", &mut l.trolley_velocity),
            ("limits.trolley_acceleration", &mut l.trolley_acceleration),
            ("limits.hook_swing_deg", &mut l.hook_swing_deg),
            ("limits.payload_swing_deg", &mut l.payload_swing_deg),
            ("limits.hook_swing_rate_deg", &mut l.hook_swing_rate_deg),
            (
                "limits.payload_swing_rate_deg",
                &mut l.payload_swing_rate_deg,
            ),
            ("search.lower", &mut self.search.lower),
            ("search.upper", &mut self.search.upper),
            ("search.tolerance", &mut self.search.tolerance),
            ("control.kp1", &mut k.kp1),
            ("control.kd1", &mut k.kd1),
            ("control.kp2", &mut k.kp2),
            ("control.kd2", &mut k.kd2),
            ("planner.optimal.tau_min", &mut o.tau_min),
            ("planner.optimal.tau_max", &mut o.tau_max),
            ("planner.optimal.tau_tolerance", &mut o.tau_tolerance),
        ];
        for (p, x) in [
            ("task.obstacle_position", &mut t.obstacle_position),
            ("task.obstacle_top", &mut t.obstacle_top),
            ("limits.hoist_velocity", &mut l.hoist_velocity),
            ("limits.hoist_acceleration", &mut l.hoist_acceleration),
            ("limits.min_rope_length", &mut l.min_rope_length),
            ("control.max_trolley_force", &mut k.max_trolley_force),
            ("control.max_hoist_force", &mut k.max_hoist_force),
        ] {
            if let Some(x) = x.as_mut() {
                out.push((p, x));
            }
        }
        let mut out: Vec<(String, &mut f64)> =
            out.into_iter().map(|(p, x)| (p.to_string(), x)).collect();
        for (i, b) in self.obstacles.iter_mut().enumerate() {
            out.push((format!("obstacles.{i}.left"), &mut b.left));
            out.push((format!("obstacles.{i}.right"), &mut b.right));
            out.push((format!("obstacles.{i}.top"), &mut b.top));
        }
        out
    }

    /// Sets a numeric field by its dotted path without a text round trip (the fast path
    /// of sweeps); any other path falls back to [`Scenario::set`]. Non-finite values are
    /// stored as given so that validation reports them by name.
    pub fn set_number(&mut self, path: &str, v: f64) -> Result<()> {
        let slot: Option<&mut f64> = match path {
            "crane.trolley_mass" => Some(&mut self.crane.trolley_mass),
            "crane.hook_mass" => Some(&mut self.crane.hook_mass),
            "crane.payload_mass" => Some(&mut self.crane.payload_mass),
            "crane.sling_length" => Some(&mut self.crane.sling_length),
            "crane.gravity" => Some(&mut self.crane.gravity),
            "task.start" => Some(&mut self.task.start),
            "task.target" => Some(&mut self.task.target),
            "task.depth" => Some(&mut self.task.depth),
            "task.payload_half_height" => Some(&mut self.task.payload_half_height),
            "task.clearance" => Some(&mut self.task.clearance),
            "limits.trolley_velocity" => Some(&mut self.limits.trolley_velocity),
            "limits.trolley_acceleration" => Some(&mut self.limits.trolley_acceleration),
            "limits.hook_swing_deg" => Some(&mut self.limits.hook_swing_deg),
            "limits.payload_swing_deg" => Some(&mut self.limits.payload_swing_deg),
            "limits.hook_swing_rate_deg" => Some(&mut self.limits.hook_swing_rate_deg),
            "limits.payload_swing_rate_deg" => Some(&mut self.limits.payload_swing_rate_deg),
            "search.lower" => Some(&mut self.search.lower),
            "search.upper" => Some(&mut self.search.upper),
            "search.tolerance" => Some(&mut self.search.tolerance),
            "control.kp1" => Some(&mut self.control.kp1),
            "control.kd1" => Some(&mut self.control.kd1),
            "control.kp2" => Some(&mut self.control.kp2),
            "control.kd2" => Some(&mut self.control.kd2),
            _ => None,
        };
        if let Some(slot) = slot {
            *slot = v;
            return Ok(());
        }
        let opt: Option<&mut Option<f64>> = match path {
            "task.obstacle_position" => Some(&mut self.task.obstacle_position),
            "task.obstacle_top" => Some(&mut self.task.obstacle_top),
            "limits.hoist_velocity" => Some(&mut self.limits.hoist_velocity),
            "limits.hoist_acceleration" => Some(&mut self.limits.hoist_acceleration),
            "limits.min_rope_length" => Some(&mut self.limits.min_rope_length),
            "control.max_trolley_force" => Some(&mut self.control.max_trolley_force),
            "control.max_hoist_force" => Some(&mut self.control.max_hoist_force),
            _ => None,
        };
        if let Some(slot) = opt {
            *slot = Some(v);
            return Ok(());
        }
        if let Some(rest) = path.strip_prefix("obstacles.") {
            if let Some((i, field)) = rest.split_once('.') {
                if let (Ok(i), true) = (i.parse::<usize>(), i.chars().all(|c| c.is_ascii_digit())) {
                    if let Some(o) = self.obstacles.get_mut(i) {
                        let slot = match field {
                            "left" => Some(&mut o.left),
                            "right" => Some(&mut o.right),
                            "top" => Some(&mut o.top),
                            _ => None,
                        };
                        if let Some(slot) = slot {
                            *slot = v;
                            return Ok(());
                        }
                    }
                }
            }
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

    /// Runs every validation rule and returns all violations (empty when valid).
    pub fn violations(&self) -> Vec<Violation> {
        let mut v = Vec::new();
        let mut positive = |field: &str, x: f64| {
            if !(x.is_finite() && x > 0.0) {
                v.push(Violation::number(field, x, "must be finite and > 0"));
            }
        };
        let c = &self.crane;
        positive("crane.trolley_mass", c.trolley_mass);
        positive("crane.hook_mass", c.hook_mass);
        positive("crane.payload_mass", c.payload_mass);
        positive("crane.sling_length", c.sling_length);
        positive("crane.gravity", c.gravity);
        let l = &self.limits;
        positive("limits.trolley_velocity", l.trolley_velocity);
        positive("limits.trolley_acceleration", l.trolley_acceleration);
        positive("limits.hook_swing_deg", l.hook_swing_deg);
        positive("limits.payload_swing_deg", l.payload_swing_deg);
        positive("limits.hook_swing_rate_deg", l.hook_swing_rate_deg);
        positive("limits.payload_swing_rate_deg", l.payload_swing_rate_deg);
        if let Some(x) = l.hoist_velocity {
            positive("limits.hoist_velocity", x);
        }
        if let Some(x) = l.hoist_acceleration {
            positive("limits.hoist_acceleration", x);
        }
        if let Some(x) = l.min_rope_length {
            positive("limits.min_rope_length", x);
        }
        let ctl = &self.control;
        if let Some(x) = ctl.max_trolley_force {
            positive("control.max_trolley_force", x);
        }
        if let Some(x) = ctl.max_hoist_force {
            positive("control.max_hoist_force", x);
        }
        // Angle limits so small that they underflow to 0 rad would divide 0 by 0.
        for (field, x) in [
            ("limits.hook_swing_deg", l.hook_swing_deg),
            ("limits.payload_swing_deg", l.payload_swing_deg),
            ("limits.hook_swing_rate_deg", l.hook_swing_rate_deg),
            ("limits.payload_swing_rate_deg", l.payload_swing_rate_deg),
        ] {
            if x.is_finite() && x > 0.0 && x * (std::f64::consts::PI / 180.0) == 0.0 {
                v.push(Violation::number(field, x, "underflows to 0 in radians"));
            }
        }
        // Finite inputs whose products overflow would give ±inf / NaN forces in the plan.
        let crane_ok = [c.trolley_mass, c.hook_mass, c.payload_mass, c.gravity]
            .iter()
            .all(|x| x.is_finite() && *x > 0.0);
        let weight = (c.trolley_mass + c.hook_mass + c.payload_mass) * c.gravity;
        if crane_ok && !weight.is_finite() {
            v.push(Violation::number(
                "crane.gravity",
                c.gravity,
                "(trolley_mass + hook_mass + payload_mass) × gravity overflows double precision",
            ));
        }
        for (name, g) in [
            ("control.kp1", ctl.kp1),
            ("control.kd1", ctl.kd1),
            ("control.kp2", ctl.kp2),
            ("control.kd2", ctl.kd2),
        ] {
            if !(g.is_finite() && g >= 0.0) {
                v.push(Violation::number(name, g, "must be finite and >= 0"));
            }
        }

        let t = &self.task;
        let mut finite = |field: &str, x: f64| {
            if !x.is_finite() {
                v.push(Violation::number(field, x, "must be finite"));
                false
            } else {
                true
            }
        };
        let ok_start = finite("task.start", t.start);
        let ok_target = finite("task.target", t.target);
        let ok_depth = finite("task.depth", t.depth);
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
        let l2 = c.sling_length;
        let l2_ok = l2.is_finite() && l2 > 0.0;
        if ok_depth && l2_ok && t.depth <= l2 {
            v.push(Violation::number(
                "task.depth",
                t.depth,
                format!("must be > crane.sling_length = {} (rope length depth − sling_length must stay > 0)", format_value(l2)),
            ));
        }
        if let (Some(minr), true, true) = (l.min_rope_length, ok_depth, l2_ok) {
            if minr.is_finite() && t.depth - l2 < minr {
                v.push(Violation::number(
                    "task.depth",
                    t.depth,
                    format!("rope length at rest depth − sling_length = {} is below limits.min_rope_length = {}", format_value(t.depth - l2), format_value(minr)),
                ));
            }
        }
        for (field, x) in [
            ("task.payload_half_height", t.payload_half_height),
            ("task.clearance", t.clearance),
        ] {
            if !(x.is_finite() && x >= 0.0) {
                v.push(Violation::number(field, x, "must be finite and >= 0"));
            }
        }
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
                            format!("must be > crane.sling_length = {}: the rope length obstacle_top − sling_length would vanish", format_value(l2)),
                        ));
                    }
                    if let Some(minr) = l.min_rope_length {
                        if minr.is_finite() && l2_ok && lb - l2 < minr {
                            v.push(Violation::number(
                                "task.obstacle_top",
                                lb,
                                format!("rope length over the obstacle obstacle_top − sling_length = {} is below limits.min_rope_length = {}", format_value(lb - l2), format_value(minr)),
                            ));
                        }
                    }
                }
            }
            (None, None) => {}
        }
        crate::hoist::validate_obstacles(self, &mut v);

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
        } else if s.upper < 1e-9 {
            v.push(Violation::number(
                "search.upper",
                s.upper,
                "must be >= 1e-9 s (T² of shorter times underflows in the limit checks)",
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
        if !(crate::search::MIN_GRID_POINTS..=MAX_GRID_POINTS).contains(&s.grid_points) {
            v.push(Violation::number(
                "search.grid_points",
                s.grid_points as f64,
                format!(
                    "must be in {}..={MAX_GRID_POINTS} (a coarser grid does not resolve the peaks of the flat outputs; a plan holds about {GRID_POINT_BYTES} bytes a point, {} MB at the most, and every sweep job its own)",
                    crate::search::MIN_GRID_POINTS,
                    MAX_GRID_POINTS * GRID_POINT_BYTES / 1_000_000
                ),
            ));
        }
        let ho = self.planner.hoist_order;
        if ho.is_multiple_of(2) || !(3..=31).contains(&ho) {
            v.push(Violation::number(
                "planner.hoist_order",
                ho as f64,
                "must be odd and in 3..=31",
            ));
        }
        self.planner.optimal.violations(&mut v);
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
