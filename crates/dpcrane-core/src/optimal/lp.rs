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
//! clarabel's interior-point solver. Its dual values give the sensitivity of u* to
//! parameters of the rows (used for the τs search).

use std::ops::ControlFlow;

use crate::basis::bspline::{BSplineBasis, BSplineCurve, BasisJets, MAX_DEGREE};
use crate::constraints::LimitSet;
use crate::error::Result;
use crate::hoist::HoistProfile;
use crate::jet::Jet;
use crate::kernel;
use crate::quantity::{PerQuantity, Quantity};

use super::backend::{Accept, DefaultBackend, LinearProgram, LpBackend, LpStatus, RowKind};
use super::row_exchange::{exchange, End, Groups, Rules};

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

/// Everything of the LP that does not depend on T (basis, grid, hoist, crossings).
#[derive(Debug, Clone)]
pub struct LpSetup {
    basis: BSplineBasis,
    /// Fixed value of each coefficient in the normalized coordinate ξ (0 at the start, 1
    /// at the target), or `None` when free.
    fixed_xi: Vec<Option<f64>>,
    /// Column of each free coefficient.
    column: Vec<Option<usize>>,
    nfree: usize,
    points: Vec<LpPoint>,
    crossings: Vec<Crossing>,
    /// sign(xd − xi).
    dir: f64,
    /// xi, m: the origin of the normalized coordinate ξ = (X − xi)/(xd − xi).
    start: f64,
    /// xd − xi, m (signed): the unit of ξ.
    span: f64,
    consts: MapConstants,
    limits: LimitSet,
    /// max over the grid of Y″ (the maps are singular for G ≤ this).
    max_ydd: f64,
    /// Per-quantity factors on the limits (1 = the scenario's limits).
    targets: PerQuantity<f64>,
    /// Bound every free ξ_j from below by 0 / from above by 1 instead of the box
    /// ([`LpSetup::with_hull`]).
    hull: [bool; 2],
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

impl LpSetup {
    /// Builds the T-independent part. `taus` are the LP grid points (any order; the
    /// crossings are added), `cache` precomputed basis jets at some of them (sorted by τ;
    /// may be empty), `y2` the hoist profile (at least C7, so one side suffices at its
    /// breakpoints), `start`/`target` the rest positions xi, xd, `crossings` the
    /// obstacle-edge equalities, `corridor(τ)` the (upper, lower) bounds on dir·X(τ).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        basis: BSplineBasis,
        taus: &[f64],
        cache: &[(f64, BasisJets<7>)],
        y2: &HoistProfile,
        start: f64,
        target: f64,
        crossings: Vec<Crossing>,
        corridor: impl Fn(f64) -> (Option<f64>, Option<f64>),
        consts: MapConstants,
        limits: LimitSet,
    ) -> Self {
        let n = basis.len();
        let mut fixed_xi = vec![None; n];
        for j in 0..FIXED_PER_END.min(n) {
            fixed_xi[j] = Some(0.0);
            fixed_xi[n - 1 - j] = Some(1.0);
        }
        let mut column = vec![None; n];
        let mut nfree = 0;
        for j in 0..n {
            if fixed_xi[j].is_none() {
                column[j] = Some(nfree);
                nfree += 1;
            }
        }
        let dir = if target >= start { 1.0 } else { -1.0 };
        let mut all: Vec<f64> = taus.to_vec();
        all.extend(crossings.iter().map(|c| c.tau));
        all.retain(|t| (0.0..=1.0).contains(t));
        all.sort_by(f64::total_cmp);
        all.dedup_by(|a, b| (*a - *b).abs() <= SAME_TAU);
        let mut max_ydd = f64::NEG_INFINITY;
        let points = all
            .iter()
            .map(|&tau| {
                let y: Jet<7> = y2.jet_side(tau, true);
                max_ydd = max_ydd.max(2.0 * y.0[2]);
                let crossing = crossings
                    .iter()
                    .position(|c| (c.tau - tau).abs() <= SAME_TAU);
                let (upper, lower) = if crossing.is_some() {
                    (None, None)
                } else {
                    corridor(tau)
                };
                let cached = cache
                    .binary_search_by(|(t, _)| t.total_cmp(&tau))
                    .ok()
                    .map(|k| cache[k].1);
                LpPoint {
                    tau,
                    y,
                    basis: cached.unwrap_or_else(|| basis.jets::<7>(tau)),
                    upper,
                    lower,
                    crossing,
                }
            })
            .collect();
        Self {
            basis,
            fixed_xi,
            column,
            nfree,
            points,
            crossings,
            dir,
            start,
            span: target - start,
            consts,
            limits,
            max_ydd,
            targets: PerQuantity([1.0; Quantity::COUNT]),
            hull: [false; 2],
        }
    }

    /// The same program with the free coefficients bounded by the rest positions instead
    /// of the box: ξ_j ≥ 0 (`lower`) and/or ξ_j ≤ 1 (`upper`). A B-spline lies in the
    /// convex hull of its coefficients, so X then stays on that side of xi (xd) at every
    /// τ, not only at the grid points: the no-overshoot corridor holds continuously.
    /// Used once the corridor rows alone let x2 dip past a rest position between grid
    /// points (where it waits at xi or xd while the hoist moves).
    pub fn with_hull(mut self, lower: bool, upper: bool) -> Self {
        self.hull = [lower, upper];
        self
    }

    /// The same program with every limit L_q multiplied by `targets[q]`: the LP's usage is
    /// then relative to the tightened limits.
    pub fn with_targets(mut self, targets: PerQuantity<f64>) -> Self {
        self.targets = targets;
        self
    }

    /// The basis.
    pub fn basis(&self) -> &BSplineBasis {
        &self.basis
    }

    /// The grid points.
    pub fn points(&self) -> &[LpPoint] {
        &self.points
    }

    /// Number of free coefficients.
    pub fn free_count(&self) -> usize {
        self.nfree
    }

    /// T at or below which G = gT² ≤ max Y″ on the grid (the maps are singular).
    pub fn singular_time(&self) -> f64 {
        if self.max_ydd > 0.0 {
            (self.max_ydd / self.consts.gravity).sqrt()
        } else {
            0.0
        }
    }

    /// Whether grid point `i` has a corridor bound on `side`.
    fn has_bound(&self, i: usize, side: Side) -> bool {
        self.points[i].bound(side).is_some()
    }

    /// Index of the grid point nearest to τ.
    fn nearest_point(&self, tau: f64) -> usize {
        let i = self.points.partition_point(|p| p.tau < tau);
        if i == 0 {
            0
        } else if i >= self.points.len() {
            self.points.len() - 1
        } else if (self.points[i].tau - tau).abs() < (tau - self.points[i - 1].tau).abs() {
            i
        } else {
            i - 1
        }
    }

    /// The scaled rows a_{q,r} = (Σ_k M_{q,k} B_{first+r,k}) / L_q(T) at every point.
    fn point_rows(&self, t: f64) -> Vec<PointRows> {
        let big_g = self.consts.gravity * t * t;
        let mut lim = tau_limits(&self.limits, t);
        for q in LP_QUANTITIES {
            lim[q] *= self.targets[q];
        }
        let (c, l2) = (self.consts.hook_ratio, self.consts.sling_length);
        // Rows act on ξ: X = xi + (xd − xi) ξ, and q is linear in X′…X⁽⁶⁾, so the row of
        // ξ_j is (xd − xi) times that of c_j.
        let unit = lim.map(|_, l| self.span / l);
        self.points
            .iter()
            .map(|p| {
                let m = quantity_map(&p.y, big_g, c, l2);
                let mut a = PerQuantity([[0.0f64; MAX_DEGREE + 1]; Quantity::COUNT]);
                for r in 0..p.basis.len {
                    let bj = &p.basis.jets[r].0;
                    for q in LP_QUANTITIES {
                        let mq = signed(&m, q);
                        let mut s = 0.0;
                        for k in 1..=6 {
                            s += mq[k - 1] * bj[k];
                        }
                        a[q][r] = s * unit[q];
                    }
                }
                PointRows {
                    first: p.basis.first,
                    len: p.basis.len,
                    a,
                }
            })
            .collect()
    }

    /// Normalized coefficients ξ_j = (c_j − xi)/(xd − xi) of coefficients relative to the
    /// start, c_j − xi in metres (the fixed ones exactly 0 and 1).
    fn normalized(&self, c: &[f64]) -> Vec<f64> {
        c.iter()
            .enumerate()
            .map(|(j, &cj)| self.fixed_xi[j].unwrap_or(cj / self.span))
            .collect()
    }

    /// A travel-coordinate bound b on dir·X as a bound on ξ: (b − dir·xi)/|xd − xi|.
    fn xi_bound(&self, b: f64) -> f64 {
        (b - self.dir * self.start) / self.span.abs()
    }

    /// Signed scaled values q/L of the six quantities at every point for normalized
    /// coefficients `c` (ξ).
    fn values(rows: &[PointRows], c: &[f64]) -> Vec<PerQuantity<f64>> {
        rows.iter()
            .map(|pr| {
                let mut v = PerQuantity::<f64>::default();
                for r in 0..pr.len {
                    let cj = c[pr.first + r];
                    for q in LP_QUANTITIES {
                        v[q] += pr.a[q][r] * cj;
                    }
                }
                v
            })
            .collect()
    }

    /// ξ(τ_i) − bound for the corridor rows of point i ([upper, lower]; ≤ 0 is kept), in
    /// units of the travel |xd − xi|, for normalized coefficients `c`.
    fn corridor_excess(&self, i: usize, c: &[f64]) -> [f64; 2] {
        let p = &self.points[i];
        let mut x = 0.0;
        for r in 0..p.basis.len {
            x += p.basis.jets[r].0[0] * c[p.basis.first + r];
        }
        [
            p.upper.map_or(f64::NEG_INFINITY, |u| x - self.xi_bound(u)),
            p.lower.map_or(f64::NEG_INFINITY, |l| self.xi_bound(l) - x),
        ]
    }

    /// Solves the LP at transport time `t` by row generation (an exchange method): a
    /// subset of the rows — the `hint` rows (e.g. the near-binding rows of the previous
    /// optimum, [`LpSolution::binding`]) at the nearest grid point and its two
    /// neighbours, plus the rows at the local peaks (within [`PRESEED_BAND`] of the top)
    /// of the hint's coefficients evaluated at this T; or without a hint all rows at
    /// [`SEED_POINTS`] evenly spaced points — is solved, every row is evaluated at the
    /// solution, the row at each local maximum of each violated quantity is added, and
    /// this repeats until no row is violated: then the subset optimum is the optimum of
    /// the full program. The program also bounds each free coefficient to
    /// [min(xi, xd) − 10 d, max(xi, xd) + 10 d] (d = |xd − xi|), so every subset program
    /// is bounded; the bound only binds far from feasibility (high-degree B-splines can
    /// hide large alternating coefficients behind a small x2). Returns the outcome and the
    /// number of clarabel solves.
    pub fn solve(&self, t: f64, hint: Option<&Hint>) -> Result<(LpOutcome, usize)> {
        self.solve_with(&mut DefaultBackend::default(), t, hint)
    }

    /// [`LpSetup::solve`] with the subset programs solved by `backend`.
    pub fn solve_with<B: LpBackend>(
        &self,
        backend: &mut B,
        t: f64,
        hint: Option<&Hint>,
    ) -> Result<(LpOutcome, usize)> {
        let mut warm = B::Warm::default();
        let big_g = self.consts.gravity * t * t;
        if t.is_nan() || t <= 0.0 || big_g <= self.max_ydd * (1.0 + SINGULAR_MARGIN) {
            return Ok((LpOutcome::Singular, 0));
        }
        let rows = self.point_rows(t);
        let np = self.points.len();
        let mut mask = RowMask::new(np);
        let seeds = if hint.is_some_and(|h| !h.rows.is_empty()) {
            0
        } else {
            SEED_POINTS
        };
        for i in (0..seeds).map(|k| k * (np - 1) / (seeds - 1)) {
            for row in QuantityRow::ALL {
                mask.set(i, Row::Quantity(row), true);
            }
            for side in Side::BOTH {
                mask.set(i, Row::Corridor(side), self.has_bound(i, side));
            }
        }
        if let Some(c) = hint
            .map(|h| h.coefficients.as_slice())
            .filter(|c| c.len() == self.basis.len())
        {
            // The hint's coefficients at this T: rows at their local peaks near the top.
            let v = Self::values(&rows, &self.normalized(c));
            let top = peak_value(&v);
            for row in QuantityRow::ALL {
                let (q, sign) = (row.quantity, row.side.sign());
                {
                    let w = |i: usize| sign * v[i][q];
                    for i in 0..np {
                        let wi = w(i);
                        let left = if i > 0 { w(i - 1) } else { f64::NEG_INFINITY };
                        let right = if i + 1 < np {
                            w(i + 1)
                        } else {
                            f64::NEG_INFINITY
                        };
                        if wi >= (1.0 - PRESEED_BAND) * top && wi >= left && wi >= right {
                            mask.set(i, Row::Quantity(row), true);
                        }
                    }
                }
            }
        }
        for key in hint.map_or(&[][..], |h| h.rows.as_slice()) {
            let i = self.nearest_point(key.tau);
            match key.row {
                Row::Quantity(_) => {
                    for j in i.saturating_sub(1)..=(i + 1).min(np - 1) {
                        mask.set(j, key.row, true);
                    }
                }
                Row::Corridor(side) => mask.set(i, key.row, self.has_bound(i, side)),
            }
        }
        // Rows in usage units first; only if clarabel cannot finish those (rows of 1e13
        // near the singularity ÿ2 → g) again with each row divided by its largest
        // coefficient, which clarabel solves but only loosely (see `solve_subset`); the
        // usage is recomputed from the coefficients either way.
        let solve = |mask: &[bool]| {
            let out = match self.solve_subset(backend, &mut warm, t, &rows, mask, false) {
                Ok(LpOutcome::Failed(_)) => {
                    self.solve_subset(backend, &mut warm, t, &rows, mask, true)
                }
                out => out,
            };
            match out {
                Ok(LpOutcome::Solved(sol)) => ControlFlow::Continue(sol),
                out => ControlFlow::Break(out),
            }
        };
        // Every row's excess at a subset optimum: q/L − u of the quantity rows (violated
        // above VIOLATION_ABSOLUTE + VIOLATION_RELATIVE · u), the corridor excess (above
        // CORRIDOR_VIOLATION). The values and ξ of the last one give the binding rows.
        let mut last: (Vec<PerQuantity<f64>>, Vec<f64>) = (Vec::new(), Vec::new());
        let evaluate = |sol: &LpSolution, excess: &mut [f64], tol: &mut [f64]| {
            let xi = self.normalized(&sol.coefficients);
            let v = Self::values(&rows, &xi);
            let u_lp = sol.usage;
            let tq = VIOLATION_ABSOLUTE + VIOLATION_RELATIVE * u_lp;
            for i in 0..np {
                for row in QuantityRow::ALL {
                    let k = RowMask::index(i, Row::Quantity(row));
                    excess[k] = row.side.sign() * v[i][row.quantity] - u_lp;
                    tol[k] = tq;
                }
                let ce = self.corridor_excess(i, &xi);
                for side in Side::BOTH {
                    let k = RowMask::index(i, Row::Corridor(side));
                    excess[k] = ce[side.index()];
                    tol[k] = CORRIDOR_VIOLATION;
                }
            }
            last = (v, xi);
        };
        let (end, solves) = exchange(
            &Self::groups(np),
            &mut mask.0,
            EXCHANGE_RULES,
            solve,
            evaluate,
        );
        let mut sol = match end {
            End::Solved { solution, .. } => solution,
            End::Stopped(out) => return Ok((out?, solves)),
        };
        let (v, xi) = last;
        let u_lp = sol.usage;
        let mut binding = Vec::new();
        for (i, vi) in v.iter().enumerate() {
            let tau = self.points[i].tau;
            for q in LP_QUANTITIES {
                let side = if vi[q] < 0.0 {
                    Side::Lower
                } else {
                    Side::Upper
                };
                let row = Row::Quantity(QuantityRow { quantity: q, side });
                if mask.get(i, row) && vi[q].abs() >= (1.0 - HINT_BAND) * u_lp {
                    binding.push(RowKey { tau, row });
                }
            }
            let ce = self.corridor_excess(i, &xi);
            for side in Side::BOTH {
                let row = Row::Corridor(side);
                if mask.get(i, row) && ce[side.index()] > -CORRIDOR_BINDING {
                    binding.push(RowKey { tau, row });
                }
            }
        }
        sol.binding = binding;
        sol.usage = peak_value(&v);
        Ok((LpOutcome::Solved(sol), solves))
    }

    /// The exchange groups of `np` points (see [`super::row_exchange`]): each quantity row
    /// along the grid, and each corridor row alone (every violated corridor row joins,
    /// not only the peaks).
    fn groups(np: usize) -> Groups {
        let mut g = Groups::new();
        for row in QuantityRow::ALL {
            g.push((0..np).map(|i| RowMask::index(i, Row::Quantity(row))));
        }
        for i in 0..np {
            for side in Side::BOTH {
                g.push([RowMask::index(i, Row::Corridor(side))]);
            }
        }
        g
    }

    /// One solve of the rows selected by `mask` (through the solver seam,
    /// [`super::backend`]).
    fn solve_subset<B: LpBackend>(
        &self,
        backend: &mut B,
        warm: &mut B::Warm,
        t: f64,
        rows: &[PointRows],
        mask: &[bool],
        scaled: bool,
    ) -> Result<LpOutcome> {
        let nf = self.nfree;
        let ucol = nf;
        let mut lp = LinearProgram::new(nf + 1);
        let mut refs: Vec<Option<DualRow>> = Vec::new();
        // Factor each row was multiplied by (duals of the original rows are z / factor).
        let mut row_scale: Vec<f64> = Vec::new();
        // The unknowns are the normalized coefficients ξ_j = (c_j − xi)/(xd − xi) (ξ = 0 at
        // the start, 1 at the target), so that every row is of order one whatever the
        // position and length of the travel. Equalities first (zero cone):
        // Σ_free B_j ξ_j = ξ(x) − Σ_fixed B_j ξ_j. A crossing row in ξ is the row in metres
        // divided by xd − xi, so the dual value of the row in metres is z/(xd − xi).
        for (k, cr) in self.crossings.iter().enumerate() {
            refs.push(Some(DualRow::Crossing(k)));
            row_scale.push(1.0 / self.span);
            let bj = self.basis.jets::<1>(cr.tau);
            let mut rhs = (cr.x - self.start) / self.span;
            for r in 0..bj.len {
                let j = bj.first + r;
                let v = bj.jets[r].0[0];
                match (self.fixed_xi[j], self.column[j]) {
                    (Some(c), _) => rhs -= v * c,
                    (None, Some(col)) => lp.push_entry(col, v),
                    _ => {}
                }
            }
            lp.end_row(RowKind::Equality, rhs);
        }
        for (i, pr) in rows.iter().enumerate() {
            for q in LP_QUANTITIES {
                let mut offset = 0.0;
                for r in 0..pr.len {
                    if let Some(cv) = self.fixed_xi[pr.first + r] {
                        offset += pr.a[q][r] * cv;
                    }
                }
                // Upper:  a·z + off ≤ u  →  a·z − u + slack = −off
                // Lower: −a·z − off ≤ u  → −a·z − u + slack = off
                // The rows are left in usage units, u with coefficient 1: clarabel's
                // residual tolerance (1e-8) then bounds the violation of q/L ≤ u itself.
                // Dividing a row by its largest coefficient (which grows like n⁶ with the
                // number n of coefficients, through X⁽⁶⁾ in the trolley acceleration)
                // shrinks u's coefficient alike and lets clarabel violate q/L ≤ u by
                // 1e-8 × that coefficient: the recomputed u* would lie far above the LP's
                // u, and T* would grow with the number of coefficients. Only
                // when clarabel cannot finish the rows as they are (`scaled`) are they
                // divided, as the fallback for rows near the singularity.
                let scale = if scaled {
                    let big = (0..pr.len)
                        .filter(|&r| self.column[pr.first + r].is_some())
                        .fold(0.0f64, |m, r| m.max(pr.a[q][r].abs()));
                    1.0 / big.max(1.0)
                } else {
                    1.0
                };
                for side in Side::BOTH {
                    let row_key = QuantityRow { quantity: q, side };
                    if !RowMask::on(mask, i, Row::Quantity(row_key)) {
                        continue;
                    }
                    let sign = side.sign();
                    for r in 0..pr.len {
                        if let Some(col) = self.column[pr.first + r] {
                            lp.push_entry(col, scale * sign * pr.a[q][r]);
                        }
                    }
                    lp.push_entry(ucol, -scale);
                    lp.end_row(RowKind::Inequality, -scale * sign * offset);
                    row_scale.push(scale);
                    refs.push(Some(DualRow::Quantity {
                        tau: self.points[i].tau,
                        row: row_key,
                        crossing: self.points[i].crossing,
                    }));
                }
            }
            let p = &self.points[i];
            for side in Side::BOTH {
                let Some(bound) = p.bound(side) else { continue };
                if !RowMask::on(mask, i, Row::Corridor(side)) {
                    continue;
                }
                let sign = side.sign();
                // sign·ξ ≤ sign·ξ(bound) (ξ grows in the direction of travel; only where a
                // free coefficient acts: near the ends X is fixed and at its bound, and a
                // zero row with a rounding-level negative right-hand side would make the
                // program infeasible).
                if !(0..p.basis.len).any(|r| self.column[p.basis.first + r].is_some()) {
                    continue;
                }
                let mut fixed_part = 0.0;
                for r in 0..p.basis.len {
                    let j = p.basis.first + r;
                    let v = p.basis.jets[r].0[0];
                    match (self.fixed_xi[j], self.column[j]) {
                        (Some(cv), _) => fixed_part += v * cv,
                        (None, Some(col)) => lp.push_entry(col, sign * v),
                        _ => {}
                    }
                }
                lp.end_row(RowKind::Inequality, sign * (self.xi_bound(bound) - fixed_part));
                refs.push(None);
                row_scale.push(1.0);
            }
        }
        // Box rows on the free coefficients (see `solve`): ξ ∈ [−10, 11], or the convex
        // hull bounds 0 / 1 ([`LpSetup::with_hull`]).
        let box_lo = if self.hull[0] { 0.0 } else { BOX_LOWER };
        let box_hi = if self.hull[1] { 1.0 } else { BOX_UPPER };
        for col in 0..nf {
            lp.push_bound(col, true, box_hi);
            lp.push_bound(col, false, -box_lo);
            refs.push(None);
            refs.push(None);
            row_scale.extend([1.0, 1.0]);
        }
        lp.set_objective(ucol, 1.0);
        let answer = backend.solve(&lp, Accept::SolutionOrInfeasibility, warm)?;
        match answer.status {
            LpStatus::Solved => {}
            LpStatus::Infeasible => return Ok(LpOutcome::Infeasible),
            LpStatus::Failed(how) => {
                // Name the quantities whose rows are extreme: the largest |coefficient| of
                // each quantity's rows (q/L_q per unit of ξ, before the row scaling).
                let mut scale = PerQuantity::<f64>::default();
                for (i, pr) in rows.iter().enumerate() {
                    for q in LP_QUANTITIES {
                        let present = Side::BOTH.into_iter().any(|side| {
                            RowMask::on(mask, i, Row::Quantity(QuantityRow { quantity: q, side }))
                        });
                        if present {
                            for r in 0..pr.len {
                                scale[q] = scale[q].max(pr.a[q][r].abs());
                            }
                        }
                    }
                }
                let scales = LP_QUANTITIES
                    .iter()
                    .map(|&q| format!("{}={:.3e}", q.name(), scale[q]))
                    .collect::<Vec<_>>()
                    .join(", ");
                return Ok(LpOutcome::Failed(format!(
                    "{how} at T = {t} s ({} rows, {} columns; largest row coefficient of each quantity, usage per unit of the travel: {scales})",
                    lp.rows(),
                    nf + 1
                )));
            }
        }
        let duals: Vec<(DualRow, f64)> = refs
            .iter()
            .zip(&answer.duals)
            .zip(&row_scale)
            .filter_map(|((r, &zv), &sc)| r.map(|r| (r, zv * sc)))
            .filter(|&(_, zv)| zv.abs() > DUAL_CUTOFF)
            .collect();
        let z = &answer.x;
        let coefficients: Vec<f64> = (0..self.basis.len())
            .map(|j| match (self.fixed_xi[j], self.column[j]) {
                (Some(c), _) => self.span * c,
                (None, Some(col)) => self.span * z[col],
                _ => 0.0,
            })
            .collect();
        Ok(LpOutcome::Solved(LpSolution {
            transport_time: t,
            usage: z[ucol],
            coefficients,
            iterations: answer.iterations,
            binding: Vec::new(),
            duals,
        }))
    }

    /// Peak usage max_{i,q} |q(τ_i)| / L_q(T) of given coefficients (relative to the
    /// start, as [`LpSolution::coefficients`]) on the LP grid (relative to the limits
    /// scaled by the targets).
    pub fn grid_usage(&self, coefficients: &[f64], t: f64) -> f64 {
        let rows = self.point_rows(t);
        peak_value(&Self::values(&rows, &self.normalized(coefficients)))
    }
}

/// Scaled rows of one LP point (see [`LpSetup::solve`]).
#[derive(Debug, Clone, Copy)]
struct PointRows {
    first: usize,
    len: usize,
    a: PerQuantity<[f64; MAX_DEGREE + 1]>,
}

/// max |q/L| over the points and [`LP_QUANTITIES`] of signed scaled values.
fn peak_value(v: &[PerQuantity<f64>]) -> f64 {
    v.iter()
        .flat_map(|x| LP_QUANTITIES.map(|q| x[q]))
        .fold(0.0f64, |m, x| m.max(x.abs()))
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

/// The side a row bounds: a quantity row q ≤ u L (`Upper`) or −q ≤ u L (`Lower`); a
/// corridor row dir·X ≤ its upper bound (`Upper`) or ≥ its lower bound (`Lower`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Side {
    /// The row bounds from above; sign +1.
    Upper,
    /// The row bounds from below; sign −1.
    Lower,
}

impl Side {
    /// Both sides, upper first (the order in which the rows of a point are emitted).
    pub const BOTH: [Side; 2] = [Side::Upper, Side::Lower];

    /// +1 for `Upper`, −1 for `Lower`: the factor of the row's quantity or position.
    pub fn sign(self) -> f64 {
        match self {
            Side::Upper => 1.0,
            Side::Lower => -1.0,
        }
    }

    /// 0 for `Upper`, 1 for `Lower` (the position in [`Side::BOTH`]).
    pub fn index(self) -> usize {
        self as usize
    }
}

/// A quantity row of one point: ±q(τ)/L_q ≤ u.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub struct QuantityRow {
    /// One of [`LP_QUANTITIES`].
    pub quantity: Quantity,
    /// Which of ±q the row bounds.
    pub side: Side,
}

impl QuantityRow {
    /// Every quantity row of a point, in the order they are emitted: by quantity in
    /// [`LP_QUANTITIES`] order, upper side first.
    pub const ALL: [QuantityRow; 2 * LP_QUANTITIES.len()] = {
        let mut out = [QuantityRow {
            quantity: Quantity::TrolleyVelocity,
            side: Side::Upper,
        }; 2 * LP_QUANTITIES.len()];
        let mut i = 0;
        while i < out.len() {
            out[i] = QuantityRow {
                quantity: LP_QUANTITIES[i / 2],
                side: Side::BOTH[i % 2],
            };
            i += 1;
        }
        out
    };
}

/// An inequality row of one LP point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash)]
pub enum Row {
    /// A quantity row.
    Quantity(QuantityRow),
    /// A corridor row on dir·X(τ).
    Corridor(Side),
}

impl Row {
    /// Inequality rows per point: two per quantity, two corridor rows.
    pub const PER_POINT: usize = 2 * LP_QUANTITIES.len() + 2;

    /// The position of this row among its point's rows, in `0..PER_POINT`: 2 q + s for
    /// quantity q (`q.index()`, its position in [`LP_QUANTITIES`]) and side s
    /// ([`Side::index`]), then the upper and the lower corridor row.
    pub fn slot(self) -> usize {
        match self {
            Row::Quantity(r) => 2 * r.quantity.index() + r.side.index(),
            Row::Corridor(side) => 2 * LP_QUANTITIES.len() + side.index(),
        }
    }
}

/// Identifies an LP row independently of the grid: the τ of its point and the row there.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RowKey {
    /// τ of the point.
    pub tau: f64,
    /// The row at that point.
    pub row: Row,
}

/// The subset of the inequality rows that enters a subset program: one flag per
/// (point, [`Row`]), at `Row::PER_POINT · point + row.slot()`.
#[derive(Debug, Clone)]
struct RowMask(Vec<bool>);

impl RowMask {
    /// No row of `points` points.
    fn new(points: usize) -> Self {
        RowMask(vec![false; Row::PER_POINT * points])
    }

    /// The flag of (`point`, `row`) in the mask's flags.
    fn index(point: usize, row: Row) -> usize {
        Row::PER_POINT * point + row.slot()
    }

    /// Whether (`point`, `row`) is on in `flags` (a mask's flags, [`RowMask::index`]).
    fn on(flags: &[bool], point: usize, row: Row) -> bool {
        flags[Self::index(point, row)]
    }

    fn get(&self, point: usize, row: Row) -> bool {
        Self::on(&self.0, point, row)
    }

    fn set(&mut self, point: usize, row: Row, on: bool) {
        self.0[Self::index(point, row)] = on;
    }
}

/// The coefficient box ξ_j ≥ BOX_LOWER (in units of the travel from the start): ten
/// travels behind the start. It only binds far from feasibility and keeps every subset
/// program bounded; the necessary bound on the trolley velocity for a long rope relies on
/// |x2 − xi| ≤ 11 D (`Problem::usage_floor`).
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

/// The exchange rules of the LP ([`super::row_exchange`]): only the peaks of each quantity
/// row join, no sweep of the rows off the peaks, the full program after
/// [`MAX_GENERATION_ROUNDS`] solves that added rows.
const EXCHANGE_RULES: Rules = Rules {
    neighbours: false,
    sweep: false,
    full_after: MAX_GENERATION_ROUNDS,
};

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;

    #[test]
    fn signed_kernel_matches_time_domain_maps() {
        // Arbitrary smooth X and Y jets; compare with flatness::angle_and_trolley_jets.
        let x = [0.3, 0.9, -0.4, 1.7, -2.2, 0.8, 3.1];
        let y = Jet([2.1, -0.7, 0.9, -0.2, 1.4, 0.3, -0.6]);
        let (c, l2, g) = (0.333, 0.4, 9.8 * 25.0);
        let q = signed_quantities(&x, &y, g, c, l2);
        let xj = Jet([x[0], x[1], x[2], x[3], x[4], x[5], x[6], 0.0]);
        let yj = Jet([y.0[0], y.0[1], y.0[2], y.0[3], y.0[4], y.0[5], y.0[6], 0.0]);
        let (t2, t1, xt) = crate::flatness::angle_and_trolley_jets(&xj, &yj, l2, c, g);
        let expect = [xt.0[1], 2.0 * xt.0[2], t1.0[0], t1.0[1], t2.0[0], t2.0[1]];
        for k in 0..6 {
            assert!(
                (q[k] - expect[k]).abs() < 1e-13,
                "k={k}: {} vs {}",
                q[k],
                expect[k]
            );
        }
        // Linearity: the map reproduces the kernel.
        let m = quantity_map(&y, g, c, l2);
        for k in 0..6 {
            let lin: f64 = (1..=6).map(|i| m[k][i - 1] * x[i]).sum();
            assert!((lin - q[k]).abs() < 1e-13);
        }
    }

    /// The LP and the dense check see the same numbers: the magnitudes of the LP's
    /// signed quantities are the dense check's kernel magnitudes, bit for bit.
    #[test]
    fn signed_quantities_equal_the_map_kernel() {
        use crate::kernel::{magnitudes, maps, Inputs, KERNEL_QUANTITIES};
        let mut seed = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            seed = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
            (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
        };
        for _ in 0..500 {
            let x: [f64; 7] = std::array::from_fn(|_| next());
            let mut y: [f64; 7] = std::array::from_fn(|_| 0.3 * next());
            y[0] += 2.5;
            let (c, l2, g) = (
                0.2 + 0.3 * next().abs(),
                0.5,
                9.81 * (1.0 + 30.0 * next().abs()),
            );
            let lp = signed_quantities(&x, &Jet(y), g, c, l2);
            let k = magnitudes::<1, { crate::kernel::NQ_BASE }>(&maps(
                Inputs::from_coefficients(&x, &y, l2).lanes(),
                g,
                c,
                l2,
            ));
            for (q, v) in KERNEL_QUANTITIES.into_iter().zip(k) {
                let w = signed(&lp, q);
                assert_eq!(
                    w.abs().to_bits(),
                    v[0].to_bits(),
                    "{q}: LP {w} vs kernel {}",
                    v[0]
                );
            }
        }
    }

    /// Every row of a point has its own slot in `0..Row::PER_POINT`; the quantity rows
    /// come in `QuantityRow::ALL` order (quantity by quantity, upper side first).
    #[test]
    fn row_slots_are_distinct_and_in_emission_order() {
        let mut rows: Vec<Row> = QuantityRow::ALL.into_iter().map(Row::Quantity).collect();
        rows.extend(Side::BOTH.map(Row::Corridor));
        assert_eq!(rows.len(), Row::PER_POINT);
        for (i, r) in rows.iter().enumerate() {
            assert_eq!(r.slot(), i, "{r:?}");
        }
        for q in LP_QUANTITIES {
            assert!(QuantityRow::ALL
                .iter()
                .any(|r| r.quantity == q && r.side == Side::Lower));
        }
    }

    /// L_q(T) is the limit times T to the table's power, applied as repeated products:
    /// the acceleration limit is (a · T) · T, the swing limits do not scale.
    #[test]
    fn tau_limits_follow_the_time_power_of_the_table() {
        let limits = LimitSet::from_scenario(&Scenario::paper());
        let t = 5.3f64;
        let lim = tau_limits(&limits, t);
        let a = limits.required(Quantity::TrolleyAcceleration);
        assert_eq!(
            lim[Quantity::TrolleyAcceleration].to_bits(),
            (a * t * t).to_bits()
        );
        for q in LP_QUANTITIES {
            let k = q.spec().time_power;
            let want = limits.required(q) * t.powi(k);
            assert!((lim[q] - want).abs() <= 4.0 * f64::EPSILON * want, "{q}");
        }
        assert_eq!(
            lim[Quantity::HookSwing],
            limits.required(Quantity::HookSwing)
        );
        assert_eq!(lim[Quantity::HoistVelocity], f64::INFINITY);
    }

    /// No obstacle, constant hoist, every limit loose except the trolley velocity.
    /// Every rest-to-rest motion has mean trolley speed d/T, so u*(T) ≥ d/(vmax T)
    /// (u*(3 s) > 1 for d = 1.5 m, vmax = 0.5 m/s); a flat-top velocity profile with
    /// smooth ramps comes close, so u*(3.5 s) < 1; u* falls with T; and the LP's usage is
    /// what the time-domain flatness maps give for its coefficients on its grid.
    #[test]
    fn velocity_only_lp_is_sane() {
        let mut s = Scenario::paper();
        s.limits.trolley_acceleration = 1e3;
        s.limits.hook_swing_deg = 80.0;
        s.limits.payload_swing_deg = 80.0;
        s.limits.hook_swing_rate_deg = 1e6;
        s.limits.payload_swing_rate_deg = 1e6;
        let basis = BSplineBasis::uniform(9, 40).unwrap();
        let taus: Vec<f64> = (0..=160).map(|i| i as f64 / 160.0).collect();
        let y2 = HoistProfile::constant(2.6);
        let c = &s.crane;
        let limits = LimitSet::from_scenario(&s);
        let setup = LpSetup::new(
            basis,
            &taus,
            &[],
            &y2,
            0.0,
            1.5,
            Vec::new(),
            |_| (None, None),
            MapConstants {
                hook_ratio: c.hook_mass * c.sling_length / (c.hook_mass + c.payload_mass),
                sling_length: c.sling_length,
                gravity: c.gravity,
            },
            limits,
        );
        assert_eq!(setup.free_count(), 24);
        let params = crate::dynamics::Params::from(&s.crane);
        let mut usages = Vec::new();
        for &t in &[3.0, 3.5, 5.0] {
            let sol = match setup.solve(t, None).unwrap().0 {
                LpOutcome::Solved(sol) => sol,
                o => panic!("{o:?}"),
            };
            let bound = 1.5 / (0.5 * t);
            assert!(
                sol.usage >= bound * (1.0 - 1e-9),
                "T={t}: {} < {bound}",
                sol.usage
            );
            assert!(sol.usage <= 1.4 * bound, "T={t}: {} vs {bound}", sol.usage);
            // Independent path: full time-domain maps at the LP grid points.
            let curve = sol.curve(setup.basis()).unwrap();
            let mut peak: f64 = 0.0;
            for &tau in &taus {
                let x: Jet<8> = curve.jet(tau);
                let y: Jet<8> = y2.jet(tau);
                let st =
                    crate::flatness::crane_state(&params, &x.rescale_time(t), &y.rescale_time(t));
                use Quantity::*;
                let m = |q| limits.required(q);
                for v in [
                    st.x[1].abs() / m(TrolleyVelocity),
                    st.x[2].abs() / m(TrolleyAcceleration),
                    st.theta1[0].abs() / m(HookSwing),
                    st.theta1[1].abs() / m(HookSwingRate),
                    st.theta2[0].abs() / m(PayloadSwing),
                    st.theta2[1].abs() / m(PayloadSwingRate),
                ] {
                    peak = peak.max(v);
                }
            }
            assert!(
                (peak - sol.usage).abs() <= 1e-7 * sol.usage,
                "T={t}: {peak} vs {}",
                sol.usage
            );
            // Rest conditions (33): x2 from 0 to 1.5 with derivatives 1…7 zero.
            let (a, b): (Jet<8>, Jet<8>) = (curve.jet(0.0), curve.jet(1.0));
            assert!(a.0[0].abs() < 1e-12 && (b.0[0] - 1.5).abs() < 1e-12);
            let (da, db) = (a.derivatives(), b.derivatives());
            for k in 1..8 {
                // Zero up to the cancellation of terms of size p!/(p−k)! · spansᵏ.
                let scale: f64 =
                    (0..k).map(|j| (9 - j) as f64).product::<f64>() * 31f64.powi(k as i32);
                assert!(
                    da[k].abs() < 1e-12 * scale && db[k].abs() < 1e-12 * scale,
                    "k={k}: {} {}",
                    da[k],
                    db[k]
                );
            }
            usages.push(sol.usage);
        }
        assert!(usages[0] > 1.0, "u*(3) = {}", usages[0]);
        assert!(usages[1] < 1.0, "u*(3.5) = {}", usages[1]);
        assert!(usages[2] < usages[1] && usages[1] < usages[0]);
    }
}
