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
//! **Necessary conditions first.** Before any LP, `Problem::usage_floor` gives lower
//! bounds on the peak usage of every motion of duration T the planner can produce (mean
//! trolley speed D/T, the bang–bang acceleration 4D/T², and the swing limits through the
//! maps; D = |xd − xi|). If one exceeds 1 at `search.upper`, the planner returns
//! [`Error::Infeasible`] with the polynomial planner's reason `UpperBoundInfeasible` and
//! those bounds as `usage` (e.g. `task.start = f64::MAX`: trolley velocity usage ≥ ∞);
//! otherwise the time search starts above the largest T they rule out. This also keeps
//! clarabel away from the programs whose optimum is astronomically above 1 (rows of
//! 1e300), which it cannot solve.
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
//!    Algorithm 1: the returned T* is feasible and T* − δ is not (on the final LP). A
//!    positive `search.lower` that the bracket ends at is solved too; if it is feasible
//!    it is the plan, with `bracket_contains_optimum = false` and `infeasible_below = 0`.
//!
//! For several obstacle spans the edge crossing times come from one parameter σ, the τ of
//! the first edge: τ(x) = σ r(x)/r(e₁) before the first edge and
//! σ + (1 − σ)(r(x) − r(e₁))/(1 − r(e₁)) after it, with r the crossing map of the paper's
//! order-15 polynomial; for the paper's single wall σ = τs.
//!
//! **Certification.** The LP only sees its grid; between grid points its optimum
//! overshoots (≈ 2 % for 121 points on the paper's scenario). Each candidate is checked on
//! a grid `certification_factor` times denser (containing the uniform LP grid; never
//! coarser than `search.grid_points`), plus a sub-grid of at least [`MOVE_POINTS`]
//! intervals in every hoist move (more where the move comes close to the singularity,
//! see `certification_taus`), where every local peak of every quantity is located
//! exactly (successive parabolic interpolation). Peaks above 1 + [`REFINE_THRESHOLD`]
//! (0.5 %) are added to the LP grid;
//! a quantity with smaller excesses gets its limit scaled by 1/ρ_q, ρ_q = dense peak / LP
//! grid peak, so that the LP optimum at usage 1 is ≤ 1 densely; a quantity whose dense
//! peak the LP grid does not see (not active on the grid, or the last scaling did not at
//! least halve its excess) gets its peaks added instead. Where x2 waits at a bound
//! (at the start or the target while the hoist moves, or at an obstacle's edge) the
//! corridor rows let it dip past the bound between LP points: past a rest position, the
//! coefficients are bounded by the convex hull from then on ([`lp::LpSetup::with_hull`]);
//! at an edge, every certification sample of the waiting stretch becomes an LP point;
//! where x2 is past the corridor at a point the LP already has (clarabel meets a row to
//! its feasibility tolerance, ~1e-8 of the travel; certification allows 1e-9 m), that
//! point's corridor rows are tightened by twice the excess.
//! After every [`DENSIFY_EVERY`] rounds without a certificate the uniform LP grid is
//! doubled (at most twice). Once no large excess is left, T* is bracketed to δ and
//! checked again, now also by the crate's dense checker
//! [`crate::constraints::Grid::check`] (which covers the hoist limits); the plan is the
//! first bracketed T* with every usage ≤ 1 (+ [`CERT_TOLERANCE`], which is 0) on the
//! certification grid. More rows, smaller limit factors and hull bounds only raise u*, so
//! an infeasible end stays infeasible across rounds. If `max_refinements` rounds do not
//! certify a plan, the planner fails with [`Error::Solver`]. `usage` of the plan is the
//! exact certification peaks (which include the dense checker's) for the six x2-dependent
//! quantities and the dense checker's for the hoist limits.
//!
//! `feasibility_checks` of the plan counts clarabel LP solves (one (T, τs) feasibility
//! test may take several, see the row generation of [`lp::LpSetup::solve`]); the dense
//! certification checks are not counted. The LP is solved in coordinates normalized by
//! the travel ([`lp`], *Scaling*). An LP that clarabel cannot finish (also with
//! iterative refinement) leaves its T unknown: it is never taken as the infeasible end
//! of a bracket; the search probes around it, and gives up after [`MAX_LP_FAILURES`]
//! failures in one bracket, or if no feasible T is found up to `search.upper`, with an
//! [`Error::Solver`] that quotes clarabel's status, the size of each quantity's rows, and
//! the scenario quantities that set them (travel, gravity, the six limits by field, and
//! the necessary bounds at that T) — never with [`Error::Infeasible`], which would claim
//! more than is known.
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
use crate::hoist::HoistProfile;
use crate::obstacle::ObstacleSpan;
use crate::plan::{crossings_of, Plan, X2_ORDER};
use crate::quantity::Quantity;
use crate::scenario::{Method, OptimalOptions, Scenario};

use lp::{Crossing, LpOutcome, LpSetup, LpSolution, MapConstants};

pub use crate::scenario::MAX_COEFFICIENTS;

/// Usage above 1 that certification tolerates: none. (It was 1e-6, the order of the LP's
/// feasibility tolerance; a certified plan now reports every usage ≤ 1, like the
/// polynomial planner's: excesses of that size are removed by lowering the LP's target
/// usage by [`TARGET_MARGIN`].)
pub const CERT_TOLERANCE: f64 = 0.0;

/// Certification rounds after which the uniform LP grid is doubled when no plan is
/// certified yet (see the certification loop of [`plan_optimal`]).
pub const DENSIFY_EVERY: usize = 6;

/// LP failures one time search tolerates inside its bracket before it gives up with
/// [`Error::Solver`] (each failed T is probed around, never taken as infeasible).
pub const MAX_LP_FAILURES: usize = 8;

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
    /// The first LP solve that failed numerically, if any: its T and clarabel's story.
    failure: Option<(f64, String)>,
    /// Convex-hull bounds on the coefficients (below by xi, above by xd), switched on
    /// when certification finds x2 past a rest position ([`LpSetup::with_hull`]).
    hull: [bool; 2],
    /// (τ, m): LP points whose corridor rows are tightened by m metres, because x2 was
    /// found past the corridor there although the point was in the LP (clarabel meets
    /// its rows to its feasibility tolerance, ~1e-8 of the travel, and certification
    /// allows 1e-9 m).
    corridor_margins: Vec<(f64, f64)>,
    /// |xd − xi|, m.
    distance: f64,
    /// max |Y″| (τ units) over the hoist profiles of every σ in [`tau_min`, `tau_max`]
    /// (0 without obstacles): see `Problem::usage_floor`.
    ///
    /// [`tau_min`]: crate::scenario::OptimalOptions::tau_min
    /// [`tau_max`]: crate::scenario::OptimalOptions::tau_max
    ydd_bound: f64,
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
    /// `search.lower` (> 0) was the lower end, unproven, and the LP found it feasible:
    /// then `hi` = `lo` = `search.lower`.
    lower_feasible: bool,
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
        let mut p = Self {
            s,
            opts,
            basis,
            spans: s.obstacle_spans(),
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
    fn densify(&mut self) {
        let m = 2 * self.lp_taus.len() - 1;
        self.lp_taus = (0..m).map(|i| i as f64 / (m - 1) as f64).collect();
        self.lp_basis = self
            .lp_taus
            .iter()
            .map(|&tau| (tau, self.basis.jets::<7>(tau)))
            .collect();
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
            if let Some(&(_, m)) = self
                .corridor_margins
                .iter()
                .find(|(t, _)| (t - tau).abs() <= 1e-14)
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

    /// Necessary lower bounds on the peak usage, at transport time T, of the six
    /// x2-dependent quantities (in [`lp::QUANTITIES`] order) for *every* rest-to-rest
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
    fn usage_floor(&self, t: f64) -> [f64; 6] {
        let [v, a, th1, w1, th2, w2] = Quantity::PAPER.map(|q| self.limits.required(q).ln());
        let (ld, lt) = (self.distance.ln(), t.ln());
        let lg = self.consts.gravity.ln();
        let lc = self.consts.hook_ratio.ln();
        // ln(H T²) = ln(g T² + min(Ȳ″, l̈1max T²)).
        let mut la = self.ydd_bound.ln();
        if let Some(ah) = self.s.limits.hoist_acceleration {
            la = la.min(ah.ln() + 2.0 * lt);
        }
        let lht2 = log_add_exp(lg + 2.0 * lt, la);
        // x = √W T/2 with W = H/c.
        let lx = 0.5 * (lht2 - lc) - std::f64::consts::LN_2;
        let lsw = lht2 - lc - 2.0 * lt; // ln W
        let (l4, l24) = (4f64.ln(), 24f64.ln());
        let mut lu = [
            ld - v - lt,
            l4 + ld - a - 2.0 * lt,
            l4 + ld - th1 - lht2 - ln_expm1(lx),
            l4 + ld - w1 - lht2 - (ln_expm1_minus_x(lx) - 0.5 * lsw),
            l4 + ld - th2 - lht2,
            l24 + ld - w2 - lht2 - lt,
        ];
        if self.spans.is_empty() {
            let lk = 0.5 * (lg - lc) + lg;
            lu[2] = lu[2].max(l24 + ld - lk - th1 - 3.0 * lt);
            lu[3] = lu[3].max(192f64.ln() + ld - lk - w1 - 4.0 * lt);
            // Long rope: 12 A D/T³ − 33 D/T with A = depth/g.
            let t1 = 12f64.ln() + self.s.task.depth.ln() - lg + ld - 3.0 * lt - v;
            let t2 = 33f64.ln() + ld - lt - v;
            if t1 > t2 {
                lu[0] = lu[0].max(t1 + (-(t2 - t1).exp_m1()).ln());
            }
        }
        lu.map(|l| if l.is_nan() { 0.0 } else { (l - 1e-9).exp() })
    }

    /// The largest T (found by bisection on ln T) that `Problem::usage_floor` proves
    /// infeasible, or 0.
    fn time_floor(&self) -> f64 {
        let over = |t: f64| self.usage_floor(t).iter().any(|&u| u > 1.0);
        let upper = self.s.search.upper;
        if over(upper) {
            return upper;
        }
        let (mut a, mut b) = (f64::MIN_POSITIVE.ln(), upper.ln());
        if !over(a.exp()) {
            return 0.0;
        }
        for _ in 0..200 {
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
            self.failure.get_or_insert_with(|| (t, msg.clone()));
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
        // LPs clarabel could not finish in this search (their T is neither end).
        let mut failures = 0usize;
        loop {
            let out = self.evaluate(setup, sigma, t)?;
            if let (Some(rel), LpOutcome::Solved(sol)) = (early, &out) {
                if (sol.usage - 1.0).abs() <= rel {
                    return Ok(TimeOutcome {
                        hi: t,
                        lo,
                        solution: sol.clone(),
                        lower_feasible: false,
                    });
                }
            }
            let mut feasible = false;
            let failed = matches!(out, LpOutcome::Failed(_));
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
                // Unknown, not infeasible: such a T never becomes the infeasible end.
                LpOutcome::Failed(_) => failures += 1,
                LpOutcome::Singular | LpOutcome::Infeasible => infeasible.push(t),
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
            if failed {
                // Probe elsewhere in the bracket: halfway to the feasible end, or to the
                // infeasible end when the failed T is next to the feasible one.
                if failures > MAX_LP_FAILURES {
                    return Err(self.solver_error(format!(
                        "the LP failed {failures} times while bracketing T* in [{lo} s, {h} s] (to search.tolerance = {} s)",
                        self.s.search.tolerance
                    )));
                }
                t = if h - t > 0.1 * tol {
                    0.5 * (t + h)
                } else {
                    0.5 * (lo + t)
                };
                continue;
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
        // A positive search.lower that is still the lower end was never evaluated (the
        // bounds did not rule it out, and no LP below T* was infeasible): Algorithm 1
        // would claim it infeasible. Decide it; if it is feasible, it is the result.
        let lower = self.s.search.lower;
        if lower > 0.0 && lo == lower && h > lower && !infeasible.contains(&lower) {
            if let LpOutcome::Solved(sol) = self.evaluate(setup, sigma, lower)? {
                if sol.usage <= 1.0 {
                    return Ok(TimeOutcome {
                        hi: lower,
                        lo: lower,
                        solution: sol,
                        lower_feasible: true,
                    });
                }
            }
        }
        Ok(TimeOutcome {
            hi: h,
            lo,
            solution,
            lower_feasible: false,
        })
    }

    /// [`Error::Infeasible`] proved by `Problem::usage_floor` at `search.upper` (some
    /// bound above 1, so every T ≤ upper is infeasible): the reason is the polynomial
    /// planner's `UpperBoundInfeasible`, and `usage` holds the six lower bounds at upper
    /// (the least peak usage any motion of that duration can have; 0 where no bound
    /// applies), not the usage of a particular plan. The hoist limits are not reported.
    fn floor_infeasible(&self, floor: [f64; 6]) -> Error {
        let mut usage = crate::constraints::Usage::default();
        for (k, u) in lp::QUANTITIES.iter().zip(floor) {
            usage.set(*k, Some(u));
        }
        Error::Infeasible {
            reason: InfeasibleReason::UpperBoundInfeasible {
                upper: self.s.search.upper,
            },
            usage: Box::new(usage),
        }
    }

    /// [`Error::Solver`] for LPs clarabel could not finish: `what` happened, the first
    /// failure (status, T, and the size of each quantity's rows), and the scenario
    /// quantities that set the scales: the travel, the six limits by field, and the
    /// necessary lower bounds of `Problem::usage_floor` at the T of the failure.
    fn solver_error(&self, what: String) -> Error {
        let (at, msg) = match &self.failure {
            Some((t, m)) => (Some(*t), m.as_str()),
            None => (None, "none recorded"),
        };
        let t = &self.s.task;
        let l = &self.s.limits;
        let limits = [
            ("limits.trolley_velocity", l.trolley_velocity),
            ("limits.trolley_acceleration", l.trolley_acceleration),
            ("limits.hook_swing_deg", l.hook_swing_deg),
            ("limits.hook_swing_rate_deg", l.hook_swing_rate_deg),
            ("limits.payload_swing_deg", l.payload_swing_deg),
            ("limits.payload_swing_rate_deg", l.payload_swing_rate_deg),
        ]
        .iter()
        .map(|(f, v)| format!("{f} = {v}"))
        .collect::<Vec<_>>()
        .join(", ");
        let floor = at.map_or(String::new(), |tf| {
            let f = self.usage_floor(tf);
            format!(
                "; necessary lower bounds on the usage at that T: {}",
                lp::QUANTITIES
                    .iter()
                    .zip(f)
                    .map(|(k, v)| format!("{}={v:.3e}", k.name()))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        });
        Error::Solver(format!(
            "{what}; first failure: {msg}; scenario: task.start = {}, task.target = {} (travel {} m), crane.gravity = {}, {limits}{floor}",
            t.start, t.target, self.distance, self.s.crane.gravity
        ))
    }

    fn infeasible(&self) -> Error {
        // An LP that failed numerically may have hidden a feasible T: say so.
        if self.failure.is_some() {
            return self.solver_error(format!(
                "no feasible T found up to search.upper = {} s, and an LP failed on the way (its T is unknown, not infeasible)",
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
                    lp::DualRow::Crossing(k) => {
                        curve.value(cr[k].tau) - (cr[k].x - self.s.task.start)
                    }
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

/// Fewest sample intervals certification puts into each hoist move
/// (`certification_taus`).
pub const MOVE_POINTS: usize = 256;

/// Most sample intervals certification puts into one hoist move.
pub const MAX_MOVE_POINTS: usize = 16384;

/// The certification samples: `points` uniform points, plus a uniform sub-grid in each
/// hoist move (sorted). Inside a move the denominator Y″ − G of the maps varies, and
/// where max Y″ of the move comes close to G the quantities have a narrow spike there:
/// near the peak of s″ at s₀, G − Y″ ≈ G(1 − ρ) + ½ Δy |s⁗(s₀)| (s − s₀)²/w² with
/// ρ = max Y″/G, so its width in the move's own coordinate s shrinks like √(1 − ρ). A
/// move gets 128/√(1 − ρ) intervals, at least [`MOVE_POINTS`] and at most
/// [`MAX_MOVE_POINTS`], so a short move between two boxes or a move close to the
/// singularity is resolved like the rest of the profile.
fn certification_taus(p: &Problem<'_>, y2: &HoistProfile, big_g: f64, points: usize) -> Vec<f64> {
    let mut taus: Vec<f64> = (0..points)
        .map(|i| i as f64 / (points - 1) as f64)
        .collect();
    let s2 = p.hoist_shape.1;
    for (a, b) in y2.move_spans() {
        let w = b - a;
        if w.is_nan() || w <= 0.0 {
            continue;
        }
        let ya: crate::jet::Jet<1> = y2.jet_side(a, true);
        let yb: crate::jet::Jet<1> = y2.jet_side(b, false);
        let rho = (yb.0[0] - ya.0[0]).abs() * s2 / (w * w * big_g);
        let k = if rho.is_finite() {
            (128.0 / (1.0 - rho).max(1e-8).sqrt()).ceil()
        } else {
            f64::INFINITY
        };
        let k = if k.is_finite() {
            (k as usize).clamp(MOVE_POINTS, MAX_MOVE_POINTS)
        } else {
            MAX_MOVE_POINTS
        };
        taus.extend((0..=k).map(|i| a + w * i as f64 / k as f64));
    }
    taus.sort_by(f64::total_cmp);
    taus.dedup();
    taus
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
    /// For a corridor finding: how far x2 is past the bound, m (≤ 0 for the samples of a
    /// waiting stretch that are not past it).
    excess: f64,
}

/// Local peaks of the six usages on the certification grid, located exactly (successive
/// parabolic interpolation between the neighbouring samples), that exceed
/// 1 + [`CERT_TOLERANCE`], plus the corridor (obstacle) violations; the dense peak
/// usage of each quantity; and whether x2 passed behind the start / beyond the target.
fn certification_peaks(
    p: &Problem<'_>,
    profile: &FlatProfile,
    sigma: f64,
    t: f64,
    points: usize,
) -> (Vec<Peak>, [f64; 6], [bool; 2]) {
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
    let taus = certification_taus(p, &profile.y2, big_g, points);
    let n = taus.len();
    let tau_i = |i: usize| taus[i];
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
                    excess: 0.0,
                });
            }
        }
    }
    // Corridor: the payload stays within [start, target] and is not over an obstacle
    // before/after its crossing.
    let (start, target) = (p.dir * p.s.task.start, p.dir * p.s.task.target);
    let mut passed = [false; 2];
    for i in 0..n {
        let tau = tau_i(i);
        let v = p.dir * profile.x2.jet::<1>(tau).0[0];
        let tol = 1e-9 * (1.0 + start.abs().max(target.abs()));
        passed[0] |= v < start - tol;
        passed[1] |= v > target + tol;
        if v > target + tol || v < start - tol {
            out.push(Peak {
                tau,
                quantity: None,
                usage: f64::INFINITY,
                excess: (v - target).max(start - v),
            });
        }
    }
    for (ta, ea, tb, eb) in p.edges(sigma) {
        let tol = 1e-9 * (1.0 + ea.abs().max(eb.abs()));
        // How far x2 is past the obstacle's edge before its entry / after its exit.
        let excess: Vec<f64> = (0..n)
            .map(|i| {
                let tau = tau_i(i);
                let v = p.dir * profile.x2.jet::<1>(tau).0[0];
                if tau < ta {
                    v - ea
                } else if tau > tb {
                    eb - v
                } else {
                    f64::NEG_INFINITY
                }
            })
            .collect();
        let worst = excess.iter().copied().fold(f64::NEG_INFINITY, f64::max);
        if worst > tol {
            // x2 waits at the edge: between LP points it dips past it. Every sample of
            // that stretch (within 4 × the worst excess of the edge) becomes an LP point,
            // so the dip cannot just move along the stretch to the next LP interval.
            let band = 4.0 * worst;
            for (i, &e) in excess.iter().enumerate() {
                if e > -band {
                    out.push(Peak {
                        tau: tau_i(i),
                        quantity: None,
                        usage: f64::INFINITY,
                        excess: e,
                    });
                }
            }
        }
    }
    for vi in &vals {
        for k in 0..6 {
            dense[k] = dense[k].max(vi[k]);
        }
    }
    (out, dense, passed)
}

/// Plans a scenario with the optimal planner (validates first). See the module docs.
pub fn plan_optimal(s: &Scenario) -> Result<Plan> {
    s.validate()?;
    let mut p = Problem::new(s)?;
    let opts = s.planner.optimal.clone();
    // Necessary conditions first: if a lower bound on some usage exceeds 1 at
    // search.upper, no T up to it is feasible (and no LP is solved); otherwise the search
    // starts above the largest T they rule out.
    let floor = p.usage_floor(s.search.upper);
    if floor.iter().any(|&u| u > 1.0) {
        return Err(p.floor_infeasible(floor));
    }
    let lo0 = s.search.lower.max(p.time_floor());
    // Starting guess: 1.6 × distance / vmax (the rest-to-rest time at the velocity limit
    // with smooth ramps); the secant corrects it in a few LP solves.
    let guess0 = 1.6 * p.distance / s.limits.trolley_velocity;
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
    // The certification grid is `certification_factor` times denser than the LP's, and
    // never coarser than the scenario's own check grid (`search.grid_points`).
    let mut cert = s.clone();
    cert.search.grid_points =
        ((opts.lp_grid_points - 1) * opts.certification_factor + 1).max(s.search.grid_points);
    let mut extras: Vec<f64> = Vec::new();
    let mut targets = ones;
    // Quantities whose limit was scaled in the last round, and the dense peaks then.
    let mut lowered = [false; 6];
    let mut prev_dense = [0.0f64; 6];
    let mut lo_cur = lo0;
    // The last bracketed T* is search.lower itself, found feasible (see `min_time`).
    let mut lower_feasible = false;
    let mut fine = false;
    let mut round = 0;
    loop {
        let curve = sol_cur.curve(&p.basis)?;
        let profile = FlatProfile {
            x2: X2Profile::Spline {
                start: s.task.start,
                curve,
            },
            y2: p.hoist(sigma),
        };
        let (peaks, mut dense, passed) =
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
            // The six x2-dependent usages from the exact peaks (they include the dense
            // checker's), the hoist limits from the dense checker.
            let mut usage = check.usage;
            for (q, k) in lp::QUANTITIES.iter().enumerate() {
                usage.set(*k, Some(dense[q]));
            }
            return Ok(Plan {
                method: Method::Optimal,
                transport_time: t_cur,
                obstacle_time: crossings.first().map(|c| c.entry_time),
                crossings,
                usage,
                active_constraint: usage.active(),
                feasibility_checks: p.solves,
                infeasible_below: if lower_feasible { 0.0 } else { lo_cur },
                bracket_contains_optimum: !lower_feasible,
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
        // Every DENSIFY_EVERY rounds without a certificate: the excesses keep moving to
        // other LP intervals (x2 waits at a bound, or a limit is active along a stretch),
        // so the LP grid is too coarse for this profile. Double it (at most twice).
        if round % DENSIFY_EVERY == 0 && p.lp_taus.len() < 4 * opts.lp_grid_points {
            p.densify();
        }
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
        // x2 behind the start or beyond the target between LP points (it waits there
        // while the hoist moves): bound the coefficients by the convex hull from then on.
        for k in 0..2 {
            p.hull[k] |= passed[k];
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
                let in_lp = extras
                    .iter()
                    .chain(&p.lp_taus)
                    .any(|&e| (e - pk.tau).abs() <= 1e-14);
                if pk.quantity.is_none() && pk.excess > 0.0 && in_lp {
                    // Past the corridor at an LP point: the LP met the row only to its
                    // tolerance. Tighten that row by twice the excess (and twice again if
                    // that was not enough).
                    match p
                        .corridor_margins
                        .iter_mut()
                        .find(|(t, _)| (*t - pk.tau).abs() <= 1e-14)
                    {
                        Some(entry) => entry.1 = (2.0 * entry.1).max(2.0 * pk.excess),
                        None => p.corridor_margins.push((pk.tau, 2.0 * pk.excess)),
                    }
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
            lower_feasible = out.lower_feasible;
            sol_cur = out.solution;
            fine = true;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::plan::flat_profile_polynomial;

    /// `Problem::usage_floor` at T is below the usage `usage` of a motion of duration T
    /// (with 0.1 % for the sampled peaks of the check); returns floor/usage per quantity.
    fn floor_ratios(s: &Scenario, t: f64, usage: &crate::constraints::Usage) -> [f64; 6] {
        let p = Problem::new(s).unwrap();
        let f = p.usage_floor(t);
        let mut r = [0.0; 6];
        for (q, k) in lp::QUANTITIES.iter().enumerate() {
            let u = usage.get(*k);
            assert!(
                f[q] <= u * (1.0 + 1e-3),
                "T = {t}: the bound {} on {} is above the usage {u} of a motion",
                f[q],
                k.name()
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
        let mut best = [0.0f64; 6];
        for s in [base, long, low_g, hook] {
            let grid = Grid::new(flat_profile_polynomial(&s), &s);
            for i in 0..=50 {
                let t = 0.2 * 1.148_153_6f64.powi(i);
                let r = floor_ratios(&s, t, &grid.check(t).usage);
                for q in 0..6 {
                    best[q] = best[q].max(r[q]);
                }
            }
        }
        // Measured: 0.66, 0.55, 0.22, 0.22, 0.26, 0.14.
        assert!(
            best[0] > 0.5,
            "trolley velocity bound / usage at most {}",
            best[0]
        );
        assert!(
            best.iter().all(|&r| r > 0.1),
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
        let p = Problem::new(&s).unwrap();
        let (d, g) = (1.5, s.crane.gravity);
        let l = Quantity::PAPER.map(|q| LimitSet::from_scenario(&s).required(q));
        for t in [0.5, 2.0, 5.0, 40.0] {
            let f = p.usage_floor(t);
            let want = [
                d / (l[0] * t),
                4.0 * d / (l[1] * t * t),
                f[2],
                f[3],
                4.0 * d / (l[4] * g * t * t),
                24.0 * d / (l[5] * g * t * t * t),
            ];
            for q in [0, 1, 4, 5] {
                assert!(
                    (f[q] - want[q]).abs() <= 1e-8 * want[q],
                    "{q}: {} vs {}",
                    f[q],
                    want[q]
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
            let p = Problem::new(&e).unwrap();
            let f = p.usage_floor(t);
            assert!(f.iter().all(|u| !u.is_nan() && *u >= 0.0), "{f:?}");
            let tf = p.time_floor();
            assert!(!tf.is_nan() && tf >= 0.0, "{tf}");
        }
    }
}
