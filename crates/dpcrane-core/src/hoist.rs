//! The hoist profile y2(τ) through the obstacles, eq (44) generalized.
//!
//! y2 is piecewise: constant holds joined by smoothstep moves of configurable order
//! (`planner.hoist_order`, default 7 as in the paper's eq (44)–(45)):
//!
//! y2(τ) = y_a + (y_b − y_a) s((τ − τ_a)/(τ_b − τ_a)),  τ ∈ [τ_a, τ_b],
//!
//! so on each move the τ-derivatives are (y_b − y_a) s⁽ⁿ⁾ / (τ_b − τ_a)ⁿ. For the paper's form
//! (one zero-width wall at xb, top lb) the moves are li → lb on [0, τs] and lb → li on
//! [τs, 1], with τs = ts/T from x2(ts) = xb.
//!
//! General obstacles (boxes `[left, right]` with a top depth) need the payload centre at or
//! above `top − payload_half_height − clearance` while x2 is over the box. The levels are
//! made unimodal — rise in steps up to the tallest requirement, then lower in steps — so
//! the payload is never lowered between two obstacles only to be raised again; boxes that
//! touch or overlap are merged. Each step happens in the gap between two boxes.
//!
//! The co-optimizing planner ([`crate::optimal`], `planner.optimal.hoist = "optimized"`)
//! gives y2 a second representation: a free-form clamped B-spline y2(τ) of degree ≥ 9
//! ([`HoistProfile::spline`]). It is C8, so every Taylor order the maps and the jerk use
//! is continuous: it has no breakpoints, and its one move spans [0, 1].

use crate::basis::bspline::BSplineCurve;
use crate::basis::Smoothstep;
use crate::jet::Jet;
use crate::obstacle::ObstacleSpan;
use crate::simd::multiversion;

/// One smoothstep move of y2 between two levels.
#[derive(Debug, Clone, Copy, PartialEq)]
struct Move {
    tau_a: f64,
    tau_b: f64,
    y_a: f64,
    y_b: f64,
    /// w⁻ᵏ for k = 0…6, w = tau_b − tau_a, formed as [`Jet::rescale_time`] forms them:
    /// the factors of [`HoistProfile::jets_lanes`], computed once per move.
    inv_w_powers: [f64; 7],
}

impl Move {
    fn new(tau_a: f64, tau_b: f64, y_a: f64, y_b: f64) -> Self {
        let inv = 1.0 / (tau_b - tau_a);
        let mut inv_w_powers = [0.0; 7];
        let mut p = 1.0;
        for v in inv_w_powers.iter_mut() {
            *v = p;
            p *= inv;
        }
        Self {
            tau_a,
            tau_b,
            y_a,
            y_b,
            inv_w_powers,
        }
    }
}

/// The hoist profile y2(τ), τ = t/T: piecewise (holds and smoothstep moves) or a spline.
#[derive(Debug, Clone, PartialEq)]
pub struct HoistProfile {
    depth: f64,
    shape: Shape,
}

/// The two representations of y2.
#[derive(Debug, Clone, PartialEq)]
enum Shape {
    /// Holds joined by smoothstep moves (eq 44 generalized).
    Piecewise { moves: Vec<Move>, basis: Smoothstep },
    /// A clamped B-spline in τ (absolute depth, m), degree ≥ 9.
    Spline(BSplineCurve),
}

/// The lowest degree of a spline y2: C8, so that Y's Taylor orders 0…7 (the jerk's) are
/// continuous and a spline profile has no breakpoints.
pub const MIN_SPLINE_DEGREE: usize = 9;

impl HoistProfile {
    /// Builds the profile through `spans`, given the crossing map `tau_of(x)` (the τ at
    /// which x2 reaches x) and the move order.
    pub fn through(
        depth: f64,
        spans: &[ObstacleSpan],
        tau_of: impl Fn(f64) -> f64,
        order: usize,
    ) -> Self {
        let mut moves = Vec::new();
        let mut level = depth;
        let mut tau_prev = 0.0;
        for sp in spans {
            let ta = tau_of(sp.entry);
            if sp.level != level {
                moves.push(Move::new(tau_prev, ta, level, sp.level));
                level = sp.level;
            }
            tau_prev = tau_of(sp.exit);
        }
        if level != depth {
            moves.push(Move::new(tau_prev, 1.0, level, depth));
        }
        Self {
            depth,
            shape: Shape::Piecewise {
                moves,
                basis: Smoothstep::with_order(order),
            },
        }
    }

    /// A constant profile (no obstacle).
    pub fn constant(depth: f64) -> Self {
        Self {
            depth,
            shape: Shape::Piecewise {
                moves: Vec::new(),
                basis: Smoothstep::new(3),
            },
        }
    }

    /// A free-form profile: the clamped B-spline `curve` (absolute depth y2, m) of degree
    /// at least [`MIN_SPLINE_DEGREE`]; `depth` is the resting depth li (the curve's end
    /// values). `None` for a lower degree.
    pub fn spline(depth: f64, curve: BSplineCurve) -> Option<Self> {
        (curve.degree() >= MIN_SPLINE_DEGREE).then_some(Self {
            depth,
            shape: Shape::Spline(curve),
        })
    }

    /// The parts of a piecewise profile: each move's (τa, τb, ya, yb) and the smoothstep's
    /// k; `None` for a spline. [`HoistProfile::from_piecewise_parts`] rebuilds it exactly.
    pub fn piecewise_parts(&self) -> Option<(Vec<[f64; 4]>, usize)> {
        match &self.shape {
            Shape::Piecewise { moves, basis } => Some((
                moves
                    .iter()
                    .map(|m| [m.tau_a, m.tau_b, m.y_a, m.y_b])
                    .collect(),
                basis.k(),
            )),
            Shape::Spline(_) => None,
        }
    }

    /// The piecewise profile of [`HoistProfile::piecewise_parts`] (resting depth `depth`,
    /// moves `(τa, τb, ya, yb)`, smoothstep k, 1 ≤ k ≤ 15); the caller checks the values.
    pub fn from_piecewise_parts(depth: f64, moves: &[[f64; 4]], k: usize) -> Self {
        Self {
            depth,
            shape: Shape::Piecewise {
                moves: moves
                    .iter()
                    .map(|m| Move::new(m[0], m[1], m[2], m[3]))
                    .collect(),
                basis: Smoothstep::new(k),
            },
        }
    }

    /// The spline of a free-form profile ([`HoistProfile::spline`]), `None` for a
    /// piecewise one.
    pub fn as_spline(&self) -> Option<&BSplineCurve> {
        match &self.shape {
            Shape::Spline(c) => Some(c),
            Shape::Piecewise { .. } => None,
        }
    }

    /// The τ intervals of the moves (where y2 changes), in order; a spline's one move is
    /// [0, 1].
    pub fn move_spans(&self) -> Vec<(f64, f64)> {
        match &self.shape {
            Shape::Piecewise { moves, .. } => moves.iter().map(|m| (m.tau_a, m.tau_b)).collect(),
            Shape::Spline(_) => vec![(0.0, 1.0)],
        }
    }

    /// Piece boundaries in τ (where higher derivatives may jump), excluding 0 and 1; none
    /// for a spline (C8, see [`MIN_SPLINE_DEGREE`]).
    pub fn breakpoints(&self) -> Vec<f64> {
        let moves = match &self.shape {
            Shape::Piecewise { moves, .. } => moves,
            Shape::Spline(_) => return Vec::new(),
        };
        let mut b: Vec<f64> = moves
            .iter()
            .flat_map(|m| [m.tau_a, m.tau_b])
            .filter(|&t| t > 0.0 && t < 1.0)
            .collect();
        b.sort_by(f64::total_cmp);
        b.dedup();
        b
    }

    /// Order of each move (the degree of a spline).
    pub fn order(&self) -> usize {
        match &self.shape {
            Shape::Piecewise { basis, .. } => basis.order(),
            Shape::Spline(c) => c.degree(),
        }
    }

    /// Jet of y2 in τ at τ. At a breakpoint, `right = true` takes the piece that starts
    /// there, `false` the one that ends there (they agree in value and the first k
    /// derivatives).
    #[inline]
    pub fn jet_side<const N: usize>(&self, tau: f64, right: bool) -> Jet<N> {
        jet_side_mv::<N>(self, tau, right)
    }

    /// [`HoistProfile::jet_side`] inlined into the caller's SIMD path.
    #[inline(always)]
    pub(crate) fn jet_side_inline<const N: usize>(&self, tau: f64, right: bool) -> Jet<N> {
        let (moves, basis) = match &self.shape {
            Shape::Piecewise { moves, basis } => (moves, basis),
            // C8: both sides agree in every order used.
            Shape::Spline(c) => return c.jet::<N>(tau),
        };
        for m in moves {
            let inside = if right {
                tau >= m.tau_a && tau < m.tau_b
            } else {
                tau > m.tau_a && tau <= m.tau_b
            };
            if inside {
                let w = m.tau_b - m.tau_a;
                let u = (tau - m.tau_a) / w;
                let s: Jet<N> = basis.jet_unclamped_inline(u);
                return s.rescale_time(w).scale(m.y_b - m.y_a).add_constant(m.y_a);
            }
        }
        // In a hold: the level is that of the last move ended before tau (or depth).
        let mut level = self.depth;
        for m in moves {
            if m.tau_b <= tau {
                level = m.y_b;
            }
        }
        Jet::constant(level)
    }

    /// Jets at `L` sorted points at once, lane-major (`out[k][l]` = Taylor coefficient k
    /// at `taus[l]`): vectorized when the points share one move, otherwise point by point;
    /// the same values as [`HoistProfile::jet_side`]. Runs in the process's SIMD path
    /// ([`crate::simd`]).
    #[inline]
    pub fn jets_lanes<const L: usize>(&self, taus: &[f64; L], right: &[bool; L]) -> [[f64; L]; 7] {
        jets_lanes_mv::<L>(self, taus, right)
    }

    /// [`HoistProfile::jets_lanes`] inlined into the caller's SIMD path.
    #[inline(always)]
    pub(crate) fn jets_lanes_inline<const L: usize>(
        &self,
        taus: &[f64; L],
        right: &[bool; L],
    ) -> [[f64; L]; 7] {
        let (moves, basis) = match &self.shape {
            Shape::Piecewise { moves, basis } => (moves, basis),
            Shape::Spline(c) => {
                let mut out = [[0.0; L]; 7];
                for l in 0..L {
                    let j: Jet<7> = c.jet(taus[l]);
                    for k in 0..7 {
                        out[k][l] = j.0[k];
                    }
                }
                return out;
            }
        };
        let mv = moves
            .iter()
            .find(|m| taus[0] > m.tau_a && taus[0] < m.tau_b);
        if let Some(m) = mv.filter(|m| taus[L - 1] > m.tau_a && taus[L - 1] < m.tau_b) {
            let w = m.tau_b - m.tau_a;
            let mut u = [0.0; L];
            for l in 0..L {
                u[l] = (taus[l] - m.tau_a) / w;
            }
            // The operations of `jet_side`: rescale_time(w), then scale(y_b − y_a).
            let mut c = basis.jet_lanes_inline::<7, L>(&u);
            let dy = m.y_b - m.y_a;
            for (ck, p) in c.iter_mut().zip(m.inv_w_powers) {
                for v in ck.iter_mut() {
                    *v = *v * p * dy;
                }
            }
            for v in c[0].iter_mut() {
                *v += m.y_a;
            }
            return c;
        }
        let mut out = [[0.0; L]; 7];
        for l in 0..L {
            let j: Jet<7> = self.jet_side_inline(taus[l], right[l]);
            for k in 0..7 {
                out[k][l] = j.0[k];
            }
        }
        out
    }

    /// Jet of y2 in τ (right-continuous at breakpoints, as the paper's eq (44)).
    #[inline]
    pub fn jet<const N: usize>(&self, tau: f64) -> Jet<N> {
        self.jet_side(tau, true)
    }

    /// The resting depth li.
    pub fn depth(&self) -> f64 {
        self.depth
    }

    /// The highest (smallest-depth) level the profile reaches (of a spline: the smallest
    /// of its values at 1001 uniform points and its local minima there, located by
    /// golden-section search).
    pub fn top_level(&self) -> f64 {
        match &self.shape {
            Shape::Piecewise { moves, .. } => moves.iter().fold(self.depth, |a, m| a.min(m.y_b)),
            Shape::Spline(c) => {
                const N: usize = 1000;
                let v: Vec<f64> = (0..=N).map(|i| c.value(i as f64 / N as f64)).collect();
                let mut best = v.iter().copied().fold(self.depth, f64::min);
                for i in 1..N {
                    if v[i] <= v[i - 1] && v[i] <= v[i + 1] {
                        let (a, b) = ((i - 1) as f64 / N as f64, (i + 1) as f64 / N as f64);
                        crate::numeric::golden_section_max(
                            a,
                            b,
                            60,
                            crate::numeric::Interior::Carried,
                            |t| -c.value(t),
                            |_, v| best = best.min(-v),
                        );
                    }
                }
                best
            }
        }
    }
}

multiversion! {
    fn jet_side_mv<const N: usize>(h: &HoistProfile, tau: f64, right: bool) -> Jet<N> {
        h.jet_side_inline::<N>(tau, right)
    }
}

multiversion! {
    fn jets_lanes_mv<const L: usize>(
        h: &HoistProfile,
        taus: &[f64; L],
        right: &[bool; L],
    ) -> [[f64; L]; 7] {
        h.jets_lanes_inline::<L>(taus, right)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_profile_meets_eq29() {
        let p = HoistProfile::through(
            2.6,
            &[ObstacleSpan {
                entry: 0.6,
                exit: 0.6,
                level: 0.8,
                top: 0.8,
            }],
            |_| 0.4678,
            7,
        );
        let a: Jet<4> = p.jet(0.0);
        assert_eq!(a.0, [2.6, 0.0, 0.0, 0.0]);
        for right in [false, true] {
            let b: Jet<4> = p.jet_side(0.4678, right);
            assert!((b.0[0] - 0.8).abs() < 1e-15);
            for k in 1..4 {
                assert!(b.0[k].abs() < 1e-9, "k={k} {:?}", b);
            }
        }
        let c: Jet<4> = p.jet_side(1.0, false);
        assert!((c.0[0] - 2.6).abs() < 1e-15 && c.0[1].abs() < 1e-12);
        assert_eq!(p.breakpoints(), vec![0.4678]);
    }

    /// Lane jets (precomputed move scales, fixed-degree chains) are the scalar jets of
    /// `jet_side`, bit for bit, inside moves and across move ends.
    #[test]
    fn lane_jets_are_the_scalar_jets_bit_for_bit() {
        let s = crate::Scenario::paper();
        let y2 = crate::plan::flat_profile_polynomial(&s).y2;
        for start in 0..2000 {
            let taus: [f64; 8] = std::array::from_fn(|l| (start * 8 + l) as f64 / 16007.0);
            let lanes = y2.jets_lanes::<8>(&taus, &[true; 8]);
            for l in 0..8 {
                let j: Jet<7> = y2.jet_side(taus[l], true);
                for k in 0..7 {
                    assert_eq!(
                        lanes[k][l].to_bits(),
                        j.0[k].to_bits(),
                        "τ={} k={k}",
                        taus[l]
                    );
                }
            }
        }
    }

    /// A spline y2 (degree 9, raised from 2.6 m to about 1 m and back) with the paper's
    /// polynomial x2: the dense check agrees with the jet-oracle reference check on every
    /// quantity, the hoist ones (found numerically from the spline) and the jerks
    /// included; the spline has no breakpoints and one move over [0, 1].
    #[test]
    fn dense_check_of_a_spline_hoist_matches_the_reference_check() {
        use crate::basis::bspline::BSplineBasis;
        use crate::constraints::{FlatProfile, Grid, GridSpec};
        let mut s = crate::Scenario::paper();
        s.limits.hoist_velocity = Some(1.0);
        s.limits.hoist_acceleration = Some(1.0);
        s.limits.hoist_jerk = Some(5.0);
        s.limits.trolley_jerk = Some(5.0);
        s.search.grid_points = 4001;
        let n = 30;
        let basis = BSplineBasis::uniform(9, n).unwrap();
        // Rest at 2.6 m (8 fixed coefficients at each end), an asymmetric bump between.
        let coeffs: Vec<f64> = (0..n)
            .map(|j| {
                if !(8..n - 8).contains(&j) {
                    2.6
                } else {
                    let u = (j - 7) as f64 / (n - 15) as f64;
                    2.6 - 1.6 * (std::f64::consts::PI * u).sin().powi(2) * (1.0 + 0.3 * u)
                }
            })
            .collect();
        let curve = BSplineCurve::new(basis.clone(), coeffs).unwrap();
        assert!(HoistProfile::spline(2.6, curve.clone()).is_some());
        let low = BSplineCurve::new(BSplineBasis::uniform(7, n).unwrap(), vec![2.6; n]).unwrap();
        assert!(
            HoistProfile::spline(2.6, low).is_none(),
            "degree 7 is refused"
        );
        let y2 = HoistProfile::spline(2.6, curve.clone()).unwrap();
        assert!(y2.breakpoints().is_empty());
        assert_eq!(y2.move_spans(), vec![(0.0, 1.0)]);
        assert!(
            (y2.top_level()
                - (0..=100_000)
                    .map(|i| curve.value(i as f64 * 1e-5))
                    .fold(9.0, f64::min))
            .abs()
                < 1e-9
        );
        // Lane jets are the scalar jets.
        let taus: [f64; 8] = std::array::from_fn(|l| 0.1 + 0.1 * l as f64);
        let lanes = y2.jets_lanes::<8>(&taus, &[true; 8]);
        for l in 0..8 {
            let j: Jet<7> = y2.jet(taus[l]);
            for k in 0..7 {
                assert_eq!(lanes[k][l].to_bits(), j.0[k].to_bits());
            }
        }
        let x2 = crate::plan::flat_profile_polynomial(&s).x2;
        let grid = Grid::new(FlatProfile { x2, y2 }, &GridSpec::from_scenario(&s));
        let params = crate::dynamics::Params::from(&s.crane);
        for t in [6.0, 9.0, 12.0] {
            let fast = grid.check(t);
            assert!(fast.singular_at.is_none());
            let slow = grid.check_reference(t, &params);
            for (q, v) in slow.iter() {
                assert!(v > 0.0, "{q} at T={t}");
                let f = fast.usage.get(q);
                assert!((f - v).abs() <= 1e-9 * v, "T={t} {q}: {f} vs {v}");
            }
        }
    }
}
