//! The optimal planner: free-form x2 (a clamped B-spline) chosen by linear programming.
//!
//! For a fixed T, crossing fraction τs = ts/T and hoist profile y2, every constrained
//! quantity is linear in the B-spline coefficients c of x2 (see [`lp`]), so
//!
//! u*(T, τs) = min_c max_{i,q} |q(τ_i; c, T)| / L_q(T)   s.t. (33), x2(τs T) = xb, corridor
//!
//! is a linear program, T*(τs) = min { T : u*(T, τs) ≤ 1 }, and the plan is
//! T* = min_τs T*(τs). y2 is the hoist profile of eq (44) with pieces of order
//! `planner.optimal.hoist_order` (15 by default: y2 is C7, so the maps are continuous at ts).
//!
//! **Searches.** u*(T) falls roughly like a power of T (velocity limits like 1/T, the
//! others faster), so T is searched by secant steps on log u* against log T. τs enters
//! through y2 nonlinearly; T*(τs) is unimodal with a sharp (nearly V-shaped) minimum —
//! on each side one of the two hoist moves is too fast — and argmin_τs u*(T, τs) barely
//! moves with T. So the planner
//!
//! 1. finds T0 with u*(T0, τ0) within 1 % of 1 at the polynomial's crossing fraction τ0;
//! 2. minimizes u*(T0, τs) over τs ∈ [`tau_min`, `tau_max`] from τ0, using the LP value
//!    and its slope du*/dτs from the LP's dual values (envelope theorem, no extra
//!    solve): bracket the sign change of the slope, then intersect the tangents at the
//!    bracket ends (exact for a V), with bisection as the safeguard, to `tau_tolerance`;
//!    where the optional hoist limits bind harder, their usage is minimized instead;
//! 3. finds T with u*(T, τs*) within 0.1 % of 1, repeating 2–3 in a narrow bracket when
//!    T moved by more than 2 %;
//! 4. certifies (below), and brackets T* to δ = `search.tolerance` with the invariant of
//!    Algorithm 1: the returned T* is feasible and T* − δ is not (on the final LP).
//!
//! For several obstacle spans the edge crossing times come from one parameter σ, the τ of
//! the first edge: τ(x) = σ r(x)/r(e₁) before the first edge and
//! σ + (1 − σ)(r(x) − r(e₁))/(1 − r(e₁)) after it, with r the crossing map of the paper's
//! order-15 polynomial; for the paper's single wall σ = τs.
//!
//! **Certification.** The LP only sees its grid; between grid points its optimum
//! overshoots (≈ 2 % for 121 points on the paper's scenario). Each candidate is checked on
//! a grid `certification_factor` times denser (containing the uniform LP grid), where
//! every local peak of every quantity is located exactly (successive parabolic
//! interpolation). Peaks above 1 + [`REFINE_THRESHOLD`] (0.5 %) are added to the LP grid;
//! a quantity with smaller excesses gets its limit scaled by 1/ρ_q, ρ_q = dense peak / LP
//! grid peak, so that the LP optimum at usage 1 is ≤ 1 densely; a quantity whose dense
//! peak the LP grid does not see (not active on the grid, or the last scaling did not at
//! least halve its excess) gets its peaks added instead. Once no large excess is
//! left, T* is bracketed to δ and checked again, now also by the crate's dense checker
//! [`crate::constraints::Grid::check`] (which covers the hoist limits); the plan is the
//! first bracketed T* with every usage ≤ 1 + [`CERT_TOLERANCE`] on the certification
//! grid. More rows and smaller limit factors only raise u*, so an infeasible end stays
//! infeasible across rounds. If `max_refinements` rounds do not certify a plan, the
//! planner fails with [`Error::Solver`]. `usage` of the plan is the dense checker's.
//!
//! `feasibility_checks` of the plan counts clarabel LP solves (one (T, τs) feasibility
//! test may take several, see the row generation of [`lp::LpSetup::solve`]); the dense
//! certification checks are not counted. An LP that clarabel cannot finish (also with
//! iterative refinement) counts as an infeasible T; if no plan results, the error is an
//! [`Error::Solver`] that quotes the failure instead of [`Error::Infeasible`].
//!
//! ```
//! use dpcrane_core::{optimal::CERT_TOLERANCE, plan, scenario::Method, Scenario};
//!
//! let mut s = Scenario::paper();
//! s.planner.method = Method::Optimal;
//! let p = plan(&s).unwrap();
//! assert!(p.transport_time < 5.8); // the polynomial method needs 8.89 s here
//! assert!(p.usage.max() <= 1.0 + CERT_TOLERANCE);
//! ```
//!
//! [`tau_min`]: crate::scenario::OptimalOptions::tau_min
//! [`tau_max`]: crate::scenario::OptimalOptions::tau_max
//! [`tau_tolerance`]: crate::scenario::OptimalOptions::tau_tolerance

pub mod lp;

use crate::basis::bspline::BSplineBasis;
use crate::basis::Smoothstep;
use crate::constraints::{Check, ConstraintKind, FlatProfile, Grid, LimitSet, X2Profile};
use crate::dynamics::Params;
use crate::error::{Error, InfeasibleReason, Result};
use crate::hoist::{obstacle_spans, HoistProfile, ObstacleSpan};
use crate::plan::{crossings_of, Plan, X2_ORDER};
use crate::scenario::{Method, OptimalOptions, Scenario};

use lp::{Crossing, LpOutcome, LpSetup, LpSolution, MapConstants};

/// Usage above 1 that certification tolerates: 1e-6 (relative), the order of the LP's
/// feasibility tolerance and of the exact peak location.
pub const CERT_TOLERANCE: f64 = 1e-6;

/// A quantity's limit factor is set to (1 − TARGET_MARGIN)/excess when certification
/// finds it exceeded by less than [`REFINE_THRESHOLD`]: 1e-5, so one correction suffices.
pub const TARGET_MARGIN: f64 = 1e-5;

/// Certification peaks above 1 + this are added to the LP grid (0.5 %); smaller ones are
/// removed by lowering the LP's target usage.
pub const REFINE_THRESHOLD: f64 = 5e-3;

/// Everything of one planning problem that does not depend on τs or T.
struct Problem<'a> {
    s: &'a Scenario,
    opts: &'a OptimalOptions,
    basis: BSplineBasis,
    spans: Vec<ObstacleSpan>,
    /// The order-15 smoothstep, whose inverse is the reference crossing map r.
    reference: Smoothstep,
    /// max |s′| and max |s″| of the hoist pieces' smoothstep.
    hoist_shape: (f64, f64),
    dir: f64,
    consts: MapConstants,
    limits: LimitSet,
    lp_taus: Vec<f64>,
    /// Basis jets at the uniform LP grid points (the same for every setup).
    lp_basis: Vec<(f64, crate::basis::bspline::BasisJets<7>)>,
    /// Clarabel solves so far.
    solves: usize,
    /// Near-binding rows of earlier LP optima by crossing parameter σ (the nearest σ's
    /// rows seed the next row generation).
    hints: Vec<(f64, lp::Hint)>,
    /// The first LP solve that failed numerically, if any.
    failure: Option<String>,
}

/// Result of the time search at one τs.
#[derive(Debug, Clone)]
struct TimeOutcome {
    /// Feasible end, s.
    hi: f64,
    /// Infeasible end, s.
    lo: f64,
    /// LP optimum at `hi`.
    solution: LpSolution,
}

impl<'a> Problem<'a> {
    fn new(s: &'a Scenario) -> Result<Self> {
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
        Ok(Self {
            s,
            opts,
            basis,
            spans: obstacle_spans(s),
            reference: Smoothstep::with_order(X2_ORDER),
            hoist_shape: smoothstep_extrema(&Smoothstep::with_order(opts.hoist_order)),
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
        })
    }

    /// Reference crossing fraction r(x) of the paper's polynomial.
    fn r(&self, x: f64) -> f64 {
        let t = &self.s.task;
        self.reference.inverse((x - t.start) / (t.target - t.start))
    }

    /// The crossing parameter of the paper's polynomial: σ0 = r(first entry).
    fn sigma0(&self) -> f64 {
        let s0 = self.spans.first().map_or(0.5, |sp| self.r(sp.entry));
        s0.clamp(self.opts.tau_min, self.opts.tau_max)
    }

    /// τ at which x2 is planned to pass x, for the crossing parameter σ.
    fn tau_of(&self, sigma: f64, x: f64) -> f64 {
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

    fn hoist(&self, sigma: f64) -> HoistProfile {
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
    fn edges(&self, sigma: f64) -> Vec<(f64, f64, f64, f64)> {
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
    fn crossings(&self, sigma: f64) -> Vec<Crossing> {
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

    fn setup(&self, sigma: f64, extras: &[f64]) -> LpSetup {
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
    }

    /// Exact extrema of the hoist profile of σ in τ: (max Y″, max |Y′|, max |Y″|). Each
    /// move between breakpoints a < b is y_a + Δy s((τ − a)/w) with w = b − a, so its
    /// extrema are |Δy| s′max/w and |Δy| s″max/w² (s″ is antisymmetric about ½, so the
    /// largest positive Y″ is |Δy| s″max/w² too).
    fn hoist_extrema(&self, sigma: f64) -> (f64, f64, f64) {
        if self.spans.is_empty() {
            return (0.0, 0.0, 0.0);
        }
        let y2 = self.hoist(sigma);
        let mut knots = vec![0.0];
        knots.extend(y2.breakpoints());
        knots.push(1.0);
        let (s1, s2) = self.hoist_shape;
        let (mut yd, mut ydd) = (0.0f64, 0.0f64);
        for w in knots.windows(2) {
            let (a, b) = (w[0], w[1]);
            let ya: crate::jet::Jet<1> = y2.jet_side(a, true);
            let yb: crate::jet::Jet<1> = y2.jet_side(b, false);
            let dy = (yb.0[0] - ya.0[0]).abs();
            if dy > 0.0 && b > a {
                yd = yd.max(dy * s1 / (b - a));
                ydd = ydd.max(dy * s2 / ((b - a) * (b - a)));
            }
        }
        (ydd, yd, ydd)
    }

    /// Lower bound on T from the hoist alone: the singularity (ÿ2 < g) and the optional
    /// hoist speed/acceleration limits, which do not depend on x2.
    fn hoist_bound(&self, sigma: f64) -> f64 {
        let (max_ydd, max_yd, max_abs_ydd) = self.hoist_extrema(sigma);
        let mut lo = (max_ydd / self.consts.gravity).sqrt();
        if let Some(v) = self.s.limits.hoist_velocity {
            lo = lo.max(max_yd / v);
        }
        if let Some(a) = self.s.limits.hoist_acceleration {
            lo = lo.max((max_abs_ydd / a).sqrt());
        }
        lo
    }

    /// One LP evaluation at T for crossing parameter σ (row generation seeded by the
    /// optimum at the nearest σ evaluated so far).
    fn evaluate(&mut self, setup: &LpSetup, sigma: f64, t: f64) -> Result<LpOutcome> {
        // The rows of the nearest σ, moved with the crossing: τ ↦ τ σ/σ' before it and
        // σ + (τ − σ')(1 − σ)/(1 − σ') after it (features sit relative to the hoist).
        let hint: Option<lp::Hint> = self
            .hints
            .iter()
            .min_by(|a, b| (a.0 - sigma).abs().total_cmp(&(b.0 - sigma).abs()))
            .map(|(from, h)| {
                let from = *from;
                if self.spans.is_empty() || from == sigma {
                    return h.clone();
                }
                let rows = h
                    .rows
                    .iter()
                    .map(|&(tau, code)| {
                        let moved = if tau <= from {
                            tau * sigma / from
                        } else {
                            sigma + (tau - from) * (1.0 - sigma) / (1.0 - from)
                        };
                        (moved, code)
                    })
                    .collect();
                lp::Hint {
                    rows,
                    coefficients: h.coefficients.clone(),
                }
            });
        let (out, n) = setup.solve(t, hint.as_ref())?;
        self.solves += n;
        if let LpOutcome::Failed(msg) = &out {
            self.failure.get_or_insert_with(|| msg.clone());
        }
        if let LpOutcome::Solved(sol) = &out {
            let h = lp::Hint {
                rows: sol.binding.clone(),
                coefficients: sol.coefficients.clone(),
            };
            match self.hints.iter_mut().find(|(x, _)| *x == sigma) {
                Some(entry) => entry.1 = h,
                None => self.hints.push((sigma, h)),
            }
        }
        Ok(out)
    }

    /// Smallest T with u*(T) ≤ 1 for one setup, to bracket width `tol`: safeguarded
    /// secant on log u* vs log T. `lo` is known infeasible (or a lower bound), `guess` a
    /// starting point. With `early = Some(rel)` the search stops at the first T with
    /// |u* − 1| ≤ rel and returns it (then `hi` may be slightly infeasible).
    fn min_time(
        &mut self,
        setup: &LpSetup,
        sigma: f64,
        lo: f64,
        guess: f64,
        tol: f64,
        early: Option<f64>,
    ) -> Result<TimeOutcome> {
        let upper = self.s.search.upper;
        let lo0 = lo.max(self.s.search.lower);
        let mut lo = lo0;
        if lo >= upper {
            return Err(self.infeasible());
        }
        let mut hi: Option<(f64, LpSolution)> = None;
        let mut infeasible: Vec<f64> = Vec::new();
        let mut t = guess.max(lo + 0.5 * tol).min(upper);
        // Evaluated (T, u*) with finite u*, for the secant.
        let mut pts: Vec<(f64, f64)> = Vec::new();
        let mut widths: Vec<f64> = Vec::new();
        loop {
            let out = self.evaluate(setup, sigma, t)?;
            if let (Some(rel), LpOutcome::Solved(sol)) = (early, &out) {
                if (sol.usage - 1.0).abs() <= rel {
                    return Ok(TimeOutcome {
                        hi: t,
                        lo,
                        solution: sol.clone(),
                    });
                }
            }
            let mut feasible = false;
            match out {
                LpOutcome::Solved(sol) => {
                    let ratio = sol.usage;
                    pts.push((t, ratio));
                    if ratio <= 1.0 {
                        feasible = true;
                        if hi.as_ref().is_none_or(|(h, _)| t < *h) {
                            hi = Some((t, sol));
                        }
                    } else {
                        infeasible.push(t);
                    }
                }
                _ => infeasible.push(t),
            }
            // The bracket: the smallest feasible T, and the largest infeasible T below it
            // (u* need not be monotone in T, so an infeasible T above a feasible one is
            // possible and ignored).
            let h_now = hi.as_ref().map_or(f64::INFINITY, |(h, _)| *h);
            lo = infeasible
                .iter()
                .copied()
                .filter(|&x| x < h_now)
                .fold(lo0, f64::max);
            let Some(h) = hi.as_ref().map(|(h, _)| *h) else {
                if t >= upper {
                    return Err(self.infeasible());
                }
                // Extrapolate upward: u ∝ T^−2 with one point, the log–log secant with two
                // (at least doubling the step when that fails to reach feasibility).
                let n = pts.len();
                t = match (n, pts.last()) {
                    (_, Some(&(pt, _))) if pt != t => t * 1.5,
                    (0, _) => t * 1.5,
                    (1, Some(&(pt, pu))) => pt * pu.sqrt() + tol,
                    (_, Some(&(t2, u2))) => {
                        let (t1, u1) = pts[n - 2];
                        let slope = (u2.ln() - u1.ln()) / (t2.ln() - t1.ln());
                        let est = if slope < -1e-3 {
                            (t2.ln() - u2.ln() / slope).exp()
                        } else {
                            f64::INFINITY
                        };
                        est.min(t2 + 2.0 * (t2 - t1).abs()).max(t2 * (1.0 + 1e-3)) + tol
                    }
                    _ => t * 1.5,
                }
                .min(upper);
                continue;
            };
            if h - lo <= tol {
                break;
            }
            widths.push(h - lo);
            // Secant through the last two finite points in log–log, else u ∝ T^−2.
            let est = match pts.len() {
                0 => 0.5 * (lo + h),
                1 => pts[0].0 * pts[0].1.sqrt(),
                n => {
                    let (t1, u1) = pts[n - 2];
                    let (t2, u2) = pts[n - 1];
                    let (x1, y1, x2, y2) = (t1.ln(), u1.ln(), t2.ln(), u2.ln());
                    let slope = if (x2 - x1).abs() > 1e-15 {
                        (y2 - y1) / (x2 - x1)
                    } else {
                        0.0
                    };
                    if slope < -1e-3 {
                        (x2 - y2 / slope).exp()
                    } else {
                        t2 * u2.sqrt()
                    }
                }
            };
            // Aim a little past the estimate, toward the end not yet closed.
            let mut next = if feasible {
                est - 0.45 * tol
            } else {
                est + 0.45 * tol
            };
            let stalled =
                widths.len() >= 3 && widths[widths.len() - 1] > 0.5 * widths[widths.len() - 3];
            let margin = 0.05 * (h - lo).min(tol);
            if stalled || !next.is_finite() {
                next = 0.5 * (lo + h);
                widths.clear();
            } else {
                next = next.clamp(lo + margin, h - margin);
            }
            t = next;
        }
        let (h, solution) = hi.expect("the loop exits with a feasible end");
        Ok(TimeOutcome {
            hi: h,
            lo,
            solution,
        })
    }

    fn infeasible(&self) -> Error {
        // An LP that failed numerically may have hidden a feasible T: say so.
        if let Some(msg) = &self.failure {
            return Error::Solver(format!(
                "no feasible T found up to search.upper = {} s, and an LP failed on the way: {msg}",
                self.s.search.upper
            ));
        }
        // Report the usage of the paper's polynomial plan at the upper end, which names
        // the limit in the way.
        let profile = crate::plan::flat_profile_polynomial(self.s);
        let check = Grid::new(profile, self.s).check(self.s.search.upper);
        Error::Infeasible {
            reason: InfeasibleReason::NoFeasibleProgram {
                upper: self.s.search.upper,
            },
            usage: Box::new(check.usage),
        }
    }

    /// T*(σ) with its LP optimum (limits scaled by `targets`, LP grid plus `extras`),
    /// to bracket width `tol`.
    #[allow(clippy::too_many_arguments)]
    fn time_at(
        &mut self,
        sigma: f64,
        extras: &[f64],
        targets: [f64; 6],
        guess: f64,
        lo: f64,
        tol: f64,
    ) -> Result<TimeOutcome> {
        let setup = self.setup(sigma, extras).with_targets(targets);
        let bound = self.hoist_bound(sigma);
        self.min_time(
            &setup,
            sigma,
            lo.max(bound),
            guess.max(bound * 1.01),
            tol,
            None,
        )
    }

    /// A T with |u*(T, σ) − 1| ≤ `rel` (the bracketing search of [`Problem::min_time`],
    /// stopped early), with the LP optimum there; or the bracketed T* if that comes first.
    #[allow(clippy::too_many_arguments)]
    fn approximate_time(
        &mut self,
        sigma: f64,
        extras: &[f64],
        targets: [f64; 6],
        guess: f64,
        lo: f64,
        rel: f64,
    ) -> Result<(f64, LpSolution)> {
        let setup = self.setup(sigma, extras).with_targets(targets);
        let bound = self.hoist_bound(sigma).max(lo);
        let tol = self.s.search.tolerance.max(1e-4 * guess);
        let out = self.min_time(
            &setup,
            sigma,
            bound,
            guess.max(bound * 1.01),
            tol,
            Some(rel),
        )?;
        Ok((out.hi, out.solution))
    }

    /// Peak |q|/L_q (unscaled limits) of each quantity over the LP grid of σ (uniform
    /// points, crossings and `extras`) for a profile at T.
    fn lp_grid_peaks(&self, profile: &FlatProfile, t: f64, sigma: f64, extras: &[f64]) -> [f64; 6] {
        let big_g = self.consts.gravity * t * t;
        let lim = lp::tau_limits(&self.limits, t);
        let (c, l2) = (self.consts.hook_ratio, self.consts.sling_length);
        let mut peak = [0.0f64; 6];
        let crossings = self.crossings(sigma);
        for tau in self
            .lp_taus
            .iter()
            .copied()
            .chain(extras.iter().copied())
            .chain(crossings.iter().map(|c| c.tau))
        {
            let (x, y) = profile.jets::<7>(tau, true);
            let q = lp::signed_quantities(&x.0, &y, big_g, c, l2);
            for k in 0..6 {
                peak[k] = peak[k].max(q[k].abs() / lim[k]);
            }
        }
        peak
    }

    /// u*(T, σ) and du*/dσ (+∞, 0 where singular or infeasible), for the τs search; where
    /// the optional hoist limits bind harder than the LP's limits, their usage and slope
    /// instead ([`Problem::with_hoist`]).
    ///
    /// The slope is the envelope-theorem sensitivity of the LP optimum: with the dual
    /// values z_r of the final subset program, du*/dσ = Σ_r z_r ∂g_r/∂σ, where g_r is row
    /// r (quantity q(τ_r)/L_q ∓ u, or X(τ_k) − x_k for a crossing) evaluated at the optimal
    /// coefficients; ∂g_r/∂σ comes from central differences (±1e-6) of the hoist profile
    /// and of the crossing times.
    fn usage_and_slope(&mut self, sigma: f64, t: f64) -> Result<(f64, f64)> {
        let setup = self.setup(sigma, &[]);
        if t <= setup.singular_time() * (1.0 + 1e-9) {
            return Ok((f64::INFINITY, 0.0));
        }
        let sol = match self.evaluate(&setup, sigma, t)? {
            LpOutcome::Solved(s) => s,
            _ => return Ok((f64::INFINITY, 0.0)),
        };
        self.with_hoist(&sol, sigma, t)
    }

    /// (u, du/dσ) of an LP optimum combined with the hoist usage: the larger of the two
    /// with its slope (the hoist limits do not depend on x2, only on σ and T).
    fn with_hoist(&self, sol: &LpSolution, sigma: f64, t: f64) -> Result<(f64, f64)> {
        let uh = self.hoist_usage(sigma, t);
        if uh > sol.usage {
            let eps = 1e-6;
            let slope =
                (self.hoist_usage(sigma + eps, t) - self.hoist_usage(sigma - eps, t)) / (2.0 * eps);
            Ok((uh, slope))
        } else {
            Ok((sol.usage, self.slope(sol, sigma, t)?))
        }
    }

    /// Usage of the optional hoist limits at T for σ: max |Y′|/(T l̇1max) and
    /// max |Y″|/(T² l̈1max) from the exact extrema; 0 when neither limit is set.
    fn hoist_usage(&self, sigma: f64, t: f64) -> f64 {
        let (_, yd, ydd) = self.hoist_extrema(sigma);
        let mut u: f64 = 0.0;
        if let Some(v) = self.s.limits.hoist_velocity {
            u = u.max(yd / (t * v));
        }
        if let Some(a) = self.s.limits.hoist_acceleration {
            u = u.max(ydd / (t * t * a));
        }
        u
    }

    /// du*/dσ at the LP optimum `sol` (see [`Problem::usage_and_slope`]).
    fn slope(&self, sol: &LpSolution, sigma: f64, t: f64) -> Result<f64> {
        let curve = sol.curve(&self.basis)?;
        let big_g = self.consts.gravity * t * t;
        let lim = lp::tau_limits(&self.limits, t);
        let (c, l2) = (self.consts.hook_ratio, self.consts.sling_length);
        let eps = 1e-6;
        let g_sum = |sg: f64| -> f64 {
            let sp = sigma + sg * eps;
            let y2 = self.hoist(sp);
            let cr = self.crossings(sp);
            let mut acc = 0.0;
            for &(row, z) in &sol.duals {
                let g = match row {
                    lp::DualRow::Crossing(k) => curve.value(cr[k].tau) - cr[k].x,
                    lp::DualRow::Quantity {
                        tau,
                        code,
                        crossing,
                    } => {
                        let tau = crossing.map_or(tau, |k| cr[k].tau);
                        let (q, s) = (code as usize / 2, code as usize % 2);
                        let x: crate::jet::Jet<7> = curve.jet(tau);
                        let y: crate::jet::Jet<7> = y2.jet_side(tau, true);
                        let v = lp::signed_quantities(&x.0, &y, big_g, c, l2)[q] / lim[q];
                        if s == 0 {
                            v
                        } else {
                            -v
                        }
                    }
                };
                acc += z * g;
            }
            acc
        };
        Ok((g_sum(1.0) - g_sum(-1.0)) / (2.0 * eps))
    }

    /// argmin_σ u*(T, σ) on [a, b] and the minimum, starting from x0 (with its LP optimum
    /// at T when known), using the values
    /// and slopes of [`Problem::usage_and_slope`]: bracket the sign change of the slope
    /// (steps of `step`, doubling, or secant steps on the slope), then shrink the bracket
    /// by intersecting the tangents at its ends (exact for a V-shaped minimum), with
    /// bisection as the safeguard, to `tau_tolerance`.
    fn sigma_search(
        &mut self,
        t: f64,
        a: f64,
        b: f64,
        x0: f64,
        start: Option<&LpSolution>,
        step: f64,
    ) -> Result<(f64, f64)> {
        let tol = self.opts.tau_tolerance;
        let (f0, s0) = match start {
            Some(sol) => self.with_hoist(sol, x0, t)?,
            None => self.usage_and_slope(x0, t)?,
        };
        let mut best = (x0, f0);
        // lo: slope < 0 (the minimum is to its right); hi: slope > 0.
        let mut lo: Option<(f64, f64, f64)> = None;
        let mut hi: Option<(f64, f64, f64)> = None;
        let place = |p: (f64, f64, f64),
                     lo: &mut Option<(f64, f64, f64)>,
                     hi: &mut Option<(f64, f64, f64)>| {
            if p.2 < 0.0 {
                *lo = Some(p);
            } else {
                *hi = Some(p);
            }
        };
        if !f0.is_finite() {
            return Ok(best);
        }
        place((x0, f0, s0), &mut lo, &mut hi);
        if s0 == 0.0 {
            return Ok(best);
        }
        // Bracket.
        let mut h = step;
        let mut prev: Option<(f64, f64)> = None; // (x, slope) of the previous same-side point
        let mut cur = (x0, f0, s0);
        while lo.is_none() || hi.is_none() {
            let dir = if cur.2 > 0.0 { -1.0 } else { 1.0 };
            let mut next = cur.0 + dir * h;
            if let Some((xp, sp)) = prev {
                // Secant on the slope toward its zero, if it points the right way.
                if (cur.2 - sp).abs() > 1e-300 {
                    let xs = cur.0 - cur.2 * (cur.0 - xp) / (cur.2 - sp);
                    if (xs - cur.0) * dir > 0.0 && (xs - cur.0).abs() <= 4.0 * h {
                        next = xs + dir * 0.5 * tol;
                    }
                }
            }
            let next = next.clamp(a, b);
            if (next - cur.0).abs() < 0.5 * tol {
                // At the end of the interval with the slope still pointing out.
                return Ok(best);
            }
            let (f, sl) = self.usage_and_slope(next, t)?;
            if f < best.1 {
                best = (next, f);
            }
            if !f.is_finite() {
                // Singular/infeasible there: treat it as the far side of the minimum
                // (a slope pointing back toward `cur`).
                place((next, f, dir), &mut lo, &mut hi);
                break;
            }
            prev = Some((cur.0, cur.2));
            cur = (next, f, sl);
            place(cur, &mut lo, &mut hi);
            h *= 2.0;
        }
        // Shrink.
        let (Some(mut l), Some(mut r)) = (lo, hi) else {
            return Ok(best);
        };
        if l.0 > r.0 {
            // The slopes disagree with the order (non-convex noise): plain bracket.
            std::mem::swap(&mut l, &mut r);
        }
        let mut last_side = 0i32;
        let mut same = 0;
        for _ in 0..60 {
            let w = r.0 - l.0;
            if w <= tol {
                break;
            }
            let mut x = 0.5 * (l.0 + r.0);
            if l.1.is_finite() && r.1.is_finite() && l.2 < 0.0 && r.2 > 0.0 && same < 2 {
                let xi = (r.1 - l.1 + l.2 * l.0 - r.2 * r.0) / (l.2 - r.2);
                if xi.is_finite() {
                    x = xi.clamp(l.0 + 0.01 * w, r.0 - 0.01 * w);
                }
            }
            let (f, sl) = self.usage_and_slope(x, t)?;
            if f < best.1 {
                best = (x, f);
            }
            let side = if !f.is_finite() {
                // Unknown side: keep the better half.
                if l.1 <= r.1 {
                    1
                } else {
                    -1
                }
            } else if sl < 0.0 {
                -1
            } else {
                1
            };
            if side < 0 {
                l = (x, f, sl.min(-1e-300));
            } else {
                r = (x, f, sl.max(1e-300));
            }
            same = if side == last_side { same + 1 } else { 0 };
            last_side = side;
        }
        Ok(best)
    }
}

/// max |s′| and max |s″| of a smoothstep on [0, 1]: dense samples, then golden section
/// around the best sample (to rounding).
fn smoothstep_extrema(s: &Smoothstep) -> (f64, f64) {
    let mut out = [0.0f64; 2];
    for (k, o) in out.iter_mut().enumerate() {
        let f = |t: f64| s.derivative(k + 1, t).abs();
        let n = 4000;
        let (mut bi, mut bv) = (0, 0.0);
        for i in 0..=n {
            let v = f(i as f64 / n as f64);
            if v > bv {
                bi = i;
                bv = v;
            }
        }
        let (mut a, mut b) = (
            (bi as f64 - 1.0).max(0.0) / n as f64,
            (bi as f64 + 1.0).min(n as f64) / n as f64,
        );
        let gr = 0.618_033_988_749_894_9;
        for _ in 0..80 {
            let m1 = b - gr * (b - a);
            let m2 = a + gr * (b - a);
            let (f1, f2) = (f(m1), f(m2));
            bv = bv.max(f1).max(f2);
            if f1 > f2 {
                b = m2;
            } else {
                a = m1;
            }
        }
        *o = bv;
    }
    (out[0], out[1])
}

/// A certification finding.
#[derive(Debug, Clone, Copy)]
struct Peak {
    /// Where.
    tau: f64,
    /// Index into [`lp::QUANTITIES`]; `None` for a corridor (obstacle) violation.
    quantity: Option<usize>,
    /// Usage at the peak (+∞ for a corridor violation).
    usage: f64,
}

/// Local peaks of the six usages on the certification grid, located exactly (successive
/// parabolic interpolation between the neighbouring samples), that exceed
/// 1 + [`CERT_TOLERANCE`], plus the corridor (obstacle) violations; and the dense peak
/// usage of each quantity.
fn certification_peaks(
    p: &Problem<'_>,
    profile: &FlatProfile,
    sigma: f64,
    t: f64,
    points: usize,
) -> (Vec<Peak>, [f64; 6]) {
    let big_g = p.consts.gravity * t * t;
    let lim = lp::tau_limits(&p.limits, t);
    let (c, l2) = (p.consts.hook_ratio, p.consts.sling_length);
    let usage = |tau: f64| -> [f64; 6] {
        let (x, y) = profile.jets::<7>(tau, true);
        let q = lp::signed_quantities(&x.0, &y, big_g, c, l2);
        let mut u = [0.0; 6];
        for k in 0..6 {
            u[k] = q[k].abs() / lim[k];
        }
        u
    };
    let n = points;
    let tau_i = |i: usize| i as f64 / (n - 1) as f64;
    let vals: Vec<[f64; 6]> = (0..n).map(|i| usage(tau_i(i))).collect();
    let mut out = Vec::new();
    let mut dense = [0.0f64; 6];
    for i in 0..n {
        for k in 0..6 {
            let v = vals[i][k];
            let left = if i > 0 {
                vals[i - 1][k]
            } else {
                f64::NEG_INFINITY
            };
            let right = if i + 1 < n {
                vals[i + 1][k]
            } else {
                f64::NEG_INFINITY
            };
            // A peak between samples exceeds its best sample by O(h²); 1 % covers it.
            if !(v >= left && v >= right && v > 0.99) {
                continue;
            }
            // Successive parabolic interpolation through the best three points (the
            // peak is smooth: a few steps reach it to rounding).
            let (mut best_tau, mut best) = (tau_i(i), v);
            if i > 0 && i + 1 < n {
                let mut pts = [(tau_i(i - 1), left), (tau_i(i), v), (tau_i(i + 1), right)];
                for _ in 0..4 {
                    let [(x0, f0), (x1, f1), (x2, f2)] = pts;
                    let num = (x1 - x0).powi(2) * (f1 - f2) - (x1 - x2).powi(2) * (f1 - f0);
                    let den = (x1 - x0) * (f1 - f2) - (x1 - x2) * (f1 - f0);
                    if den.abs() <= f64::MIN_POSITIVE {
                        break;
                    }
                    let x = x1 - 0.5 * num / den;
                    if !(x > x0 && x < x2) || (x - x1).abs() <= 1e-13 {
                        break;
                    }
                    let fx = usage(x)[k];
                    if fx > best {
                        best = fx;
                        best_tau = x;
                    }
                    pts = match (x < x1, fx > f1) {
                        (true, true) => [(x0, f0), (x, fx), (x1, f1)],
                        (true, false) => [(x, fx), (x1, f1), (x2, f2)],
                        (false, true) => [(x1, f1), (x, fx), (x2, f2)],
                        (false, false) => [(x0, f0), (x1, f1), (x, fx)],
                    };
                }
            }
            dense[k] = dense[k].max(best);
            if best > 1.0 + CERT_TOLERANCE {
                out.push(Peak {
                    tau: best_tau,
                    quantity: Some(k),
                    usage: best,
                });
            }
        }
    }
    // Corridor: the payload stays within [start, target] and is not over an obstacle
    // before/after its crossing.
    let (start, target) = (p.dir * p.s.task.start, p.dir * p.s.task.target);
    for i in 0..n {
        let tau = tau_i(i);
        let v = p.dir * profile.x2.jet::<1>(tau).0[0];
        let tol = 1e-9 * (1.0 + start.abs().max(target.abs()));
        if v > target + tol || v < start - tol {
            out.push(Peak {
                tau,
                quantity: None,
                usage: f64::INFINITY,
            });
        }
    }
    for (ta, ea, tb, eb) in p.edges(sigma) {
        let tol = 1e-9 * (1.0 + ea.abs().max(eb.abs()));
        for i in 0..n {
            let tau = tau_i(i);
            let v = p.dir * profile.x2.jet::<1>(tau).0[0];
            if (tau < ta && v > ea + tol) || (tau > tb && v < eb - tol) {
                out.push(Peak {
                    tau,
                    quantity: None,
                    usage: f64::INFINITY,
                });
            }
        }
    }
    for vi in &vals {
        for k in 0..6 {
            dense[k] = dense[k].max(vi[k]);
        }
    }
    (out, dense)
}

/// Plans a scenario with the optimal planner (validates first). See the module docs.
pub fn plan_optimal(s: &Scenario) -> Result<Plan> {
    s.validate()?;
    let mut p = Problem::new(s)?;
    let opts = s.planner.optimal.clone();
    // Starting guess: 1.6 × distance / vmax (the rest-to-rest time at the velocity limit
    // with smooth ramps); the secant corrects it in a few LP solves.
    let distance = (s.task.target - s.task.start).abs();
    let guess0 = 1.6 * distance / s.limits.trolley_velocity;
    let lo0 = s.search.lower;
    let tol = s.search.tolerance;
    let sigma0 = p.sigma0();
    let ones = [1.0; 6];
    let mut sigma = sigma0;
    // (1)–(4): σ* and an approximate T*(σ*) (|u* − 1| ≤ 1e-3) with its LP optimum.
    let (mut t_cur, mut sol_cur) = if p.spans.is_empty() {
        p.approximate_time(sigma0, &[], ones, guess0, lo0, 1e-3)?
    } else {
        // (1) T0 ≈ T*(σ0) to 1 % in usage (the σ search only needs T near T*).
        let (mut t_sigma, first) = p.approximate_time(sigma0, &[], ones, guess0, lo0, 0.01)?;
        let mut start = Some(first);
        let (a, b) = (opts.tau_min, opts.tau_max);
        let step = 0.02f64.min(0.25 * (b - a));
        // (2) σ* = argmin u*(T0, σ); (3) T*(σ*); (4) again in a narrow bracket if T moved.
        let mut bracket = (a, b, step);
        let mut pass = 0;
        loop {
            let (best, u_best) = p.sigma_search(
                t_sigma,
                bracket.0,
                bracket.1,
                sigma,
                start.take().as_ref(),
                bracket.2,
            )?;
            sigma = best;
            // u* ∝ T^−k with k ≈ 2 near the optimum.
            let guess = t_sigma * u_best.max(0.5).sqrt();
            let (t, sol) = p.approximate_time(sigma, &[], ones, guess, lo0, 1e-3)?;
            pass += 1;
            if pass == 3 || (t - t_sigma).abs() <= 0.02 * t_sigma {
                break (t, sol);
            }
            t_sigma = t;
            start = Some(sol);
            let narrow = (10.0 * opts.tau_tolerance).max(0.005);
            bracket = (
                (sigma - 2.0 * narrow).max(a),
                (sigma + 2.0 * narrow).min(b),
                narrow,
            );
        }
    };
    // Certification: dense check of the current optimum; big excesses refine the LP grid,
    // small ones scale that quantity's limit by its overshoot ratio ρ_q = dense peak / LP
    // grid peak (so that the final optimum, at LP usage ≤ 1, is ≤ 1 densely). Once no
    // big excess remains, T* is searched to the full bracket tolerance; the plan is the
    // first bracketed T* that certifies.
    let mut cert = s.clone();
    cert.search.grid_points = (opts.lp_grid_points - 1) * opts.certification_factor + 1;
    let mut extras: Vec<f64> = Vec::new();
    let mut targets = ones;
    // Quantities whose limit was scaled in the last round, and the dense peaks then.
    let mut lowered = [false; 6];
    let mut prev_dense = [0.0f64; 6];
    let mut lo_cur = lo0;
    let mut fine = false;
    let mut round = 0;
    loop {
        let curve = sol_cur.curve(&p.basis)?;
        let profile = FlatProfile {
            x2: X2Profile::Spline(curve),
            y2: p.hoist(sigma),
        };
        let (peaks, mut dense) =
            certification_peaks(&p, &profile, sigma, t_cur, cert.search.grid_points);
        // The crate's dense checker certifies the bracketed T* (and covers the hoist
        // limits); before that, the exact peaks are enough to steer.
        let check: Option<Check> = fine.then(|| Grid::new(profile.clone(), &cert).check(t_cur));
        if let Some(check) = &check {
            for (q, k) in lp::QUANTITIES.iter().enumerate() {
                dense[q] = dense[q].max(check.usage.get(*k));
            }
        }
        let worst = peaks
            .iter()
            .map(|pk| pk.usage)
            .chain(dense.iter().copied())
            .fold(check.as_ref().map_or(0.0, |c| c.usage.max()), f64::max);
        if let Some(check) =
            check.filter(|c| c.singular_at.is_none() && worst <= 1.0 + CERT_TOLERANCE)
        {
            let crossings = crossings_of(s, &profile.x2, t_cur);
            return Ok(Plan {
                method: Method::Optimal,
                transport_time: t_cur,
                obstacle_time: crossings.first().map(|c| c.entry_time),
                crossings,
                usage: check.usage,
                active_constraint: check.usage.active(),
                feasibility_checks: p.solves,
                infeasible_below: lo_cur,
                profile,
                params: Params::from(&s.crane),
            });
        }
        if round >= opts.max_refinements {
            return Err(Error::Solver(format!(
                "optimal plan not certified after {round} refinement rounds: at T = {t_cur} s the dense check finds a peak usage of {worst} (dense peaks {dense:?} in {:?} order)",
                lp::QUANTITIES.map(|k| k.name())
            )));
        }
        round += 1;
        // Hoist limits do not depend on x2: raise the lower end of the time search.
        if let Some(check) = &check {
            let hv = check.usage.get(ConstraintKind::HoistVelocity);
            let ha = check.usage.get(ConstraintKind::HoistAcceleration);
            if hv > 1.0 + CERT_TOLERANCE || ha > 1.0 + CERT_TOLERANCE {
                lo_cur = lo_cur.max(t_cur * hv).max(t_cur * ha.sqrt());
            }
        }
        // Where the LP grid does not see a quantity's dense peak — it is not active on the
        // grid, or scaling its limit last round did not lower the peak — scaling cannot
        // help: its peaks are refined like large ones.
        let lp_peak = p.lp_grid_peaks(&profile, t_cur, sigma, &extras);
        let mut refine_q = [false; 6];
        for q in 0..6 {
            if dense[q] > 1.0 + CERT_TOLERANCE {
                let active = lp_peak[q] >= 0.999 * targets[q] * sol_cur.usage.min(1.0);
                // Scaling removes the excess in one round when it works; if it did not
                // even halve it, the grid is missing the peak.
                let stalled = lowered[q] && dense[q] - 1.0 > 0.5 * (prev_dense[q] - 1.0);
                refine_q[q] = !active || stalled;
            }
        }
        // Large excesses (and corridor violations): new LP points there.
        let mut refined = [false; 6];
        let mut any_big = false;
        for pk in &peaks {
            let forced = pk.quantity.is_some_and(|q| refine_q[q]);
            if pk.usage > 1.0 + REFINE_THRESHOLD || forced {
                any_big |= pk.usage > 1.0 + REFINE_THRESHOLD;
                if let Some(q) = pk.quantity {
                    refined[q] = true;
                }
                if !extras.iter().any(|&e| (e - pk.tau).abs() <= 1e-12) {
                    extras.push(pk.tau);
                }
            }
        }
        // Other quantities: limit factor from the overshoot ratio, if that binds.
        let lp_peak = p.lp_grid_peaks(&profile, t_cur, sigma, &extras);
        lowered = [false; 6];
        for q in 0..6 {
            if refined[q] || lp_peak[q] <= 0.0 {
                continue;
            }
            let rho = dense[q] / lp_peak[q];
            if rho * targets[q] > 1.0 + CERT_TOLERANCE {
                targets[q] = targets[q].min((1.0 - TARGET_MARGIN) / rho);
                lowered[q] = true;
            }
        }
        prev_dense = dense;
        if any_big && !fine {
            let (t, sol) = p.approximate_time(sigma, &extras, targets, t_cur, lo_cur, 1e-3)?;
            t_cur = t;
            sol_cur = sol;
        } else {
            let out = p.time_at(sigma, &extras, targets, t_cur, lo_cur, tol)?;
            t_cur = out.hi;
            lo_cur = out.lo;
            sol_cur = out.solution;
            fine = true;
        }
    }
}
