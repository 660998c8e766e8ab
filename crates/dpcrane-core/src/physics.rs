//! What a plan asks of the hoist, limited or not: the peak rope speed and acceleration
//! and the least rope tension. A plan without hoist limits (the default scenario) moves
//! the rope as fast as the trolley limits allow; these numbers say how fast.

use serde::Serialize;

use crate::plan::{Plan, PlanReport, SAMPLE_COLUMNS};

/// Peaks of the plan's hoist motion and force over [0, T].
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct HoistPhysics {
    /// max |l̇1|, m/s.
    pub peak_hoist_velocity: f64,
    /// max |l̈1|, m/s².
    pub peak_hoist_acceleration: f64,
    /// min of the rope tension −fl (fl the feedforward hoist force; the rope pulls the
    /// load up when it is positive, it would go slack at 0), N.
    pub min_rope_tension: f64,
}

/// The plan summary of `dpcrane plan --format json` and Python's `Plan.to_dict`: the
/// report and the hoist physics.
#[derive(Debug, Clone, Serialize)]
pub struct PlanSummary {
    /// The planner's report.
    #[serde(flatten)]
    pub report: PlanReport,
    /// What the plan asks of the hoist.
    pub hoist: HoistPhysics,
}

/// Uniform samples of t/T ∈ [0, 1] before the polish.
const POINTS: usize = 4001;

/// Golden-section steps of the polish (the bracket shrinks by 0.618 a step: 80 steps
/// take two sample spacings below 1e-16 of T).
const POLISH_STEPS: usize = 80;

fn column(name: &str) -> usize {
    SAMPLE_COLUMNS
        .iter()
        .position(|c| *c == name)
        .expect("a sample column")
}

/// The largest value of `f` on [0, T]: the best of [`POINTS`] uniform samples, polished
/// by a golden-section search between its two neighbours (the peak of a smooth function
/// between samples; never below the best sample).
fn peak(tt: f64, f: impl Fn(f64) -> f64) -> f64 {
    let at = |i: usize| tt * i as f64 / (POINTS - 1) as f64;
    let (mut best_i, mut best) = (0, f(0.0));
    for i in 1..POINTS {
        let v = f(at(i));
        if v > best {
            (best_i, best) = (i, v);
        }
    }
    let (mut a, mut b) = (
        at(best_i.saturating_sub(1)),
        at((best_i + 1).min(POINTS - 1)),
    );
    let g = (5f64.sqrt() - 1.0) / 2.0;
    let (mut c, mut d) = (b - g * (b - a), a + g * (b - a));
    let (mut fc, mut fd) = (f(c), f(d));
    for _ in 0..POLISH_STEPS {
        if fc > fd {
            (b, d, fd) = (d, c, fc);
            c = b - g * (b - a);
            fc = f(c);
        } else {
            (a, c, fc) = (c, d, fd);
            d = a + g * (b - a);
            fd = f(d);
        }
    }
    best.max(fc).max(fd)
}

impl Plan {
    /// What the plan asks of the hoist ([`HoistPhysics`]), from the reference of
    /// [`Plan::sample_row`].
    pub fn hoist_physics(&self) -> HoistPhysics {
        let tt = self.transport_time;
        let (v, a, fl) = (column("l1dot_r"), column("l1ddot_r"), column("fl_ff"));
        HoistPhysics {
            peak_hoist_velocity: peak(tt, |t| self.sample_row(t)[v].abs()),
            peak_hoist_acceleration: peak(tt, |t| self.sample_row(t)[a].abs()),
            min_rope_tension: -peak(tt, |t| self.sample_row(t)[fl]),
        }
    }

    /// The report with the hoist physics ([`PlanSummary`]).
    pub fn summary(&self) -> PlanSummary {
        PlanSummary {
            report: self.report(),
            hoist: self.hoist_physics(),
        }
    }
}
