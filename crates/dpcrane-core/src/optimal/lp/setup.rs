//! The T-independent part of the LP ([`LpSetup`]): the basis, its fixed and free
//! coefficients, the grid points with their hoist and basis jets, corridor bounds and
//! crossings, the travel's normalization, the limits, their targets and the choice of box
//! or convex-hull bounds.

use crate::basis::bspline::{BSplineBasis, BasisJets};
use crate::constraints::LimitSet;
use crate::hoist::HoistProfile;
use crate::jet::Jet;
use crate::quantity::{PerQuantity, Quantity};

use super::{Crossing, LpPoint, MapConstants, Side, FIXED_PER_END, SAME_TAU};

/// Everything of the LP that does not depend on T (basis, grid, hoist, crossings).
///
/// The planner builds one per crossing parameter σ from its problem (the fixed-hoist
/// planner's `setup`): a view of that problem at σ, which copies the problem's map
/// constants and limits (two small `Copy` values) so that the LP can also be built and
/// solved on its own through [`LpSetup::new`].
#[derive(Debug, Clone)]
pub struct LpSetup {
    pub(super) basis: BSplineBasis,
    /// Fixed value of each coefficient in the normalized coordinate ξ (0 at the start, 1
    /// at the target), or `None` when free.
    pub(super) fixed_xi: Vec<Option<f64>>,
    /// Column of each free coefficient.
    pub(super) column: Vec<Option<usize>>,
    pub(super) nfree: usize,
    pub(super) points: Vec<LpPoint>,
    pub(super) crossings: Vec<Crossing>,
    /// sign(xd − xi).
    pub(super) dir: f64,
    /// xi, m: the origin of the normalized coordinate ξ = (X − xi)/(xd − xi).
    pub(super) start: f64,
    /// xd − xi, m (signed): the unit of ξ.
    pub(super) span: f64,
    pub(super) consts: MapConstants,
    pub(super) limits: LimitSet,
    /// max over the grid of Y″ (the maps are singular for G ≤ this).
    pub(super) max_ydd: f64,
    /// Per-quantity factors on the limits (1 = the scenario's limits).
    pub(super) targets: PerQuantity<f64>,
    /// Bound every free ξ_j from below by 0 / from above by 1 instead of the box
    /// ([`LpSetup::with_hull`]).
    pub(super) hull: [bool; 2],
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
    pub(super) fn has_bound(&self, i: usize, side: Side) -> bool {
        self.points[i].bound(side).is_some()
    }

    /// Index of the grid point nearest to τ.
    pub(super) fn nearest_point(&self, tau: f64) -> usize {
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
}
