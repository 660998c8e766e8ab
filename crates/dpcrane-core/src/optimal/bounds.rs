//! Necessary conditions: lower bounds on the peak usage of every motion of duration T
//! the planner can produce, the largest T they rule out, and the infeasibility they prove.

use crate::error::{Error, InfeasibleReason};
use crate::quantity::{PerQuantity, Quantity};

use super::fixed::FixedHoist;
use super::lp;

/// The bounds are lowered by this relative amount (subtracted from their logarithm)
/// against the rounding of their closed forms, so that a bound is never above the usage
/// it bounds by rounding alone.
pub const FLOOR_MARGIN: f64 = 1e-9;

/// Bisection steps on ln T in [`FixedHoist::time_floor`]: ln T spans at most
/// ln(f64::MAX / f64::MIN_POSITIVE) ≈ 1417, and 200 halvings take that below the spacing
/// of doubles (the loop stops there).
pub const FLOOR_BISECTIONS: usize = 200;

impl FixedHoist<'_> {
    /// Necessary lower bounds on the peak usage, at transport time T, of the six
    /// x2-dependent quantities ([`lp::LP_QUANTITIES`]; 0 for the others) for *every* rest-to-rest
    /// motion this planner can produce: any x2, any hoist profile of the family (any σ
    /// in [`tau_min`, `tau_max`]). They follow from the maps of the LP alone (θ2 = ẍ2/(ÿ2 − g),
    /// θ1 = θ2 + c θ̈2/(g − ÿ2), x(0) = x2(0) = xi, x(T) = x2(T) = xd, everything at rest at
    /// both ends), with D = |xd − xi| and h = g − ÿ2 ≤ H = g + A, A = min(Ȳ″/T², l̈1max)
    /// the largest |ÿ2| of the family (Ȳ″ = `ydd_bound`):
    ///
    /// * trolley velocity: the mean speed is D/T, so u ≥ D/(vmax T);
    /// * trolley acceleration: a rest-to-rest move of D in T needs a peak of at least 4D/T²
    ///   (bang–bang), so u ≥ 4D/(amax T²);
    /// * payload swing: |ẍ2| = h|θ2| ≤ H u θ2max, and ẍ2 must reach 4D/T²:
    ///   u ≥ 4D/(θ2max H T²);
    /// * payload swing rate: θ2 = 0 at both ends, so |θ2(t)| ≤ u ω2max min(t, T − t) and
    ///   |ẍ2(t)| ≤ H u ω2max min(t, T − t); the longest move under |ẍ2(t)| ≤ b(t) (b
    ///   symmetric about T/2) is ∫|T/2 − t| b(t) dt = H u ω2max T³/24, so
    ///   u ≥ 24D/(ω2max H T³);
    /// * hook swing and its rate: θ̈2 = ω(t)²(θ1 − θ2) with ω² = h/c ≤ W = H/c and
    ///   θ2 = θ̇2 = 0 at both ends. For r = (θ̇2² + W θ2²)^½, ṙ ≤ W|θ1| + √W r, so (Grönwall)
    ///   |θ2(t)| ≤ √W ∫₀ᵗ e^{√W(t−s)} |θ1(s)| ds, from either end: with |θ1| ≤ u θ1max,
    ///   |θ2(t)| ≤ u θ1max ψ(min(t, T − t)), ψ(t) = e^{√W t} − 1; with |θ̇1| ≤ u ω1max,
    ///   ψ(t) = (e^{√W t} − 1 − √W t)/√W. Then D ≤ ∫|T/2 − t| H|θ2| dt ≤ H u L ψ(T/2) T²/4
    ///   (L the limit): u ≥ 4D/(L H T² ψ(T/2)). Weak (exponential in √W T) but enough for
    ///   absurd limits. Without obstacles h = g exactly, and the driven oscillator
    ///   p̈ + (g/c) p = −(g²/c) θ1 of p = ẍ2 gives (Duhamel) |ẍ2(t)| ≤ √(g/c) g u θ1max
    ///   min(t, T − t), so u ≥ 24D/(√(g/c) g θ1max T³), and with the rate limit
    ///   |ẍ2(t)| ≤ √(g/c) g u ω1max min(t, T − t)²/2, so u ≥ 192D/(√(g/c) g ω1max T⁴).
    /// * trolley velocity, long rope (no obstacles): with the hoist at rest, (11) reads
    ///   x = x2 + A ẍ2 + B x2⁽⁴⁾ (A = depth/g). With φ = t(T − t)/T² (∫φ = T/6,
    ///   φ″ = −2/T², φ⁗ = 0) and x2′…x2⁽⁴⁾ zero at both ends, integration by parts gives
    ///   ∫ẋφ = ∫ẋ2 φ − 2A(xd − xi)/T², and |∫ẋ2 φ| = |∫(x2 − xi)φ′| ≤ 11D · ½ because
    ///   the LP's box keeps |x2 − xi| ≤ 11D. So max|ẋ| T/6 ≥ 2AD/T² − 5.5D:
    ///   u ≥ (12AD/T³ − 33D/T)/vmax.
    ///
    /// Every bound falls with T. They are computed from logarithms (no overflow or
    /// underflow to NaN; inf and 0 are the limits) and lowered by a relative 1e-9 against
    /// rounding. Any T with a bound above 1 is infeasible without solving an LP.
    ///
    /// [`tau_min`]: crate::scenario::OptimalOptions::tau_min
    /// [`tau_max`]: crate::scenario::OptimalOptions::tau_max
    pub(super) fn usage_floor(&self, t: f64) -> PerQuantity<f64> {
        use Quantity::*;
        let ln_limit = |q| self.problem.limits.required(q).ln();
        let (v, a) = (ln_limit(TrolleyVelocity), ln_limit(TrolleyAcceleration));
        let (th1, w1) = (ln_limit(HookSwing), ln_limit(HookSwingRate));
        let (th2, w2) = (ln_limit(PayloadSwing), ln_limit(PayloadSwingRate));
        let (ld, lt) = (self.problem.distance().ln(), t.ln());
        let lg = self.problem.consts().gravity.ln();
        let lc = self.problem.consts().hook_ratio.ln();
        // ln(H T²) = ln(g T² + min(Ȳ″, l̈1max T²)).
        let mut la = self.ydd_bound.ln();
        if let Some(ah) = self.problem.limits.get(Quantity::HoistAcceleration) {
            la = la.min(ah.ln() + 2.0 * lt);
        }
        let lht2 = log_add_exp(lg + 2.0 * lt, la);
        // x = √W T/2 with W = H/c.
        let lx = 0.5 * (lht2 - lc) - std::f64::consts::LN_2;
        let lsw = lht2 - lc - 2.0 * lt; // ln W
        let (l4, l24) = (4f64.ln(), 24f64.ln());
        // ln of each bound; −∞ (a bound of 0) for the quantities without one.
        let mut lu = PerQuantity([f64::NEG_INFINITY; Quantity::COUNT]);
        lu[TrolleyVelocity] = ld - v - lt;
        lu[TrolleyAcceleration] = l4 + ld - a - 2.0 * lt;
        lu[HookSwing] = l4 + ld - th1 - lht2 - ln_expm1(lx);
        lu[HookSwingRate] = l4 + ld - w1 - lht2 - (ln_expm1_minus_x(lx) - 0.5 * lsw);
        lu[PayloadSwing] = l4 + ld - th2 - lht2;
        lu[PayloadSwingRate] = l24 + ld - w2 - lht2 - lt;
        if self.problem.spans.is_empty() {
            let lk = 0.5 * (lg - lc) + lg;
            lu[HookSwing] = lu[HookSwing].max(l24 + ld - lk - th1 - 3.0 * lt);
            lu[HookSwingRate] = lu[HookSwingRate].max(192f64.ln() + ld - lk - w1 - 4.0 * lt);
            // Long rope: 12 A D/T³ − 33 D/T with A = depth/g.
            let t1 = 12f64.ln() + self.problem.depth.ln() - lg + ld - 3.0 * lt - v;
            let t2 = 33f64.ln() + ld - lt - v;
            if t1 > t2 {
                lu[TrolleyVelocity] = lu[TrolleyVelocity].max(t1 + (-(t2 - t1).exp_m1()).ln());
            }
        }
        lu.map(|_, &l| {
            if l.is_nan() {
                0.0
            } else {
                (l - FLOOR_MARGIN).exp()
            }
        })
    }

    /// The largest T (found by bisection on ln T) that `FixedHoist::usage_floor` proves
    /// infeasible, or 0.
    pub(super) fn time_floor(&self) -> f64 {
        let over = |t: f64| self.usage_floor(t).iter().any(|(_, &u)| u > 1.0);
        let upper = self.o.search.upper;
        if over(upper) {
            return upper;
        }
        let (mut a, mut b) = (f64::MIN_POSITIVE.ln(), upper.ln());
        if !over(a.exp()) {
            return 0.0;
        }
        for _ in 0..FLOOR_BISECTIONS {
            let m = 0.5 * (a + b);
            if !(m > a && m < b) {
                break;
            }
            if over(m.exp()) {
                a = m;
            } else {
                b = m;
            }
        }
        a.exp()
    }

    /// [`Error::Infeasible`] proved by `FixedHoist::usage_floor` at `search.upper` (some
    /// bound above 1, so every T ≤ upper is infeasible), or at `planner.duration` when
    /// that is set: the reason is the polynomial planner's `UpperBoundInfeasible` (or
    /// `Duration`), and `usage` holds the six lower bounds at that T (the least peak
    /// usage any motion of that duration can have; 0 where no bound applies), not the
    /// usage of a particular plan. The hoist limits are not reported.
    pub(super) fn floor_infeasible(&self, floor: PerQuantity<f64>) -> Error {
        let mut usage = crate::constraints::Usage::default();
        for q in lp::LP_QUANTITIES {
            usage.set(q, Some(floor[q]));
        }
        let reason = match self.o.duration {
            Some(duration) => InfeasibleReason::Duration {
                duration,
                at_fraction: None,
            },
            None => InfeasibleReason::UpperBoundInfeasible {
                upper: self.o.search.upper,
            },
        };
        Error::Infeasible {
            reason,
            usage: Box::new(usage),
        }
    }
}

/// ln(e^a + e^b), for a, b in [−∞, ∞].
fn log_add_exp(a: f64, b: f64) -> f64 {
    let (hi, lo) = if a >= b { (a, b) } else { (b, a) };
    if hi.is_infinite() {
        return hi;
    }
    hi + (lo - hi).exp().ln_1p()
}

/// ln(eˣ − 1) from ln x (x > 0), without overflow or cancellation.
fn ln_expm1(lx: f64) -> f64 {
    let x = lx.exp();
    if x < 1e-8 {
        // ln(1 + x/2 + …) = x/2 + O(x²) (also where x underflows to 0).
        lx + 0.5 * x
    } else if x > 1.0 {
        // eˣ − 1 = eˣ (1 − e⁻ˣ).
        x + (-(-x).exp()).ln_1p()
    } else {
        // eˣ − 1 = x (1 + x/2 + x²/6 + …) with the series in (1, e − 1].
        lx + (x.exp_m1() / x).ln()
    }
}

/// ln(eˣ − 1 − x) from ln x (x > 0), without overflow or cancellation.
fn ln_expm1_minus_x(lx: f64) -> f64 {
    let x = lx.exp();
    if x > 700.0 {
        // (1 + x) e⁻ˣ < 1e-300.
        x
    } else if x > 1.0 {
        // eˣ − 1 − x = eˣ (1 − (1 + x) e⁻ˣ), and (1 + x) e⁻ˣ ≤ 2/e there.
        x + (-(1.0 + x) * (-x).exp()).ln_1p()
    } else {
        // eˣ − 1 − x = x²/2 · Σ_k 2 xᵏ/(k + 2)!, the sum in [1, 2(e − 2)].
        let (mut term, mut sum) = (1.0f64, 1.0f64);
        for k in 1..30 {
            term *= x / (k + 2) as f64;
            sum += term;
            if term < 1e-18 * sum {
                break;
            }
        }
        2.0 * lx - std::f64::consts::LN_2 + sum.ln()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::constraints::{Grid, GridSpec, LimitSet};
    use crate::optimal::plan_optimal;
    use crate::plan::flat_profile_polynomial;
    use crate::problem::Problem;
    use crate::scenario::{Method, Scenario};

    /// `FixedHoist::usage_floor` at T is below the usage `usage` of a motion of duration T
    /// (with 0.1 % for the sampled peaks of the check); returns floor/usage per quantity.
    fn floor_ratios(s: &Scenario, t: f64, usage: &crate::constraints::Usage) -> PerQuantity<f64> {
        let pb = Problem::new(s);
        let p = FixedHoist::new(&pb, &pb.options).unwrap();
        let f = p.usage_floor(t);
        let mut r = PerQuantity::default();
        for q in lp::LP_QUANTITIES {
            let u = usage.get(q);
            assert!(
                f[q] <= u * (1.0 + 1e-3),
                "T = {t}: the bound {} on {} is above the usage {u} of a motion",
                f[q],
                q.name()
            );
            r[q] = f[q] / u;
        }
        r
    }

    /// The necessary bounds hold for actual motions: without obstacles the polynomial
    /// plan has the optimal planner's constant hoist, so it is one of its motions; it is
    /// checked at T from 0.2 s to 200 s on the paper's crane, a long rope, low gravity and a
    /// heavy hook. With obstacles, the optimal plans themselves at T*. And the bounds are
    /// not vacuous: somewhere each is above a tenth of the polynomial's usage, the trolley
    /// velocity bound D/(vmax T) above half.
    #[test]
    fn usage_floor_is_below_the_usage_of_actual_motions() {
        let mut base = Scenario::paper();
        (base.task.obstacle_position, base.task.obstacle_top) = (None, None);
        base.search.grid_points = 8001;
        let mut long = base.clone();
        long.task.depth = 1e3;
        let mut low_g = base.clone();
        low_g.crane.gravity = 0.1;
        let mut hook = base.clone();
        hook.crane.hook_mass = 50.0;
        let mut best = PerQuantity::<f64>::default();
        for s in [base, long, low_g, hook] {
            let grid = Grid::new(flat_profile_polynomial(&s), &GridSpec::from_scenario(&s));
            for i in 0..=50 {
                let t = 0.2 * 1.148_153_6f64.powi(i);
                let r = floor_ratios(&s, t, &grid.check(t).usage);
                for q in lp::LP_QUANTITIES {
                    best[q] = best[q].max(r[q]);
                }
            }
        }
        // Measured: 0.66, 0.55, 0.22, 0.22, 0.26, 0.14.
        let v = best[Quantity::TrolleyVelocity];
        assert!(v > 0.5, "trolley velocity bound / usage at most {v}");
        assert!(
            lp::LP_QUANTITIES.iter().all(|&q| best[q] > 0.1),
            "bound / usage at most {best:?}"
        );
        let mut two = Scenario::paper();
        (two.task.obstacle_position, two.task.obstacle_top) = (None, None);
        (two.task.start, two.task.target, two.task.depth) = (0.0, 2.0, 2.6);
        (two.task.payload_half_height, two.task.clearance) = (0.1, 0.05);
        two.obstacles = vec![
            crate::scenario::Obstacle {
                left: 0.4,
                right: 0.6,
                top: 1.5,
            },
            crate::scenario::Obstacle {
                left: 1.3,
                right: 1.6,
                top: 1.3,
            },
        ];
        for mut s in [Scenario::paper(), two] {
            s.planner.method = Method::Optimal;
            let p = plan_optimal(&s).unwrap();
            let usage = p.certify(&s, 20001);
            floor_ratios(&s, p.transport_time, &usage);
        }
    }

    /// The bounds at a few T in closed form (paper's numbers, no obstacle): trolley
    /// velocity D/(vmax T), trolley acceleration 4D/(amax T²), payload swing 4D/(θ2max g T²),
    /// payload swing rate 24D/(ω2max g T³); and no NaN for extreme numbers.
    #[test]
    fn usage_floor_in_closed_form_and_without_nan() {
        let mut s = Scenario::paper();
        (s.task.obstacle_position, s.task.obstacle_top) = (None, None);
        let pb = Problem::new(&s);
        let p = FixedHoist::new(&pb, &pb.options).unwrap();
        let (d, g) = (1.5, s.crane.gravity);
        let l = |q| LimitSet::from_scenario(&s).required(q);
        use Quantity::*;
        for t in [0.5, 2.0, 5.0, 40.0] {
            let f = p.usage_floor(t);
            for (q, want) in [
                (TrolleyVelocity, d / (l(TrolleyVelocity) * t)),
                (
                    TrolleyAcceleration,
                    4.0 * d / (l(TrolleyAcceleration) * t * t),
                ),
                (PayloadSwing, 4.0 * d / (l(PayloadSwing) * g * t * t)),
                (
                    PayloadSwingRate,
                    24.0 * d / (l(PayloadSwingRate) * g * t * t * t),
                ),
            ] {
                assert!(
                    (f[q] - want).abs() <= 1e-8 * want,
                    "{q}: {} vs {want}",
                    f[q]
                );
            }
        }
        for (start, depth, t) in [
            (f64::MAX, 2.6, 5.0),
            (-f64::MAX, 2.6, 1e300),
            (0.0, f64::MAX, 1e-300),
            (0.0, 0.4 + 1e-15, f64::MAX),
        ] {
            let mut e = s.clone();
            (e.task.start, e.task.target, e.task.depth) = (start, 0.2, depth);
            let pb = Problem::new(&e);
            let p = FixedHoist::new(&pb, &pb.options).unwrap();
            let f = p.usage_floor(t);
            assert!(f.iter().all(|(_, u)| !u.is_nan() && *u >= 0.0), "{f:?}");
            let tf = p.time_floor();
            assert!(!tf.is_nan() && tf >= 0.0, "{tf}");
        }
    }
}
