//! The co-optimizing planner (`planner.optimal.hoist = "optimized"`): both flat outputs
//! free, x2 and y2 clamped B-splines chosen by sequential linear programming.
//!
//! In normalized time τ = t/T, X = xi + D ξ(τ) (D = xd − xi) and Y = y2(Tτ) are clamped
//! B-splines (ξ with `planner.optimal.degree`/`coefficients`, y2 with
//! `planner.optimal.hoist_degree`/`hoist_coefficients`); the rest conditions (33) fix the
//! first and last [`FIXED_PER_END`] coefficients of ξ (0 / 1: derivatives 1…7 vanish at
//! both ends) and [`HOIST_FIXED_PER_END`] of y2 (li: y2′ = y2″ = 0 at rest). At a fixed T
//! the planner solves
//!
//! minimize u  s.t.  |q(τ_i)| ≤ u L_q(T)       the six maps (21), (22), (11) and the
//!                                             hoist limits |Y′|, |Y″|, |Y‴| ≤ u L(T),
//!                                             the trolley jerk (when limited) and the
//!                                             taut rope Y″ ≤ u G/2 (one-sided),
//!                   ξ′(τ_i) ≥ 0               (the payload crosses each edge once),
//!                   0 ≤ ξ_j ≤ 1               (x2 between start and target: convex hull),
//!                   l2 + l_min ≤ Y(τ_i)       (rope range, with a margin; without
//!                                             `limits.min_rope_length`, 1 cm above the
//!                                             highest obstacle level bounds Y instead),
//!                   b_j ≤ li                  (y2 ≤ li: convex hull of its coefficients),
//!                   Y(τ_e) ≤ level_k          at every crossing ξ(τ_e) = edge of span k
//!                                             and at every τ_i between its edges,
//!
//! on `hoist_grid_points` uniform τ_i. The maps are linear in ξ given Y
//! ([`super::lp::quantity_map`]) and rational in Y; each iterate linearizes them with
//! the exact Y-derivatives of [`super::sensitivity`]. The crossing times are unknowns:
//! with ξ(τ_e) = e, a step moves τ_e by δτ_e = −δξ(τ_e)/ξ′(τ_e) (implicit function
//! theorem), so the clearance row is Y(τ_e) + δY(τ_e) + Y′(τ_e) δτ_e ≤ level − band,
//! linear in the step; τ_e is solved exactly again at each iterate. The step LP
//! ([`super::slp`]) minimizes u + μ s within a trust region scaled per group
//! (|δξ_j| ≤ Δx, |δb_j| ≤ Δy) with the hard rows elastic through one slack s; a step is
//! accepted by the merit test on m = (peak usage) + μ (largest hard-row violation),
//! evaluated exactly on the grid: ratio of actual to predicted decrease ≥ 0.1 (the
//! radius doubles above 0.75 and halves below 0.25; a rejected step shrinks it by 0.3).
//!
//! **T.** The SLP takes two kinds of step ([`Setup::optimize`]). A *usage step* at the
//! iterate's T is the program above (minimize u); an accepted shape is then time-rescaled
//! (fixed in τ) to the T at which its peak usage on the LP grid is 1 (bracket by steps
//! T·u^(1/2), then regula falsi on ln u against ln T; singular T count as +∞,
//! [`Setup::rescaled`]), so every step that lowers the peak usage shortens T. Alone,
//! these converge linearly: the rescale moves T by the slope of the shape's worst row,
//! not by that of the optimal usage u*(T). Near convergence (a usage step that predicts
//! less than [`TAIL`] of decrease) *time steps* take over: ln T is one more LP column,
//! every usage row gets its exact derivative in ln T at fixed τ (d/d ln T = 2G ∂/∂G −
//! k, with ∂/∂G from [`super::sensitivity::g_derivatives`] and k the limit's power of
//! T), and the LP minimizes the step of ln T with the linearized usage ≤ 1. A trial is
//! time-rescaled from the predicted T and judged by the merit ln T + μ (largest
//! violation). u(T) of a shape need not be monotone (a rescale can jump to a far root),
//! so a rejected time step hands over to usage steps, and after [`MAX_TIME_REJECTIONS`]
//! of them an SLP takes usage steps only; a trial rescaled more than [`FAR_ROOT`] from
//! its predicted T ends the time steps of the plan. The SLP ends when a usage step
//! predicts less than [`STEP_TOLERANCE`] of decrease.
//!
//! Time steps are taken only when one of [`HOIST_LIMITS`] is set. The SLP's path is
//! sensitive to the last bits of the LP answers (the local optimum it ends in changes),
//! and on the table of docs/coopt.md time steps never lengthen a hoist-limited plan and
//! save up to half of the LPs, while without a hoist limit they end in worse optima
//! (the paper scenario: 5.5358 s against 5.4698 s with usage steps only).
//!
//! The start is the shorter certified plan of the fixed-hoist optimal planner and the
//! polynomial planner (x2 taken as it is when its basis matches, else both fitted by
//! least squares on the splines). When neither plans (a hoist limit that both break at
//! every T up to `search.upper`), the start is the polynomial shape at `search.upper`.
//!
//! **Certification.** The iterate that ends each SLP is certified as a shape in τ: the
//! exact clearance (each crossing solved exactly, Y there ≤ level, Y ≤ level over a box
//! span's interior on a dense grid with every local maximum refined), on the dense grid
//! x2 within start and target and short of/past each edge before/after its crossing,
//! y2 ≤ li, and the smallest T (bisection to 1e-7) at which the crate's dense check
//! ([`crate::constraints::Grid::check`], every limit of the table, exact peaks) passes
//! on a grid `certification_factor` times denser than the LP's. Dense peaks more than
//! [`REFINE_BAND`] above 1 (any excess of the rope minimum) join the LP grid and the SLP
//! goes on, at most [`MAX_POINT_REFINEMENTS`] rounds. The plan is the shortest certified
//! T among these and the start plans: never longer than the fixed-hoist optimal or the
//! polynomial plan.

use nalgebra::{DMatrix, DVector};

use crate::basis::bspline::{BSplineBasis, BSplineCurve, BasisJets};
use crate::constraints::{FlatProfile, Grid, GridSpec, LimitSet, X2Profile};
use crate::dynamics::Params;
use crate::error::{Error, InfeasibleReason, Result};
use crate::hoist::HoistProfile;
use crate::jet::Jet;
use crate::numeric::{golden_section_max, Interior};
use crate::obstacle::ObstacleSpan;
use crate::plan::{crossings_of, Plan};
use crate::quantity::{Bound, Quantity, Usage};
use crate::scenario::{HoistMode, Method, Scenario};

use super::lp::{quantity_map, signed_quantities, tau_limits, MapConstants, LP_QUANTITIES};
use super::sensitivity::{g_derivatives, jerk_derivatives, y_derivatives};
use super::slp::{self, LinRow, Objective, Program};

/// Coefficients fixed at each end of both splines by the rest conditions (33).
pub const FIXED_PER_END: usize = super::lp::FIXED_PER_END;

/// Coefficients of y2 fixed at each end: y2 = li, y2′ = 0 and y2″ = 0 at rest, so the
/// rope is at rest and the hoist acceleration starts from and returns to 0 (continuous,
/// its jerk bounded). The maps need no more: x2's rest conditions (33) make θ1, θ2 and
/// the trolley's motion vanish near both ends whatever y2 does. (With y2″ free at the
/// ends the hoist-limited cases plan up to 0.9 % shorter, but the unlimited case's
/// trolley acceleration then peaks between LP points near the ends without time-scaling:
/// 5.5405 s instead of 5.3811 s.)
pub const HOIST_FIXED_PER_END: usize = 3;

/// Penalty μ of the merit function and the step LP, per unit of hard-row violation
/// (metres of y2, travels of ξ): far above the sensitivity of u* to any of the rows, so
/// that the penalty is exact (a violation never pays).
pub const PENALTY: f64 = 100.0;

/// The clearance rows aim this far (m) below each level: the optimal hoist peaks at the
/// crossing, and the linearized crossing overshoots by the square of the step.
pub const CLEARANCE_BAND: f64 = 1e-6;

/// Over a box's interior the LP points keep y2 this much (m) below the level: y2 bulges
/// between LP points by up to h²/8 · |Y″| (10 µm on the README's two boxes), and the
/// clearance does not scale with T.
pub const INTERIOR_MARGIN: f64 = 1e-4;

/// SLP iterations (LP solves) per round of LP points at most.
pub const MAX_SLP_STEPS: usize = 100;

/// Newton steps of a time rescale ([`Setup::rescaled`]) at most.
pub const RESCALE_STEPS: usize = 12;

/// A hard-row violation up to this (m, travels) is the LP's feasibility tolerance
/// (clarabel meets rows to ~1e-8): such a shape is time-rescaled. Certification checks
/// the clearance and the corridor exactly.
pub const VIOLATION_TOLERANCE: f64 = 1e-7;

/// The LP keeps the rope this much (m) longer than `limits.min_rope_length`: Y dips
/// between LP points by up to h²/8 · max Y″ (h the LP spacing), and a minimum does not
/// scale with T, so the certification's time rescale cannot absorb it.
pub const ROPE_MARGIN: f64 = 1e-4;

/// Without `limits.min_rope_length`, how far (m) above the highest obstacle level the
/// payload may be raised (room for the clearance rows' band and the crossing's
/// linearization).
pub const HEADROOM: f64 = 0.01;

/// LP solves of one plan at most (over all rounds).
pub const MAX_SOLVES: usize = 600;

/// Rounds of adding the dense check's peaks to the LP grid at most.
pub const MAX_POINT_REFINEMENTS: usize = 12;

/// A dense peak more than this fraction above the LP grid's usage joins the LP grid.
pub const REFINE_BAND: f64 = 1e-3;

/// The trust regions of the two kinds of SLP step ([`Setup::optimize`]).
#[derive(Debug, Clone, Copy)]
struct Radii {
    /// Time steps: Δx (travels), Δy (m), Δ ln T.
    time: [f64; 3],
    /// Usage steps: Δx, Δy.
    usage: [f64; 2],
    /// Near convergence: time steps are tried first.
    tail: bool,
    /// A time step's rescale jumped to a far root: no more time steps in this plan.
    no_time: bool,
}

/// The hoist limits: with one of them set the SLP takes time steps near convergence
/// (module docs, "T").
pub const HOIST_LIMITS: [Quantity; 3] = [
    Quantity::HoistVelocity,
    Quantity::HoistAcceleration,
    Quantity::HoistJerk,
];

/// A time step whose trial rescales to a T more than this (in ln T) from the predicted
/// one ends the time steps of the plan (u(T) is not monotone there, [`Setup::optimize`]).
pub const FAR_ROOT: f64 = 0.05;

/// A usage step that predicts less than this relative decrease of the merit marks the
/// SLP's tail, where time steps take over.
pub const TAIL: f64 = 1e-3;

/// Rejected time steps of one SLP at most; then usage steps only.
pub const MAX_TIME_REJECTIONS: usize = 3;

/// Initial trust-region radii.
const INITIAL_RADIUS: Radii = Radii {
    time: [0.02, 0.02, 0.05],
    usage: [0.02, 0.02],
    tail: false,
    no_time: false,
};

/// The SLP at one T stops when the predicted decrease of the merit is below this
/// (relative).
pub const STEP_TOLERANCE: f64 = 1e-6;

/// What the SLP of [`Setup::optimize`] does with T.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum TimeMode {
    /// Time-rescale after every accepted step: T falls to the shape's shortest.
    Shortest,
    /// T is given (`planner.duration`): the steps lower the peak usage at it.
    Fixed,
}

/// Everything of the problem that does not depend on T or the iterate.
struct Setup<'a> {
    s: &'a Scenario,
    xb: BSplineBasis,
    yb: BSplineBasis,
    taus: Vec<f64>,
    xjets: Vec<BasisJets<8>>,
    yjets: Vec<BasisJets<8>>,
    start: f64,
    span: f64,
    depth: f64,
    consts: MapConstants,
    limits: LimitSet,
    spans: Vec<ObstacleSpan>,
    /// Smallest Y: l2 + `limits.min_rope_length` + [`ROPE_MARGIN`]; without that limit
    /// [`HEADROOM`] above the highest obstacle level.
    y_min: f64,
    /// Free columns: x coefficients FIXED_PER_END..nx−FIXED_PER_END, then y ones
    /// (yfix..ny−yfix).
    nxf: usize,
    yfix: usize,
    nyf: usize,
    /// LP solves so far.
    solves: usize,
    /// The rows near-binding at the last usage-step LP (the next one starts from them).
    hint: Vec<slp::RowRef>,
    /// The same for the time steps.
    time_hint: Vec<slp::RowRef>,
}

/// One iterate: every coefficient of ξ (travel units) and of y2 (m).
#[derive(Debug, Clone, PartialEq)]
struct Shape {
    xi: Vec<f64>,
    y: Vec<f64>,
}

impl Shape {
    /// Every coefficient finite: a fit or step of a scenario at the edge of f64 (a travel
    /// of 1e308 m) can overflow, and such a shape is no iterate.
    fn is_finite(&self) -> bool {
        self.xi.iter().chain(&self.y).all(|v| v.is_finite())
    }
}

/// Exact evaluation of a shape at T on the LP grid.
struct Eval {
    usage: f64,
    violation: f64,
}

impl Eval {
    fn merit(&self) -> f64 {
        self.usage + PENALTY * self.violation
    }
}

impl<'a> Setup<'a> {
    fn new(s: &'a Scenario) -> Result<Self> {
        let o = &s.planner.optimal;
        let xb = BSplineBasis::uniform(o.degree, o.coefficients)?;
        let yb = BSplineBasis::uniform(o.hoist_degree, o.hoist_coefficients)?;
        let m = o.hoist_grid_points;
        let taus: Vec<f64> = (0..m).map(|i| i as f64 / (m - 1) as f64).collect();
        let c = &s.crane;
        let limits = LimitSet::from_scenario(s);
        let yfix = HOIST_FIXED_PER_END;
        Ok(Self {
            s,
            xjets: taus.iter().map(|&t| xb.jets::<8>(t)).collect(),
            yjets: taus.iter().map(|&t| yb.jets::<8>(t)).collect(),
            nxf: xb.len() - 2 * FIXED_PER_END,
            nyf: yb.len() - 2 * yfix,
            yfix,
            xb,
            yb,
            taus,
            start: s.task.start,
            span: s.task.target - s.task.start,
            depth: s.task.depth,
            consts: MapConstants::new(c.hook_mass, c.payload_mass, c.sling_length, c.gravity),
            y_min: match limits.get(Quantity::MinRopeLength) {
                Some(l) => c.sling_length + l + ROPE_MARGIN,
                // Without a rope limit the payload is raised no higher than HEADROOM above
                // what the obstacles require (the highest level of the spans): a rope
                // shortened towards 0 swings faster than the linearized maps describe
                // (with vh = 2 the LP would take l1 to 0.1 mm and the prescribed
                // simulation's hook swing rate to 115°/s).
                None => {
                    s.obstacle_spans()
                        .iter()
                        .map(|sp| sp.level)
                        .fold(s.task.depth, f64::min)
                        - HEADROOM
                }
            },
            limits,
            spans: s.obstacle_spans(),
            solves: 0,
            hint: Vec::new(),
            time_hint: Vec::new(),
        })
    }

    fn xcurve(&self, sh: &Shape) -> BSplineCurve {
        BSplineCurve::new(self.xb.clone(), sh.xi.clone()).expect("coefficient count")
    }

    fn ycurve(&self, sh: &Shape) -> BSplineCurve {
        BSplineCurve::new(self.yb.clone(), sh.y.clone()).expect("coefficient count")
    }

    /// The flat profile of a shape.
    fn profile(&self, sh: &Shape) -> FlatProfile {
        let x = BSplineCurve::new(
            self.xb.clone(),
            sh.xi.iter().map(|v| v * self.span).collect(),
        )
        .expect("coefficient count");
        FlatProfile {
            x2: X2Profile::Spline {
                start: self.start,
                curve: x,
            },
            y2: HoistProfile::spline(self.depth, self.ycurve(sh)).expect("degree ≥ 9 (FIELDS)"),
        }
    }

    /// Taylor coefficients 0…6 of a curve at grid point i from the basis jets.
    fn taylor(jets: &BasisJets<8>, coeffs: &[f64]) -> [f64; 8] {
        let mut out = [0.0; 8];
        for r in 0..jets.len {
            let c = coeffs[jets.first + r];
            for (o, v) in out.iter_mut().zip(jets.jets[r].0) {
                *o += c * v;
            }
        }
        out
    }

    /// The hoist limits in τ units at T: (Taylor order k, factor k!, limit · Tᵏ).
    fn hoist_rows(&self, t: f64) -> Vec<(usize, f64, f64)> {
        [
            (Quantity::HoistVelocity, 1usize, 1.0),
            (Quantity::HoistAcceleration, 2, 2.0),
            (Quantity::HoistJerk, 3, 6.0),
        ]
        .into_iter()
        .filter_map(|(q, k, f)| {
            self.limits
                .get(q)
                .map(|l| (k, f, l * t.powi(q.spec().time_power)))
        })
        .collect()
    }

    /// The trolley jerk limit in τ units at T (limit · T³), if set.
    fn jerk_limit(&self, t: f64) -> Option<f64> {
        let q = Quantity::TrolleyJerk;
        self.limits.get(q).map(|l| l * t.powi(q.spec().time_power))
    }

    /// (τ, span index) of every edge crossing of ξ (entry and exit), solved exactly.
    fn crossings(&self, x: &BSplineCurve) -> Vec<(f64, f64, f64)> {
        // (τ_entry, τ_exit, level)
        self.spans
            .iter()
            .map(|sp| {
                let e = x.crossing((sp.entry - self.start) / self.span);
                let q = x.crossing((sp.exit - self.start) / self.span);
                (e, q, sp.level)
            })
            .collect()
    }

    /// Taylor coefficients 0…7 of ξ and Y at every LP point: all that the usage of a
    /// shape at any T needs.
    fn taylors(&self, sh: &Shape) -> Vec<([f64; 8], [f64; 8])> {
        self.xjets
            .iter()
            .zip(&self.yjets)
            .map(|(xj, yj)| (Self::taylor(xj, &sh.xi), Self::taylor(yj, &sh.y)))
            .collect()
    }

    /// Peak usage at T on the LP grid (exact) of a shape given by its [`Setup::taylors`];
    /// +∞ where the maps are singular.
    fn usage_at(&self, tay: &[([f64; 8], [f64; 8])], t: f64) -> f64 {
        let big_g = self.consts.gravity * t * t;
        let lim = tau_limits(&self.limits, t);
        let hoist = self.hoist_rows(t);
        let jerk = self.jerk_limit(t);
        let (c, l2) = (self.consts.hook_ratio, self.consts.sling_length);
        let mut usage = 0.0f64;
        for (xt, yt) in tay {
            let x: [f64; 8] = std::array::from_fn(|k| xt[k] * self.span);
            let (x7, y7) = (first7(&x), Jet(first7(yt)));
            let q = signed_quantities(&x7, &y7, big_g, c, l2);
            for (v, qq) in q.iter().zip(LP_QUANTITIES) {
                usage = usage.max(v.abs() / lim[qq]);
            }
            if let Some(l) = jerk {
                let (v, _, _, _) = jerk_derivatives(&x, &Jet(*yt), big_g, c, l2);
                usage = usage.max(v.abs() / l);
            }
            for &(k, f, l) in &hoist {
                usage = usage.max((f * yt[k]).abs() / l);
            }
            usage = usage.max(4.0 * yt[2] / big_g);
        }
        if usage.is_finite() {
            usage
        } else {
            f64::INFINITY
        }
    }

    /// Largest hard-row violation of a shape on the LP grid (exact; T-independent).
    fn violation(&self, sh: &Shape, tay: &[([f64; 8], [f64; 8])]) -> f64 {
        let mut viol = 0.0f64;
        for (xt, yt) in tay {
            viol = viol.max(-xt[1]).max(self.y_min - yt[0]);
        }
        for v in &sh.y {
            viol = viol.max(v - self.depth);
        }
        for v in &sh.xi {
            viol = viol.max(v - 1.0).max(-v);
        }
        let xc = self.xcurve(sh);
        let yc = self.ycurve(sh);
        for (te, tx, level) in self.crossings(&xc) {
            let target = level - CLEARANCE_BAND;
            viol = viol.max(yc.value(te) - target).max(yc.value(tx) - target);
            for &tau in self.taus.iter().filter(|&&tau| tau > te && tau < tx) {
                viol = viol.max(yc.value(tau) - (level - INTERIOR_MARGIN));
            }
        }
        viol.max(0.0)
    }

    /// Peak usage and largest hard-row violation of a shape at T on the LP grid (exact).
    fn eval(&self, sh: &Shape, t: f64) -> Eval {
        let tay = self.taylors(sh);
        Eval {
            usage: self.usage_at(&tay, t),
            violation: self.violation(sh, &tay),
        }
    }

    /// Gradient entries of a curve's Taylor coefficient k at grid point i over the free
    /// columns starting at `offset`, times `scale`.
    fn grad_entries(
        jets: &BasisJets<8>,
        (n, fixed): (usize, usize),
        offset: usize,
        k: usize,
        scale: f64,
        out: &mut Vec<(usize, f64)>,
    ) {
        for r in 0..jets.len {
            let j = jets.first + r;
            if j >= fixed && j < n - fixed {
                let v = jets.jets[r].0[k] * scale;
                if v != 0.0 {
                    out.push((offset + j - fixed, v));
                }
            }
        }
    }

    /// Accumulates `w · (basis row of Taylor order k)` of grid point i into a dense
    /// gradient of the free columns.
    fn add_dense(
        dense: &mut [f64],
        jets: &BasisJets<8>,
        (n, fixed): (usize, usize),
        offset: usize,
        coef: &[f64],
    ) {
        for r in 0..jets.len {
            let j = jets.first + r;
            if j >= fixed && j < n - fixed {
                let b = &jets.jets[r].0;
                let v: f64 = (0..8).map(|k| coef[k] * b[k]).sum();
                dense[offset + j - fixed] += v;
            }
        }
    }

    /// The program linearized at a shape and T; with `time_column`, the usage rows carry
    /// their derivative in ln T in the column after the shape's.
    fn linearize(&self, sh: &Shape, t: f64, time_column: bool) -> Program {
        let big_g = self.consts.gravity * t * t;
        let lim = tau_limits(&self.limits, t);
        let hoist = self.hoist_rows(t);
        let jerk = self.jerk_limit(t);
        let (c, l2) = (self.consts.hook_ratio, self.consts.sling_length);
        let (nx, ny) = ((self.xb.len(), FIXED_PER_END), (self.yb.len(), self.yfix));
        let yoff = self.nxf;
        let ncols = self.nxf + self.nyf;
        let mut prog = Program::default();
        let mut dense = vec![0.0; ncols];
        for i in 0..self.taus.len() {
            let (xj, yj) = (&self.xjets[i], &self.yjets[i]);
            let xt = Self::taylor(xj, &sh.xi);
            let yt = Self::taylor(yj, &sh.y);
            let x8: [f64; 8] = std::array::from_fn(|k| xt[k] * self.span);
            let x = first7(&x8);
            let y = Jet(first7(&yt));
            let q = signed_quantities(&x, &y, big_g, c, l2);
            let m = quantity_map(&y, big_g, c, l2);
            let dy = y_derivatives(&x, &y, big_g, c, l2);
            let dg = if time_column {
                g_derivatives(&x, &y, big_g, c, l2)
            } else {
                [0.0; 6]
            };
            if let Some(l) = jerk {
                // The trolley jerk x‴ (11) one Taylor order higher.
                let (v, djx, djy, djg) = jerk_derivatives(&x8, &Jet(yt), big_g, c, l2);
                dense.iter_mut().for_each(|v| *v = 0.0);
                let cx: [f64; 8] = std::array::from_fn(|k| self.span * djx[k] / l);
                Self::add_dense(&mut dense, xj, nx, 0, &cx);
                let cy: [f64; 8] = std::array::from_fn(|k| djy[k] / l);
                Self::add_dense(&mut dense, yj, ny, yoff, &cy);
                let mut grad = nonzero(&dense);
                // d/d ln T at fixed τ: 2G ∂/∂G, and the limit's T³.
                if time_column {
                    grad.push((ncols, (2.0 * big_g * djg - 3.0 * v) / l));
                }
                prog.usage.push(LinRow {
                    one_sided: false,
                    group: LP_QUANTITIES.len() + 4,
                    value: v / l,
                    grad,
                });
            }
            for (qi, qq) in LP_QUANTITIES.into_iter().enumerate() {
                let l = lim[qq];
                dense.iter_mut().for_each(|v| *v = 0.0);
                // ∂q/∂ξ-Taylor k = D · M[q][k − 1] (k = 1…6), over the basis.
                let mut cx = [0.0; 8];
                for k in 1..7 {
                    cx[k] = self.span * m[qi][k - 1] / l;
                }
                Self::add_dense(&mut dense, xj, nx, 0, &cx);
                let cy: [f64; 8] = std::array::from_fn(|k| if k < 7 { dy[qi][k] / l } else { 0.0 });
                Self::add_dense(&mut dense, yj, ny, yoff, &cy);
                let mut grad = nonzero(&dense);
                // d/d ln T at fixed τ: 2G ∂q/∂G, and the limit's T^k.
                let k = qq.spec().time_power as f64;
                if time_column {
                    grad.push((ncols, (2.0 * big_g * dg[qi] - k * q[qi]) / l));
                }
                prog.usage.push(LinRow {
                    one_sided: false,
                    group: qi,
                    value: q[qi] / l,
                    grad,
                });
            }
            for (h, &(k, f, l)) in hoist.iter().enumerate() {
                let mut g = Vec::new();
                Self::grad_entries(yj, ny, yoff, k, f / l, &mut g);
                // The limit's Tᵏ.
                if time_column {
                    g.push((ncols, -(k as f64) * f * yt[k] / l));
                }
                prog.usage.push(LinRow {
                    one_sided: false,
                    group: LP_QUANTITIES.len() + h,
                    value: f * yt[k] / l,
                    grad: g,
                });
            }
            // Hard rows: −ξ′ ≤ 0, y_min − Y ≤ 0, Y − li ≤ 0, (2Y₂ − G/2)/G ≤ 0.
            let mut g = Vec::new();
            Self::grad_entries(xj, nx, 0, 1, -1.0, &mut g);
            prog.hard.push(LinRow {
                one_sided: false,
                group: 0,
                value: -xt[1],
                grad: g,
            });
            let mut g = Vec::new();
            Self::grad_entries(yj, ny, yoff, 0, -1.0, &mut g);
            prog.hard.push(LinRow {
                one_sided: false,
                group: 1,
                value: self.y_min - yt[0],
                grad: g,
            });
            // Taut rope: Y″ ≤ G/2 as the one-sided usage Y″/(G/2) ≤ u, so that the time
            // rescale and the LP treat it as the limit it is (it scales as T⁻²).
            let mut g = Vec::new();
            Self::grad_entries(yj, ny, yoff, 2, 4.0 / big_g, &mut g);
            if time_column {
                g.push((ncols, -8.0 * yt[2] / big_g));
            }
            prog.usage.push(LinRow {
                one_sided: true,
                group: LP_QUANTITIES.len() + 3,
                value: 4.0 * yt[2] / big_g,
                grad: g,
            });
        }
        // Convex-hull rows: y2_j ≤ li and 0 ≤ ξ_j ≤ 1 for every free coefficient keep
        // y2 ≤ li and x2 between start and target at every τ (a B-spline lies in the
        // convex hull of its coefficients), not only at the LP points.
        for j in 0..self.nyf {
            prog.hard.push(LinRow {
                one_sided: false,
                group: 2,
                value: sh.y[self.yfix + j] - self.depth,
                grad: vec![(yoff + j, 1.0)],
            });
        }
        for j in 0..self.nxf {
            let v = sh.xi[FIXED_PER_END + j];
            for (value, a) in [(v - 1.0, 1.0), (-v, -1.0)] {
                prog.hard.push(LinRow {
                    one_sided: false,
                    group: 5,
                    value,
                    grad: vec![(j, a)],
                });
            }
        }
        // Clearance rows: at each crossing (moving with the step, implicit function
        // theorem) and at the grid points between a span's edges.
        let xc = self.xcurve(sh);
        let yc = self.ycurve(sh);
        for (te, tx, level) in self.crossings(&xc) {
            let target = level - CLEARANCE_BAND;
            for tau in [te, tx] {
                let (xjt, yjt) = (self.xb.jets::<8>(tau), self.yb.jets::<8>(tau));
                let xt = Self::taylor(&xjt, &sh.xi);
                let yt = Self::taylor(&yjt, &sh.y);
                let mut g = Vec::new();
                Self::grad_entries(&yjt, ny, yoff, 0, 1.0, &mut g);
                // δτ = −δξ(τ)/ξ′(τ); Y changes by Y′ δτ. Where ξ waits (ξ′ ≈ 0) the
                // crossing is not a function of the step: the grid rows hold Y there.
                if xt[1] > 1e-6 {
                    Self::grad_entries(&xjt, nx, 0, 0, -yt[1] / xt[1], &mut g);
                }
                prog.hard.push(LinRow {
                    one_sided: false,
                    group: 4 + prog.hard.len(),
                    value: yt[0] - target,
                    grad: g,
                });
            }
            for (i, &tau) in self.taus.iter().enumerate() {
                if tau > te && tau < tx {
                    let mut g = Vec::new();
                    Self::grad_entries(&self.yjets[i], ny, yoff, 0, 1.0, &mut g);
                    prog.hard.push(LinRow {
                        one_sided: false,
                        group: 4,
                        value: yc.value(tau) - (level - INTERIOR_MARGIN),
                        grad: g,
                    });
                }
            }
        }
        prog
    }

    /// The shape moved by a step of the free columns.
    fn moved(&self, sh: &Shape, step: &[f64]) -> Shape {
        let mut out = sh.clone();
        for (j, d) in step[..self.nxf].iter().enumerate() {
            out.xi[FIXED_PER_END + j] += d;
        }
        for (j, d) in step[self.nxf..self.nxf + self.nyf].iter().enumerate() {
            out.y[self.yfix + j] += d;
        }
        out
    }

    /// Second-order correction of a trial shape: the linearized crossing overshoots by
    /// about ½ Y″ δτ² (Y peaks at the crossing), so where Y at an exactly solved
    /// crossing is above its target, the free y2 coefficients there are lowered by the
    /// smallest (least-squares) change that puts it on the target. Y is linear in them
    /// and the crossing does not depend on them, so one pass is exact for a wall.
    fn restored(&self, mut sh: Shape) -> Shape {
        let xc = self.xcurve(&sh);
        let ny = self.yb.len();
        for (te, tx, level) in self.crossings(&xc) {
            let target = level - CLEARANCE_BAND;
            for tau in [te, tx] {
                let jets = self.yb.jets::<1>(tau);
                let v = Self::taylor_any(&jets, &sh.y) - target;
                if v <= 0.0 {
                    continue;
                }
                let free = |r: usize| {
                    let j = jets.first + r;
                    j >= self.yfix && j < ny - self.yfix
                };
                let norm: f64 = (0..jets.len)
                    .filter(|&r| free(r))
                    .map(|r| jets.jets[r].0[0].powi(2))
                    .sum();
                if norm <= 0.0 {
                    continue;
                }
                for r in (0..jets.len).filter(|&r| free(r)) {
                    sh.y[jets.first + r] -= v * jets.jets[r].0[0] / norm;
                }
            }
        }
        sh
    }

    /// The value of a curve from its basis jets of one order.
    fn taylor_any(jets: &BasisJets<1>, coeffs: &[f64]) -> f64 {
        (0..jets.len)
            .map(|r| coeffs[jets.first + r] * jets.jets[r].0[0])
            .sum()
    }

    /// The shortest T from `t` at which a shape's LP-grid usage is 1 (Newton steps on
    /// log u against log T, the slope by a forward difference; the taut-rope row is one of
    /// the usages). The shape in τ is kept: a time rescale. Returns that T and the
    /// shape's [`Setup::eval`] there (its Taylor coefficients formed once).
    fn rescaled(&self, sh: &Shape, t: f64) -> (f64, Eval) {
        let tay = self.taylors(sh);
        let t = self.rescaled_time(&tay, t);
        let ev = Eval {
            usage: self.usage_at(&tay, t),
            violation: self.violation(sh, &tay),
        };
        (t, ev)
    }

    /// The T of [`Setup::rescaled`] for a shape given by its [`Setup::taylors`].
    fn rescaled_time(&self, tay: &[([f64; 8], [f64; 8])], t: f64) -> f64 {
        // log u, +∞ where the maps are singular (u grows without bound as T falls to
        // the singular T, and a shape is not time-scalable below it).
        let f = |t: f64| {
            let u = self.usage_at(tay, t);
            if u.is_finite() && u > 0.0 {
                u.ln()
            } else {
                f64::INFINITY
            }
        };
        // Bracket [lo, hi] with f(lo) > 0 ≥ f(hi), stepping by T·u^(1/2) (u ∝ T⁻²).
        let f0 = f(t);
        let (mut lo, mut hi, mut flo, mut fhi) = (t, t, f0, f0);
        let mut found = false;
        for _ in 0..RESCALE_STEPS {
            if fhi <= 0.0 {
                let next = lo * (0.5 * flo.min(0.0)).exp().min(0.99);
                let fnext = f(next);
                if fnext > 0.0 {
                    (lo, flo) = (next, fnext);
                    found = true;
                    break;
                }
                (lo, flo, hi, fhi) = (next, fnext, next, fnext);
            } else {
                let step = if flo.is_finite() {
                    (0.5 * flo).exp()
                } else {
                    1.1
                };
                let next = hi * step.clamp(1.01, 1.5);
                let fnext = f(next);
                if fnext <= 0.0 {
                    (hi, fhi) = (next, fnext);
                    found = true;
                    break;
                }
                (lo, flo, hi, fhi) = (next, fnext, next, fnext);
            }
        }
        if !found {
            return t;
        }
        // Regula falsi (Illinois) in log T, bisection where f is infinite.
        let (mut a, mut b) = (lo.ln(), hi.ln());
        let (mut fa, mut fb) = (flo, fhi);
        for _ in 0..4 * RESCALE_STEPS {
            if b - a <= 1e-12 || fb.abs() <= 1e-12 {
                break;
            }
            let m = if fa.is_finite() {
                (b - fb * (b - a) / (fb - fa)).clamp(a + 0.01 * (b - a), b - 0.01 * (b - a))
            } else {
                0.5 * (a + b)
            };
            let fm = f(m.exp());
            if fm > 0.0 {
                (a, fa) = (m, fm);
                fb *= 0.5;
            } else {
                (b, fb) = (m, fm);
                fa *= 0.5;
            }
        }
        b.exp()
    }

    /// Sequential linear programming from (`sh`, `t`) for the shortest T, with two kinds of
    /// step (module docs):
    ///
    /// - a **time step** ([`Objective::Column`]): the LP minimizes the step of ln T (its
    ///   column holds every usage row's derivative in ln T at fixed τ) with the
    ///   linearized usage ≤ 1; the trial shape is time-rescaled exactly from the predicted
    ///   T ([`Setup::rescaled`]) and judged by m = ln T + μ (largest hard-row violation);
    /// - a **usage step** ([`Objective::Usage`]) at the iterate's T: the LP minimizes the
    ///   peak usage, judged by m = u + μ (largest violation) at that T, and an accepted
    ///   shape is then time-rescaled.
    ///
    /// Time steps converge fast where T and the shape trade smoothly; where u(T) is not
    /// monotone the exact rescale of a trial can jump to a far root, and a rejected time
    /// step hands over to usage steps until one is accepted. Ends when a usage step
    /// predicts less than [`STEP_TOLERANCE`] of relative decrease. `radius` holds the
    /// trust regions (Δx, Δy, Δ ln T) of the time steps and (Δx, Δy) of the usage steps,
    /// carried between calls.
    ///
    /// With [`TimeMode::Fixed`] T stays `t`: usage steps only, without the rescale, so
    /// the steps lower the peak usage at `t`.
    fn optimize(
        &mut self,
        mut sh: Shape,
        mut t: f64,
        radius: &mut Radii,
        mode: TimeMode,
    ) -> (Shape, f64) {
        let rescale = mode == TimeMode::Shortest;
        let mut cur = self.eval(&sh, t);
        if rescale && cur.violation <= VIOLATION_TOLERANCE {
            (t, cur) = self.rescaled(&sh, t);
        }
        // The time steps' merit (a rescale that found no root leaves u ≠ 1: its excess
        // counts like a violation).
        let time_merit =
            |ev: &Eval, t: f64| t.ln() + PENALTY * (ev.violation + ev.usage.ln().max(0.0));
        let lam = self.nxf + self.nyf;
        let mut time_step = rescale && radius.tail;
        let mut rejected = 0usize;
        for _ in 0..MAX_SLP_STEPS {
            if self.solves >= MAX_SOLVES || crate::cancel::requested(crate::cancel::Loop::Slp) {
                break;
            }
            let prog = self.linearize(&sh, t, time_step);
            let r = if time_step {
                radius.time
            } else {
                [radius.usage[0], radius.usage[1], 0.0]
            };
            let rad: Vec<f64> = (0..lam + time_step as usize)
                .map(|j| {
                    if j < self.nxf {
                        r[0]
                    } else if j < lam {
                        r[1]
                    } else {
                        r[2]
                    }
                })
                .collect();
            self.solves += 1;
            let objective = if time_step {
                Objective::Column(lam)
            } else {
                Objective::Usage
            };
            // Each kind of step seeds its LP from the rows near-binding at its last one.
            let hint = if time_step {
                &mut self.time_hint
            } else {
                &mut self.hint
            };
            let Some(sol) = slp::solve(&prog, &rad, PENALTY, hint, objective) else {
                if time_step {
                    radius.time.iter_mut().for_each(|r| *r *= 0.3);
                    time_step = false;
                } else {
                    radius.usage.iter_mut().for_each(|r| *r *= 0.3);
                }
                continue;
            };
            let at_edge = sol.step.iter().zip(&rad).any(|(d, r)| d.abs() >= 0.99 * r);
            if time_step {
                let m0 = time_merit(&cur, t);
                let predicted = m0 - (t.ln() + sol.step[lam] + PENALTY * sol.slack);
                if predicted <= STEP_TOLERANCE {
                    time_step = false;
                    continue;
                }
                let trial = self.restored(self.moved(&sh, &sol.step));
                if !trial.is_finite() {
                    radius.time.iter_mut().for_each(|r| *r *= 0.3);
                    time_step = false;
                    continue;
                }
                let (tt, ev) = self.rescaled(&trial, t * sol.step[lam].exp());
                let ratio = (m0 - time_merit(&ev, tt)) / predicted;
                if (tt / t).ln() - sol.step[lam] > FAR_ROOT {
                    // u(T) of the trial is not monotone near T: the rescale's root is
                    // not the LP's; time steps are left for good.
                    radius.no_time = true;
                }
                if ratio >= 0.1 {
                    (sh, t, cur) = (trial, tt, ev);
                    accepted(&mut radius.time, ratio, at_edge);
                } else {
                    radius.time.iter_mut().for_each(|r| *r *= 0.3);
                    time_step = false;
                    rejected += 1;
                    if rejected >= MAX_TIME_REJECTIONS || radius.no_time {
                        radius.tail = false;
                    }
                }
            } else {
                let m0 = cur.merit();
                let predicted = m0 - (sol.usage + PENALTY * sol.slack);
                if predicted <= STEP_TOLERANCE * m0 {
                    break;
                }
                if rescale
                    && predicted <= TAIL * m0
                    && rejected < MAX_TIME_REJECTIONS
                    && !radius.no_time
                {
                    radius.tail = true;
                }
                let trial = self.restored(self.moved(&sh, &sol.step));
                if !trial.is_finite() {
                    radius.usage.iter_mut().for_each(|r| *r *= 0.3);
                    continue;
                }
                let ev = self.eval(&trial, t);
                let ratio = (m0 - ev.merit()) / predicted;
                if ratio >= 0.1 {
                    sh = trial;
                    accepted(&mut radius.usage, ratio, at_edge);
                    if rescale && ev.violation <= VIOLATION_TOLERANCE {
                        (t, cur) = self.rescaled(&sh, t);
                    } else {
                        cur = ev;
                    }
                    time_step = radius.tail;
                } else {
                    radius.usage.iter_mut().for_each(|r| *r *= 0.3);
                }
            }
            if radius.time.iter().chain(&radius.usage).all(|&r| r < 1e-9) {
                break;
            }
        }
        (sh, t)
    }

    /// τ of the dense grid's points where y2 is below li or x2 past start or target (and
    /// their neighbours): rows the LP grid misses between its points.
    fn corridor_peaks(&self, sh: &Shape) -> Vec<f64> {
        let (xc, yc) = (self.xcurve(sh), self.ycurve(sh));
        let n = self.dense_points();
        let tol = 1e-9 / self.span.abs();
        let excess = |tau: f64| {
            let v = xc.value(tau);
            (yc.value(tau) - self.depth)
                .max(-tol - v)
                .max(v - 1.0 - tol)
        };
        let e: Vec<f64> = (0..n).map(|i| excess(i as f64 / (n - 1) as f64)).collect();
        // Every dense point of an excursion and one on each side: a bump between LP
        // points moves when one point is added, not when the LP sees all of it.
        (1..n - 1)
            .filter(|&i| e[i - 1] > 0.0 || e[i] > 0.0 || e[i + 1] > 0.0)
            .map(|i| i as f64 / (n - 1) as f64)
            .collect()
    }

    /// The shape's clearance and corridor hold exactly (T-independent): each crossing
    /// solved exactly with Y there ≤ level, Y ≤ level over each span's interior (dense
    /// grid, local maxima refined), and on the dense grid x2 between start and target,
    /// short of each edge before its crossing and past it after, y2 ≤ li.
    fn shape_certified(&self, sh: &Shape, dense: usize) -> bool {
        let xc = self.xcurve(sh);
        let yc = self.ycurve(sh);
        // The payload stays between start and target (the corridor's 1e-9 m), each edge
        // is crossed once (before its crossing x2 is short of the edge, after it past),
        // and the rope is no longer than at rest (y2 ≤ li).
        let tol = 1e-9 / self.span.abs();
        let edges: Vec<(f64, f64, f64, f64)> = self
            .spans
            .iter()
            .zip(self.crossings(&xc))
            .map(|(sp, (te, tx, _))| {
                let e = (sp.entry - self.start) / self.span;
                let x = (sp.exit - self.start) / self.span;
                (te, e, tx, x)
            })
            .collect();
        for i in 0..dense {
            let tau = i as f64 / (dense - 1) as f64;
            let v = xc.value(tau);
            if !(-tol..=1.0 + tol).contains(&v) || yc.value(tau) > self.depth + 1e-9 {
                return false;
            }
            for &(te, e, tx, x) in &edges {
                if (tau < te && v > e) || (tau > tx && v < x) {
                    return false;
                }
            }
        }
        for (te, tx, level) in self.crossings(&xc) {
            let mut worst = yc.value(te).max(yc.value(tx));
            if tx > te {
                let n = ((tx - te) * dense as f64).ceil() as usize + 2;
                let h = (tx - te) / n as f64;
                for i in 0..=n {
                    let tau = te + h * i as f64;
                    worst = worst.max(yc.value(tau));
                    golden_section_max(
                        (tau - h).max(te),
                        (tau + h).min(tx),
                        40,
                        Interior::Carried,
                        |u| yc.value(u),
                        |_, v| worst = worst.max(v),
                    );
                }
            }
            if worst > level {
                return false;
            }
        }
        true
    }

    /// Adds LP points at `taus` (those not already on the grid); whether any was added.
    fn add_points(&mut self, taus: &[f64]) -> bool {
        let mut added = false;
        for &tau in taus {
            if !(0.0..=1.0).contains(&tau) {
                continue;
            }
            let at = self.taus.partition_point(|&t| t < tau);
            if self.taus.get(at) == Some(&tau) {
                continue;
            }
            self.taus.insert(at, tau);
            self.xjets.insert(at, self.xb.jets::<8>(tau));
            self.yjets.insert(at, self.yb.jets::<8>(tau));
            added = true;
        }
        added
    }

    /// One refinement of the LP grid at a shape and T: the dense check's peak of every
    /// quantity more than [`REFINE_BAND`] above `level` (the LP grid's usage: 1 after a
    /// time rescale) joins the LP grid, and so do the corridor's excursions; smaller
    /// excesses are left to the certification. Whether points were added (none when the
    /// maps are singular at T).
    fn refine(&mut self, sh: &Shape, t: f64, level: f64) -> bool {
        let check = self.dense_grid(sh).check(t);
        let mut peaks: Vec<f64> = check
            .usage
            .iter()
            .filter(|&(q, u)| {
                // A minimum (the rope length) does not scale with T: any excess needs its
                // row.
                u > level * (1.0 + REFINE_BAND) || (q.spec().bound == Bound::Minimum && u > 1.0)
            })
            .map(|(q, _)| check.peak_fraction[q])
            .collect();
        peaks.extend(self.corridor_peaks(sh));
        check.singular_at.is_none() && self.add_points(&peaks)
    }

    /// The dense check's grid of a shape: `certification_factor` times the LP grid's
    /// uniform points (never fewer than `search.grid_points`).
    fn dense_grid(&self, sh: &Shape) -> Grid {
        let mut spec = GridSpec::from_scenario(self.s);
        spec.grid_points = self.dense_points().max(self.s.search.grid_points);
        Grid::new(self.profile(sh), &spec)
    }

    fn dense_points(&self) -> usize {
        let o = &self.s.planner.optimal;
        (o.hoist_grid_points - 1) * o.certification_factor + 1
    }

    /// The smallest T (to `tol` relative) at which the shape passes the dense check, from
    /// a guess; `None` if the shape itself is not certified or no T up to `upper` passes.
    fn certified_time(&self, sh: &Shape, guess: f64, upper: f64) -> Option<(f64, Grid)> {
        if crate::cancel::requested(crate::cancel::Loop::Certification) {
            return None;
        }
        if !self.shape_certified(sh, self.dense_points()) {
            return None;
        }
        let grid = self.dense_grid(sh);
        let ok = |t: f64| grid.check(t).feasible();
        let (mut lo, mut hi) = (guess, guess);
        if ok(guess) {
            while lo > 1e-3 {
                if crate::cancel::requested(crate::cancel::Loop::Certification) {
                    return None;
                }
                lo *= 0.98;
                if !ok(lo) {
                    break;
                }
                hi = lo;
            }
        } else {
            loop {
                if crate::cancel::requested(crate::cancel::Loop::Certification) {
                    return None;
                }
                hi *= 1.02;
                if hi > upper {
                    return None;
                }
                if ok(hi) {
                    break;
                }
                lo = hi;
            }
        }
        while hi - lo > 1e-7 * hi {
            if crate::cancel::requested(crate::cancel::Loop::Certification) {
                return None;
            }
            let mid = 0.5 * (lo + hi);
            if ok(mid) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        Some((hi, grid))
    }

    /// A least-squares fit of the splines to a profile's flat outputs, ends fixed.
    fn fit(&self, p: &FlatProfile) -> Shape {
        let xi = match &p.x2 {
            X2Profile::Spline { curve, .. } if curve.basis() == &self.xb => {
                curve.coefficients().iter().map(|c| c / self.span).collect()
            }
            x2 => fit_curve(&self.xb, FIXED_PER_END, 0.0, 1.0, |tau| {
                (x2.jet::<1>(tau).0[0] - self.start) / self.span
            }),
        };
        let y = fit_curve(&self.yb, self.yfix, self.depth, self.depth, |tau| {
            p.y2.jet::<1>(tau).0[0]
        });
        Shape { xi, y }
    }

    /// The plan of a certified shape at T.
    fn plan(&self, sh: &Shape, t: f64, grid: &Grid, checks: usize) -> Plan {
        let check = grid.check(t);
        let profile = self.profile(sh);
        let crossings = crossings_of(self.s, &profile.x2, t);
        Plan {
            method: Method::Optimal,
            transport_time: t,
            obstacle_time: crossings.first().map(|c| c.entry_time),
            crossings,
            usage: check.usage,
            active_constraint: check.usage.active(),
            feasibility_checks: checks,
            infeasible_below: 0.0,
            bracket_contains_optimum: false,
            profile,
            params: Params::from(&self.s.crane),
        }
    }
}

/// The trust region after an accepted step with this ratio of actual to predicted
/// decrease: doubled (at most 1) above 0.5 when the step reached it, halved below 0.25.
fn accepted(radius: &mut [f64], ratio: f64, at_edge: bool) {
    if ratio > 0.5 && at_edge {
        radius.iter_mut().for_each(|r| *r = (*r * 2.0).min(1.0));
    } else if ratio < 0.25 {
        radius.iter_mut().for_each(|r| *r *= 0.5);
    }
}

/// Taylor coefficients 0…6 of 0…7.
fn first7(v: &[f64; 8]) -> [f64; 7] {
    std::array::from_fn(|k| v[k])
}

/// The nonzero entries of a dense gradient.
fn nonzero(dense: &[f64]) -> Vec<(usize, f64)> {
    dense
        .iter()
        .enumerate()
        .filter(|(_, v)| **v != 0.0)
        .map(|(j, v)| (j, *v))
        .collect()
}

/// Least-squares fit of f on `basis` at 40 points per coefficient, the first and last
/// `fixed` coefficients fixed at `a` and `b`.
fn fit_curve(
    basis: &BSplineBasis,
    fixed: usize,
    a: f64,
    b: f64,
    f: impl Fn(f64) -> f64,
) -> Vec<f64> {
    let n = basis.len();
    let nf = n - 2 * fixed;
    let m = 40 * n;
    let mut am = DMatrix::<f64>::zeros(m, nf);
    let mut rhs = DVector::<f64>::zeros(m);
    for i in 0..m {
        let tau = i as f64 / (m - 1) as f64;
        let jets = basis.jets::<1>(tau);
        let mut r = f(tau);
        for k in 0..jets.len {
            let j = jets.first + k;
            let v = jets.jets[k].0[0];
            if j < fixed {
                r -= a * v;
            } else if j >= n - fixed {
                r -= b * v;
            } else {
                am[(i, j - fixed)] = v;
            }
        }
        rhs[i] = r;
    }
    let sol = am
        .svd(true, true)
        .solve(&rhs, 1e-12)
        .unwrap_or_else(|_| DVector::zeros(nf));
    let mut out = vec![a; n];
    for j in 0..nf {
        out[fixed + j] = sol[j];
    }
    for v in out.iter_mut().skip(n - fixed) {
        *v = b;
    }
    out
}

/// With more coefficients than the defaults (`planner.optimal.coefficients`,
/// `hoist_coefficients`, each at least its default and one above it), the co-optimized
/// plan of the default sizes (same degrees): a candidate of [`plan_linear`], and, when it
/// is shorter than the SLP's plan from the usual start, a second start (fitted onto the
/// finer splines by least squares), so more freedom never lengthens the plan.
/// The SLP is local and its end depends on where it starts: from the fixed-hoist start,
/// 100 + 100 coefficients ended at 8.5946 s where 40 + 40 plan 5.7170 s (hoist limits
/// 1 m/s, 1 m/s²).
///
/// With both sizes above the defaults, the coarser plans are those of one size at its
/// default and the other as given (each of which has the default-size plan as its own
/// candidate), the shorter wins: so T(c, h) ≤ T(c, default) and ≤ T(default, h), each
/// ≤ T(default, default) (hoist limits 1/1: 100 + 100 coefficients planned 5.7170 s, the
/// default-size plan, while 100 + 40 planned 5.6993 s). Each coarser plan is planned
/// anew: with both sizes above the defaults, the default-size plan is planned twice.
fn coarse_plan(s: &Scenario) -> Option<Plan> {
    let o = &s.planner.optimal;
    let d = crate::scenario::OptimalOptions::default();
    let finer = o.coefficients >= d.coefficients
        && o.hoist_coefficients >= d.hoist_coefficients
        && (o.coefficients, o.hoist_coefficients) != (d.coefficients, d.hoist_coefficients);
    if !finer {
        return None;
    }
    let sizes = if o.coefficients > d.coefficients && o.hoist_coefficients > d.hoist_coefficients {
        vec![
            (o.coefficients, d.hoist_coefficients),
            (d.coefficients, o.hoist_coefficients),
        ]
    } else {
        vec![(d.coefficients, d.hoist_coefficients)]
    };
    sizes
        .into_iter()
        .filter_map(|(nx, ny)| {
            let mut c = s.clone();
            c.planner.optimal.coefficients = nx;
            c.planner.optimal.hoist_coefficients = ny;
            c.validate().ok()?;
            plan(&c).ok()
        })
        .min_by(|a, b| a.transport_time.total_cmp(&b.transport_time))
}

/// A co-optimized plan prescribed to the nonlinear model (the `prescribed` simulation on
/// the ideal plant, eqs (3)–(4)) keeps every swing limit to this fraction of it.
pub const NONLINEAR_TOLERANCE: f64 = 0.01;

/// Rounds of tightening the swing limits against the nonlinear model at most.
pub const MAX_NONLINEAR_ROUNDS: usize = 4;

/// The swing limits of a scenario, for the nonlinear verification of [`plan`].
fn swing_limits(l: &mut crate::scenario::Limits) -> [&mut f64; 4] {
    [
        &mut l.hook_swing_deg,
        &mut l.payload_swing_deg,
        &mut l.hook_swing_rate_deg,
        &mut l.payload_swing_rate_deg,
    ]
}

/// The peak swing angles and rates of `p` prescribed to the nonlinear model (ideal plant),
/// each over its limit in `s`, in the order of [`swing_limits`]; `None` for the single
/// pendulum or when the simulation does not run.
fn nonlinear_swing_usage(s: &Scenario, p: &Plan) -> Option<[f64; 4]> {
    if s.crane.model == crate::scenario::CraneModel::Single {
        return None;
    }
    let mut ideal = s.clone();
    ideal.plant = Default::default();
    let options = crate::simulate::SimOptions {
        controller: crate::simulate::Controller::Prescribed,
        record_every: 0,
        ..Default::default()
    };
    let m = crate::simulate::simulate(&ideal, p, &options).ok()?.metrics;
    let l = &s.limits;
    Some([
        m.max_hook_swing_deg / l.hook_swing_deg,
        m.max_payload_swing_deg / l.payload_swing_deg,
        m.max_hook_swing_rate_deg / l.hook_swing_rate_deg,
        m.max_payload_swing_rate_deg / l.payload_swing_rate_deg,
    ])
}

/// Plans `s` (validated, no duration) with both flat outputs optimized, certified on the
/// linearized maps (21), (22), (11) ([`plan_linear`]) and verified on the nonlinear model:
/// prescribed to it (trolley and rope as planned, the swing integrated), a swing angle or
/// rate more than [`NONLINEAR_TOLERANCE`] above its limit tightens that limit by the
/// ratio (aiming a quarter of the tolerance below it) and `s` is planned again, at most
/// [`MAX_NONLINEAR_ROUNDS`] times; a plan still outside the tolerance is an
/// [`Error::Solver`]. The linearization's error grows with the swing and the hoist's
/// speed (a 12 m move over three boxes with 5° and 10°/s limits, hoist ≤ 0.5 m/s: the
/// payload swing rate reached 10.161°/s). A tightened plan's usage is against the limits
/// of `s`.
pub(super) fn plan(s: &Scenario) -> Result<Plan> {
    let mut p = plan_linear(s)?;
    let mut tightened = s.clone();
    for round in 0..=MAX_NONLINEAR_ROUNDS {
        let Some(usage) = nonlinear_swing_usage(s, &p) else {
            break;
        };
        if usage.iter().all(|&u| u <= 1.0 + NONLINEAR_TOLERANCE) {
            break;
        }
        if round == MAX_NONLINEAR_ROUNDS {
            let worst = usage.iter().copied().fold(0.0, f64::max);
            return Err(Error::Solver(format!(
                "co-optimized plan not within {} % of the swing limits on the nonlinear model after {MAX_NONLINEAR_ROUNDS} rounds of tightening them: prescribed, its peak swing usage is {worst}",
                NONLINEAR_TOLERANCE * 100.0
            )));
        }
        for (limit, u) in swing_limits(&mut tightened.limits).into_iter().zip(usage) {
            if u > 1.0 + NONLINEAR_TOLERANCE {
                *limit *= (1.0 - 0.25 * NONLINEAR_TOLERANCE) / u;
            }
        }
        p = plan_linear(&tightened)?;
        // The usage against the limits of s, on the certification's dense grid.
        let o = &s.planner.optimal;
        let mut spec = GridSpec::from_scenario(s);
        spec.grid_points =
            ((o.hoist_grid_points - 1) * o.certification_factor + 1).max(s.search.grid_points);
        let check = Grid::new(p.profile.clone(), &spec).check(p.transport_time);
        p.usage = check.usage;
        p.active_constraint = check.usage.active();
    }
    Ok(p)
}

/// [`plan`] on the linearized maps only: the shortest certified plan of the co-optimizer
/// and its starts (the fixed-hoist optimal and the polynomial plan); only when neither
/// start plans, the fixed-hoist planner's error.
fn plan_linear(s: &Scenario) -> Result<Plan> {
    let mut fixed_s = s.clone();
    fixed_s.planner.optimal.hoist = HoistMode::Fixed;
    let fixed = super::plan_searched_or_fixed(&fixed_s);
    let poly = crate::plan::plan_polynomial(&{
        let mut p = s.clone();
        p.planner.method = Method::Polynomial;
        p
    });
    let mut starts: Vec<&Plan> = [fixed.as_ref().ok(), poly.as_ref().ok()]
        .into_iter()
        .flatten()
        .collect();
    starts.sort_by(|a, b| a.transport_time.total_cmp(&b.transport_time));
    // Only an infeasible end (not an invalid scenario or a solver failure) is worth a
    // start from the polynomial shape.
    if starts.is_empty() && !matches!(fixed, Err(Error::Infeasible { .. })) {
        return fixed;
    }
    let mut setup = Setup::new(s)?;
    let upper = s.search.upper;
    // Without a start plan (a tight hoist limit breaks both at every T up to
    // search.upper) the SLP starts from the polynomial shape at search.upper: the merit
    // test lowers its peak usage, and only a certified T ≤ search.upper makes a plan.
    let (mut best, sh, t) = match starts.first() {
        Some(&first) => (
            Some(first.clone()),
            setup.fit(&first.profile),
            first.transport_time,
        ),
        None => (
            None,
            setup.fit(&crate::plan::flat_profile_polynomial(s)),
            upper,
        ),
    };
    if sh.is_finite() {
        slp_rounds(&mut setup, sh, t, &mut best)?;
    }
    // More coefficients than the defaults: the default-size plan is a candidate, and
    // when it is shorter than the SLP's plan, the SLP runs again from it.
    if let Some(coarse) = coarse_plan(s) {
        if best
            .as_ref()
            .is_none_or(|b| coarse.transport_time < b.transport_time)
        {
            let mut again = Setup::new(s)?;
            let sh = again.fit(&coarse.profile);
            let t = coarse.transport_time;
            best = Some(coarse);
            if sh.is_finite() {
                slp_rounds(&mut again, sh, t, &mut best)?;
            }
        }
    }
    // Neither a start nor the SLP planned: the fixed-hoist planner's error.
    let Some(mut best) = best else {
        return fixed;
    };
    if best.profile.y2.as_spline().is_some() {
        best.feasibility_checks += fixed.as_ref().map_or(0, |p| p.feasibility_checks);
    }
    Ok(best)
}

/// The SLP of [`plan_linear`] from (`sh`, `t`) with its refinement rounds; every round's
/// certified plan shorter than `best` replaces it.
fn slp_rounds(
    setup: &mut Setup<'_>,
    mut sh: Shape,
    mut t: f64,
    best: &mut Option<Plan>,
) -> Result<()> {
    let upper = setup.s.search.upper;
    let mut radius = INITIAL_RADIUS;
    // Time steps only with a hoist limit (module docs, "T").
    radius.no_time = !HOIST_LIMITS
        .into_iter()
        .any(|q| setup.limits.get(q).is_some());
    for round in 0..=MAX_POINT_REFINEMENTS {
        crate::cancel::check(crate::cancel::Loop::Slp)?;
        let (next, tn) = setup.optimize(sh, t, &mut radius, TimeMode::Shortest);
        (sh, t) = (next, tn);
        // Every round's iterate is certified; the shortest certified T is kept.
        if let Some((tc, grid)) = setup.certified_time(&sh, t, upper) {
            if best.as_ref().is_none_or(|b| tc < b.transport_time) {
                *best = Some(setup.plan(&sh, tc, &grid, setup.solves));
            }
        }
        // Peaks between the LP points: the dense check's peak of every quantity more than
        // REFINE_BAND above 1 joins the LP grid, and the SLP goes on; smaller excesses
        // are left to the certification's time rescale.
        if round == MAX_POINT_REFINEMENTS {
            break;
        }
        if !setup.refine(&sh, t, 1.0) {
            break;
        }
    }
    Ok(())
}

/// Most dense-grid points of a held plan's check ([`held`]).
pub const MAX_HELD_POINTS: usize = 200_001;

/// The plan `p` (of T* ≤ `t`) held at rest from T* to `t`: the same motion in physical
/// time, then the crane at rest at the target, so it keeps every limit `p` keeps (its
/// usage is `p`'s, checked again on a grid as dense over the motion as the
/// co-optimizer's certification grid). Stretching a plan in time does not: with gravity
/// the swing and the trolley's motion do not scale with T (the paper's co-optimized
/// plan of 5.4698 s stretched to 5.475 s has a trolley acceleration usage of 1.0198, at
/// 6 s of 5.8). The knots of both splines are compressed by r = T*/t onto [0, r] and a
/// rest piece on [r, 1] (a knot of multiplicity p + 1 at r, its coefficients the end
/// value) follows: x2′…x2⁽⁷⁾ vanish at the end of `p` (33), so every map (21), (22),
/// (11) is continuous there; y2‴ may jump to 0, which no limit's peak sees. A piecewise
/// y2 (the fixed hoist) keeps its moves, their τ compressed by r. `None` unless x2 is a
/// spline (an optimal plan) and the held profile's check passes.
pub(super) fn held(s: &Scenario, p: &Plan, t: f64) -> Option<Plan> {
    let r = p.transport_time / t;
    if !(r > 0.0 && r <= 1.0) {
        return None;
    }
    let X2Profile::Spline { start, curve } = &p.profile.x2 else {
        return None;
    };
    let profile = if r == 1.0 {
        p.profile.clone()
    } else {
        let hold = |c: &BSplineCurve| -> Option<BSplineCurve> {
            let b = c.basis();
            let deg = b.degree();
            let mut knots: Vec<f64> = b.knots().iter().map(|k| k * r).collect();
            knots.extend(std::iter::repeat_n(1.0, deg + 1));
            let last = *c.coefficients().last()?;
            let mut coeffs = c.coefficients().to_vec();
            coeffs.extend(std::iter::repeat_n(last, deg + 1));
            BSplineCurve::new(BSplineBasis::with_knots(deg, knots).ok()?, coeffs).ok()
        };
        let depth = p.profile.y2.depth();
        let y2 = match (p.profile.y2.as_spline(), p.profile.y2.piecewise_parts()) {
            (Some(y2), _) => HoistProfile::spline(depth, hold(y2)?)?,
            (None, Some((moves, k))) => {
                let moves: Vec<[f64; 4]> = moves
                    .iter()
                    .map(|m| [m[0] * r, m[1] * r, m[2], m[3]])
                    .collect();
                HoistProfile::from_piecewise_parts(depth, &moves, k)
            }
            (None, None) => return None,
        };
        FlatProfile {
            x2: X2Profile::Spline {
                start: *start,
                curve: hold(curve)?,
            },
            y2,
        }
    };
    let o = &s.planner.optimal;
    let dense = (o.hoist_grid_points.max(o.lp_grid_points) - 1) * o.certification_factor + 1;
    let mut spec = GridSpec::from_scenario(s);
    spec.grid_points = (((dense - 1) as f64 / r).ceil() as usize + 1)
        .max(s.search.grid_points)
        .min(MAX_HELD_POINTS);
    let check = Grid::new(profile.clone(), &spec).check(t);
    if check.singular_at.is_some() || !check.feasible() {
        return None;
    }
    let crossings = crossings_of(s, &profile.x2, t);
    Some(Plan {
        transport_time: t,
        obstacle_time: crossings.first().map(|c| c.entry_time),
        crossings,
        usage: check.usage,
        active_constraint: check.usage.active(),
        infeasible_below: 0.0,
        bracket_contains_optimum: false,
        profile,
        ..p.clone()
    })
}

/// Plans `s` (validated) at the fixed transport time `t` (`planner.duration`) with both
/// flat outputs optimized: the SLP of [`Setup::optimize`] in [`TimeMode::Fixed`] lowers
/// the peak usage at `t`, with the refinement rounds of [`plan`]. It starts from the
/// lowest-usage of the certified plans at `t` it is given or makes (`fixed`: the fixed
/// hoist planned at `t`; `stretched`: the co-optimized plan of the shortest T stretched to
/// `t`; `searched`, that plan of T ≤ `t`, held at rest to `t` by [`held`], which keeps its
/// usage, so every `t` ≥ T* plans), so the result is never worse than any of them; when
/// none exists (and `fixed` is [`Error::Infeasible`]), from the polynomial shape at `t`. Each round's shape is
/// certified at `t` ([`Setup::shape_certified`], then [`Grid::check`] on the dense
/// grid, whose usage is the plan's); the plan is the lowest-usage certified candidate.
/// If its peak usage exceeds 1, `t` is refused with [`InfeasibleReason::Duration`] and
/// the lowest usage found (that of `fixed`'s error when it is lower); with no certified
/// candidate at all, `fixed`'s error.
pub(super) fn plan_at(
    s: &Scenario,
    t: f64,
    fixed: Result<Plan>,
    stretched: Option<Plan>,
    searched: Option<&Plan>,
    prev: Option<&Plan>,
) -> Result<Plan> {
    let held = prev.or(searched).and_then(|p| held(s, p, t));
    let mut starts: Vec<Plan> = fixed
        .iter()
        .cloned()
        .chain(stretched)
        .chain(held.clone())
        .collect();
    starts.sort_by(|a, b| a.usage.max().total_cmp(&b.usage.max()));
    // Only an infeasible T (not an invalid scenario or a solver failure) is worth a start
    // from the polynomial shape.
    if starts.is_empty() && !matches!(fixed, Err(Error::Infeasible { .. })) {
        return fixed;
    }
    let mut setup = Setup::new(s)?;
    let best = starts.first().cloned();
    // The SLP starts from the shape of least merit at t among the start plans' and the
    // searched and previous plans' own shapes (time-scaled to t, certified or not): a
    // held plan's rest piece is not in the uniform basis, and its fit can be far off (two
    // boxes at 7.5 s: usage 13.8 and a clearance violation of 0.12 m on the LP grid).
    let mut shapes: Vec<Shape> = starts
        .iter()
        .chain(searched)
        .chain(prev)
        .map(|p| setup.fit(&p.profile))
        .filter(Shape::is_finite)
        .collect();
    if starts.is_empty() {
        shapes.push(setup.fit(&crate::plan::flat_profile_polynomial(s)));
    }
    let mut sh = shapes
        .iter()
        .map(|sh| (setup.eval(sh, t).merit(), sh))
        .filter(|(m, _)| !m.is_nan())
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map_or_else(
            || setup.fit(&crate::plan::flat_profile_polynomial(s)),
            |(_, sh)| sh.clone(),
        );
    let mut best = best;
    if !sh.is_finite() {
        // Only a start plan (or, without one, the fixed-hoist planner's error).
        return best.map_or(fixed, Ok);
    }
    let mut radius = INITIAL_RADIUS;
    for round in 0..=MAX_POINT_REFINEMENTS {
        crate::cancel::check(crate::cancel::Loop::Slp)?;
        (sh, _) = setup.optimize(sh, t, &mut radius, TimeMode::Fixed);
        if setup.shape_certified(&sh, setup.dense_points()) {
            let grid = setup.dense_grid(&sh);
            let check = grid.check(t);
            if check.singular_at.is_none()
                && best
                    .as_ref()
                    .is_none_or(|b| check.usage.max() < b.usage.max())
            {
                best = Some(setup.plan(&sh, t, &grid, setup.solves));
            }
        }
        if round == MAX_POINT_REFINEMENTS {
            break;
        }
        let level = setup.eval(&sh, t).usage;
        if !setup.refine(&sh, t, level) {
            break;
        }
    }
    let refused = |usage: Box<Usage>| Error::Infeasible {
        reason: InfeasibleReason::Duration {
            duration: t,
            at_fraction: None,
        },
        usage,
    };
    match (best, fixed) {
        (Some(mut p), fixed) if p.usage.max() <= 1.0 => {
            if p.profile.y2.as_spline().is_some() {
                p.feasibility_checks += fixed.as_ref().map_or(0, |f| f.feasibility_checks);
            }
            // Prescribed to the nonlinear model, a plan more than NONLINEAR_TOLERANCE
            // over a swing limit gives way to the held T* plan (verified by `plan`: the
            // same motion).
            let within = |p: &Plan| {
                nonlinear_swing_usage(s, p)
                    .is_none_or(|u| u.iter().all(|&u| u <= 1.0 + NONLINEAR_TOLERANCE))
            };
            match held {
                Some(h) if !within(&p) => Ok(h),
                _ => Ok(p),
            }
        }
        // Over the limits: the lowest usage found at t, the fixed hoist's included.
        (
            Some(p),
            Err(Error::Infeasible {
                reason: reason @ InfeasibleReason::Duration { .. },
                usage,
            }),
        ) if usage.max() < p.usage.max() => Err(Error::Infeasible { reason, usage }),
        (Some(p), _) => Err(refused(Box::new(p.usage))),
        (None, fixed) => fixed,
    }
}
