//! The rows of the LP: their names ([`Side`], [`QuantityRow`], [`Row`], [`RowKey`]), the
//! flags of the rows that enter a subset program (`RowMask`), and the scaled rows of every
//! grid point at one T with their values at given coefficients: the quantity rows
//! q(τ_i)/L_q(T) and the corridor excesses.

use crate::basis::bspline::MAX_DEGREE;
use crate::quantity::{PerQuantity, Quantity};

use super::{quantity_map, signed, tau_limits, LpSetup, LP_QUANTITIES};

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
pub(super) struct RowMask(pub(super) Vec<bool>);

impl RowMask {
    /// No row of `points` points.
    pub(super) fn new(points: usize) -> Self {
        RowMask(vec![false; Row::PER_POINT * points])
    }

    /// The flag of (`point`, `row`) in the mask's flags.
    pub(super) fn index(point: usize, row: Row) -> usize {
        Row::PER_POINT * point + row.slot()
    }

    /// Whether (`point`, `row`) is on in `flags` (a mask's flags, [`RowMask::index`]).
    pub(super) fn on(flags: &[bool], point: usize, row: Row) -> bool {
        flags[Self::index(point, row)]
    }

    pub(super) fn get(&self, point: usize, row: Row) -> bool {
        Self::on(&self.0, point, row)
    }

    pub(super) fn set(&mut self, point: usize, row: Row, on: bool) {
        self.0[Self::index(point, row)] = on;
    }
}

/// Scaled rows of one LP point (see [`LpSetup::solve`]).
#[derive(Debug, Clone, Copy)]
pub(super) struct PointRows {
    pub(super) first: usize,
    pub(super) len: usize,
    pub(super) a: PerQuantity<[f64; MAX_DEGREE + 1]>,
}

/// max |q/L| over the points and [`LP_QUANTITIES`] of signed scaled values.
pub(super) fn peak_value(v: &[PerQuantity<f64>]) -> f64 {
    v.iter()
        .flat_map(|x| LP_QUANTITIES.map(|q| x[q]))
        .fold(0.0f64, |m, x| m.max(x.abs()))
}

impl LpSetup {
    /// The scaled rows a_{q,r} = (Σ_k M_{q,k} B_{first+r,k}) / L_q(T) at every point.
    pub(super) fn point_rows(&self, t: f64) -> Vec<PointRows> {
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
    pub(super) fn normalized(&self, c: &[f64]) -> Vec<f64> {
        c.iter()
            .enumerate()
            .map(|(j, &cj)| self.fixed_xi[j].unwrap_or(cj / self.span))
            .collect()
    }

    /// A travel-coordinate bound b on dir·X as a bound on ξ: (b − dir·xi)/|xd − xi|.
    pub(super) fn xi_bound(&self, b: f64) -> f64 {
        (b - self.dir * self.start) / self.span.abs()
    }

    /// Signed scaled values q/L of the six quantities at every point for normalized
    /// coefficients `c` (ξ).
    pub(super) fn values(rows: &[PointRows], c: &[f64]) -> Vec<PerQuantity<f64>> {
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
    pub(super) fn corridor_excess(&self, i: usize, c: &[f64]) -> [f64; 2] {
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

    /// Peak usage max_{i,q} |q(τ_i)| / L_q(T) of given coefficients (relative to the
    /// start, as [`LpSolution::coefficients`](super::LpSolution::coefficients)) on the LP grid (relative to the limits
    /// scaled by the targets).
    pub fn grid_usage(&self, coefficients: &[f64], t: f64) -> f64 {
        let rows = self.point_rows(t);
        peak_value(&Self::values(&rows, &self.normalized(coefficients)))
    }
}
