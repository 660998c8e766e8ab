//! The linear program of the optimal planner for one transport time T and one hoist
//! profile, and its clarabel adapter.
//!
//! In normalized time τ = t/T with G = gT², X(τ) = x2(Tτ), Y(τ) = y2(Tτ) and ′ = d/dτ:
//!
//! θ2 = X″/(Y″ − G) (22),  θ1 = θ2 − c θ2″/(Y″ − G) (21),  x = X − (Y − l2) θ1 − l2 θ2 (11),
//!
//! with c = m1 l2/(m1 + m2), and θ̇ = θ′/T, ẋ = x′/T, ẍ = x″/T². For a fixed Y every one of
//! the six constrained quantities q ∈ {x′, x″, θ1, θ1′, θ2, θ2′} is a *linear* function of
//! the Taylor coefficients X_1…X_6 of X at τ (X_0 drops out: a shift of x2 shifts x), so
//! with X = Σ_j c_j B_j (a clamped B-spline, [`crate::basis::bspline`])
//!
//! q(τ_i) = Σ_j c_j Σ_{k=1}^{6} M_{q,k}(τ_i; G) B_{j,k}(τ_i),
//!
//! where M(τ_i; G) is the 6 × 6 matrix of the jet recurrences of [`crate::constraints`]
//! applied to unit coefficient vectors and B_{j,k} are the basis functions' Taylor
//! coefficients. The LP in the free coefficients z and the peak usage u is
//!
//! minimize u  subject to  −u ≤ q(τ_i)/L_q(T) ≤ u        for every grid point τ_i and q,
//!                         X(τ_e) = x_e                  at each obstacle edge crossing,
//!                         dir·X(τ_i) ≤ dir·entry_k       for τ_i < τ_entry_k,
//!                         dir·X(τ_i) ≥ dir·exit_k        for τ_i > τ_exit_k,
//!                         dir·xi ≤ dir·X(τ_i) ≤ dir·xd   at every grid point,
//!                         |z_j − (xi + xd)/2| ≤ 10.5 |xd − xi|,
//!
//! with L = (vmax T, amax T², θ1max, ω1max T, θ2max, ω2max T) and dir = sign(xd − xi); the
//! rest conditions (33) (x2(0) = xi, x2(T) = xd, derivatives 1…7 zero at both ends) fix
//! c_0 = … = c_7 = xi and c_{n−8} = … = c_{n−1} = xd. The corridor rows keep the payload
//! out of every obstacle's x-range while the hoist is not at that obstacle's level
//! (the paper's zero-width wall: X < xb before τs, X > xb after) and between start and
//! target (no overshoot); the coefficient box keeps every subset program bounded. u* ≤ 1
//! means that T is feasible on the grid. Limits may be scaled per quantity
//! ([`LpSetup::with_targets`]), and the box replaced by the convex-hull bounds
//! dir·xi ≤ dir·z_j (and/or dir·z_j ≤ dir·xd), which keep X between start and target at
//! every τ ([`LpSetup::with_hull`]).
//!
//! **Scaling.** Clarabel sees the program in the normalized coordinate
//! ξ = (X − xi)/(xd − xi), which runs from 0 to 1 in the direction of travel whatever
//! the position and length of the travel: the unknowns are ξ_j = (z_j − xi)/(xd − xi)
//! (the box is ξ_j ∈ [−10, 11]), the quantity rows are multiplied by xd − xi (q is linear
//! in X′…X⁽⁶⁾, so this is exact), and the equality and corridor rows are in units of the
//! travel. Coefficients, hints and dual values are converted back at the interface, so
//! callers see metres; the coefficients are relative to the start (c_j − xi), so that
//! the curve keeps the digits of a short travel far from the origin (1e-9 m at 1e6).
//! Without this a travel far from the origin (xi = 1e15) or of extreme length loses the
//! motion to rounding in the fixed coefficients. The quantity rows stay in usage units
//! (u with coefficient 1), so clarabel's tolerance bounds the violation of each limit.
//!
//! **Solving.** With 121 grid points the program has ~1450 rows but only ~25 columns, and
//! at the optimum a few hundred rows matter. [`LpSetup::solve`] therefore solves subsets
//! (row generation / exchange method: add the row at every local peak of each violated
//! quantity, repeat until no row of the full program is violated), seeded by the rows
//! that were near-binding in a previous, nearby solve; each subset program goes to
//! the solver seam ([`crate::optimal::backend`], clarabel's interior-point solver). Its
//! dual values give the sensitivity of u* to parameters of the rows (used for the τs
//! search).
//!
//! **Files.** The T-independent program [`LpSetup`] (`setup.rs`), its rows and their
//! values (`rows.rs`), the row generation of [`LpSetup::solve`] (`exchange.rs`, on the
//! loop of `optimal/row_exchange.rs`) and one subset program through the solver seam
//! (`subset.rs`, [`crate::optimal::backend`]); here the maps, the grid's points, the
//! outcomes and the constants.

mod exchange;
mod extra;
mod rows;
mod setup;
mod subset;
#[cfg(test)]
mod tests;

pub use extra::{ExtraCone, ExtraRow, ExtraRows};
pub use rows::{QuantityRow, Row, RowKey, Side};
pub use setup::LpSetup;

use crate::basis::bspline::{BSplineBasis, BSplineCurve, BasisJets};
use crate::constraints::LimitSet;
use crate::error::Result;
use crate::jet::Jet;
use crate::kernel;
use crate::quantity::{PerQuantity, Quantity};

/// Number of X coefficients fixed at each end by the rest conditions (value and
/// derivatives 1…7 at τ = 0 and at τ = 1).
pub const FIXED_PER_END: usize = 8;

/// The quantities the LP limits: the x2-dependent ones, the paper's (30)–(32). The hoist
/// limits depend on σ and T only and are not rows of the LP.
pub const LP_QUANTITIES: [Quantity; 6] = Quantity::PAPER;

// `signed_quantities` and `quantity_map` list the LP's quantities in `LP_QUANTITIES`
// order, which is the start of `Quantity::ALL`: the position of `q` in their output is
// `q.index()` (see `signed`).
const _: () = {
    let mut i = 0;
    while i < LP_QUANTITIES.len() {
        assert!(LP_QUANTITIES[i] as usize == i);
        i += 1;
    }
};

/// Quantity `q` (one of [`LP_QUANTITIES`]) of an output of [`signed_quantities`] or a row
/// of [`quantity_map`]: the one place where their positions are read.
#[inline(always)]
pub fn signed<T: Copy>(values: &[T; 6], q: Quantity) -> T {
    values[q.index()]
}

/// The six quantities at one point, signed, in τ units, in [`LP_QUANTITIES`] order:
/// [x′, x″, θ1, θ1′, θ2, θ2′], from the Taylor coefficients of X (1…6) and Y (0…6).
///
/// The map kernel (`kernel::maps`, the dense check's; [`crate::kernel`]) at one lane: θ2 = X″/den
/// with den = Y″ − G (22), θ1 = θ2 − c θ2″/den (21), x from (11); only the order of the
/// outputs differs.
#[inline(always)]
pub fn signed_quantities(x: &[f64; 7], y: &Jet<7>, big_g: f64, c: f64, l2: f64) -> [f64; 6] {
    let m = kernel::maps(
        kernel::Inputs::from_coefficients(x, &y.0, l2).lanes(),
        big_g,
        c,
        l2,
    );
    let mut out = [0.0; 6];
    for (q, v) in kernel::KERNEL_QUANTITIES
        .into_iter()
        .zip(kernel::signed::<1, { kernel::NQ_BASE }>(&m))
    {
        out[q.index()] = v[0];
    }
    out
}

/// The 6 × 6 linear map of [`signed_quantities`] at one point: `m[q][k − 1]` is the
/// coefficient of X's Taylor coefficient k (1…6) in quantity q.
pub fn quantity_map(y: &Jet<7>, big_g: f64, c: f64, l2: f64) -> [[f64; 6]; 6] {
    let mut m = [[0.0; 6]; 6];
    for k in 1..=6 {
        let mut x = [0.0; 7];
        x[k] = 1.0;
        let q = signed_quantities(&x, y, big_g, c, l2);
        for (row, v) in m.iter_mut().zip(q) {
            row[k - 1] = v;
        }
    }
    m
}

/// The limit L_q(T) of one of [`LP_QUANTITIES`] in τ units: limit · Tᵏ with
/// k = [`crate::quantity::QuantitySpec::time_power`], multiplied by T k times in turn
/// (so T² is applied as (limit · T) · T).
pub fn tau_limit(limits: &LimitSet, q: Quantity, t: f64) -> f64 {
    let mut l = limits.required(q);
    for _ in 0..q.spec().time_power {
        l *= t;
    }
    l
}

/// [`tau_limit`] of every one of [`LP_QUANTITIES`]; +∞ for the quantities the LP does
/// not limit (their usage in τ units is then 0).
pub fn tau_limits(limits: &LimitSet, t: f64) -> PerQuantity<f64> {
    let mut lim = PerQuantity([f64::INFINITY; Quantity::COUNT]);
    for q in LP_QUANTITIES {
        lim[q] = tau_limit(limits, q, t);
    }
    lim
}

pub use crate::kernel::MapConstants;

/// One point of the LP grid: τ, the hoist jet there and the nonzero basis jets.
#[derive(Debug, Clone, Copy)]
pub struct LpPoint {
    /// τ ∈ [0, 1].
    pub tau: f64,
    /// Taylor coefficients 0…6 of Y at τ.
    pub y: Jet<7>,
    /// Taylor coefficients 0…6 of the nonzero basis functions at τ.
    pub basis: BasisJets<7>,
    /// Corridor bound from above on dir·X(τ) (travel coordinate), if any.
    pub upper: Option<f64>,
    /// Corridor bound from below on dir·X(τ), if any.
    pub lower: Option<f64>,
    /// Index of the crossing this point sits on (it moves with the crossing time).
    pub crossing: Option<usize>,
}

impl LpPoint {
    /// The corridor bound of one side, if any.
    pub fn bound(&self, side: Side) -> Option<f64> {
        match side {
            Side::Upper => self.upper,
            Side::Lower => self.lower,
        }
    }
}

/// An obstacle-edge crossing: X(τ) = x.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Crossing {
    /// τ of the crossing.
    pub tau: f64,
    /// Position x2 at that τ, m.
    pub x: f64,
}

/// A row of the LP with a nonzero dual value at the optimum.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum DualRow {
    /// The equality X(τ_k) = x_k of crossing k.
    Crossing(usize),
    /// A quantity row at τ; `crossing` when the point sits on a crossing and so moves
    /// with it.
    Quantity {
        /// τ of the grid point.
        tau: f64,
        /// The quantity and the side it bounds.
        row: QuantityRow,
        /// The crossing the point sits on, if any.
        crossing: Option<usize>,
    },
}

/// The LP optimum at one T.
#[derive(Debug, Clone)]
pub struct LpSolution {
    /// Transport time, s.
    pub transport_time: f64,
    /// Peak usage on the LP grid: max_i,q |q(τ_i)| / L_q (recomputed from the coefficients).
    pub usage: f64,
    /// All n coefficients (fixed ones included) relative to the start: c_j − xi, m. Kept
    /// relative so that a short travel far from the origin (1e-9 m at x = 1e6) keeps its
    /// digits: in absolute metres the coefficients would differ only in their last bits.
    pub coefficients: Vec<f64>,
    /// Interior-point iterations of the last clarabel solve.
    pub iterations: u32,
    /// The rows of the final subset within [`HINT_BAND`] of u* (a hint for the next
    /// solve).
    pub binding: Vec<RowKey>,
    /// Dual values z_r of the equality and quantity rows of the final subset program
    /// (clarabel's convention: Ax + s = b, s ∈ K, z ∈ K*), for sensitivities: if the
    /// rows depend on a parameter p, du*/dp = Σ_r z_r ∂(A_r x − b_r)/∂p at the optimum.
    pub duals: Vec<(DualRow, f64)>,
}

impl LpSolution {
    /// x2 − xi of this solution (the curve of [`LpSolution::coefficients`]).
    pub fn curve(&self, basis: &BSplineBasis) -> Result<BSplineCurve> {
        BSplineCurve::new(basis.clone(), self.coefficients.clone())
    }
}

/// What one LP solve says about a transport time.
#[derive(Debug, Clone)]
pub enum LpOutcome {
    /// The program was solved: u* and the coefficients.
    Solved(LpSolution),
    /// G = gT² ≤ max Y″ on the grid: the maps are singular at this T.
    Singular,
    /// The equality and corridor constraints cannot be met.
    Infeasible,
    /// Clarabel stopped without a solution or certificate (also with refinement on);
    /// the searches treat this T as infeasible and say so if no plan results.
    Failed(String),
}

impl LpOutcome {
    /// u* − 1, +∞ when singular, infeasible or failed (the function the time search
    /// roots).
    pub fn excess(&self) -> f64 {
        match self {
            LpOutcome::Solved(s) => s.usage - 1.0,
            _ => f64::INFINITY,
        }
    }
}

/// Without a hint, the rows of this many evenly spaced grid points enter the first
/// subset LP.
pub const SEED_POINTS: usize = 16;

/// The rows of the final subset within this fraction of u* form the hint for the next
/// solve ([`LpSolution::binding`]).
pub const HINT_BAND: f64 = 0.01;

/// Rows at local peaks of the hint's coefficients within this fraction of their top
/// usage (at the new T) also enter the first subset LP.
pub const PRESEED_BAND: f64 = 0.05;

/// What a previous solve tells the next one (see [`LpSetup::solve`]).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Hint {
    /// Rows near-binding at the previous optimum.
    pub rows: Vec<RowKey>,
    /// The previous optimal coefficients, relative to the start (empty: unknown).
    pub coefficients: Vec<f64>,
}

/// The coefficient box ξ_j ≥ BOX_LOWER (in units of the travel from the start): ten
/// travels behind the start. It only binds far from feasibility and keeps every subset
/// program bounded; the necessary bound on the trolley velocity for a long rope relies on
/// |x2 − xi| ≤ 11 D (`FixedHoist::usage_floor`).
pub const BOX_LOWER: f64 = -10.0;

/// The coefficient box ξ_j ≤ BOX_UPPER: ten travels beyond the target (see
/// [`BOX_LOWER`]).
pub const BOX_UPPER: f64 = 11.0;

/// Two τ within this are the same LP point: grid τ are sums and quotients of a few
/// doubles in [0, 1], equal to well within 1e-14 when they are meant to be equal.
pub const SAME_TAU: f64 = 1e-14;

/// T with G = gT² ≤ max Y″ · (1 + this) counts as singular: the relative 1e-9 keeps the
/// rows of 1/(Y″ − G) away from the pole, where they overflow clarabel's scaling.
pub const SINGULAR_MARGIN: f64 = 1e-9;

/// A row with q/L − u above VIOLATION_ABSOLUTE + VIOLATION_RELATIVE · u is violated by
/// the subset optimum (and enters the next subset): clarabel meets rows to ~1e-8
/// relative, so smaller excesses are its tolerance, not a missing row.
pub const VIOLATION_ABSOLUTE: f64 = 1e-9;

/// See [`VIOLATION_ABSOLUTE`].
pub const VIOLATION_RELATIVE: f64 = 1e-8;

/// Dual values of at most this size are dropped from [`LpSolution::duals`]: a row of
/// clarabel's inactive set has a dual of its tolerance squared or less.
pub const DUAL_CUTOFF: f64 = 1e-14;

/// A corridor excess (units of the travel) above this adds the corridor row in the row
/// generation: the rounding of ξ(τ) is ~1e-16, and clarabel meets a row to ~1e-8.
pub const CORRIDOR_VIOLATION: f64 = 1e-12;

/// A corridor row within this of its bound (units of the travel) is near-binding and
/// goes into the hint: a tenth of clarabel's feasibility tolerance (1e-8).
pub const CORRIDOR_BINDING: f64 = 1e-9;

/// Row-generation rounds before the full program is solved.
pub const MAX_GENERATION_ROUNDS: usize = 12;
