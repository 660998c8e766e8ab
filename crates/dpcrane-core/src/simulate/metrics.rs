//! Summary metrics of a simulation run, accumulated step by step (no stored series needed).
//!
//! Every metric is one row of the `metric_table!` invocation below: its name (the field
//! of [`Metrics`], the JSON key and, for a scalar, the CSV column), its unit, its
//! description and the limit it is checked against. The struct, [`METRICS`],
//! [`METRIC_COLUMNS`], [`Metrics::values`] and [`Metrics::broken_limits`] are generated
//! from, or loop over, that one list; the value itself comes from `Accumulator`.

use std::fmt;

use serde::{Deserialize, Serialize};

use crate::error::format_value;
use crate::obstacle::{point_box_distance, segment_box_distance, Obstacle};
use crate::plan::{Plan, Reference};
use crate::quantity::{Bound, Quantity};
use crate::scenario::{CraneModel, Scenario};

/// What a metric is compared with.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MetricLimit {
    /// The scenario's limit on a limited quantity ([`Quantity::spec`]: its field and its
    /// bound — the metric ≤ the limit for a magnitude, ≥ for a minimum). Unset when the
    /// scenario sets no such limit, or the crane has no such quantity
    /// ([`crate::single::ABSENT`]: a single pendulum's hook columns repeat the payload's).
    Quantity(Quantity),
    /// No collision: the clearance ≥ 0 m (set when the metric is, i.e. over an obstacle).
    NoCollision,
}

impl MetricLimit {
    /// The scenario field that holds the limit (`None` for [`MetricLimit::NoCollision`]).
    pub fn field(self) -> Option<&'static str> {
        match self {
            MetricLimit::Quantity(q) => Some(q.spec().limit_field),
            MetricLimit::NoCollision => None,
        }
    }

    /// `true` when the limit is a lower bound (the metric must be ≥ it).
    pub fn is_minimum(self) -> bool {
        match self {
            MetricLimit::Quantity(q) => q.spec().bound == Bound::Minimum,
            MetricLimit::NoCollision => true,
        }
    }

    /// The limit in `s` (in the metric's unit), `None` when it is not set.
    pub fn value(self, s: &Scenario) -> Option<f64> {
        match self {
            MetricLimit::Quantity(q) => {
                if s.crane.model == CraneModel::Single && crate::single::ABSENT.contains(&q) {
                    return None;
                }
                s.limits.get(q)
            }
            MetricLimit::NoCollision => Some(0.0),
        }
    }

    /// Whether `value` breaks `limit` (no tolerance; a NaN breaks every limit).
    pub fn breaks(self, value: f64, limit: f64) -> bool {
        let within = if self.is_minimum() {
            value >= limit
        } else {
            value <= limit
        };
        !within
    }
}

/// Whether a metric is one number (a CSV column) or one number per obstacle.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum MetricKind {
    /// One value (`None` only for an absent clearance): a [`METRIC_COLUMNS`] column.
    Scalar,
    /// One value per obstacle, in scenario order (JSON and Python only).
    PerObstacle,
}

/// One row of the metric table.
#[derive(Debug, Clone, Copy)]
pub struct MetricSpec {
    /// The name: field of [`Metrics`], JSON key, CSV column (scalars).
    pub name: &'static str,
    /// The unit of the value (`deg` for angles).
    pub unit: &'static str,
    /// The field's documentation, its lines joined (starting with a space; see
    /// [`MetricSpec::description`]).
    pub doc: &'static str,
    /// One number or one per obstacle.
    pub kind: MetricKind,
    /// The limit the metric is checked against, if any.
    pub limit: Option<MetricLimit>,
    /// The scalar value of the metric in `m` (`None` for an absent clearance and for a
    /// per-obstacle metric).
    pub get: fn(&Metrics) -> Option<f64>,
}

impl MetricSpec {
    /// What the metric measures (the field's documentation, on one line).
    pub fn description(&self) -> &'static str {
        self.doc.trim()
    }
}

/// A field type of [`Metrics`]: its [`MetricKind`] and scalar value.
trait MetricValue {
    const KIND: MetricKind;
    fn scalar(&self) -> Option<f64>;
}

impl MetricValue for f64 {
    const KIND: MetricKind = MetricKind::Scalar;
    fn scalar(&self) -> Option<f64> {
        Some(*self)
    }
}

impl MetricValue for Option<f64> {
    const KIND: MetricKind = MetricKind::Scalar;
    fn scalar(&self) -> Option<f64> {
        *self
    }
}

impl MetricValue for Vec<Option<f64>> {
    const KIND: MetricKind = MetricKind::PerObstacle;
    fn scalar(&self) -> Option<f64> {
        None
    }
}

/// Generates [`Metrics`] (one field per row, in row order: the JSON key order) and
/// [`METRICS`] (one [`MetricSpec`] per row) from the rows
/// `/// doc` `name: type, "unit", limit;`.
macro_rules! metric_table {
    ($( $(#[doc = $doc:literal])+ $name:ident: $ty:ty, $unit:literal, $limit:expr; )+) => {
        /// Metrics of one simulation run (JSON keys and CSV columns are part of the
        /// contract), one field per row of [`METRICS`]. Angles in degrees, lengths in m,
        /// forces in N.
        #[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
        pub struct Metrics {
            $(
                $(#[doc = $doc])+
                #[doc = ""]
                #[doc = concat!("Unit: ", $unit, ".")]
                pub $name: $ty,
            )+
        }

        /// The metric table: every field of [`Metrics`] in JSON order, with its unit and
        /// limit.
        pub const METRICS: [MetricSpec; [$(stringify!($name)),+].len()] = [
            $(
                MetricSpec {
                    name: stringify!($name),
                    unit: $unit,
                    doc: concat!($($doc),+),
                    kind: <$ty as MetricValue>::KIND,
                    limit: $limit,
                    get: |m: &Metrics| MetricValue::scalar(&m.$name),
                },
            )+
        ];
    };
}

use MetricLimit::{NoCollision, Quantity as Limit};

metric_table! {
    /// |x(end) − xd|.
    final_trolley_error: f64, "m", None;
    /// max |x − x_r| over the run.
    max_trolley_tracking_error: f64, "m", None;
    /// max |l1 − l1_r| over the run.
    max_rope_tracking_error: f64, "m", None;
    /// max |θ1|.
    max_hook_swing_deg: f64, "deg", Some(Limit(Quantity::HookSwing));
    /// max |θ2|.
    max_payload_swing_deg: f64, "deg", Some(Limit(Quantity::PayloadSwing));
    /// max |θ̇1|.
    max_hook_swing_rate_deg: f64, "deg/s", Some(Limit(Quantity::HookSwingRate));
    /// max |θ̇2|.
    max_payload_swing_rate_deg: f64, "deg/s", Some(Limit(Quantity::PayloadSwingRate));
    /// max |θ1| over [T*, T* + settle].
    residual_hook_swing_deg: f64, "deg", None;
    /// max |θ2| over [T*, T* + settle].
    residual_payload_swing_deg: f64, "deg", None;
    /// The hook's oscillation left over [T*, T* + settle]: max |θ1 − mean θ1| over that
    /// window (a steady tilt under constant wind does not count).
    residual_hook_swing_amplitude_deg: f64, "deg", None;
    /// The payload's oscillation left over [T*, T* + settle]: max |θ2 − mean θ2| over
    /// that window.
    residual_payload_swing_amplitude_deg: f64, "deg", None;
    /// max |ẋ|.
    max_trolley_velocity: f64, "m/s", Some(Limit(Quantity::TrolleyVelocity));
    /// max |ẍ|.
    max_trolley_acceleration: f64, "m/s²", Some(Limit(Quantity::TrolleyAcceleration));
    /// max |fx|.
    max_trolley_force: f64, "N", None;
    /// max |fl|.
    max_hoist_force: f64, "N", None;
    /// max |l̇1|.
    max_hoist_velocity: f64, "m/s", Some(Limit(Quantity::HoistVelocity));
    /// max |l̈1|.
    max_hoist_acceleration: f64, "m/s²", Some(Limit(Quantity::HoistAcceleration));
    /// min l1.
    min_rope_length: f64, "m", Some(Limit(Quantity::MinRopeLength));
    /// Smallest signed vertical clearance of the payload (bottom) over any obstacle top
    /// while the payload is over the obstacle; negative means a collision; `null`
    /// without obstacle (or if the payload never reached one).
    min_obstacle_clearance: Option<f64>, "m", Some(NoCollision);
    /// The same per obstacle, in scenario order (one entry for the paper form).
    obstacle_clearance: Vec<Option<f64>>, "m", None;
    /// Simulated duration.
    duration: f64, "s", None;
    /// max |ẍ(tₙ) − ẍ(tₙ₋₁)| / (tₙ − tₙ₋₁) over consecutive steps: the trolley jerk as
    /// the finite difference of the trolley acceleration the run applies (for
    /// `prescribed` the reference's, for the force-driven controllers the integrated
    /// model's, both at the start of each step). Each difference is the mean of x⁽³⁾
    /// over the step, so for `prescribed` it is at most the reference's peak jerk and
    /// within dt·max|x⁽⁴⁾|/2 of it.
    max_trolley_jerk: f64, "m/s³", Some(Limit(Quantity::TrolleyJerk));
    /// The same for the rope acceleration l̈1.
    max_hoist_jerk: f64, "m/s³", Some(Limit(Quantity::HoistJerk));
    /// Smallest signed distance from the rope — the segments trolley–hook and
    /// hook–payload (centre; a single pendulum's one segment trolley–payload) — to any
    /// obstacle over the run, at every step; negative means the rope passes through a
    /// box; `null` without obstacle.
    min_rope_clearance: Option<f64>, "m", Some(NoCollision);
    /// The same for the hook (the end of the rope; a single pendulum's is the payload
    /// centre).
    min_hook_clearance: Option<f64>, "m", Some(NoCollision);
}

/// The number of scalar metrics ([`MetricKind::Scalar`] rows of [`METRICS`]).
pub const METRIC_COLUMN_COUNT: usize = {
    let mut n = 0;
    let mut i = 0;
    while i < METRICS.len() {
        if matches!(METRICS[i].kind, MetricKind::Scalar) {
            n += 1;
        }
        i += 1;
    }
    n
};

/// The positions in [`METRICS`] of the scalar metrics, in CSV order.
const SCALAR_ROWS: [usize; METRIC_COLUMN_COUNT] = {
    let mut out = [0; METRIC_COLUMN_COUNT];
    let (mut i, mut j) = (0, 0);
    while i < METRICS.len() {
        if matches!(METRICS[i].kind, MetricKind::Scalar) {
            out[j] = i;
            j += 1;
        }
        i += 1;
    }
    out
};

/// Names of the scalar metrics in CSV order (the [`MetricKind::Scalar`] rows of
/// [`METRICS`]).
pub const METRIC_COLUMNS: [&str; METRIC_COLUMN_COUNT] = {
    let mut out = [""; METRIC_COLUMN_COUNT];
    let mut j = 0;
    while j < METRIC_COLUMN_COUNT {
        out[j] = METRICS[SCALAR_ROWS[j]].name;
        j += 1;
    }
    out
};

/// A metric of a run beyond its limit ([`Metrics::broken_limits`]).
#[derive(Debug, Clone, Copy)]
pub struct BrokenLimit {
    /// The metric's row of [`METRICS`].
    pub metric: &'static MetricSpec,
    /// The metric's value.
    pub value: f64,
    /// The limit it breaks (in the metric's unit).
    pub limit: f64,
}

impl BrokenLimit {
    /// The limit's row ([`MetricSpec::limit`] of a broken metric is always set).
    fn kind(&self) -> MetricLimit {
        self.metric.limit.unwrap_or(MetricLimit::NoCollision)
    }
}

/// `> limit 2 deg (limits.payload_swing_deg)`; `< limit 0 m (collision)` for a clearance.
impl fmt::Display for BrokenLimit {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        let kind = self.kind();
        let op = if kind.is_minimum() { '<' } else { '>' };
        let why = kind.field().unwrap_or("collision");
        write!(
            f,
            "{op} limit {} {} ({why})",
            format_value(self.limit),
            self.metric.unit
        )
    }
}

impl Metrics {
    /// Scalar metrics in [`METRIC_COLUMNS`] order (`None` for an absent clearance).
    pub fn values(&self) -> [Option<f64>; METRIC_COLUMN_COUNT] {
        SCALAR_ROWS.map(|i| (METRICS[i].get)(self))
    }

    /// Every metric that breaks the limit [`METRICS`] gives it in `s`, in table order: a
    /// metric whose limit is set and whose value is present and beyond it (no
    /// tolerance; a NaN breaks).
    pub fn broken_limits(&self, s: &Scenario) -> Vec<BrokenLimit> {
        METRICS
            .iter()
            .filter_map(|spec| {
                let kind = spec.limit?;
                let (value, limit) = ((spec.get)(self)?, kind.value(s)?);
                kind.breaks(value, limit).then_some(BrokenLimit {
                    metric: spec,
                    value,
                    limit,
                })
            })
            .collect()
    }
}

/// One obstacle for the collision check: horizontal extent and top depth.
#[derive(Debug, Clone, Copy)]
struct Box2 {
    lo: f64,
    hi: f64,
    top: f64,
}

impl Box2 {
    fn solid(self) -> Obstacle {
        Obstacle {
            left: self.lo,
            right: self.hi,
            top: self.top,
        }
    }
}

/// `m[i] = v[i]` where `v[i] > m[i]` (a NaN never replaces a maximum): one vector max.
#[inline(always)]
fn update_max<const N: usize>(m: &mut [f64; N], v: [f64; N]) {
    for i in 0..N {
        m[i] = if v[i] > m[i] { v[i] } else { m[i] };
    }
}

/// Running extrema of a run, updated once per step with a few vector maxima in groups of
/// four laid out like the state, and no multiplications: angles are kept in radians and
/// converted to degrees at the end (rounding is monotone, so the maximum of the converted
/// values is the converted maximum, bit for bit).
pub(crate) struct Accumulator {
    /// Residual swing is measured from this time on (T* − 1e-12).
    residual_from: f64,
    half_height: f64,
    boxes: Vec<Box2>,
    /// The smallest left edge and largest right edge of all boxes: a step whose payload
    /// stays on one side of that span cannot touch or cross any box.
    span: (f64, f64),
    clearance: Vec<Option<f64>>,
    /// Smallest distance of the rope and of the hook to any box so far (`None` before the
    /// first sample and without boxes).
    rope: Option<f64>,
    hook: Option<f64>,
    /// Previous payload sample (NaN before the first: no edge crossing).
    prev_payload: (f64, f64),
    /// max |x − x_r|, |l1 − l1_r|, |θ1|, |θ2|.
    m_q: [f64; 4],
    /// max |ẋ|, |l̇1|, |θ̇1|, |θ̇2|.
    m_qd: [f64; 4],
    /// max |ẍ|, |l̈1|, |fx|, |fl|.
    m_f: [f64; 4],
    /// max θ1, θ2 from T* on (−inf before the first sample).
    m_hi: [f64; 2],
    /// max −θ1, −θ2 from T* on (−inf before the first sample).
    m_lo: [f64; 2],
    /// Σ θ1, Σ θ2 from T* on, the number of samples (exact in f64 below 2⁵³) and 0: one
    /// vector addition a step.
    sum_res: [f64; 4],
    min_l1: f64,
    last_x: f64,
    last_t: f64,
    /// ẍ, l̈1 of the previous sample (NaN before the first: no difference).
    prev_dd: [f64; 2],
    /// max |Δẍ/Δt|, |Δl̈1/Δt|.
    m_jerk: [f64; 2],
}

impl Accumulator {
    pub(crate) fn new(s: &Scenario, transport_time: f64) -> Self {
        let boxes: Vec<Box2> = match (s.task.obstacle_position, s.task.obstacle_top) {
            (Some(xb), Some(lb)) => vec![Box2 {
                lo: xb,
                hi: xb,
                top: lb,
            }],
            _ => s
                .obstacles
                .iter()
                .map(|o| Box2 {
                    lo: o.left,
                    hi: o.right,
                    top: o.top,
                })
                .collect(),
        };
        let span = boxes
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), b| {
                (lo.min(b.lo), hi.max(b.hi))
            });
        Self {
            residual_from: transport_time - 1e-12,
            half_height: if s.task.obstacle_position.is_some() {
                0.0
            } else {
                s.task.payload_half_height
            },
            clearance: vec![None; boxes.len()],
            rope: None,
            hook: None,
            boxes,
            span,
            prev_payload: (f64::NAN, f64::NAN),
            m_q: [0.0; 4],
            m_qd: [0.0; 4],
            m_f: [0.0; 4],
            m_hi: [f64::NEG_INFINITY; 2],
            m_lo: [f64::NEG_INFINITY; 2],
            sum_res: [0.0; 4],
            min_l1: f64::INFINITY,
            last_x: 0.0,
            last_t: 0.0,
            prev_dd: [f64::NAN; 2],
            m_jerk: [0.0; 2],
        }
    }

    fn clear(&mut self, i: usize, y2: f64) {
        let c = self.boxes[i].top - (y2 + self.half_height);
        self.clearance[i] = Some(self.clearance[i].map_or(c, |v: f64| v.min(c)));
    }

    /// One sample at time t: coordinates q, velocities q̇, ẍ and l̈1 (of the first
    /// stage), the forces, the hook position, the payload position and the reference.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub(crate) fn observe(
        &mut self,
        t: f64,
        q: &[f64; 4],
        qd: &[f64; 4],
        xdd: f64,
        l1dd: f64,
        fx: f64,
        fl: f64,
        hook: [f64; 2],
        x2: f64,
        y2: f64,
        r: &Reference,
    ) {
        let rq = [r.x[0], r.l1[0], 0.0, 0.0];
        let mut dq = [0.0; 4];
        for i in 0..4 {
            dq[i] = (q[i] - rq[i]).abs();
        }
        update_max(&mut self.m_q, dq);
        update_max(&mut self.m_qd, qd.map(f64::abs));
        update_max(&mut self.m_f, [xdd.abs(), l1dd.abs(), fx.abs(), fl.abs()]);
        if t >= self.residual_from {
            update_max(&mut self.m_hi, [q[2], q[3]]);
            update_max(&mut self.m_lo, [-q[2], -q[3]]);
            let add = [q[2], q[3], 1.0, 0.0];
            for i in 0..4 {
                self.sum_res[i] += add[i];
            }
        }
        if q[1] < self.min_l1 {
            self.min_l1 = q[1];
        }
        // Jerks as differences over the step (NaN on the first sample, which a maximum
        // ignores).
        let dt = t - self.last_t;
        update_max(
            &mut self.m_jerk,
            [
                ((xdd - self.prev_dd[0]) / dt).abs(),
                ((l1dd - self.prev_dd[1]) / dt).abs(),
            ],
        );
        self.prev_dd = [xdd, l1dd];
        self.last_x = q[0];
        self.last_t = t;
        if !self.boxes.is_empty() {
            self.rope_and_hook(q[0], hook, [x2, y2]);
        }
        // Collision check: samples over each box, plus interpolated edge crossings.
        let (px, py) = self.prev_payload;
        self.prev_payload = (x2, y2);
        let (lo, hi) = self.span;
        if (x2 < lo && px < lo) || (x2 > hi && px > hi) {
            return;
        }
        for i in 0..self.boxes.len() {
            let b = self.boxes[i];
            if x2 >= b.lo && x2 <= b.hi {
                self.clear(i, y2);
            }
            for edge in [b.lo, b.hi] {
                if (px - edge) * (x2 - edge) < 0.0 {
                    let y = py + (edge - px) / (x2 - px) * (y2 - py);
                    self.clear(i, y);
                }
            }
        }
    }

    /// The rope (trolley at (x, 0) – hook – payload) and the hook against every box. A box
    /// farther horizontally from all three points than both minima so far cannot lower
    /// them and is skipped.
    #[inline(never)]
    fn rope_and_hook(&mut self, x: f64, hook: [f64; 2], payload: [f64; 2]) {
        let trolley = [x, 0.0];
        let lo = x.min(hook[0]).min(payload[0]);
        let hi = x.max(hook[0]).max(payload[0]);
        let (mut rope, mut hk) = (self.rope, self.hook);
        for b in &self.boxes {
            let gap = (b.lo - hi).max(lo - b.hi);
            if rope.is_some_and(|r| gap > r) && hk.is_some_and(|h| gap > h) {
                continue;
            }
            let o = b.solid();
            let r = segment_box_distance(&o, trolley, hook)
                .min(segment_box_distance(&o, hook, payload));
            let h = point_box_distance(&o, hook);
            rope = Some(rope.map_or(r, |v| v.min(r)));
            hk = Some(hk.map_or(h, |v| v.min(h)));
        }
        (self.rope, self.hook) = (rope, hk);
    }

    pub(crate) fn finish(self, plan: &Plan) -> Metrics {
        let target = plan.reference(plan.transport_time * 2.0).x[0];
        self.finish_at(target)
    }

    /// The metrics of the run, `final_trolley_error` against the trolley target `target`.
    pub(crate) fn finish_at(self, target: f64) -> Metrics {
        let deg = 180.0 / std::f64::consts::PI;
        let min_c = self
            .clearance
            .iter()
            .flatten()
            .fold(None, |a: Option<f64>, &c| Some(a.map_or(c, |v| v.min(c))));
        let [dx, dl, th1, th2] = self.m_q;
        let [xd, l1d, w1, w2] = self.m_qd;
        let [xdd, l1dd, fx, fl] = self.m_f;
        // max |θ| = max(max θ, max −θ) (0 without a sample, as the maxima start there);
        // max |θ − mean| = max(max θ − mean, mean − min θ).
        let ([hi1, hi2], [lo1, lo2]) = (self.m_hi, self.m_lo);
        let peak = |a: f64, b: f64| [a, b].iter().fold(0.0, |m, &v| if v > m { v } else { m });
        let count = self.sum_res[2];
        let amplitude = |hi: f64, lo: f64, sum: f64| {
            if count == 0.0 {
                return 0.0;
            }
            let mean = sum / count;
            peak(hi - mean, lo + mean)
        };
        Metrics {
            final_trolley_error: (self.last_x - target).abs(),
            max_trolley_tracking_error: dx,
            max_rope_tracking_error: dl,
            max_hook_swing_deg: th1 * deg,
            max_payload_swing_deg: th2 * deg,
            max_hook_swing_rate_deg: w1 * deg,
            max_payload_swing_rate_deg: w2 * deg,
            residual_hook_swing_deg: peak(hi1, lo1) * deg,
            residual_payload_swing_deg: peak(hi2, lo2) * deg,
            residual_hook_swing_amplitude_deg: amplitude(hi1, lo1, self.sum_res[0]) * deg,
            residual_payload_swing_amplitude_deg: amplitude(hi2, lo2, self.sum_res[1]) * deg,
            max_trolley_velocity: xd,
            max_trolley_acceleration: xdd,
            max_trolley_force: fx,
            max_hoist_force: fl,
            max_hoist_velocity: l1d,
            max_hoist_acceleration: l1dd,
            min_rope_length: self.min_l1,
            min_obstacle_clearance: min_c,
            obstacle_clearance: self.clearance,
            duration: self.last_t,
            max_trolley_jerk: self.m_jerk[0],
            max_hoist_jerk: self.m_jerk[1],
            min_rope_clearance: self.rope,
            min_hook_clearance: self.hook,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Metrics with every scalar `v` (and one obstacle at clearance `v`).
    fn all(v: f64) -> Metrics {
        let obj: serde_json::Map<String, serde_json::Value> = METRICS
            .iter()
            .map(|r| {
                let x = match r.kind {
                    MetricKind::Scalar => serde_json::json!(v),
                    MetricKind::PerObstacle => serde_json::json!([v]),
                };
                (r.name.to_string(), x)
            })
            .collect();
        serde_json::from_value(serde_json::Value::Object(obj)).unwrap()
    }

    #[test]
    fn the_table_is_the_struct_its_json_keys_and_the_columns() {
        let m = all(1.5);
        let text = serde_json::to_string(&m).unwrap();
        let keys: Vec<String> = METRICS.iter().map(|r| format!("\"{}\":", r.name)).collect();
        let at: Vec<usize> = keys
            .iter()
            .map(|k| text.find(k.as_str()).unwrap())
            .collect();
        assert!(at.windows(2).all(|w| w[0] < w[1]), "{text}");
        assert_eq!(text.matches("\":").count(), METRICS.len());
        let scalars: Vec<&str> = METRICS
            .iter()
            .filter(|r| r.kind == MetricKind::Scalar)
            .map(|r| r.name)
            .collect();
        assert_eq!(METRIC_COLUMNS.to_vec(), scalars);
        assert_eq!(METRIC_COLUMNS.len(), 24);
        assert_eq!(m.values(), [Some(1.5); 24]);
        assert_eq!((METRICS[3].get)(&m), Some(m.max_hook_swing_deg));
        assert_eq!(
            METRICS[0].description(),
            "|x(end) − xd|.",
            "the doc comment, trimmed"
        );
    }

    #[test]
    fn each_limited_quantity_is_checked_by_one_metric_in_its_unit() {
        for q in Quantity::ALL {
            let rows: Vec<&MetricSpec> = METRICS
                .iter()
                .filter(|r| r.limit == Some(MetricLimit::Quantity(q)))
                .collect();
            assert_eq!(rows.len(), 1, "{q:?}");
            assert_eq!(rows[0].unit, q.spec().unit, "{q:?}");
            assert_eq!(rows[0].limit.unwrap().field(), Some(q.spec().limit_field));
        }
    }

    #[test]
    fn broken_limits_compare_each_bound_without_tolerance() {
        let mut s = Scenario::paper();
        let mut m = all(0.0);
        m.min_rope_length = 1.0;
        assert!(m.broken_limits(&s).is_empty());
        // At the limit is within it; above a magnitude limit or below a minimum breaks.
        m.max_payload_swing_deg = 2.0;
        assert!(m.broken_limits(&s).is_empty());
        m.max_payload_swing_deg = 2.0779;
        s.limits.min_rope_length = Some(1.25);
        m.min_obstacle_clearance = Some(-0.01);
        m.max_hoist_jerk = f64::NAN;
        let b = m.broken_limits(&s);
        let text: Vec<String> = b.iter().map(|b| format!("{} {b}", b.metric.name)).collect();
        assert_eq!(
            text,
            [
                "max_payload_swing_deg > limit 2 deg (limits.payload_swing_deg)",
                "min_rope_length < limit 1.25 m (limits.min_rope_length)",
                "min_obstacle_clearance < limit 0 m (collision)",
            ]
        );
        assert_eq!((b[0].value, b[0].limit), (2.0779, 2.0));
        // A NaN breaks a limit that is set; an unset one is not checked.
        s.limits.hoist_jerk = Some(1.0);
        assert_eq!(m.broken_limits(&s).len(), 4);
        // No clearance (no obstacle reached): nothing to compare.
        m.min_obstacle_clearance = None;
        assert_eq!(m.broken_limits(&s).len(), 3);
        // A single pendulum has no hook limits.
        m.max_hook_swing_deg = 9.0;
        assert_eq!(m.broken_limits(&s).len(), 4);
        s.crane.model = CraneModel::Single;
        assert_eq!(m.broken_limits(&s).len(), 3);
    }
}
