//! The rope and hook clearance of a plan (issue 31 item 5): the planned states' rope —
//! the segments trolley–hook and hook–payload — and hook against every box, on a dense
//! grid of the transport with each sampled local minimum refined.
//!
//! The planned states are the plan's reference ([`Plan::reference`]): the trolley at
//! (x_r, 0) on the rail, the hook at the end of the rope l1_r at the planned angle θ1
//! (x_r + l1_r sin θ1, l1_r cos θ1), the payload at the flat outputs (x2, y2). Distances
//! are [`segment_box_distance`] and [`point_box_distance`] (signed: negative inside a box).
//! The samples are `search.grid_points` (at least [`MIN_POINTS`]) uniform in t/T; each
//! sampled local minimum is refined by golden-section search between its neighbours to
//! [`REFINE_TOLERANCE`] in t/T. Before 0 and after T the crane rests at the start and the
//! target with the rope vertical, which the end samples are.

use crate::obstacle::{point_box_distance, segment_box_distance, Obstacle};
use crate::plan::Plan;
use crate::scenario::Scenario;

/// The fewest samples of the check.
pub const MIN_POINTS: usize = 2001;

/// The golden-section refinement ends when its bracket is this narrow in t/T.
pub const REFINE_TOLERANCE: f64 = 1e-10;

/// The smallest rope and hook clearance of a plan and where.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RopeClearance {
    /// Smallest signed distance of the rope (both segments) to any box, m.
    pub rope: f64,
    /// Where, t/T.
    pub rope_tau: f64,
    /// Which box (scenario order; 0 for the paper form).
    pub rope_box: usize,
    /// Smallest signed distance of the hook to any box, m.
    pub hook: f64,
    /// Where, t/T.
    pub hook_tau: f64,
    /// Which box.
    pub hook_box: usize,
}

/// The boxes of a scenario as solids: the `[[obstacles]]`, or the paper form's zero-width
/// wall at `obstacle_position` from `obstacle_top` down.
pub fn solids(s: &Scenario) -> Vec<Obstacle> {
    match (s.task.obstacle_position, s.task.obstacle_top) {
        (Some(xb), Some(lb)) => vec![Obstacle {
            left: xb,
            right: xb,
            top: lb,
        }],
        _ => s.obstacles.clone(),
    }
}

/// The planned trolley, hook and payload at t/T = `tau`.
pub fn planned_points(plan: &Plan, tau: f64) -> [[f64; 2]; 3] {
    let r = plan.reference(tau * plan.transport_time);
    let (x, l1, th1) = (r.x[0], r.l1[0], r.theta1[0]);
    [[x, 0.0], [x + l1 * th1.sin(), l1 * th1.cos()], r.payload]
}

/// (rope, hook) clearance to box `o` at t/T = `tau`.
fn at(plan: &Plan, o: &Obstacle, tau: f64) -> [f64; 2] {
    let [t, h, p] = planned_points(plan, tau);
    [
        segment_box_distance(o, t, h).min(segment_box_distance(o, h, p)),
        point_box_distance(o, h),
    ]
}

/// The rope and hook clearance of `plan` in `s` (module docs); `None` without obstacle.
pub fn rope_clearance(plan: &Plan, s: &Scenario) -> Option<RopeClearance> {
    let boxes = solids(s);
    if boxes.is_empty() {
        return None;
    }
    let n = s.search.grid_points.max(MIN_POINTS);
    let taus: Vec<f64> = (0..n).map(|i| i as f64 / (n - 1) as f64).collect();
    let mut best = [(f64::INFINITY, 0.0, 0); 2];
    for (k, o) in boxes.iter().enumerate() {
        let vals: Vec<[f64; 2]> = taus.iter().map(|&tau| at(plan, o, tau)).collect();
        for q in 0..2 {
            for i in 0..n {
                let v = vals[i][q];
                let left = if i > 0 { vals[i - 1][q] } else { f64::INFINITY };
                let right = if i + 1 < n {
                    vals[i + 1][q]
                } else {
                    f64::INFINITY
                };
                if !(v <= left && v <= right) {
                    continue;
                }
                let (mut tau, mut value) = (taus[i], v);
                if i > 0 && i + 1 < n {
                    let (t, w) = golden_min(|x| at(plan, o, x)[q], taus[i - 1], taus[i + 1]);
                    if w < value {
                        (tau, value) = (t, w);
                    }
                }
                if value < best[q].0 {
                    best[q] = (value, tau, k);
                }
            }
        }
    }
    let [(rope, rope_tau, rope_box), (hook, hook_tau, hook_box)] = best;
    Some(RopeClearance {
        rope,
        rope_tau,
        rope_box,
        hook,
        hook_tau,
        hook_box,
    })
}

/// Golden-section search for a minimum of `f` on [a, b]: (argument, value).
fn golden_min(f: impl Fn(f64) -> f64, mut a: f64, mut b: f64) -> (f64, f64) {
    let r = 0.5 * (5f64.sqrt() - 1.0);
    let (mut c, mut d) = (b - r * (b - a), a + r * (b - a));
    let (mut fc, mut fd) = (f(c), f(d));
    while b - a > REFINE_TOLERANCE {
        if fc < fd {
            (b, d, fd) = (d, c, fc);
            c = b - r * (b - a);
            fc = f(c);
        } else {
            (a, c, fc) = (c, d, fd);
            d = a + r * (b - a);
            fd = f(d);
        }
    }
    if fc < fd {
        (c, fc)
    } else {
        (d, fd)
    }
}
