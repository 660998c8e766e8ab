//! Certification: a candidate plan checked on a grid denser than the LP's, with every
//! local peak located exactly, and the corrections of the LP that its findings call for.

use crate::constraints::{Check, FlatProfile, Grid, GridSpec, Usage, X2Profile};
use crate::error::{Error, InfeasibleReason, Result};
use crate::hoist::HoistProfile;
use crate::plan::Plan;
use crate::problem::{PlanOptions, Problem};
use crate::quantity::{PerQuantity, Quantity};
use crate::scenario::Method;

use super::fixed::FixedHoist;
use super::lp::{self, LpSolution, SAME_TAU};

/// Usage above 1 that certification tolerates: none. A certified plan reports every usage
/// ≤ 1, like the polynomial planner's; excesses of the order of the LP's feasibility
/// tolerance are removed by lowering the LP's target usage by [`TARGET_MARGIN`].
pub const CERT_TOLERANCE: f64 = 0.0;

/// Certification rounds after which the uniform LP grid is doubled when no plan is
/// certified yet (`Certification::step`).
pub const DENSIFY_EVERY: usize = 6;

/// A quantity's limit factor is set to (1 − TARGET_MARGIN)/excess when certification
/// finds it exceeded by less than [`REFINE_THRESHOLD`]: 1e-5, so one correction suffices.
pub const TARGET_MARGIN: f64 = 1e-5;

/// Certification peaks above 1 + this are added to the LP grid (0.5 %); smaller ones are
/// removed by lowering the LP's target usage.
pub const REFINE_THRESHOLD: f64 = 5e-3;

impl FixedHoist<'_> {
    /// Peak |q|/L_q (unscaled limits) of each quantity over the LP grid of σ (uniform
    /// points, crossings and `extras`) for a profile at T.
    pub(super) fn lp_grid_peaks(
        &self,
        profile: &FlatProfile,
        t: f64,
        sigma: f64,
        extras: &[f64],
    ) -> PerQuantity<f64> {
        let big_g = self.problem.consts().gravity * t * t;
        let lim = lp::tau_limits(&self.problem.limits, t);
        let (c, l2) = (
            self.problem.consts().hook_ratio,
            self.problem.consts().sling_length,
        );
        let mut peak = PerQuantity::<f64>::default();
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
            for k in lp::LP_QUANTITIES {
                peak[k] = peak[k].max(lp::signed(&q, k).abs() / lim[k]);
            }
        }
        peak
    }
}

/// A quantity whose LP grid peak is at least this fraction of its target times the LP
/// optimum is active on the grid (its limit factor then acts on the LP optimum); the
/// 0.1 % below covers the LP's tolerance.
pub const ACTIVE_FRACTION: f64 = 0.999;

/// A scaled limit that did not bring the excess below this fraction of the last round's
/// has stalled: the LP grid misses the peak (scaling removes the excess in one round when
/// it works), so the peak is refined instead.
pub const STALL_FRACTION: f64 = 0.5;

/// A peak within this of an extra LP point is not added again (peaks located by
/// parabolic interpolation agree to about 1e-13 between rounds).
pub const SAME_EXTRA_TAU: f64 = 1e-12;

/// Fewest sample intervals certification puts into each hoist move
/// (`certification_taus`).
pub const MOVE_POINTS: usize = 256;

/// Most sample intervals certification puts into one hoist move.
pub const MAX_MOVE_POINTS: usize = 16384;

/// A hoist move gets this/√(1 − ρ) intervals (before the clamp to [`MOVE_POINTS`],
/// [`MAX_MOVE_POINTS`]): its spike of width ∝ √(1 − ρ) is then resolved by the same
/// number of intervals whatever ρ; below ρ = 0.75 the floor [`MOVE_POINTS`] is larger.
pub const MOVE_POINTS_SCALE: f64 = 128.0;

/// 1 − ρ is taken as at least this in the count of a move's intervals, so that a move at
/// the singularity (ρ → 1) gets [`MAX_MOVE_POINTS`] rather than infinitely many.
pub const MIN_SINGULAR_GAP: f64 = 1e-8;

/// Sampled local maxima above this usage are located exactly: a peak between samples
/// exceeds its best sample by O(h²), well within the 1 % below 1.
pub const PEAK_CANDIDATE: f64 = 0.99;

/// Successive parabolic interpolation steps per peak: the peak is smooth, and a few
/// steps reach it to rounding.
pub const PARABOLIC_STEPS: usize = 4;

/// A parabolic step that moves the peak's τ by less than this ends the interpolation (τ
/// is then known to a few hundred ulps of 1).
pub const PARABOLIC_TAU_TOLERANCE: f64 = 1e-13;

/// Positions past the corridor by more than this × (1 + |bound|) metres are
/// violations: clarabel meets a row to ~1e-8 of the travel, and the LP's corridor
/// margins remove what remains above this.
pub const CORRIDOR_TOLERANCE: f64 = 1e-9;

/// Where x2 waits at an obstacle's edge, every certification sample whose excess is
/// within this × the worst excess of the edge becomes an LP point, so the dip cannot just
/// move along the waiting stretch to the next LP interval.
pub const WAIT_BAND: f64 = 4.0;

/// The certification samples: `points` uniform points, plus a uniform sub-grid in each
/// hoist move (sorted). Inside a move the denominator Y″ − G of the maps varies, and
/// where max Y″ of the move comes close to G the quantities have a narrow spike there:
/// near the peak of s″ at s₀, G − Y″ ≈ G(1 − ρ) + ½ Δy |s⁗(s₀)| (s − s₀)²/w² with
/// ρ = max Y″/G, so its width in the move's own coordinate s shrinks like √(1 − ρ). A
/// move gets [`MOVE_POINTS_SCALE`]/√(1 − ρ) intervals, at least [`MOVE_POINTS`] and at most
/// [`MAX_MOVE_POINTS`], so a short move between two boxes or a move close to the
/// singularity is resolved like the rest of the profile.
fn certification_taus(
    p: &FixedHoist<'_>,
    y2: &HoistProfile,
    big_g: f64,
    points: usize,
) -> Vec<f64> {
    let mut taus: Vec<f64> = (0..points)
        .map(|i| i as f64 / (points - 1) as f64)
        .collect();
    let s2 = p.hoist_ydd_shape;
    for (a, b) in y2.move_spans() {
        let w = b - a;
        if w.is_nan() || w <= 0.0 {
            continue;
        }
        let ya: crate::jet::Jet<1> = y2.jet_side(a, true);
        let yb: crate::jet::Jet<1> = y2.jet_side(b, false);
        let rho = (yb.0[0] - ya.0[0]).abs() * s2 / (w * w * big_g);
        let k = if rho.is_finite() {
            (MOVE_POINTS_SCALE / (1.0 - rho).max(MIN_SINGULAR_GAP).sqrt()).ceil()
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
pub(super) struct Peak {
    /// Where.
    tau: f64,
    /// The quantity (one of [`lp::LP_QUANTITIES`]); `None` for a corridor (obstacle)
    /// violation.
    quantity: Option<Quantity>,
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
pub(super) fn certification_peaks(
    p: &FixedHoist<'_>,
    profile: &FlatProfile,
    sigma: f64,
    t: f64,
    points: usize,
) -> (Vec<Peak>, PerQuantity<f64>, [bool; 2]) {
    let big_g = p.problem.consts().gravity * t * t;
    let lim = lp::tau_limits(&p.problem.limits, t);
    let (c, l2) = (
        p.problem.consts().hook_ratio,
        p.problem.consts().sling_length,
    );
    let usage = |tau: f64| -> PerQuantity<f64> {
        let (x, y) = profile.jets::<7>(tau, true);
        let q = lp::signed_quantities(&x.0, &y, big_g, c, l2);
        let mut u = PerQuantity::<f64>::default();
        for k in lp::LP_QUANTITIES {
            u[k] = lp::signed(&q, k).abs() / lim[k];
        }
        u
    };
    let taus = certification_taus(p, &profile.y2, big_g, points);
    let n = taus.len();
    let tau_i = |i: usize| taus[i];
    let vals: Vec<PerQuantity<f64>> = (0..n).map(|i| usage(tau_i(i))).collect();
    let mut out = Vec::new();
    let mut dense = PerQuantity::<f64>::default();
    for i in 0..n {
        for k in lp::LP_QUANTITIES {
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
            if !(v >= left && v >= right && v > PEAK_CANDIDATE) {
                continue;
            }
            // Successive parabolic interpolation through the best three points.
            let (mut best_tau, mut best) = (tau_i(i), v);
            if i > 0 && i + 1 < n {
                let mut pts = [(tau_i(i - 1), left), (tau_i(i), v), (tau_i(i + 1), right)];
                for _ in 0..PARABOLIC_STEPS {
                    let [(x0, f0), (x1, f1), (x2, f2)] = pts;
                    let num = (x1 - x0).powi(2) * (f1 - f2) - (x1 - x2).powi(2) * (f1 - f0);
                    let den = (x1 - x0) * (f1 - f2) - (x1 - x2) * (f1 - f0);
                    if den.abs() <= f64::MIN_POSITIVE {
                        break;
                    }
                    let x = x1 - 0.5 * num / den;
                    if !(x > x0 && x < x2) || (x - x1).abs() <= PARABOLIC_TAU_TOLERANCE {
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
    let (start, target) = (p.dir * p.problem.start, p.dir * p.problem.target);
    let mut passed = [false; 2];
    for i in 0..n {
        let tau = tau_i(i);
        let v = p.dir * profile.x2.jet::<1>(tau).0[0];
        let tol = CORRIDOR_TOLERANCE * (1.0 + start.abs().max(target.abs()));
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
        let tol = CORRIDOR_TOLERANCE * (1.0 + ea.abs().max(eb.abs()));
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
            // x2 waits at the edge: between LP points it dips past it (see `WAIT_BAND`).
            let band = WAIT_BAND * worst;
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
        for k in lp::LP_QUANTITIES {
            dense[k] = dense[k].max(vi[k]);
        }
    }
    (out, dense, passed)
}

/// The state of the certification loop (step 4 of the module docs of [`super`]) between
/// two rounds, advanced by [`Certification::step`] in the manner of argmin's solvers:
/// state in, next state or termination out.
///
/// Each round checks the current LP optimum densely. Large excesses (above
/// [`REFINE_THRESHOLD`]) and corridor violations become LP points; a quantity with a
/// smaller excess gets its limit scaled by its overshoot ratio ρ_q = dense peak / LP grid
/// peak (so that the LP optimum at usage ≤ 1 is ≤ 1 densely). Once no large excess is
/// left, T* is bracketed to `search.tolerance` and the crate's dense checker runs too; the
/// plan is the first bracketed T* that certifies.
pub(super) struct Certification {
    /// The crossing parameter σ of the candidate (fixed during certification).
    sigma: f64,
    /// The candidate transport time, s.
    t: f64,
    /// The LP optimum at `t`.
    solution: LpSolution,
    /// The infeasible (or lower-bound) end of the time bracket, s.
    lo: f64,
    /// T is bracketed to `search.tolerance` (no large excess was left): the crate's dense
    /// checker runs too.
    fine: bool,
    /// Rounds done without a certificate.
    round: usize,
    /// The certification grid: `certification_factor` times denser than the LP's, and
    /// never coarser than `search.grid_points`.
    grid: GridSpec,
    /// LP points added to the uniform LP grid.
    extras: Vec<f64>,
    /// Factor on each quantity's limit in the LP.
    targets: PerQuantity<f64>,
    /// The quantities whose limit was scaled in the last round.
    lowered: PerQuantity<bool>,
    /// The dense peaks of the last round.
    prev_dense: PerQuantity<f64>,
    /// T is fixed (`planner.duration`): every round re-solves the LP at `t` instead of
    /// searching T, and a candidate that cannot be brought within the limits ends the
    /// loop with [`Termination::Exceeded`].
    fixed: bool,
    /// At a fixed T: the best candidate so far (see [`Termination::Exceeded`]).
    best: Option<Exceeded>,
    /// At a fixed T: the lowest-usage certified plan so far (the rounds go on while its
    /// dense usage is more than [`REFINE_THRESHOLD`] above the LP's optimum).
    certified: Option<Box<Plan>>,
}

/// The best candidate at a fixed T that breaks a limit or the corridor.
#[derive(Debug, Clone, Copy)]
pub(super) struct Exceeded {
    /// The fixed transport time, s.
    pub(super) duration: f64,
    /// Its usage: the certification peaks for the six x2-dependent quantities, the
    /// dense checker's for the hoist limits (as a certified plan reports them).
    pub(super) usage: Usage,
    /// Where x2 is farthest past the corridor (an obstacle edge, the start or the
    /// target), if it is: (τ, metres past).
    pub(super) corridor: Option<(f64, f64)>,
}

impl Exceeded {
    /// Order of preference: within the corridor first, then the smaller largest usage.
    fn better_than(&self, other: &Exceeded) -> bool {
        (self.corridor.is_some(), self.usage.max()) < (other.corridor.is_some(), other.usage.max())
    }
}

/// What one [`Certification::step`] leads to.
pub(super) enum Step {
    /// Not certified yet: the state of the next round.
    Next(Box<Certification>),
    /// The loop has ended.
    Done(Termination),
}

/// How the certification loop ends (an LP or curve error ends it through `Err`).
pub(super) enum Termination {
    /// The bracketed T* passes the exact peaks, the corridor and the dense checker: the
    /// plan.
    Certified(Box<Plan>),
    /// At a fixed T (`planner.duration`): no candidate kept every limit and the corridor
    /// (the LP's own optimum is above 1 and the dense peaks agree with it to
    /// [`REFINE_THRESHOLD`], a hoist limit is broken, or the rounds ran out); the best
    /// candidate.
    Exceeded(Exceeded),
    /// `planner.optimal.max_refinements` rounds did not certify a plan.
    Exhausted {
        /// Rounds done.
        rounds: usize,
        /// The last candidate T, s.
        transport_time: f64,
        /// Its largest usage found.
        worst: f64,
        /// Its dense peaks.
        dense: PerQuantity<f64>,
    },
}

impl Certification {
    /// The state before the first round: candidate T `t` with its LP optimum `solution`
    /// at crossing parameter `sigma`, time bracket from `lo`.
    pub(super) fn new(
        p: &FixedHoist<'_>,
        sigma: f64,
        t: f64,
        solution: LpSolution,
        lo: f64,
    ) -> Self {
        let opts = p.opts;
        let spec = p.problem.grid;
        let grid = spec.with_points(
            ((opts.lp_grid_points - 1) * opts.certification_factor + 1).max(spec.grid_points),
        );
        Self {
            sigma,
            t,
            solution,
            lo,
            fine: false,
            round: 0,
            grid,
            extras: Vec::new(),
            targets: PerQuantity([1.0; Quantity::COUNT]),
            lowered: PerQuantity::<bool>::default(),
            prev_dense: PerQuantity::<f64>::default(),
            fixed: false,
            best: None,
            certified: None,
        }
    }

    /// The state before the first round at the fixed transport time `t`
    /// (`planner.duration`), with the LP optimum `solution` there at crossing parameter
    /// `sigma`: the crate's dense checker runs from the first round on.
    pub(super) fn at_duration(
        p: &FixedHoist<'_>,
        sigma: f64,
        t: f64,
        solution: LpSolution,
    ) -> Self {
        Self {
            fixed: true,
            fine: true,
            ..Self::new(p, sigma, t, solution, 0.0)
        }
    }

    /// One round: checks the candidate; returns the plan if it certifies, stops after
    /// `max_refinements` rounds, and otherwise corrects the LP (points, limit factors,
    /// hull bounds, corridor margins, a denser grid) and solves for the next candidate.
    pub(super) fn step(mut self, p: &mut FixedHoist<'_>) -> Result<Step> {
        crate::cancel::check(crate::cancel::Loop::Certification)?;
        let opts = p.opts;
        let sigma = self.sigma;
        let curve = self.solution.curve(&p.basis)?;
        let profile = FlatProfile {
            x2: X2Profile::Spline {
                start: p.problem.start,
                curve,
            },
            y2: p.hoist(sigma),
        };
        let (peaks, mut dense, passed) =
            certification_peaks(p, &profile, sigma, self.t, self.grid.grid_points);
        // The crate's dense checker certifies the bracketed T* (and covers the hoist
        // limits); before that, the exact peaks are enough to steer.
        let check: Option<Check> = self
            .fine
            .then(|| Grid::new(profile.clone(), &self.grid).check(self.t));
        if let Some(check) = &check {
            for q in lp::LP_QUANTITIES {
                dense[q] = dense[q].max(check.usage.get(q));
            }
        }
        let worst = peaks
            .iter()
            .map(|pk| pk.usage)
            .chain(lp::LP_QUANTITIES.iter().map(|&q| dense[q]))
            .fold(check.as_ref().map_or(0.0, |c| c.usage.max()), f64::max);
        if let Some(check) =
            check.filter(|c| c.singular_at.is_none() && worst <= 1.0 + CERT_TOLERANCE)
        {
            let crossings = p.problem.crossings_of(&profile.x2, self.t);
            // The six x2-dependent usages from the exact peaks (they include the dense
            // checker's), the hoist limits from the dense checker.
            let mut usage = check.usage;
            for q in lp::LP_QUANTITIES {
                usage.set(q, Some(dense[q]));
            }
            let plan = Box::new(Plan {
                method: Method::Optimal,
                transport_time: self.t,
                obstacle_time: crossings.first().map(|c| c.entry_time),
                crossings,
                usage,
                active_constraint: usage.active(),
                feasibility_checks: p.solves,
                solves: p.solves,
                start_method: None,
                // The infeasible end of the bracket is one of the LP at this σ with the
                // limit factors of these rounds (factors < 1 make it stricter than the
                // limits), and T*(σ) is not monotone in σ's local search: it proves
                // nothing about other σ or about a plan at that T (a duration just
                // below T* can plan). So no infeasible end is claimed.
                infeasible_below: 0.0,
                bracket_contains_optimum: false,
                profile: profile.clone(),
                params: p.problem.params,
                robust: None,
            });
            if !self.fixed {
                return Ok(Step::Done(Termination::Certified(plan)));
            }
            // At a fixed T the first certified candidate need not be the LP's best: its
            // dense peaks can be well above the LP grid's (the paper scenario, fixed
            // hoist, 5.62 s: 0.99964 against the LP's 0.973, and 5.61 s planned 0.97860).
            // The rounds go on with the limit factors of those peaks while the dense usage
            // is more than REFINE_THRESHOLD above the LP optimum; the lowest certified
            // usage is the plan.
            let u = plan.usage.max();
            let lower = self.certified.as_ref().is_none_or(|b| u < b.usage.max());
            if lower {
                self.certified = Some(plan);
            }
            if !lower
                || u <= self.solution.usage * (1.0 + REFINE_THRESHOLD)
                || self.round >= opts.max_refinements
            {
                return Ok(Step::Done(Termination::Certified(
                    self.certified.take().expect("a certified plan"),
                )));
            }
        } else if self.fixed {
            if let Some(end) =
                self.fixed_round(&peaks, &dense, check.as_ref(), worst, opts.max_refinements)
            {
                return Ok(Step::Done(match self.certified.take() {
                    Some(plan) => Termination::Certified(plan),
                    None => Termination::Exceeded(end),
                }));
            }
        }
        if self.round >= opts.max_refinements {
            if let Some(plan) = self.certified.take() {
                return Ok(Step::Done(Termination::Certified(plan)));
            }
            return Ok(Step::Done(Termination::Exhausted {
                rounds: self.round,
                transport_time: self.t,
                worst,
                dense,
            }));
        }
        self.round += 1;
        // Every DENSIFY_EVERY rounds without a certificate: the excesses keep moving to
        // other LP intervals (x2 waits at a bound, or a limit is active along a stretch),
        // so the LP grid is too coarse for this profile. Double it (at most twice).
        if self.round.is_multiple_of(DENSIFY_EVERY) && p.lp_taus.len() < 4 * opts.lp_grid_points {
            p.densify();
        }
        // Hoist limits do not depend on x2: raise the lower end of the time search (a
        // usage u of time power k at T is 1 at T·u^(1/k), `QuantitySpec::time_root`).
        if let Some(check) = &check {
            if Quantity::time_bounding_hoist().any(|q| check.usage.get(q) > 1.0 + CERT_TOLERANCE) {
                for q in Quantity::time_bounding_hoist() {
                    self.lo = self.lo.max(self.t * q.spec().time_root(check.usage.get(q)));
                }
            }
        }
        // Where the LP grid does not see a quantity's dense peak — it is not active on the
        // grid, or scaling its limit last round did not lower the peak — scaling cannot
        // help: its peaks are refined like large ones.
        let lp_peak = p.lp_grid_peaks(&profile, self.t, sigma, &self.extras);
        let mut refine_q = PerQuantity::<bool>::default();
        for q in lp::LP_QUANTITIES {
            if dense[q] > 1.0 + CERT_TOLERANCE {
                let active =
                    lp_peak[q] >= ACTIVE_FRACTION * self.targets[q] * self.solution.usage.min(1.0);
                // Scaling removes the excess in one round when it works; if it did not
                // even halve it, the grid is missing the peak.
                let stalled =
                    self.lowered[q] && dense[q] - 1.0 > STALL_FRACTION * (self.prev_dense[q] - 1.0);
                refine_q[q] = !active || stalled;
            }
        }
        // x2 behind the start or beyond the target between LP points (it waits there
        // while the hoist moves): bound the coefficients by the convex hull from then on.
        for k in 0..2 {
            p.hull[k] |= passed[k];
        }
        // Large excesses (and corridor violations): new LP points there.
        let mut refined = PerQuantity::<bool>::default();
        let mut any_big = false;
        for pk in &peaks {
            let forced = pk.quantity.is_some_and(|q| refine_q[q]);
            if pk.usage > 1.0 + REFINE_THRESHOLD || forced {
                any_big |= pk.usage > 1.0 + REFINE_THRESHOLD;
                if let Some(q) = pk.quantity {
                    refined[q] = true;
                }
                let in_lp = self
                    .extras
                    .iter()
                    .chain(&p.lp_taus)
                    .any(|&e| (e - pk.tau).abs() <= SAME_TAU);
                if pk.quantity.is_none() && pk.excess > 0.0 && in_lp {
                    // Past the corridor at an LP point: the LP met the row only to its
                    // tolerance. Tighten that row by twice the excess (and twice again if
                    // that was not enough).
                    match p
                        .corridor_margins
                        .iter_mut()
                        .find(|(t, _)| (*t - pk.tau).abs() <= SAME_TAU)
                    {
                        Some(entry) => entry.1 = (2.0 * entry.1).max(2.0 * pk.excess),
                        None => p.corridor_margins.push((pk.tau, 2.0 * pk.excess)),
                    }
                }
                if !self
                    .extras
                    .iter()
                    .any(|&e| (e - pk.tau).abs() <= SAME_EXTRA_TAU)
                {
                    self.extras.push(pk.tau);
                }
            }
        }
        // Other quantities: limit factor from the overshoot ratio, if that binds.
        let lp_peak = p.lp_grid_peaks(&profile, self.t, sigma, &self.extras);
        self.lowered = PerQuantity::<bool>::default();
        for q in lp::LP_QUANTITIES {
            if refined[q] || lp_peak[q] <= 0.0 {
                continue;
            }
            let rho = dense[q] / lp_peak[q];
            if rho * self.targets[q] > 1.0 + CERT_TOLERANCE {
                self.targets[q] = self.targets[q].min((1.0 - TARGET_MARGIN) / rho);
                self.lowered[q] = true;
            }
        }
        self.prev_dense = dense;
        if self.fixed {
            // The same T with the corrected LP; a program that cannot be solved any more
            // (the tightened corridor rows) leaves the best candidate.
            let setup = p.setup(sigma, &self.extras).with_targets(self.targets);
            match p.evaluate(&setup, sigma, self.t)? {
                lp::LpOutcome::Solved(sol) => self.solution = sol,
                _ => {
                    if let Some(plan) = self.certified.take() {
                        return Ok(Step::Done(Termination::Certified(plan)));
                    }
                    if let Some(best) = self.best {
                        return Ok(Step::Done(Termination::Exceeded(best)));
                    }
                }
            }
        } else if any_big && !self.fine {
            let (t, sol) = p.approximate_time(
                sigma,
                &self.extras,
                self.targets,
                self.t,
                self.lo,
                super::crossing_search::USAGE_TOLERANCE,
            )?;
            self.t = t;
            self.solution = sol;
        } else {
            let out = p.time_at(
                sigma,
                &self.extras,
                self.targets,
                self.t,
                self.lo,
                p.o.search.tolerance,
            )?;
            self.t = out.hi;
            self.lo = out.lo;
            self.solution = out.solution;
            self.fine = true;
        }
        Ok(Step::Next(Box::new(self)))
    }
}

impl Certification {
    /// At a fixed T, after a round that did not certify: records the candidate (usage as
    /// a certified plan reports it, and its worst corridor excess) and says whether the
    /// loop ends with the best candidate: a hoist limit is broken (x2 cannot change it,
    /// and σ was chosen at this T), the LP's own optimum is above 1 with the dense peaks
    /// within [`REFINE_THRESHOLD`] of it (the LP has seen the peaks, and its optimum,
    /// which further rows and smaller limit factors only raise, is above 1), or
    /// `max_refinements` rounds are done.
    fn fixed_round(
        &mut self,
        peaks: &[Peak],
        dense: &PerQuantity<f64>,
        check: Option<&Check>,
        worst: f64,
        max_rounds: usize,
    ) -> Option<Exceeded> {
        let mut usage = check.map_or_else(Usage::default, |c| c.usage);
        for q in lp::LP_QUANTITIES {
            usage.set(q, Some(dense[q]));
        }
        let corridor = peaks
            .iter()
            .filter(|pk| pk.quantity.is_none() && pk.excess > 0.0)
            .max_by(|a, b| a.excess.total_cmp(&b.excess))
            .map(|pk| (pk.tau, pk.excess));
        let candidate = Exceeded {
            duration: self.t,
            usage,
            corridor,
        };
        let best = match self.best {
            Some(b) if !candidate.better_than(&b) => b,
            _ => candidate,
        };
        self.best = Some(best);
        let hoist = Quantity::time_bounding_hoist().any(|q| usage.get(q) > 1.0 + CERT_TOLERANCE);
        let u = self.solution.usage;
        let settled = corridor.is_none() && u > 1.0 && worst <= u * (1.0 + REFINE_THRESHOLD);
        let singular = check.is_some_and(|c| c.singular_at.is_some());
        (hoist || settled || singular || self.round >= max_rounds).then_some(best)
    }
}

/// Keeps a trolley jerk limit, which is not a row of the LP (its order is not in the LP's
/// point jets): `plan` is certified for `s` without that limit; its profile is kept and
/// T raised, by bisection to `search.tolerance` between T (infeasible for the jerk) and
/// the first feasible T of the steps T·u^(1/3) (the jerk's usage u falls as T⁻³; the other
/// usages of a fixed τ-shape fall with T too), until the dense check
/// ([`crate::search::dense_check`], every row of the table) passes. The bisection's
/// infeasible end is that of the fixed profile only, so the result claims none
/// (`infeasible_below = 0`, `bracket_contains_optimum = false`): a profile planned with
/// the jerk in the LP could be faster.
pub(super) fn slow_to_jerk_limit(p: &Problem<'_>, o: &PlanOptions, plan: Plan) -> Result<Plan> {
    let grid = Grid::new(plan.profile.clone(), &p.grid);
    let check = |t: f64| crate::search::dense_check(&grid, t, &o.search);
    let mut checks = 1;
    let first = check(plan.transport_time);
    // A fixed duration is not raised: the plan at that T keeps the jerk or is refused.
    if let (Some(duration), false) = (o.duration, first.feasible()) {
        return Err(Error::Infeasible {
            reason: InfeasibleReason::Duration {
                duration,
                at_fraction: None,
            },
            usage: Box::new(first.usage),
        });
    }
    let (mut lo, mut hi, mut at_hi) = if first.feasible() {
        (plan.infeasible_below, plan.transport_time, first)
    } else {
        let mut lo = plan.transport_time;
        let mut c = first;
        loop {
            crate::cancel::check(crate::cancel::Loop::Certification)?;
            // At least 1e-6 of T per step, so that a usage a hair above 1 ends.
            let step = c
                .usage
                .get(Quantity::TrolleyJerk)
                .max(1.0)
                .cbrt()
                .max(1.0 + 1e-6);
            let t = (c.transport_time * step).min(o.search.upper);
            let next = check(t);
            checks += 1;
            if next.feasible() {
                break (lo, t, next);
            }
            if t >= o.search.upper {
                return Err(Error::Infeasible {
                    reason: InfeasibleReason::UpperBoundInfeasible {
                        upper: o.search.upper,
                    },
                    usage: Box::new(next.usage),
                });
            }
            lo = t;
            c = next;
        }
    };
    let raised = hi > plan.transport_time;
    if raised {
        while hi - lo > o.search.tolerance {
            crate::cancel::check(crate::cancel::Loop::Certification)?;
            let mid = 0.5 * (lo + hi);
            let c = check(mid);
            checks += 1;
            if c.feasible() {
                (hi, at_hi) = (mid, c);
            } else {
                lo = mid;
            }
        }
    }
    let crossings = p.crossings_of(&plan.profile.x2, hi);
    // The certified usages stay where T did not move (they are the certification's exact
    // peaks); the jerk's comes from the dense check.
    let mut usage = at_hi.usage;
    if !raised {
        usage = plan.usage;
        usage.set(
            Quantity::TrolleyJerk,
            at_hi.usage.try_get(Quantity::TrolleyJerk),
        );
    }
    Ok(Plan {
        transport_time: hi,
        obstacle_time: crossings.first().map(|c| c.entry_time),
        crossings,
        usage,
        active_constraint: usage.active(),
        feasibility_checks: plan.feasibility_checks + checks,
        // `lo` is infeasible for this profile only; a profile planned at that T could
        // keep the jerk (see above): no infeasible end is claimed.
        infeasible_below: 0.0,
        bracket_contains_optimum: false,
        ..plan
    })
}

/// `plan`'s profile (x2 and y2 as functions of τ = t/T) stretched to the transport time
/// `t`, if the dense check ([`crate::search::dense_check`], every row of the table)
/// passes there; `None` if it does not. The payload's path is the same curve, so its
/// clearance over the obstacles is unchanged. The result is a fixed-duration plan
/// (`bracket_contains_optimum = false`, `infeasible_below = 0`).
pub(super) fn stretched(p: &Problem<'_>, o: &PlanOptions, plan: &Plan, t: f64) -> Option<Plan> {
    let grid = Grid::new(plan.profile.clone(), &p.grid);
    let check = crate::search::dense_check(&grid, t, &o.search);
    if !check.feasible() {
        return None;
    }
    let crossings = p.crossings_of(&plan.profile.x2, t);
    Some(Plan {
        transport_time: t,
        obstacle_time: crossings.first().map(|c| c.entry_time),
        crossings,
        usage: check.usage,
        active_constraint: check.usage.active(),
        feasibility_checks: plan.feasibility_checks + 1,
        infeasible_below: 0.0,
        bracket_contains_optimum: false,
        ..plan.clone()
    })
}
