//! The plan: T*, crossing times, usage, and the reference at any time.
//!
//! References for t ∈ [0, T*] come from the flat outputs through the exact maps
//! ([`crate::flatness`]): x_r from (24) and l1_r = y2 − l2 from (12), i.e. eqs (46)–(47).
//! Before 0 and after T* the flat outputs are held (the bases are constant outside
//! [0, 1]), which gives x_r = xi / xd, l1_r = li − l2 and zero swing — the hold of (46)–(47).

use serde::Serialize;

use crate::basis::Smoothstep;
use crate::constraints::{ConstraintKind, FlatProfile, Grid, Usage, X2Profile};
use crate::dynamics::Params;
use crate::error::Result;
use crate::flatness::{crane_state, CraneState};
use crate::hoist::{obstacle_spans, HoistProfile};
use crate::scenario::{Method, Scenario};
use crate::search::minimal_time;

/// The order of the x2 polynomial (eq 41): 16 boundary conditions (33).
pub const X2_ORDER: usize = 15;

/// The paper's flat profile of a scenario: x2 the order-15 smoothstep, y2 the hoist
/// profile through the obstacles with crossing times from x2.
pub fn flat_profile_polynomial(s: &Scenario) -> FlatProfile {
    let x2 = X2Profile::Polynomial {
        start: s.task.start,
        distance: s.task.target - s.task.start,
        basis: Smoothstep::with_order(X2_ORDER),
    };
    let y2 = hoist_for(s, &x2);
    FlatProfile { x2, y2 }
}

/// The hoist profile of a scenario for a given x2 profile.
pub fn hoist_for(s: &Scenario, x2: &X2Profile) -> HoistProfile {
    let spans = obstacle_spans(s);
    if spans.is_empty() {
        HoistProfile::constant(s.task.depth)
    } else {
        HoistProfile::through(
            s.task.depth,
            &spans,
            |x| x2.crossing(x),
            s.planner.hoist_order,
        )
    }
}

/// One crossing of an obstacle: when the payload reaches its first edge and leaves its last.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Crossing {
    /// Time x2 reaches the obstacle's first edge, s.
    pub entry_time: f64,
    /// Time x2 leaves the obstacle's last edge, s.
    pub exit_time: f64,
}

/// A planned motion.
#[derive(Debug, Clone)]
pub struct Plan {
    /// Planner that made it.
    pub method: Method,
    /// T*, s.
    pub transport_time: f64,
    /// ts: time the payload reaches the (first) obstacle, s; `None` without obstacle.
    pub obstacle_time: Option<f64>,
    /// Crossing times of every obstacle span.
    pub crossings: Vec<Crossing>,
    /// Peak usage of each limit at T*.
    pub usage: Usage,
    /// The constraint with the largest usage.
    pub active_constraint: ConstraintKind,
    /// Feasibility decisions made by the search: dense checks and peak probes for the
    /// polynomial method, LP solves for the optimal method.
    pub feasibility_checks: usize,
    /// The infeasible end of the final bracket, s.
    pub infeasible_below: f64,
    /// Flat outputs in normalized time.
    pub profile: FlatProfile,
    /// Crane parameters of the maps.
    pub params: Params,
}

/// The reference signals a controller needs at one time.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Reference {
    /// x_r, ẋ_r, ẍ_r.
    pub x: [f64; 3],
    /// l1_r, l̇1_r, l̈1_r.
    pub l1: [f64; 3],
    /// Planned θ1, θ̇1 (rad).
    pub theta1: [f64; 2],
    /// Planned θ2, θ̇2 (rad).
    pub theta2: [f64; 2],
    /// Feedforward fx, fl of eqs (1)–(2) along the plan, N.
    pub force: [f64; 2],
    /// Planned payload x2, y2.
    pub payload: [f64; 2],
}

/// Column names of a sampled plan (CSV header, Python dict keys); see [`Plan::sample_row`].
pub const SAMPLE_COLUMNS: [&str; 16] = [
    "t",
    "x_r",
    "xdot_r",
    "xddot_r",
    "l1_r",
    "l1dot_r",
    "l1ddot_r",
    "x2",
    "y2",
    "theta1_deg",
    "theta1dot_deg",
    "theta2_deg",
    "theta2dot_deg",
    "fx_ff",
    "fl_ff",
    "xjerk_r",
];

impl Plan {
    /// The crane state along the plan at time t (any t; held outside [0, T*]).
    pub fn state(&self, t: f64) -> CraneState {
        let tt = self.transport_time;
        let tau = t / tt;
        let (x, y) = self.profile.jets::<{ crate::flatness::ORDER }>(tau, true);
        crane_state(&self.params, &x.rescale_time(tt), &y.rescale_time(tt))
    }

    /// The reference at time t.
    pub fn reference(&self, t: f64) -> Reference {
        let s = self.state(t);
        Reference {
            x: [s.x[0], s.x[1], s.x[2]],
            l1: s.l1,
            theta1: [s.theta1[0], s.theta1[1]],
            theta2: [s.theta2[0], s.theta2[1]],
            force: [s.fx, s.fl],
            payload: [s.x2[0], s.y2[0]],
        }
    }

    /// References at t_k = k·`step`, k = 0…`count`−1: the same values as
    /// [`Plan::reference`] (to rounding), computed eight times at once on vector lanes.
    /// This is the simulator's reference table.
    pub fn reference_table(&self, step: f64, count: usize) -> Vec<Reference> {
        const L: usize = 8;
        let tt = self.transport_time;
        let hold = self.reference(tt * 2.0);
        let p = &self.params;
        let c = p.m1 * p.l2 / (p.m1 + p.m2);
        let mut out = Vec::with_capacity(count);
        let mut k = 0;
        while k < count {
            let t0 = k as f64 * step;
            if t0 >= tt {
                out.push(hold);
                k += 1;
                continue;
            }
            if k + L > count || (k + L - 1) as f64 * step >= tt {
                out.push(self.reference(t0));
                k += 1;
                continue;
            }
            let mut tau = [0.0; L];
            for l in 0..L {
                tau[l] = (k + l) as f64 * step / tt;
            }
            let mut x = match &self.profile.x2 {
                X2Profile::Polynomial {
                    start,
                    distance,
                    basis,
                } => {
                    let mut j = basis.jet_lanes::<7, L>(&tau);
                    for row in j.iter_mut() {
                        for v in row.iter_mut() {
                            *v *= distance;
                        }
                    }
                    for v in j[0].iter_mut() {
                        *v += start;
                    }
                    j
                }
                #[allow(unreachable_patterns)]
                other => {
                    let mut j = [[0.0; L]; 7];
                    for l in 0..L {
                        let jx = other.jet::<7>(tau[l]);
                        for n in 0..7 {
                            j[n][l] = jx.0[n];
                        }
                    }
                    j
                }
            };
            let mut y = self.profile.y2.jets_lanes::<L>(&tau, &[true; L]);
            // Normalized time to time: Taylor coefficient n divided by Tⁿ.
            let mut scale = 1.0;
            for n in 0..7 {
                for l in 0..L {
                    x[n][l] *= scale;
                    y[n][l] *= scale;
                }
                scale /= tt;
            }
            let mut xdd = [[0.0; L]; 5];
            let mut ydd = [[0.0; L]; 5];
            for n in 0..5 {
                let f = ((n + 1) * (n + 2)) as f64;
                for l in 0..L {
                    xdd[n][l] = f * x[n + 2][l];
                    ydd[n][l] = f * y[n + 2][l];
                }
            }
            let mut l1 = [[0.0; L]; 3];
            for l in 0..L {
                l1[0][l] = y[0][l] - p.l2;
                l1[1][l] = y[1][l];
                l1[2][l] = y[2][l];
            }
            let [t20, t21, t22, t10, t11, t12, v1, v2] = crate::constraints::lane_maps(
                [&xdd[0], &xdd[1], &xdd[2], &xdd[3], &xdd[4]],
                [&ydd[0], &ydd[1], &ydd[2], &ydd[3], &ydd[4]],
                [&x[1], &x[2]],
                [&l1[0], &l1[1], &l1[2]],
                p.g,
                c,
                p.l2,
            );
            for l in 0..L {
                let xr = x[0][l] - l1[0][l] * t10[l] - p.l2 * t20[l];
                let q = [xr, l1[0][l], t10[l], t20[l]];
                let qd = [v1[l], l1[1][l], t11[l], t21[l]];
                let qdd = [2.0 * v2[l], 2.0 * l1[2][l], 2.0 * t12[l], 2.0 * t22[l]];
                let (fx, fl) = crate::dynamics::actuator_forces(p, &q, &qd, &qdd);
                out.push(Reference {
                    x: [q[0], qd[0], qdd[0]],
                    l1: [q[1], qd[1], qdd[1]],
                    theta1: [q[2], qd[2]],
                    theta2: [q[3], qd[3]],
                    force: [fx, fl],
                    payload: [x[0][l], y[0][l]],
                });
            }
            k += L;
        }
        out
    }

    /// One row of [`SAMPLE_COLUMNS`] at time t (SI units, angles in degrees).
    pub fn sample_row(&self, t: f64) -> [f64; 16] {
        let s = self.state(t);
        let d = 180.0 / std::f64::consts::PI;
        [
            t,
            s.x[0],
            s.x[1],
            s.x[2],
            s.l1[0],
            s.l1[1],
            s.l1[2],
            s.x2[0],
            s.y2[0],
            s.theta1[0] * d,
            s.theta1[1] * d,
            s.theta2[0] * d,
            s.theta2[1] * d,
            s.fx,
            s.fl,
            s.x[3],
        ]
    }

    /// Sample times 0, dt, 2dt, … up to T* (T* included). `dt` must be finite, > 0 and
    /// give at most 1e8 samples.
    pub fn sample_times(&self, dt: f64) -> Result<Vec<f64>> {
        let count = self.transport_time / dt;
        if !(dt.is_finite() && dt > 0.0 && count <= 1e8) {
            return Err(crate::Error::Invalid(vec![crate::Violation::number(
                "sample_dt",
                dt,
                format!(
                    "must be finite, > 0 and give at most 1e8 samples over T* = {} s",
                    self.transport_time
                ),
            )]));
        }
        let n = count.floor() as usize;
        let mut v: Vec<f64> = (0..=n).map(|i| i as f64 * dt).collect();
        // n·dt may round to just below or above T*: the last sample is T* exactly.
        match v.last_mut() {
            Some(l) if (self.transport_time - *l).abs() <= 1e-6 * dt => *l = self.transport_time,
            _ => v.push(self.transport_time),
        }
        Ok(v)
    }

    /// A dense reference check of the plan (the full time-domain maps at every grid point,
    /// golden-section refinement of every local maximum) on `grid_points` points.
    pub fn certify(&self, scenario: &Scenario, grid_points: usize) -> Usage {
        let mut s = scenario.clone();
        s.search.grid_points = grid_points;
        Grid::new(self.profile.clone(), &s).check_reference(self.transport_time, &self.params)
    }

    /// The summary that the CLI prints as JSON and Python exposes as attributes.
    pub fn report(&self) -> PlanReport {
        PlanReport {
            transport_time: self.transport_time,
            obstacle_time: self.obstacle_time,
            active_constraint: self.active_constraint.name(),
            usage: self.usage,
            feasibility_checks: self.feasibility_checks,
            method: self.method.name(),
            crossings: self.crossings.clone(),
            infeasible_below: self.infeasible_below,
        }
    }
}

/// Serializable plan summary (JSON keys are part of the public contract).
#[derive(Debug, Clone, Serialize)]
pub struct PlanReport {
    /// T*, s.
    pub transport_time: f64,
    /// ts, s (null without obstacle).
    pub obstacle_time: Option<f64>,
    /// Name of the active constraint.
    pub active_constraint: &'static str,
    /// Constraint name → peak / limit.
    pub usage: Usage,
    /// Number of feasibility decisions (polynomial: dense checks and probes; optimal: LP
    /// solves).
    pub feasibility_checks: usize,
    /// `polynomial` or `optimal`.
    pub method: &'static str,
    /// Entry and exit time of every obstacle span.
    pub crossings: Vec<Crossing>,
    /// Infeasible end of the final bracket, s.
    pub infeasible_below: f64,
}

/// Crossing times of a profile's obstacle spans at transport time T.
pub fn crossings_of(s: &Scenario, x2: &X2Profile, transport_time: f64) -> Vec<Crossing> {
    obstacle_spans(s)
        .iter()
        .map(|sp| Crossing {
            entry_time: x2.crossing(sp.entry) * transport_time,
            exit_time: x2.crossing(sp.exit) * transport_time,
        })
        .collect()
}

/// The paper's method: order-15 x2, piecewise y2, Algorithm 1 over T. Validates first.
pub fn plan_polynomial(s: &Scenario) -> Result<Plan> {
    s.validate()?;
    let profile = flat_profile_polynomial(s);
    let grid = Grid::new(profile, s);
    let out = minimal_time(&grid, &s.search)?;
    let profile = grid.profile().clone();
    let t = out.transport_time;
    let crossings = crossings_of(s, &profile.x2, t);
    Ok(Plan {
        method: Method::Polynomial,
        transport_time: t,
        obstacle_time: crossings.first().map(|c| c.entry_time),
        crossings,
        usage: out.at_optimum.usage,
        active_constraint: out.at_optimum.usage.active(),
        feasibility_checks: out.checks,
        infeasible_below: out.infeasible_below,
        profile,
        params: Params::from(&s.crane),
    })
}
