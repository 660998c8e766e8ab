//! The plan: T*, crossing times, usage, and the reference at any time.
//!
//! References for t ∈ [0, T*] come from the flat outputs through the exact maps
//! ([`crate::flatness`]): x_r from (24) and l1_r = y2 − l2 from (12), i.e. eqs (46)–(47).
//! Before 0 and after T* the flat outputs are held (the bases are constant outside
//! [0, 1]), which gives x_r = xi / xd, l1_r = li − l2 and zero swing — the hold of (46)–(47).

use serde::{Deserialize, Serialize};

use crate::basis::Smoothstep;
use crate::constraints::{ConstraintKind, FlatProfile, Grid, GridSpec, Usage, X2Profile};
use crate::dynamics::Params;
use crate::error::{Result, MAX_SAMPLES};
use crate::flatness::{crane_state, CraneState};
use crate::hoist::HoistProfile;
use crate::kernel::{hook_ratio, Inputs, Maps};
use crate::obstacle::ObstacleSpan;
use crate::problem::{PlanOptions, Problem};
use crate::scenario::{CraneModel, Method, Scenario};
use crate::search::{fixed_time, fixed_time_with, minimal_time, minimal_time_with, SearchOutcome};
use crate::single::SingleGrid;

/// The order of the x2 polynomial (eq 41): 16 boundary conditions (33).
pub const X2_ORDER: usize = 15;

/// [`Plan::sample_times`]: a last sample n·dt within this fraction of dt of T* is T*
/// itself. The rounding of n·dt is at most n ulps of dt, below 1.2e-8·dt for the largest
/// n allowed ([`MAX_SAMPLES`]), so a last sample this close is T* up to rounding, and a
/// genuine remainder shorter than a millionth of dt is not worth a sample of its own.
const LAST_SAMPLE_SNAP: f64 = 1e-6;

/// The paper's flat profile of a scenario: x2 the order-15 smoothstep, y2 the hoist
/// profile through the obstacles with crossing times from x2.
pub fn flat_profile_polynomial(s: &Scenario) -> FlatProfile {
    Problem::new(s).polynomial_profile()
}

/// The hoist profile of a scenario for a given x2 profile.
pub fn hoist_for(s: &Scenario, x2: &X2Profile) -> HoistProfile {
    Problem::new(s).hoist_for(x2)
}

impl Problem<'_> {
    /// [`flat_profile_polynomial`] of the problem's scenario.
    pub(crate) fn polynomial_profile(&self) -> FlatProfile {
        let x2 = X2Profile::Polynomial {
            start: self.start,
            distance: self.target - self.start,
            basis: Smoothstep::with_order(X2_ORDER),
        };
        let y2 = self.hoist_for(&x2);
        FlatProfile { x2, y2 }
    }

    /// [`hoist_for`] of the problem's scenario.
    pub(crate) fn hoist_for(&self, x2: &X2Profile) -> HoistProfile {
        if self.spans.is_empty() {
            HoistProfile::constant(self.depth)
        } else {
            HoistProfile::through(
                self.depth,
                &self.spans,
                |x| x2.crossing(x),
                self.hoist_order,
            )
        }
    }

    /// [`crossings_of`] of the problem's spans.
    pub(crate) fn crossings_of(&self, x2: &X2Profile, transport_time: f64) -> Vec<Crossing> {
        crossings_through(&self.spans, x2, transport_time)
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

/// The start plan of the co-optimizer's SLP (`start_method` in the plan's report).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StartMethod {
    /// The fixed-hoist optimal plan (`planner.optimal.hoist = "fixed"`).
    FixedHoist,
    /// The polynomial plan.
    Polynomial,
    /// The polynomial shape at `search.upper`: neither start plan exists.
    PolynomialShape,
    /// The co-optimized plan of the default spline sizes (finer splines than the defaults).
    DefaultSizes,
}

impl StartMethod {
    /// Every start, in the order of the enum.
    pub const ALL: [StartMethod; 4] = [
        StartMethod::FixedHoist,
        StartMethod::Polynomial,
        StartMethod::PolynomialShape,
        StartMethod::DefaultSizes,
    ];

    /// The start of a name of [`StartMethod::name`].
    pub fn from_name(name: &str) -> Option<StartMethod> {
        StartMethod::ALL.into_iter().find(|m| m.name() == name)
    }

    /// The name in the plan's report: `fixed_hoist`, `polynomial`, `polynomial_shape` or
    /// `default_sizes`.
    pub fn name(self) -> &'static str {
        match self {
            StartMethod::FixedHoist => "fixed_hoist",
            StartMethod::Polynomial => "polynomial",
            StartMethod::PolynomialShape => "polynomial_shape",
            StartMethod::DefaultSizes => "default_sizes",
        }
    }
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
    /// LP/QP solves of the optimal planners: the fixed hoist's LPs; the co-optimizer's
    /// step programs plus its fixed-hoist start's LPs. 0 for the polynomial method.
    pub solves: usize,
    /// The plan the co-optimizer's SLP started from (when the SLP found nothing shorter,
    /// the plan is that start itself); `None` for the other planners and at a fixed
    /// duration.
    pub start_method: Option<StartMethod>,
    /// The infeasible end of the final bracket, s (0 when `search.lower` is feasible, and
    /// for a plan at `planner.duration`).
    pub infeasible_below: f64,
    /// False when T is not a searched optimum: `search.lower` > 0 turned out feasible
    /// (then T* is `search.lower`, the optimum may be shorter, and nothing below
    /// `search.lower` was checked), or T is `planner.duration`.
    pub bracket_contains_optimum: bool,
    /// Flat outputs in normalized time.
    pub profile: FlatProfile,
    /// Crane parameters of the maps.
    pub params: Params,
    /// What robust planning (`[planner.robust]`) reports about the plan; `None` without
    /// robust planning.
    pub robust: Option<RobustReport>,
}

/// One crane model of robust planning: the values that differ between models.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobustModel {
    /// Sling length l2, m.
    pub sling_length: f64,
    /// Hook mass m1, kg.
    pub hook_mass: f64,
    /// Payload mass m2, kg.
    pub payload_mass: f64,
}

/// What robust planning ([planner.robust]) reports about a plan.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RobustReport {
    /// The worst residual swing amplitude (hook or payload, prescribed to the nonlinear model,
    /// over 10 s after the move) over the verification grid, degrees.
    pub residual_deg: f64,
    /// The model where it occurs.
    pub worst: RobustModel,
    /// Models in the design set of the final program (0 for the polynomial method: it has no freedom).
    pub design_models: usize,
    /// Models of the verification grid.
    pub verification_models: usize,
    /// The residual bound the final program kept on its design models (after the
    /// nonlinear/linear correction), degrees.
    pub bound_deg: f64,
}

impl RobustReport {
    /// The report in one line, as `dpcrane plan` prints it: `worst residual 0.048 deg
    /// over 81 models (sling 0.5 m, hook 5 kg, payload 5 kg); design set 27 models;
    /// bound 0.046 deg` (the degrees to 3 significant digits, the model to 6).
    pub fn summary(&self) -> String {
        use crate::error::format_rounded;
        let w = &self.worst;
        let models = |n: usize| format!("{n} model{}", if n == 1 { "" } else { "s" });
        format!(
            "worst residual {} deg over {} (sling {} m, hook {} kg, payload {} kg); design set {}; bound {} deg",
            format_rounded(self.residual_deg, 3),
            models(self.verification_models),
            format_rounded(w.sling_length, 6),
            format_rounded(w.hook_mass, 6),
            format_rounded(w.payload_mass, 6),
            models(self.design_models),
            format_rounded(self.bound_deg, 3),
        )
    }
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
        let (x, y) = (x.rescale_time(tt), y.rescale_time(tt));
        match self.params.model {
            CraneModel::Double => crane_state(&self.params, &x, &y),
            CraneModel::Single => crate::single::crane_state(&self.params, &x, &y),
        }
    }

    /// The reference at time t.
    pub fn reference(&self, t: f64) -> Reference {
        let s = self.state(t);
        Reference {
            x: [s.x[0], s.x[1], s.x[2]],
            l1: [s.l1[0], s.l1[1], s.l1[2]],
            theta1: [s.theta1[0], s.theta1[1]],
            theta2: [s.theta2[0], s.theta2[1]],
            force: [s.fx, s.fl],
            payload: [s.x2[0], s.y2[0]],
        }
    }

    /// References at t_k = k·`step`, k = 0…`count`−1: the same values as
    /// [`Plan::reference`] (to rounding), computed eight times at once on vector lanes.
    /// The simulator streams the same values through a small buffer instead of
    /// tabulating them.
    pub fn reference_table(&self, step: f64, count: usize) -> Vec<Reference> {
        const N: usize = 64;
        let lanes = self.reference_lanes();
        let mut block = ReferenceBlock::<N>::new();
        let mut out = Vec::with_capacity(count);
        let mut k0 = 0;
        while k0 < count {
            lanes.fill(step, count, k0, &mut block, 0, true);
            out.extend((0..N.min(count - k0)).map(|i| block.get(i)));
            k0 += N;
        }
        out
    }

    /// The lane kernels of [`Plan::reference_table`], set up once (Taylor tables of x2, the
    /// rest state, the inverse-dynamics constants) for repeated [`ReferenceLanes::fill`]s.
    pub(crate) fn reference_lanes(&self) -> ReferenceLanes<'_> {
        let x2 = match &self.profile.x2 {
            X2Profile::Polynomial {
                start,
                distance,
                basis,
            } => Some(X2Lanes {
                basis,
                start: *start,
                distance: *distance,
            }),
            _ => None,
        };
        ReferenceLanes {
            plan: self,
            x2,
            solver: crate::dynamics::Solver::new(&self.params),
            hold: self.reference(self.transport_time * 2.0),
            single: self.params.model == CraneModel::Single,
        }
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
        if !(dt.is_finite() && dt > 0.0 && count <= MAX_SAMPLES as f64) {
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
            Some(l) if (self.transport_time - *l).abs() <= LAST_SAMPLE_SNAP * dt => {
                *l = self.transport_time
            }
            _ => v.push(self.transport_time),
        }
        Ok(v)
    }

    /// A dense reference check of the plan (the full time-domain maps at every grid point,
    /// golden-section refinement of every local maximum) on `grid_points` points.
    pub fn certify(&self, scenario: &Scenario, grid_points: usize) -> Usage {
        let spec = GridSpec::from_scenario(scenario).with_points(grid_points);
        match self.params.model {
            CraneModel::Double => Grid::new(self.profile.clone(), &spec)
                .check_reference(self.transport_time, &self.params),
            // The single pendulum's check is its reference: the exact maps at every
            // point, peaks refined by golden section.
            CraneModel::Single => {
                SingleGrid::new(self.profile.clone(), &spec)
                    .check(self.transport_time)
                    .usage
            }
        }
    }

    /// The summary that the CLI prints as JSON and Python exposes as attributes.
    pub fn report(&self) -> PlanReport {
        PlanReport {
            transport_time: self.transport_time,
            obstacle_time: self.obstacle_time,
            active_constraint: self.active_constraint.name(),
            usage: self.usage,
            feasibility_checks: self.feasibility_checks,
            solves: self.solves,
            start_method: self.start_method.map(StartMethod::name),
            method: self.method.name(),
            crossings: self.crossings.clone(),
            infeasible_below: self.infeasible_below,
            bracket_contains_optimum: self.bracket_contains_optimum,
            robust_residual_deg: self.robust.as_ref().map(|r| r.residual_deg),
            robust_design_models: self.robust.as_ref().map(|r| r.design_models),
            robust_verification_models: self.robust.as_ref().map(|r| r.verification_models),
            robust_bound_deg: self.robust.as_ref().map(|r| r.bound_deg),
            robust_worst: self.robust.as_ref().map(|r| r.worst),
        }
    }
}

/// Lanes per batch of [`ReferenceLanes::fill`].
const LANES: usize = 8;

/// The x2 polynomial's lane kernel (x2 = start + distance·s(τ)), borrowing the plan's
/// basis.
#[derive(Debug, Clone)]
struct X2Lanes<'a> {
    basis: &'a Smoothstep,
    start: f64,
    distance: f64,
}

impl X2Lanes<'_> {
    /// Taylor coefficients 0…6 of x2 in τ at eight points in [0, 1] (the basis's
    /// fixed-degree lane chains: the values of its scalar jets, bit for bit).
    fn jets(&self, tau: &[f64; LANES]) -> [[f64; LANES]; 7] {
        x2_jets_mv(self, tau)
    }

    #[inline(always)]
    fn jets_inline(&self, tau: &[f64; LANES]) -> [[f64; LANES]; 7] {
        let mut out = self.basis.jet_lanes_inline::<7, LANES>(tau);
        for o in out.iter_mut() {
            for v in o.iter_mut() {
                *v *= self.distance;
            }
        }
        for v in out[0].iter_mut() {
            *v += self.start;
        }
        out
    }
}

/// The reference lane kernels of a plan ([`Plan::reference_lanes`]).
pub(crate) struct ReferenceLanes<'a> {
    plan: &'a Plan,
    /// `None`: x2 is not the smoothstep polynomial (the generic jets are used).
    x2: Option<X2Lanes<'a>>,
    solver: crate::dynamics::Solver,
    /// The rest state after T*.
    hold: Reference,
    /// Whether the plan is a single pendulum's (its references are not the lanes').
    single: bool,
}

/// References at consecutive times as lanes (structure of arrays): `x[j][i]` is x_r's
/// j-th derivative at the i-th time, and so on for every field of [`Reference`].
#[derive(Debug, Clone, Copy)]
pub(crate) struct ReferenceBlock<const N: usize> {
    x: [[f64; N]; 3],
    l1: [[f64; N]; 3],
    theta1: [[f64; N]; 2],
    theta2: [[f64; N]; 2],
    force: [[f64; N]; 2],
    payload: [[f64; N]; 2],
}

impl<const N: usize> ReferenceBlock<N> {
    pub(crate) fn new() -> Self {
        Self {
            x: [[0.0; N]; 3],
            l1: [[0.0; N]; 3],
            theta1: [[0.0; N]; 2],
            theta2: [[0.0; N]; 2],
            force: [[0.0; N]; 2],
            payload: [[0.0; N]; 2],
        }
    }

    /// Each row of the block, for operations on all fields alike.
    fn rows_mut(&mut self) -> [&mut [f64; N]; 14] {
        let [x0, x1, x2] = &mut self.x;
        let [l0, l1, l2] = &mut self.l1;
        let [a0, a1] = &mut self.theta1;
        let [b0, b1] = &mut self.theta2;
        let [f0, f1] = &mut self.force;
        let [p0, p1] = &mut self.payload;
        [x0, x1, x2, l0, l1, l2, a0, a1, b0, b1, f0, f1, p0, p1]
    }

    /// The reference at index i (only the fields used are loaded, once inlined).
    #[inline(always)]
    pub(crate) fn get(&self, i: usize) -> Reference {
        Reference {
            x: [self.x[0][i], self.x[1][i], self.x[2][i]],
            l1: [self.l1[0][i], self.l1[1][i], self.l1[2][i]],
            theta1: [self.theta1[0][i], self.theta1[1][i]],
            theta2: [self.theta2[0][i], self.theta2[1][i]],
            force: [self.force[0][i], self.force[1][i]],
            payload: [self.payload[0][i], self.payload[1][i]],
        }
    }

    pub(crate) fn set(&mut self, i: usize, r: &Reference) {
        let v = [
            r.x[0],
            r.x[1],
            r.x[2],
            r.l1[0],
            r.l1[1],
            r.l1[2],
            r.theta1[0],
            r.theta1[1],
            r.theta2[0],
            r.theta2[1],
            r.force[0],
            r.force[1],
            r.payload[0],
            r.payload[1],
        ];
        for (row, v) in self.rows_mut().into_iter().zip(v) {
            row[i] = v;
        }
    }

    /// Moves entries `from..N` to the front.
    pub(crate) fn shift(&mut self, from: usize) {
        for row in self.rows_mut() {
            row.copy_within(from.., 0);
        }
    }
}

impl ReferenceLanes<'_> {
    /// The rest state held after T*.
    pub(crate) fn hold(&self) -> &Reference {
        &self.hold
    }

    /// Entries `start..N` of `out` = entries k0, k0 + 1, … of
    /// [`Plan::reference_table`]`(step, count)`, as far as they are < `count` (later ones
    /// are left alone): lane batches of eight where the table has them (the same values
    /// when k0 and N − start are multiples of 8), the pointwise reference elsewhere before
    /// T*, the rest state from T* on. With `forces = false` the feedforward forces of
    /// batched points are not computed (left 0): the `pd` controller does not need them.
    pub(crate) fn fill<const N: usize>(
        &self,
        step: f64,
        count: usize,
        k0: usize,
        out: &mut ReferenceBlock<N>,
        start: usize,
        forces: bool,
    ) {
        let tt = self.plan.transport_time;
        let end = count.min(k0 + (N - start));
        let at = |k: usize| k - k0 + start;
        let mut k = k0;
        while k < end {
            let t0 = k as f64 * step;
            if t0 >= tt {
                // Held from here on: every later t is beyond T* too.
                for i in at(k)..at(end) {
                    out.set(i, &self.hold);
                }
                return;
            }
            // The lane kernels are the double pendulum's maps: a single pendulum's
            // references are evaluated pointwise.
            if k + LANES > end || (k + LANES - 1) as f64 * step >= tt || self.single {
                out.set(at(k), &self.plan.reference(t0));
                k += 1;
                continue;
            }
            self.batch(step, k, out, at(k), forces);
            k += LANES;
        }
    }

    /// Eight planned references at t = (k + l)·`step`, l = 0…7 (all before T*), into
    /// entries `i..i + 8` of `out`.
    fn batch<const N: usize>(
        &self,
        step: f64,
        k: usize,
        out: &mut ReferenceBlock<N>,
        i: usize,
        forces: bool,
    ) {
        batch_mv::<N>(self, step, k, out, i, forces)
    }

    #[inline(always)]
    fn batch_inline<const N: usize>(
        &self,
        step: f64,
        k: usize,
        out: &mut ReferenceBlock<N>,
        i: usize,
        forces: bool,
    ) {
        const L: usize = LANES;
        let plan = self.plan;
        let tt = plan.transport_time;
        let p = &plan.params;
        let mut tau = [0.0; L];
        for l in 0..L {
            tau[l] = (k + l) as f64 * step / tt;
        }
        let mut x = match &self.x2 {
            Some(x2) => x2.jets(&tau),
            None => {
                let mut j = [[0.0; L]; 7];
                for l in 0..L {
                    let jx = plan.profile.x2.jet::<7>(tau[l]);
                    for n in 0..7 {
                        j[n][l] = jx.0[n];
                    }
                }
                j
            }
        };
        let mut y = hoist_jets(&plan.profile.y2, &tau);
        let maps = flat_maps(&mut x, &mut y, p, tt);
        let Maps {
            theta2: [t20, t21, t22],
            theta1: [t10, t11, t12],
            x: [v1, v2],
            ..
        } = maps.maps;
        let l1 = maps.l1;
        let mut xr = [0.0; L];
        let mut qdd = [[0.0; L]; 4];
        for l in 0..L {
            xr[l] = x[0][l] - l1[0][l] * t10[l] - p.l2 * t20[l];
            qdd[0][l] = 2.0 * v2[l];
            qdd[1][l] = 2.0 * l1[2][l];
            qdd[2][l] = 2.0 * t12[l];
            qdd[3][l] = 2.0 * t22[l];
        }
        let lanes = |row: &mut [f64; N], v: &[f64; L]| row[i..i + L].copy_from_slice(v);
        lanes(&mut out.x[0], &xr);
        lanes(&mut out.x[1], &v1);
        lanes(&mut out.x[2], &qdd[0]);
        lanes(&mut out.l1[0], &l1[0]);
        lanes(&mut out.l1[1], &l1[1]);
        lanes(&mut out.l1[2], &qdd[1]);
        lanes(&mut out.theta1[0], &t10);
        lanes(&mut out.theta1[1], &t11);
        lanes(&mut out.theta2[0], &t20);
        lanes(&mut out.theta2[1], &t21);
        lanes(&mut out.payload[0], &x[0]);
        lanes(&mut out.payload[1], &y[0]);
        let f = if forces {
            self.solver.actuator_forces_lanes_inline(
                &[xr, l1[0], t10, t20],
                &[v1, l1[1], t11, t21],
                &qdd,
            )
        } else {
            [[0.0; L]; 2]
        };
        lanes(&mut out.force[0], &f[0]);
        lanes(&mut out.force[1], &f[1]);
    }
}

crate::simd::multiversion! {
    /// Jets of y2 at eight points (its own small function, so that it vectorizes).
    fn hoist_jets(y2: &HoistProfile, tau: &[f64; LANES]) -> [[f64; LANES]; 7] {
        y2.jets_lanes_inline::<LANES>(tau, &[true; LANES])
    }
}

crate::simd::multiversion! {
    fn x2_jets_mv(x2: &X2Lanes<'_>, tau: &[f64; LANES]) -> [[f64; LANES]; 7] {
        x2.jets_inline(tau)
    }
}

crate::simd::multiversion! {
    fn batch_mv<const N: usize>(
        lanes: &ReferenceLanes<'_>,
        step: f64,
        k: usize,
        out: &mut ReferenceBlock<N>,
        i: usize,
        forces: bool,
    ) {
        lanes.batch_inline::<N>(step, k, out, i, forces)
    }
}

crate::simd::multiversion! {
    fn flat_maps(
        x: &mut [[f64; LANES]; 7],
        y: &mut [[f64; LANES]; 7],
        p: &Params,
        tt: f64,
    ) -> BatchMaps {
        flat_maps_inline(x, y, p, tt)
    }
}

/// The flatness maps of a batch ([`crate::kernel::maps`]) and l1 = y2 − l2, from the
/// jets in τ.
struct BatchMaps {
    maps: Maps<LANES>,
    l1: [[f64; LANES]; 3],
}

/// Rescales the jets from τ to time (coefficient n divided by Tⁿ) and applies the maps.
#[inline(always)]
fn flat_maps_inline(
    x: &mut [[f64; LANES]; 7],
    y: &mut [[f64; LANES]; 7],
    p: &Params,
    tt: f64,
) -> BatchMaps {
    const L: usize = LANES;
    let c = hook_ratio(p.m1, p.m2, p.l2);
    let mut scale = 1.0;
    for n in 0..7 {
        for l in 0..L {
            x[n][l] *= scale;
            y[n][l] *= scale;
        }
        scale /= tt;
    }
    let inputs = Inputs::from_lanes(x, y, p.l2);
    let maps = crate::kernel::maps(inputs.lanes(), p.g, c, p.l2);
    BatchMaps {
        maps,
        l1: inputs.l1,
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
    /// LP/QP solves of the optimal planners (0 for the polynomial method).
    pub solves: usize,
    /// The co-optimizer's start plan: `fixed_hoist`, `polynomial`, `polynomial_shape` or
    /// `default_sizes`; null for the other planners.
    pub start_method: Option<&'static str>,
    /// `polynomial` or `optimal`.
    pub method: &'static str,
    /// Entry and exit time of every obstacle span.
    pub crossings: Vec<Crossing>,
    /// Infeasible end of the final bracket, s (0 when `search.lower` is feasible, and at
    /// `planner.duration`).
    pub infeasible_below: f64,
    /// False when `search.lower` > 0 is feasible (T* = `search.lower`; the optimum may be
    /// shorter, nothing below it was checked), and for a plan at `planner.duration` (T is
    /// given, not searched). Serialized only when false, so the report
    /// of a search whose bracket contained T* has the same keys as always.
    #[serde(skip_serializing_if = "is_true")]
    pub bracket_contains_optimum: bool,
    /// Robust planning ([`RobustReport::residual_deg`]): the worst nonlinear residual swing
    /// over the verification grid, degrees. This and the four `robust_` keys below are
    /// serialized only for a plan with a robust report.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub robust_residual_deg: Option<f64>,
    /// Models in the robust program's final design set ([`RobustReport::design_models`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub robust_design_models: Option<usize>,
    /// Models of the verification grid ([`RobustReport::verification_models`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub robust_verification_models: Option<usize>,
    /// The residual bound kept on the design models, degrees ([`RobustReport::bound_deg`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub robust_bound_deg: Option<f64>,
    /// The model of the worst residual ([`RobustReport::worst`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub robust_worst: Option<RobustModel>,
}

/// For `skip_serializing_if`: the usual value of a flag.
fn is_true(b: &bool) -> bool {
    *b
}

/// Crossing times of a profile's obstacle spans at transport time T.
pub fn crossings_of(s: &Scenario, x2: &X2Profile, transport_time: f64) -> Vec<Crossing> {
    crossings_through(&s.obstacle_spans(), x2, transport_time)
}

/// Crossing times of a profile through `spans` at transport time T.
fn crossings_through(spans: &[ObstacleSpan], x2: &X2Profile, transport_time: f64) -> Vec<Crossing> {
    spans
        .iter()
        .map(|sp| Crossing {
            entry_time: x2.crossing(sp.entry) * transport_time,
            exit_time: x2.crossing(sp.exit) * transport_time,
        })
        .collect()
}

/// The paper's method: order-15 x2, piecewise y2, Algorithm 1 over T (or T =
/// `planner.duration` when it is set: the same profile scaled to it, refused with its
/// usage when a limit is broken there). Validates first.
pub fn plan_polynomial(s: &Scenario) -> Result<Plan> {
    plan_polynomial_reusing(s, &mut None)
}

/// [`plan_polynomial`], reusing the grid of the previous call when its columns fit this
/// scenario ([`Grid::columns_match`]: same flat profile, grid size and sling length — a
/// sweep over masses, gravity or limits), and leaving this scenario's grid in `grid` for
/// the next call. The result is the same plan, bit for bit (the columns are the same
/// numbers; only the T-independent precompute is skipped).
pub fn plan_polynomial_reusing(s: &Scenario, grid: &mut Option<Grid>) -> Result<Plan> {
    if s.crane.model == CraneModel::Single {
        return plan_single(s);
    }
    s.validate()?;
    let p = Problem::new(s);
    plan_polynomial_on(&p, &p.options, grid)
}

/// The polynomial planner on a problem (validated for it) with options `o`: the
/// double pendulum's search of [`plan_polynomial_reusing`], or the single pendulum's of
/// [`plan_single`].
pub(crate) fn plan_polynomial_on(
    p: &Problem<'_>,
    o: &PlanOptions,
    grid: &mut Option<Grid>,
) -> Result<Plan> {
    if p.params.model == CraneModel::Single {
        return plan_single_on(p, o);
    }
    let profile = p.polynomial_profile();
    let spec = p.grid;
    let reused = match grid.take() {
        Some(mut g) if g.columns_match(&profile, &spec) => {
            g.retarget(&spec);
            g
        }
        _ => Grid::new(profile, &spec),
    };
    let grid = &*grid.insert(reused);
    // A given duration: the same profile scaled to it (one dense check), else the search.
    let out = match o.duration {
        Some(t) => fixed_time(grid, t, &o.search)?,
        None => minimal_time(grid, &o.search)?,
    };
    Ok(polynomial_plan(p, &out, grid.profile().clone()))
}

/// The polynomial plan of a single-pendulum scenario ([`crate::single`]): the flat
/// profile of the double pendulum's planner ([`flat_profile_polynomial`]: y2 is the
/// payload depth), checked by [`SingleGrid`], T found by the time search
/// ([`minimal_time_with`]) or fixed by `planner.duration` ([`fixed_time_with`]).
/// Validates first.
pub fn plan_single(s: &Scenario) -> Result<Plan> {
    s.validate()?;
    let p = Problem::new(s);
    plan_single_on(&p, &p.options)
}

/// [`plan_single`] on a problem (validated) with options `o`.
fn plan_single_on(p: &Problem<'_>, o: &PlanOptions) -> Result<Plan> {
    let grid = SingleGrid::new(p.polynomial_profile(), &p.grid);
    let out = match o.duration {
        Some(t) => fixed_time_with(|t| grid.check(t), t)?,
        None => minimal_time_with(|t| grid.check(t), &o.search)?,
    };
    Ok(polynomial_plan(p, &out, grid.profile().clone()))
}

/// The polynomial plan of problem `p` with flat profile `profile` from the time search's
/// outcome `out`.
fn polynomial_plan(p: &Problem<'_>, out: &SearchOutcome, profile: FlatProfile) -> Plan {
    let t = out.transport_time;
    let crossings = p.crossings_of(&profile.x2, t);
    Plan {
        method: Method::Polynomial,
        transport_time: t,
        obstacle_time: crossings.first().map(|c| c.entry_time),
        crossings,
        usage: out.at_optimum.usage,
        active_constraint: out.at_optimum.usage.active(),
        feasibility_checks: out.checks,
        solves: 0,
        start_method: None,
        infeasible_below: out.infeasible_below,
        bracket_contains_optimum: out.bracket_contains_optimum,
        profile,
        params: p.params,
        robust: None,
    }
}
