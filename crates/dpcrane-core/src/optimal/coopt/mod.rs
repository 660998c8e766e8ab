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
//! **Unique steps.** The optimum of a step LP is often a face, not a point (in 57 of 355
//! LPs of the vh = 1 plan an interior-point and a simplex solver returned steps up to
//! twice the radius apart at the same objective), and which point of it the solver
//! returned decided the SLP's path: an input changed in its 12th digit moved a plan by up
//! to 1.3 %. So with time steps (a hoist limit bounds T) the step program minimizes
//! u + μ s + ½ ρ Σ (δ_j/Δ_j)²: a strictly convex QP, whose one optimum is continuous in
//! the data, with ρ [`PROXIMAL_FRACTION`] of the last predicted decrease of the same kind
//! of step, per column: at the trust region's corner the term costs a tenth of that
//! decrease, and the step's length stays the trust region's. An SLP of usage steps only
//! (no hoist limit) solves the plain LP and stays sensitive to the last bits: no weight
//! found keeps its plans (ρ = 0.001: the paper scenario 5.4563 s, unchanged by such
//! perturbations, but the README's two boxes 8.3757 s against 6.5193 s; ρ = 1e-4 or the
//! adaptive ρ: nothing shorter than the fixed hoist's 5.5405 s on the paper scenario).
//! The merit test compares the actual decrease with the linear model's.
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
//! Time steps are taken only when a hoist limit that bounds T is set
//! ([`Quantity::time_bounding_hoist`]): on the table of docs/coopt.md they save LPs on
//! every hoist-limited case, while without a hoist limit they ended the paper scenario's
//! SLP in a worse optimum (measured without the proximal term below).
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

//!
//! **Files.** The problem at a shape (`setup.rs`), the linearized step program
//! (`linearize.rs`), the SLP's steps and the time rescale (`step.rs`), the hand-off to
//! certification (`certification.rs`), the plan of the shortest T from its start plans
//! (`plan.rs`) and the plan at a given duration (`duration.rs`); here the constants and
//! the types they share.

mod certification;
mod duration;
mod linearize;
mod plan;
mod setup;
mod step;

pub(super) use duration::{held, plan_at};
pub(super) use plan::plan;
pub(super) use plan::NONLINEAR_TOLERANCE;

use nalgebra::{DMatrix, DVector};

use crate::basis::bspline::{BSplineBasis, BSplineCurve, BasisJets};
use crate::constraints::{FlatProfile, Grid, X2Profile};
use crate::error::{Error, InfeasibleReason, Result};
use crate::hoist::HoistProfile;
use crate::jet::Jet;
use crate::numeric::{golden_section_max, Interior};
use crate::plan::{Plan, StartMethod};
use crate::problem::{PlanOptions, Problem};
use crate::quantity::{Bound, Quantity, Usage};
use crate::scenario::{HoistMode, Method};

use super::lp::{quantity_map, signed_quantities, tau_limits, LP_QUANTITIES};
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
    /// No hoist limit bounds T: the step programs are plain LPs (no proximal term).
    plain_lp: bool,
    /// The last predicted decrease of a usage step and of a time step (the proximal
    /// weight, [`PROXIMAL_FRACTION`]).
    predicted: [f64; 2],
}

impl Radii {
    /// The initial trust regions of an SLP of `setup`: time steps and the proximal term
    /// only when a hoist limit bounds T (module docs, "T" and "Unique steps").
    fn initial(setup: &Setup<'_>) -> Radii {
        let hoist_bounds_t =
            Quantity::time_bounding_hoist().any(|q| setup.problem.limits.get(q).is_some());
        Radii {
            no_time: !hoist_bounds_t,
            plain_lp: !hoist_bounds_t,
            ..INITIAL_RADIUS
        }
    }
}

/// A time step whose trial rescales to a T more than this (in ln T) from the predicted
/// one ends the time steps of the plan (u(T) is not monotone there, [`Setup::optimize`]).
pub const FAR_ROOT: f64 = 0.05;

/// A usage step that predicts less than this relative decrease of the merit marks the
/// SLP's tail, where time steps take over.
pub const TAIL: f64 = 1e-3;

/// Rejected time steps of one SLP at most; then usage steps only.
pub const MAX_TIME_REJECTIONS: usize = 3;

/// In an SLP with time steps, the step program's proximal term costs at most this fraction
/// of the previous step's predicted decrease (module docs, "Unique steps").
pub const PROXIMAL_FRACTION: f64 = 0.1;

/// A predicted decrease is taken as at least this in the proximal weight (the term stays
/// positive, the step unique).
pub const MIN_PREDICTED: f64 = 1e-9;

/// Initial trust-region radii.
const INITIAL_RADIUS: Radii = Radii {
    time: [0.02, 0.02, 0.05],
    usage: [0.02, 0.02],
    tail: false,
    no_time: false,
    plain_lp: false,
    predicted: [1e-2, 1e-2],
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

/// The co-optimizer's view of a [`Problem`]: the splines, the LP grid and its jets,
/// what does not depend on T or the iterate, and the hints its LPs learn.
struct Setup<'a> {
    /// The problem (limits, constants, spans, travel).
    problem: &'a Problem<'a>,
    /// The options planned with.
    o: &'a PlanOptions,
    xb: BSplineBasis,
    yb: BSplineBasis,
    taus: Vec<f64>,
    xjets: Vec<BasisJets<8>>,
    yjets: Vec<BasisJets<8>>,
    /// xd − xi, m (signed): the unit of ξ.
    span: f64,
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

/// The T-dependent constants of the LP grid's rows ([`Setup::at`]).
struct AtT {
    /// G = g T².
    big_g: f64,
    /// Each map quantity's limit in τ units ([`tau_limits`]).
    lim: crate::quantity::PerQuantity<f64>,
    /// The hoist rows ([`Setup::hoist_rows`]).
    hoist: Vec<(usize, f64, f64)>,
    /// The trolley jerk limit in τ units ([`Setup::jerk_limit`]).
    jerk: Option<f64>,
    /// c = m1 l2/(m1 + m2) and the sling length l2.
    c: f64,
    l2: f64,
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
