//! The planning problem: everything that does not depend on T or the crossing
//! parameter σ, the σ parametrization of the obstacle-edge crossing times, the hoist
//! profile of a σ and the linear program of a (σ, LP grid).

use crate::basis::bspline::{BSplineBasis, BasisJets};
use crate::basis::Smoothstep;
use crate::constraints::LimitSet;
use crate::error::Result;
use crate::hoist::HoistProfile;
use crate::numeric::{golden_section_max, Interior};
use crate::obstacle::ObstacleSpan;
use crate::plan::X2_ORDER;
use crate::scenario::{OptimalOptions, Scenario};

use super::lp::{self, Crossing, LpSetup, MapConstants};

/// Everything of one planning problem that does not depend on τs or T.
pub(super) struct Problem<'a> {
    pub(super) s: &'a Scenario,
    pub(super) opts: &'a OptimalOptions,
    pub(super) basis: BSplineBasis,
    pub(super) spans: Vec<ObstacleSpan>,
    /// The order-15 smoothstep, whose inverse is the reference crossing map r.
    pub(super) reference: Smoothstep,
    /// max |s′|, max |s″| and (with a hoist jerk limit, else 0) max |s‴| of the hoist
    /// pieces' smoothstep.
    pub(super) hoist_shape: (f64, f64, f64),
    pub(super) dir: f64,
    pub(super) consts: MapConstants,
    pub(super) limits: LimitSet,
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
    /// |xd − xi|, m.
    pub(super) distance: f64,
    /// max |Y″| (τ units) over the hoist profiles of every σ in [`tau_min`, `tau_max`]
    /// (0 without obstacles): see `Problem::usage_floor`.
    ///
    /// [`tau_min`]: crate::scenario::OptimalOptions::tau_min
    /// [`tau_max`]: crate::scenario::OptimalOptions::tau_max
    pub(super) ydd_bound: f64,
}

impl<'a> Problem<'a> {
    pub(super) fn new(s: &'a Scenario) -> Result<Self> {
        let opts = &s.planner.optimal;
        let basis = BSplineBasis::uniform(opts.degree, opts.coefficients)?;
        let c = &s.crane;
        let m = opts.lp_grid_points;
        let lp_basis = (0..m)
            .map(|i| {
                let tau = i as f64 / (m - 1) as f64;
                (tau, basis.jets::<7>(tau))
            })
            .collect();
        let mut p = Self {
            s,
            opts,
            basis,
            spans: s.obstacle_spans(),
            reference: Smoothstep::with_order(X2_ORDER),
            hoist_shape: smoothstep_extrema(
                &Smoothstep::with_order(opts.hoist_order),
                s.limits.hoist_jerk.is_some(),
            ),
            dir: if s.task.target >= s.task.start {
                1.0
            } else {
                -1.0
            },
            consts: MapConstants {
                hook_ratio: c.hook_mass * c.sling_length / (c.hook_mass + c.payload_mass),
                sling_length: c.sling_length,
                gravity: c.gravity,
            },
            limits: LimitSet::from_scenario(s),
            lp_taus: (0..m).map(|i| i as f64 / (m - 1) as f64).collect(),
            lp_basis,
            solves: 0,
            hints: Vec::new(),
            failure: None,
            hull: [false; 2],
            corridor_margins: Vec::new(),
            distance: (s.task.target - s.task.start).abs(),
            ydd_bound: 0.0,
        };
        // Every breakpoint of the hoist profile is τ(σ, x) for a fixed x, linear in σ (see
        // `tau_of`), so every move's width is linear in σ and its |Y″| ∝ 1/width² is convex
        // in σ: the largest over [tau_min, tau_max] is at an end.
        if !p.spans.is_empty() {
            p.ydd_bound = p
                .hoist_extrema(opts.tau_min)
                .2
                .max(p.hoist_extrema(opts.tau_max).2);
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
        let t = &self.s.task;
        self.reference.inverse((x - t.start) / (t.target - t.start))
    }

    /// The crossing parameter of the paper's polynomial: σ0 = r(first entry).
    pub(super) fn sigma0(&self) -> f64 {
        let s0 = self.spans.first().map_or(0.5, |sp| self.r(sp.entry));
        s0.clamp(self.opts.tau_min, self.opts.tau_max)
    }

    /// τ at which x2 is planned to pass x, for the crossing parameter σ.
    pub(super) fn tau_of(&self, sigma: f64, x: f64) -> f64 {
        let Some(first) = self.spans.first() else {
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
        if self.spans.is_empty() {
            HoistProfile::constant(self.s.task.depth)
        } else {
            HoistProfile::through(
                self.s.task.depth,
                &self.spans,
                |x| self.tau_of(sigma, x),
                self.opts.hoist_order,
            )
        }
    }

    /// (τ_entry, dir·entry, τ_exit, dir·exit) of every span.
    pub(super) fn edges(&self, sigma: f64) -> Vec<(f64, f64, f64, f64)> {
        self.spans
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
        for sp in &self.spans {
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
        let (start, target) = (self.dir * self.s.task.start, self.dir * self.s.task.target);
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
        let t = &self.s.task;
        LpSetup::new(
            self.basis.clone(),
            &taus,
            &self.lp_basis,
            &y2,
            t.start,
            t.target,
            crossings,
            corridor,
            self.consts,
            self.limits,
        )
        .with_hull(self.hull[0], self.hull[1])
    }

    /// Exact extrema of the hoist profile of σ in τ: (max Y″, max |Y′|, max |Y″|,
    /// max |Y‴|). Each move between breakpoints a < b is y_a + Δy s((τ − a)/w) with
    /// w = b − a, so its extrema are |Δy| s′max/w, |Δy| s″max/w² (s″ is antisymmetric
    /// about ½, so the largest positive Y″ is |Δy| s″max/w² too) and |Δy| s‴max/w³ (0
    /// without a hoist jerk limit, see [`Problem::hoist_shape`]).
    pub(super) fn hoist_extrema(&self, sigma: f64) -> (f64, f64, f64, f64) {
        if self.spans.is_empty() {
            return (0.0, 0.0, 0.0, 0.0);
        }
        let y2 = self.hoist(sigma);
        let mut knots = vec![0.0];
        knots.extend(y2.breakpoints());
        knots.push(1.0);
        let (s1, s2, s3) = self.hoist_shape;
        let (mut yd, mut ydd, mut yddd) = (0.0f64, 0.0f64, 0.0f64);
        for w in knots.windows(2) {
            let (a, b) = (w[0], w[1]);
            let ya: crate::jet::Jet<1> = y2.jet_side(a, true);
            let yb: crate::jet::Jet<1> = y2.jet_side(b, false);
            let dy = (yb.0[0] - ya.0[0]).abs();
            if dy > 0.0 && b > a {
                yd = yd.max(dy * s1 / (b - a));
                ydd = ydd.max(dy * s2 / ((b - a) * (b - a)));
                yddd = yddd.max(dy * s3 / ((b - a) * (b - a) * (b - a)));
            }
        }
        (ydd, yd, ydd, yddd)
    }

    /// Lower bound on T from the hoist alone: the singularity (ÿ2 < g) and the optional
    /// hoist speed/acceleration/jerk limits, which do not depend on x2.
    pub(super) fn hoist_bound(&self, sigma: f64) -> f64 {
        let (max_ydd, max_yd, max_abs_ydd, max_yddd) = self.hoist_extrema(sigma);
        let mut lo = (max_ydd / self.consts.gravity).sqrt();
        if let Some(v) = self.s.limits.hoist_velocity {
            lo = lo.max(max_yd / v);
        }
        if let Some(a) = self.s.limits.hoist_acceleration {
            lo = lo.max((max_abs_ydd / a).sqrt());
        }
        if let Some(j) = self.s.limits.hoist_jerk {
            lo = lo.max((max_yddd / j).cbrt());
        }
        lo
    }
}

/// Uniform samples of [0, 1] in which [`smoothstep_extrema`] first looks for the largest
/// |s′| and |s″|: for every smoothstep order the planner accepts they are polynomials with
/// fewer than 30 local extrema on [0, 1], so 4000 samples put the global one in the
/// bracket of its best sample.
pub const EXTREMA_SAMPLES: usize = 4000;

/// Golden-section steps of [`smoothstep_extrema`]: 0.618⁸⁰ ≈ 2e-17, so 80 take the
/// bracket of two sample intervals (5e-4) below the spacing of doubles near 1.
pub const GOLDEN_STEPS: usize = 80;

/// max |s′|, max |s″| and (when `jerk`, else 0) max |s‴| of a smoothstep on [0, 1]:
/// dense samples, then golden section around the best sample (to rounding).
pub(super) fn smoothstep_extrema(s: &Smoothstep, jerk: bool) -> (f64, f64, f64) {
    let mut out = [0.0f64; 3];
    let orders = if jerk { 3 } else { 2 };
    for (k, o) in out.iter_mut().enumerate().take(orders) {
        let f = |t: f64| s.derivative(k + 1, t).abs();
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
        *o = bv;
    }
    (out[0], out[1], out[2])
}
