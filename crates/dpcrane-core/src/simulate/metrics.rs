//! Summary metrics of a simulation run, accumulated step by step (no stored series needed).

use serde::Serialize;

use crate::plan::{Plan, Reference};
use crate::scenario::Scenario;

/// Metrics of one simulation run (JSON keys and CSV columns are part of the contract).
/// Angles in degrees, lengths in m, forces in N.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Metrics {
    /// |x(end) − xd|, m.
    pub final_trolley_error: f64,
    /// max |x − x_r| over the run, m.
    pub max_trolley_tracking_error: f64,
    /// max |l1 − l1_r| over the run, m.
    pub max_rope_tracking_error: f64,
    /// max |θ1|, deg.
    pub max_hook_swing_deg: f64,
    /// max |θ2|, deg.
    pub max_payload_swing_deg: f64,
    /// max |θ̇1|, deg/s.
    pub max_hook_swing_rate_deg: f64,
    /// max |θ̇2|, deg/s.
    pub max_payload_swing_rate_deg: f64,
    /// max |θ1| over [T*, T* + settle], deg.
    pub residual_hook_swing_deg: f64,
    /// max |θ2| over [T*, T* + settle], deg.
    pub residual_payload_swing_deg: f64,
    /// The hook's oscillation left over [T*, T* + settle]: max |θ1 − mean θ1| over that
    /// window, deg (a steady tilt under constant wind does not count).
    pub residual_hook_swing_amplitude_deg: f64,
    /// The payload's oscillation left over [T*, T* + settle]: max |θ2 − mean θ2| over
    /// that window, deg.
    pub residual_payload_swing_amplitude_deg: f64,
    /// max |ẋ|, m/s.
    pub max_trolley_velocity: f64,
    /// max |ẍ|, m/s².
    pub max_trolley_acceleration: f64,
    /// max |fx|, N.
    pub max_trolley_force: f64,
    /// max |fl|, N.
    pub max_hoist_force: f64,
    /// max |l̇1|, m/s.
    pub max_hoist_velocity: f64,
    /// max |l̈1|, m/s².
    pub max_hoist_acceleration: f64,
    /// min l1, m.
    pub min_rope_length: f64,
    /// Smallest signed vertical clearance of the payload (bottom) over any obstacle top
    /// while the payload is over the obstacle, m; negative means a collision; `null`
    /// without obstacle (or if the payload never reached one).
    pub min_obstacle_clearance: Option<f64>,
    /// The same per obstacle, in scenario order (one entry for the paper form).
    pub obstacle_clearance: Vec<Option<f64>>,
    /// Simulated duration, s.
    pub duration: f64,
    /// max |ẍ(tₙ) − ẍ(tₙ₋₁)| / (tₙ − tₙ₋₁) over consecutive steps, m/s³: the trolley
    /// jerk as the finite difference of the trolley acceleration the run applies (for
    /// `prescribed` the reference's, for the force-driven controllers the integrated
    /// model's, both at the start of each step). Each difference is the mean of x⁽³⁾
    /// over the step, so for `prescribed` it is at most the reference's peak jerk and
    /// within dt·max|x⁽⁴⁾|/2 of it.
    pub max_trolley_jerk: f64,
    /// The same for the rope acceleration l̈1, m/s³.
    pub max_hoist_jerk: f64,
}

/// Names of the scalar metrics in CSV order.
pub const METRIC_COLUMNS: [&str; 22] = [
    "final_trolley_error",
    "max_trolley_tracking_error",
    "max_rope_tracking_error",
    "max_hook_swing_deg",
    "max_payload_swing_deg",
    "max_hook_swing_rate_deg",
    "max_payload_swing_rate_deg",
    "residual_hook_swing_deg",
    "residual_payload_swing_deg",
    "residual_hook_swing_amplitude_deg",
    "residual_payload_swing_amplitude_deg",
    "max_trolley_velocity",
    "max_trolley_acceleration",
    "max_trolley_force",
    "max_hoist_force",
    "max_hoist_velocity",
    "max_hoist_acceleration",
    "min_rope_length",
    "min_obstacle_clearance",
    "duration",
    "max_trolley_jerk",
    "max_hoist_jerk",
];

impl Metrics {
    /// Scalar metrics in [`METRIC_COLUMNS`] order (`None` for an absent clearance).
    pub fn values(&self) -> [Option<f64>; 22] {
        [
            Some(self.final_trolley_error),
            Some(self.max_trolley_tracking_error),
            Some(self.max_rope_tracking_error),
            Some(self.max_hook_swing_deg),
            Some(self.max_payload_swing_deg),
            Some(self.max_hook_swing_rate_deg),
            Some(self.max_payload_swing_rate_deg),
            Some(self.residual_hook_swing_deg),
            Some(self.residual_payload_swing_deg),
            Some(self.residual_hook_swing_amplitude_deg),
            Some(self.residual_payload_swing_amplitude_deg),
            Some(self.max_trolley_velocity),
            Some(self.max_trolley_acceleration),
            Some(self.max_trolley_force),
            Some(self.max_hoist_force),
            Some(self.max_hoist_velocity),
            Some(self.max_hoist_acceleration),
            Some(self.min_rope_length),
            self.min_obstacle_clearance,
            Some(self.duration),
            Some(self.max_trolley_jerk),
            Some(self.max_hoist_jerk),
        ]
    }
}

/// One obstacle for the collision check: horizontal extent and top depth.
#[derive(Debug, Clone, Copy)]
struct Box2 {
    lo: f64,
    hi: f64,
    top: f64,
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
    /// stage), the forces, the payload position and the reference.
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

    pub(crate) fn finish(self, plan: &Plan) -> Metrics {
        let deg = 180.0 / std::f64::consts::PI;
        let target = plan.reference(plan.transport_time * 2.0).x[0];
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
        }
    }
}
