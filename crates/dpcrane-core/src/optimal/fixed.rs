//! The fixed-hoist planner's state on a [`Problem`]: what does not depend on T or the
//! crossing parameter σ (the basis, the LP grid, the hoist shape constants), what the
//! rounds learn (hints, hull bounds, corridor margins), the σ parametrization of the
//! obstacle-edge crossing times, the hoist profile of a σ and the linear program of a
//! (σ, LP grid).

use crate::basis::bspline::{BSplineBasis, BasisJets};
use crate::basis::Smoothstep;
use crate::error::Result;
use crate::hoist::HoistProfile;
use crate::numeric::{golden_section_max, Interior};
use crate::plan::X2_ORDER;
use crate::problem::{PlanOptions, Problem};
use crate::quantity::{PerQuantity, Quantity};
use crate::scenario::OptimalOptions;

use super::lp::{self, Crossing, LpSetup};

/// The fixed-hoist planner on one problem and options: everything that does not depend
/// on τs or T, and what its rounds have learnt.
pub(super) struct FixedHoist<'a> {
    /// The problem (limits, constants, spans, travel).
    pub(super) problem: &'a Problem<'a>,
    /// The options planned with.
    pub(super) o: &'a PlanOptions,
    /// `o.optimal`.
    pub(super) opts: &'a OptimalOptions,
    pub(super) basis: BSplineBasis,
    /// The order-15 smoothstep, whose inverse is the reference crossing map r.
    pub(super) reference: Smoothstep,
    /// max |s″| of the hoist pieces' smoothstep s: a move's max Y″ (the singularity) is
    /// |Δy| s″max/w².
    pub(super) hoist_ydd_shape: f64,
    /// max |s⁽ᵏ⁾| of the hoist pieces' smoothstep for every hoist quantity whose limit
    /// bounds T ([`Quantity::time_bounding_hoist`]) and is set, k its time power; 0 for
    /// every other quantity.
    pub(super) hoist_shape: PerQuantity<f64>,
    pub(super) dir: f64,
    pub(super) lp_taus: Vec<f64>,
    /// Basis jets at the uniform LP grid points (the same for every setup).
    pub(super) lp_basis: Vec<(f64, BasisJets<7>)>,
    /// Clarabel solves so far.
    pub(super) solves: usize,
    /// Near-binding rows of earlier LP optima by crossing parameter σ (the nearest σ's
    /// rows seed the next row generation).
    pub(super) hints: Vec<(f64, lp::Hint)>,
    /// The first LP solve that failed numerically, if any: its T and clarabel's story.
    pub(super) failure: Option<(f64, String)>,
    /// Convex-hull bounds on the coefficients (below by xi, above by xd), switched on
    /// when certification finds x2 past a rest position ([`LpSetup::with_hull`]).
    pub(super) hull: [bool; 2],
    /// (τ, m): LP points whose corridor rows are tightened by m metres, because x2 was
    /// found past the corridor there although the point was in the LP (clarabel meets
    /// its rows to its feasibility tolerance, ~1e-8 of the travel, and certification
    /// allows 1e-9 m).
    pub(super) corridor_margins: Vec<(f64, f64)>,
    /// max |Y″| (τ units) over the hoist profiles of every σ in [`tau_min`, `tau_max`]
    /// (0 without obstacles): see `FixedHoist::usage_floor`.
    ///
    /// [`tau_min`]: crate::scenario::OptimalOptions::tau_min
    /// [`tau_max`]: crate::scenario::OptimalOptions::tau_max
    pub(super) ydd_bound: f64,
}

impl<'a> FixedHoist<'a> {
    pub(super) fn new(problem: &'a Problem<'a>, o: &'a PlanOptions) -> Result<Self> {
        let opts = &o.optimal;
        let basis = BSplineBasis::uniform(opts.degree, opts.coefficients)?;
        let m = opts.lp_grid_points;
        let limits = problem.limits;
        let hoist_smoothstep = Smoothstep::with_order(opts.hoist_order);
        let lp_basis = (0..m)
            .map(|i| {
                let tau = i as f64 / (m - 1) as f64;
                (tau, basis.jets::<7>(tau))
            })
            .collect();
        let mut p = Self {
            problem,
            o,
            opts,
            basis,
            reference: Smoothstep::with_order(X2_ORDER),
            hoist_ydd_shape: smoothstep_extremum(&hoist_smoothstep, 2),
            hoist_shape: PerQuantity::from_fn(|q| match limits.get(q) {
                Some(_) if q.spec().bounds_time() => {
                    smoothstep_extremum(&hoist_smoothstep, q.spec().time_power as usize)
                }
                _ => 0.0,
            }),
            dir: if problem.target >= problem.start {
                1.0
            } else {
                -1.0
            },
            lp_taus: (0..m).map(|i| i as f64 / (m - 1) as f64).collect(),
            lp_basis,
            solves: 0,
            hints: Vec::new(),
            failure: None,
            hull: [false; 2],
            corridor_margins: Vec::new(),
            ydd_bound: 0.0,
        };
        // Every breakpoint of the hoist profile is τ(σ, x) for a fixed x, linear in σ (see
        // `tau_of`), so every move's width is linear in σ and its |Y″| ∝ 1/width² is convex
        // in σ: the largest over [tau_min, tau_max] is at an end.
        if !p.problem.spans.is_empty() {
            p.ydd_bound = p
                .hoist_extrema(opts.tau_min)
                .max_ydd
                .max(p.hoist_extrema(opts.tau_max).max_ydd);
        }
        Ok(p)
    }

    /// Doubles the uniform LP grid (m → 2m − 1 points, the old ones kept).
    pub(super) fn densify(&mut self) {
        let m = 2 * self.lp_taus.len() - 1;
        self.lp_taus = (0..m).map(|i| i as f64 / (m - 1) as f64).collect();
        self.lp_basis = self
            .lp_taus
            .iter()
            .map(|&tau| (tau, self.basis.jets::<7>(tau)))
            .collect();
    }

    /// Reference crossing fraction r(x) of the paper's polynomial.
    pub(super) fn r(&self, x: f64) -> f64 {
        let p = self.problem;
        self.reference.inverse((x - p.start) / (p.target - p.start))
    }

    /// The crossing parameter of the paper's polynomial: σ0 = r(first entry).
    pub(super) fn sigma0(&self) -> f64 {
        let s0 = self
            .problem
            .spans
            .first()
            .map_or(0.5, |sp| self.r(sp.entry));
        s0.clamp(self.opts.tau_min, self.opts.tau_max)
    }

    /// τ at which x2 is planned to pass x, for the crossing parameter σ.
    pub(super) fn tau_of(&self, sigma: f64, x: f64) -> f64 {
        let Some(first) = self.problem.spans.first() else {
            return self.r(x);
        };
        let r1 = self.r(first.entry);
        let r = self.r(x);
        if r <= r1 {
            sigma * r / r1
        } else {
            sigma + (1.0 - sigma) * (r - r1) / (1.0 - r1)
        }
    }

    pub(super) fn hoist(&self, sigma: f64) -> HoistProfile {
        if self.problem.spans.is_empty() {
            HoistProfile::constant(self.problem.depth)
        } else {
            HoistProfile::through(
                self.problem.depth,
                &self.problem.spans,
                |x| self.tau_of(sigma, x),
                self.opts.hoist_order,
            )
        }
    }

    /// (τ_entry, dir·entry, τ_exit, dir·exit) of every span.
    pub(super) fn edges(&self, sigma: f64) -> Vec<(f64, f64, f64, f64)> {
        self.problem
            .spans
            .iter()
            .map(|sp| {
                (
                    self.tau_of(sigma, sp.entry),
                    self.dir * sp.entry,
                    self.tau_of(sigma, sp.exit),
                    self.dir * sp.exit,
                )
            })
            .collect()
    }

    /// The obstacle-edge equalities for σ, in the order the LP numbers them.
    pub(super) fn crossings(&self, sigma: f64) -> Vec<Crossing> {
        let mut crossings = Vec::new();
        for sp in &self.problem.spans {
            let ta = self.tau_of(sigma, sp.entry);
            let tb = self.tau_of(sigma, sp.exit);
            crossings.push(Crossing {
                tau: ta,
                x: sp.entry,
            });
            if tb != ta {
                crossings.push(Crossing {
                    tau: tb,
                    x: sp.exit,
                });
            }
        }
        crossings
    }

    pub(super) fn setup(&self, sigma: f64, extras: &[f64]) -> LpSetup {
        let y2 = self.hoist(sigma);
        let edges = self.edges(sigma);
        let crossings = self.crossings(sigma);
        // The payload stays between start and target (no overshoot), and off every
        // obstacle's x-range while the hoist is not at that obstacle's level.
        let (start, target) = (
            self.dir * self.problem.start,
            self.dir * self.problem.target,
        );
        let corridor = |tau: f64| {
            let mut upper = target;
            let mut lower = start;
            for &(ta, ea, tb, eb) in &edges {
                if tau < ta {
                    upper = upper.min(ea);
                }
                if tau > tb {
                    lower = lower.max(eb);
                }
            }
            if let Some(&(_, m)) = self
                .corridor_margins
                .iter()
                .find(|(t, _)| (t - tau).abs() <= lp::SAME_TAU)
            {
                (upper, lower) = (upper - m, lower + m);
            }
            (Some(upper), Some(lower))
        };
        let mut taus = self.lp_taus.clone();
        taus.extend_from_slice(extras);
        let p = self.problem;
        LpSetup::new(
            self.basis.clone(),
            &taus,
            &self.lp_basis,
            &y2,
            p.start,
            p.target,
            crossings,
            corridor,
            self.problem.consts(),
            self.problem.limits,
        )
        .with_hull(self.hull[0], self.hull[1])
    }

    /// Exact extrema of the hoist profile of σ in τ. Each move between breakpoints a < b
    /// is y_a + Δy s((τ − a)/w) with w = b − a, so its k-th derivative peaks at
    /// |Δy| s⁽ᵏ⁾max/wᵏ (s″ is antisymmetric about ½, so the largest positive Y″ is
    /// |Δy| s″max/w² too); wᵏ is [`QuantitySpec::time_scale`] of w, the products T's
    /// power is.
    ///
    /// [`QuantitySpec::time_scale`]: crate::quantity::QuantitySpec::time_scale
    pub(super) fn hoist_extrema(&self, sigma: f64) -> HoistExtrema {
        let mut e = HoistExtrema {
            max_ydd: 0.0,
            peaks: PerQuantity::default(),
        };
        if self.problem.spans.is_empty() {
            return e;
        }
        let y2 = self.hoist(sigma);
        let mut knots = vec![0.0];
        knots.extend(y2.breakpoints());
        knots.push(1.0);
        for w in knots.windows(2) {
            let (a, b) = (w[0], w[1]);
            let ya: crate::jet::Jet<1> = y2.jet_side(a, true);
            let yb: crate::jet::Jet<1> = y2.jet_side(b, false);
            let dy = (yb.0[0] - ya.0[0]).abs();
            if dy > 0.0 && b > a {
                for q in Quantity::time_bounding_hoist() {
                    let width = q.spec().time_scale(b - a);
                    e.peaks[q] = e.peaks[q].max(dy * self.hoist_shape[q] / width);
                }
                e.max_ydd = e
                    .max_ydd
                    .max(dy * self.hoist_ydd_shape / ((b - a) * (b - a)));
            }
        }
        e
    }

    /// Lower bound on T from the hoist alone: the singularity (ÿ2 < g) and the optional
    /// hoist limits that bound T ([`Quantity::time_bounding_hoist`]), which do not depend
    /// on x2: a τ-peak p keeps the limit L for T ≥ the k-th root of p/L
    /// ([`QuantitySpec::time_root`]).
    ///
    /// [`QuantitySpec::time_root`]: crate::quantity::QuantitySpec::time_root
    pub(super) fn hoist_bound(&self, sigma: f64) -> f64 {
        let e = self.hoist_extrema(sigma);
        let mut lo = (e.max_ydd / self.problem.consts().gravity).sqrt();
        for q in Quantity::time_bounding_hoist() {
            if let Some(limit) = self.problem.limits.get(q) {
                lo = lo.max(q.spec().time_root(e.peaks[q] / limit));
            }
        }
        lo
    }
}

/// Exact extrema of one σ's hoist profile in τ units ([`FixedHoist::hoist_extrema`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct HoistExtrema {
    /// max Y″ (the singularity: the maps need gT² > max Y″), also max |Y″|.
    pub(super) max_ydd: f64,
    /// The τ-peak of every hoist quantity whose limit bounds T and is set (max |Y′|,
    /// max |Y″|, max |Y‴|; see [`FixedHoist::hoist_shape`]), 0 elsewhere.
    pub(super) peaks: PerQuantity<f64>,
}

/// Uniform samples of [0, 1] in which [`smoothstep_extremum`] first looks for the largest
/// |s⁽ᵏ⁾|: for every smoothstep order the planner accepts and k ≤ 3 they are polynomials
/// with fewer than 30 local extrema on [0, 1], so 4000 samples put the global one in the
/// bracket of its best sample.
pub const EXTREMA_SAMPLES: usize = 4000;

/// Golden-section steps of [`smoothstep_extremum`]: 0.618⁸⁰ ≈ 2e-17, so 80 take the
/// bracket of two sample intervals (5e-4) below the spacing of doubles near 1.
pub const GOLDEN_STEPS: usize = 80;

/// max |s⁽ᵏ⁾| of a smoothstep on [0, 1] (k ≥ 1): dense samples, then golden section
/// around the best sample (to rounding).
pub(super) fn smoothstep_extremum(s: &Smoothstep, k: usize) -> f64 {
    let f = |t: f64| s.derivative(k, t).abs();
    let n = EXTREMA_SAMPLES;
    let (mut bi, mut bv) = (0, 0.0);
    for i in 0..=n {
        let v = f(i as f64 / n as f64);
        if v > bv {
            bi = i;
            bv = v;
        }
    }
    let (a, b) = (
        (bi as f64 - 1.0).max(0.0) / n as f64,
        (bi as f64 + 1.0).min(n as f64) / n as f64,
    );
    golden_section_max(a, b, GOLDEN_STEPS, Interior::Recomputed, f, |_, v| {
        bv = bv.max(v)
    });
    bv
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;

    /// The floor on T from the hoist limits (each τ-peak's k-th root over its limit) is
    /// where their usage (τ-peak over Tᵏ times the limit) reaches 1, for each limit that
    /// bounds T alone and for all of them together: both read the power of T from the
    /// table.
    #[test]
    fn hoist_bound_is_where_hoist_usage_reaches_one() {
        let mut s = Scenario::paper();
        s.planner.hoist_order = 15;
        let limits = [
            (Quantity::HoistVelocity, 0.3),
            (Quantity::HoistAcceleration, 0.1),
            (Quantity::HoistJerk, 0.05),
        ];
        for set in [vec![0], vec![1], vec![2], vec![0, 1, 2]] {
            let mut s = s.clone();
            for &i in &set {
                let (q, v) = limits[i];
                match q {
                    Quantity::HoistVelocity => s.limits.hoist_velocity = Some(v),
                    Quantity::HoistAcceleration => s.limits.hoist_acceleration = Some(v),
                    _ => s.limits.hoist_jerk = Some(v),
                }
            }
            let pb = Problem::new(&s);
            let p = FixedHoist::new(&pb, &pb.options).unwrap();
            for sigma in [0.3, p.sigma0(), 0.6] {
                let t = p.hoist_bound(sigma);
                let singular = (p.hoist_extrema(sigma).max_ydd / p.problem.consts().gravity).sqrt();
                assert!(t > 1.01 * singular, "{set:?}: a hoist limit binds");
                let u = p.hoist_usage(sigma, t);
                assert!(
                    (u - 1.0).abs() <= 1e-12,
                    "{set:?} σ = {sigma}: usage {u} at the floor"
                );
                assert!(p.hoist_usage(sigma, 1.01 * t) < 1.0);
            }
        }
    }
}
