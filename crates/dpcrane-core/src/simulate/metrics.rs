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
}

/// Names of the scalar metrics in CSV order.
pub const METRIC_COLUMNS: [&str; 18] = [
    "final_trolley_error",
    "max_trolley_tracking_error",
    "max_rope_tracking_error",
    "max_hook_swing_deg",
    "max_payload_swing_deg",
    "max_hook_swing_rate_deg",
    "max_payload_swing_rate_deg",
    "residual_hook_swing_deg",
    "residual_payload_swing_deg",
    "max_trolley_velocity",
    "max_trolley_acceleration",
    "max_trolley_force",
    "max_hoist_force",
    "max_hoist_velocity",
    "max_hoist_acceleration",
    "min_rope_length",
    "min_obstacle_clearance",
    "duration",
];

impl Metrics {
    /// Scalar metrics in [`METRIC_COLUMNS`] order (`None` for an absent clearance).
    pub fn values(&self) -> [Option<f64>; 18] {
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
            Some(self.max_trolley_velocity),
            Some(self.max_trolley_acceleration),
            Some(self.max_trolley_force),
            Some(self.max_hoist_force),
            Some(self.max_hoist_velocity),
            Some(self.max_hoist_acceleration),
            Some(self.min_rope_length),
            self.min_obstacle_clearance,
            Some(self.duration),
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

pub(crate) struct Accumulator {
    transport_time: f64,
    half_height: f64,
    boxes: Vec<Box2>,
    clearance: Vec<Option<f64>>,
    prev_payload: Option<(f64, f64)>,
    m: [f64; 16],
    last_x: f64,
    last_t: f64,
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
        let mut m = [0.0; 16];
        m[15] = f64::INFINITY;
        Self {
            transport_time,
            half_height: if s.task.obstacle_position.is_some() {
                0.0
            } else {
                s.task.payload_half_height
            },
            clearance: vec![None; boxes.len()],
            boxes,
            prev_payload: None,
            m,
            last_x: 0.0,
            last_t: 0.0,
        }
    }

    fn clear(&mut self, i: usize, y2: f64) {
        let c = self.boxes[i].top - (y2 + self.half_height);
        self.clearance[i] = Some(self.clearance[i].map_or(c, |v: f64| v.min(c)));
    }

    #[allow(clippy::too_many_arguments)]
    #[inline]
    pub(crate) fn observe(
        &mut self,
        t: f64,
        q: &[f64; 4],
        qd: &[f64; 4],
        xdd: f64,
        fx: f64,
        fl: f64,
        x2: f64,
        y2: f64,
        r: &Reference,
    ) {
        let deg = 180.0 / std::f64::consts::PI;
        let m = &mut self.m;
        let upd = |m: &mut [f64; 16], k: usize, v: f64| {
            if v > m[k] {
                m[k] = v;
            }
        };
        upd(m, 0, (q[0] - r.x[0]).abs());
        upd(m, 1, (q[1] - r.l1[0]).abs());
        upd(m, 2, q[2].abs() * deg);
        upd(m, 3, q[3].abs() * deg);
        upd(m, 4, qd[2].abs() * deg);
        upd(m, 5, qd[3].abs() * deg);
        if t >= self.transport_time - 1e-12 {
            upd(m, 6, q[2].abs() * deg);
            upd(m, 7, q[3].abs() * deg);
        }
        upd(m, 8, qd[0].abs());
        upd(m, 9, xdd.abs());
        upd(m, 10, fx.abs());
        upd(m, 11, fl.abs());
        upd(m, 12, qd[1].abs());
        if q[1] < m[15] {
            m[15] = q[1];
        }
        self.last_x = q[0];
        self.last_t = t;
        // Collision check: samples over each box, plus interpolated edge crossings.
        for i in 0..self.boxes.len() {
            let b = self.boxes[i];
            if x2 >= b.lo && x2 <= b.hi {
                self.clear(i, y2);
            }
            if let Some((px, py)) = self.prev_payload {
                for edge in [b.lo, b.hi] {
                    if (px - edge) * (x2 - edge) < 0.0 {
                        let y = py + (edge - px) / (x2 - px) * (y2 - py);
                        self.clear(i, y);
                    }
                }
            }
        }
        self.prev_payload = Some((x2, y2));
    }

    /// Records the hoist acceleration l̈1 (from the stage derivative).
    #[inline]
    pub(crate) fn observe_hoist_acceleration(&mut self, l1dd: f64) {
        if l1dd.abs() > self.m[13] {
            self.m[13] = l1dd.abs();
        }
    }

    pub(crate) fn finish(self, plan: &Plan) -> Metrics {
        let m = self.m;
        let target = plan.reference(plan.transport_time * 2.0).x[0];
        let min_c = self
            .clearance
            .iter()
            .flatten()
            .fold(None, |a: Option<f64>, &c| Some(a.map_or(c, |v| v.min(c))));
        Metrics {
            final_trolley_error: (self.last_x - target).abs(),
            max_trolley_tracking_error: m[0],
            max_rope_tracking_error: m[1],
            max_hook_swing_deg: m[2],
            max_payload_swing_deg: m[3],
            max_hook_swing_rate_deg: m[4],
            max_payload_swing_rate_deg: m[5],
            residual_hook_swing_deg: m[6],
            residual_payload_swing_deg: m[7],
            max_trolley_velocity: m[8],
            max_trolley_acceleration: m[9],
            max_trolley_force: m[10],
            max_hoist_force: m[11],
            max_hoist_velocity: m[12],
            max_hoist_acceleration: m[13],
            min_rope_length: m[15],
            min_obstacle_clearance: min_c,
            obstacle_clearance: self.clearance,
            duration: self.last_t,
        }
    }
}
