//! Single-pendulum cranes (`crane.model = "single"`): the payload, a point mass m2, hangs
//! on the hoist rope directly. Exact flatness maps, the dense check over the planner's
//! τ-grid (the plan is [`crate::plan::plan_single`]), and the nonlinear dynamics of the
//! simulator.
//!
//! **Geometry.** y is measured downward; trolley x, rope length l, swing θ:
//! x2 = x + l sin θ, y2 = l cos θ.
//!
//! **Exact flatness maps.** The rope is massless and the payload a point, so the rope
//! force is along the rope: m2 (ẍ2, ÿ2 − g) is parallel to (sin θ, cos θ) with the rope
//! pulling upward. Hence (no linearization; the sign convention of the paper's eq 22)
//!
//! ```text
//! tan θ = ẍ2 / (ÿ2 − g),   x = x2 − y2 tan θ,   l = y2 √(1 + tan²θ) = y2 / cos θ
//! ```
//!
//! Unlike the double pendulum's l1 = y2 − l2 (12), l depends on x2 too. Every derivative
//! is formed by jet arithmetic ([`crate::jet`]: `atan`, `sqrt`). In normalized time τ =
//! t/T the same maps hold with g → gT² ([`crate::constraints`]), and a k-th time
//! derivative is the τ-derivative over Tᵏ.
//!
//! **Dynamics.** q = (x, l, θ): the equations of motion are in [`crate::model::single`]
//! (re-exported here); the simulator integrates them.
//!
//! **Reporting.** A single pendulum fills the double pendulum's [`CraneState`] with
//! θ1 = θ2 = θ and l1 = l, so references, series, metrics and trackers work unchanged
//! (the hook columns repeat the payload's). Its limited quantities are θ, θ̇ (as
//! `payload_swing`, `payload_swing_rate`), the trolley's ẋ, ẍ, x⁽³⁾ and the hoist's l̇,
//! l̈, l⁽³⁾, l; the hook quantities do not exist (their usage is unset, like an unset
//! limit's).

use crate::constraints::{Check, FlatProfile, GridSpec, LimitSet, SINGULAR_MARGIN};
use crate::dynamics::{Loads, Params};
use crate::flatness::{CraneState, ORDER};
use crate::jet::Jet;
pub use crate::model::single::{accelerations, actuator_forces, energy, Solver};
use crate::numeric::{golden_section_max, Interior};
use crate::quantity::{Bound, PerQuantity, Quantity, Usage};

/// Jets of θ, x and l from jets of x2 and y2 (the exact maps of the module docs) with
/// gravity `g` (gT² in normalized time). With x2, y2 exact to order N − 1, the results
/// are exact to order N − 3.
#[inline]
pub fn maps<const N: usize>(x2: &Jet<N>, y2: &Jet<N>, g: f64) -> (Jet<N>, Jet<N>, Jet<N>) {
    let den = y2.derivative().derivative() - g;
    let tan = x2.derivative().derivative() / den;
    let theta = tan.atan();
    let x = *x2 - *y2 * tan;
    let l = *y2 * (tan * tan + 1.0).sqrt();
    (theta, x, l)
}

/// The crane state of a single pendulum from time-domain jets of x2 and y2 (derivatives
/// 0…7): θ1 = θ2 = θ, l1 = l, and the forces fx, fl of the dynamics (module docs)
/// along the motion.
pub fn crane_state(p: &Params, x2: &Jet<ORDER>, y2: &Jet<ORDER>) -> CraneState {
    let (th, x, l) = maps(x2, y2, p.g);
    let t = th.derivatives();
    let xd = x.derivatives();
    let ld = l.derivatives();
    let yd = y2.derivatives();
    let x2d = x2.derivatives();
    let (fx, fl) = Solver::new(p).actuator_forces(
        &crate::dynamics::trig(t[0], t[0]),
        ld[0],
        &[xd[1], ld[1], t[1]],
        &[xd[2], ld[2], t[2]],
        &Loads::default(),
    );
    let theta = [t[0], t[1], t[2]];
    CraneState {
        x: [xd[0], xd[1], xd[2], xd[3]],
        l1: [ld[0], ld[1], ld[2], ld[3]],
        theta1: theta,
        theta2: theta,
        x2: [x2d[0], x2d[1]],
        y2: [yd[0], yd[1]],
        fx,
        fl,
        denominator: yd[2] - p.g,
    }
}

/// The quantities a single pendulum does not have (no hook): their usage is unset.
pub const ABSENT: [Quantity; 2] = [Quantity::HookSwing, Quantity::HookSwingRate];

/// Taylor length of the check's τ-jets: x⁽³⁾ and l⁽³⁾ need x2, y2 to order 5.
const N: usize = 6;

/// Golden-section steps around each sampled local maximum near the peak (the bracket of
/// two grid intervals shrinks by 0.618⁴⁰ ≈ 4e-9, as in the double pendulum's reference
/// check).
const REFINE_STEPS: usize = 40;

/// Sampled local maxima within this fraction of the sampled peak are refined.
const REFINE_BAND: f64 = 1e-3;

/// The maximized value of `q` in τ units from the τ-jets of the maps (θ, x, l) at one
/// point: a magnitude, or −l for the minimum rope length (a minimum is the maximum of
/// its negative); 0 for the quantities a single pendulum does not have ([`ABSENT`]).
/// Read by name, so a new quantity needs its arm here.
#[inline]
fn tau_value(q: Quantity, th: &Jet<N>, x: &Jet<N>, l: &Jet<N>) -> f64 {
    match q {
        Quantity::PayloadSwing => th.0[0].abs(),
        Quantity::PayloadSwingRate => th.0[1].abs(),
        Quantity::TrolleyVelocity => x.0[1].abs(),
        Quantity::TrolleyAcceleration => (2.0 * x.0[2]).abs(),
        Quantity::TrolleyJerk => (6.0 * x.0[3]).abs(),
        Quantity::HoistVelocity => l.0[1].abs(),
        Quantity::HoistAcceleration => (2.0 * l.0[2]).abs(),
        Quantity::HoistJerk => (6.0 * l.0[3]).abs(),
        Quantity::MinRopeLength => -l.0[0],
        Quantity::HookSwing | Quantity::HookSwingRate => 0.0,
    }
}

/// [`tau_value`] of every quantity at one point, from the τ-jets of x2 and y2.
#[inline]
fn tau_values(x: &Jet<N>, y: &Jet<N>, big_g: f64) -> PerQuantity<f64> {
    let (th, xx, l) = maps(x, y, big_g);
    PerQuantity::from_fn(|q| tau_value(q, &th, &xx, &l))
}

/// The dense check of a single pendulum over one flat profile: the τ-jets of x2 and y2
/// at the uniform points of `search.grid_points` plus both sides of every hoist
/// breakpoint, computed once; each [`SingleGrid::check`] runs the exact maps at one T.
#[derive(Debug, Clone)]
pub struct SingleGrid {
    profile: FlatProfile,
    taus: Vec<f64>,
    right_side: Vec<bool>,
    jets: Vec<(Jet<N>, Jet<N>)>,
    g: f64,
    limits: LimitSet,
    /// max Y″ over τ and where (the maps are singular for gT² ≤ max Y″).
    max_ydd: (f64, f64),
}

impl SingleGrid {
    /// The grid of `spec.grid_points` (at least 3) uniform points and the hoist
    /// breakpoints of `profile`.
    pub fn new(profile: FlatProfile, spec: &GridSpec) -> Self {
        let n = spec.grid_points.max(3);
        let mut pts: Vec<(f64, bool)> = (0..n).map(|i| (i as f64 / (n - 1) as f64, true)).collect();
        for b in profile.y2.breakpoints() {
            pts.push((b, false));
            pts.push((b, true));
        }
        // Left side before right side at equal τ; a uniform point equal to a breakpoint
        // is its right side twice (harmless).
        pts.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
        let (taus, right_side): (Vec<f64>, Vec<bool>) = pts.into_iter().unzip();
        let jets: Vec<_> = taus
            .iter()
            .zip(&right_side)
            .map(|(&t, &r)| profile.jets::<N>(t, r))
            .collect();
        let mut max_ydd = (f64::NEG_INFINITY, 0.0);
        let mut at = 0;
        for (i, (_, y)) in jets.iter().enumerate() {
            if 2.0 * y.0[2] > max_ydd.0 {
                max_ydd = (2.0 * y.0[2], taus[i]);
                at = i;
            }
        }
        let (a, b) = (
            taus[at.saturating_sub(1)],
            taus[(at + 1).min(taus.len() - 1)],
        );
        let side = right_side[at];
        golden_section_max(
            a,
            b,
            REFINE_STEPS,
            Interior::Carried,
            |t| 2.0 * profile.y2.jet_side::<3>(t, side).0[2],
            |t, v| {
                if v > max_ydd.0 {
                    max_ydd = (v, t);
                }
            },
        );
        Self {
            profile,
            taus,
            right_side,
            jets,
            g: spec.consts.gravity,
            limits: spec.limits,
            max_ydd,
        }
    }

    /// The flat profile.
    pub fn profile(&self) -> &FlatProfile {
        &self.profile
    }

    /// The dense check at transport time `t`: every limited quantity at every point, each
    /// sampled local maximum within 0.1 % of the sampled peak refined by golden section
    /// on exact evaluations over its two neighbouring intervals.
    pub fn check(&self, t: f64) -> Check {
        let big_g = self.g * t * t;
        let mut peak_fraction = PerQuantity::<f64>::default();
        if self.max_ydd.0 >= big_g * (1.0 - SINGULAR_MARGIN) {
            let peaks = PerQuantity::from_fn(|q| match q.spec().bound {
                Bound::Magnitude => f64::INFINITY,
                Bound::Minimum => 0.0,
            });
            return Check {
                transport_time: t,
                usage: self.usage(&peaks, t),
                peak_fraction,
                singular_at: Some(self.max_ydd.1),
                refinements: 0,
            };
        }
        let active: Vec<Quantity> = Quantity::ALL
            .into_iter()
            .filter(|&q| !ABSENT.contains(&q) && self.limits.get(q).is_some())
            .collect();
        let vals: Vec<PerQuantity<f64>> = self
            .jets
            .iter()
            .map(|(x, y)| tau_values(x, y, big_g))
            .collect();
        let n = vals.len();
        let mut peaks = PerQuantity::<f64>::default();
        let mut refinements = 0;
        for &q in &active {
            let (mut best, mut best_tau) = (f64::NEG_INFINITY, 0.0);
            for i in 0..n {
                if vals[i][q] > best {
                    (best, best_tau) = (vals[i][q], self.taus[i]);
                }
            }
            let band = best - REFINE_BAND * best.abs();
            for i in 1..n.saturating_sub(1) {
                let v = vals[i][q];
                if v < band || v < vals[i - 1][q] || v < vals[i + 1][q] {
                    continue;
                }
                let side = self.right_side[i];
                golden_section_max(
                    self.taus[i - 1],
                    self.taus[i + 1],
                    REFINE_STEPS,
                    Interior::Carried,
                    |tau| {
                        refinements += 1;
                        let (x, y) = self.profile.jets::<N>(tau, side);
                        tau_values(&x, &y, big_g)[q]
                    },
                    |tau, v| {
                        if v > best {
                            (best, best_tau) = (v, tau);
                        }
                    },
                );
            }
            peaks[q] = match q.spec().bound {
                Bound::Magnitude => best,
                Bound::Minimum => -best,
            };
            peak_fraction[q] = best_tau;
        }
        Check {
            transport_time: t,
            usage: self.usage(&peaks, t),
            peak_fraction,
            singular_at: None,
            refinements,
        }
    }

    /// The usage of τ-peaks at T, with the hook quantities unset ([`ABSENT`]).
    fn usage(&self, peaks: &PerQuantity<f64>, t: f64) -> Usage {
        let mut u = self.limits.usage(peaks, t);
        for q in ABSENT {
            u.set(q, None);
        }
        u
    }
}
