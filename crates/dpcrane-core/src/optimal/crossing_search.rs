//! The search on the crossing parameter σ at a fixed T: u*(T, σ) and its slope from
//! the LP's dual values, minimized by tangent intersection with bisection as safeguard.

use crate::constraints::{FlatProfile, Grid};
use crate::error::{format_value, Error, Result};
use crate::quantity::{PerQuantity, Quantity};

use super::fixed::FixedHoist;
use super::lp::{self, LpOutcome, LpSolution};

/// Step of the central differences in σ of the rows and the hoist usage (du*/dσ): σ is
/// of order 0.5, so ±1e-6 balances the rounding of the rows (~1e-16/1e-6) against the
/// curvature error (~1e-12).
pub const SIGMA_DIFFERENCE_STEP: f64 = 1e-6;

/// Most steps that shrink the σ bracket: each takes at least 1 % off its width (the clamp
/// of the tangent intersection), and after two steps on the same side one bisects it, so
/// 60 steps halve a bracket in [0, 1] at least 20 times (to below 1e-6).
pub const MAX_SHRINK_STEPS: usize = 60;

/// The tangent intersection is kept this fraction of the bracket inside its ends, so that
/// every shrinking step removes at least that much.
pub const TANGENT_CLAMP: f64 = 0.01;

/// After this many shrinking steps on the same side of the bracket the next one bisects
/// (the tangents of a curved minimum converge from one side only).
pub const MAX_SAME_SIDE: usize = 2;

/// |u* − 1| to which T0 ≈ T*(σ0) is found before the σ search: that search only needs T
/// near T*, since argmin_σ u*(T, σ) barely moves with T.
pub const COARSE_USAGE_TOLERANCE: f64 = 0.01;

/// |u* − 1| to which T*(σ) is found before certification (which brackets T* to
/// `search.tolerance` itself).
pub const USAGE_TOLERANCE: f64 = 1e-3;

/// Largest first step of the σ search's bracketing (it doubles from there), as a
/// fraction of [`tau_min`, `tau_max`] at most a quarter of it.
///
/// [`tau_min`]: crate::scenario::OptimalOptions::tau_min
/// [`tau_max`]: crate::scenario::OptimalOptions::tau_max
pub const SIGMA_STEP: f64 = 0.02;

/// Passes of σ search and time search at most: the second and third run in a narrow
/// bracket around σ* and are needed only when T moved by more than [`T_MOVED`]; on the
/// scenarios tried T settles in two.
pub const MAX_PASSES: usize = 3;

/// Relative change of T between passes below which σ* is kept (σ* barely moves with T).
pub const T_MOVED: f64 = 0.02;

/// Half-width of the narrow σ bracket of later passes, in units of its step
/// max(10 `tau_tolerance`, [`NARROW_STEP`]).
const NARROW_HALF_WIDTH: f64 = 2.0;

/// Smallest step of a narrow σ bracket.
pub const NARROW_STEP: f64 = 0.005;

/// Points of the uniform scan of u*(T, σ) over [`tau_min`, `tau_max`] (ends included) of
/// [`FixedHoist::sigma_multistart`]: u*(T, ·) has several local minima on some scenarios
/// (a 12 m move over a box: the search from σ0 alone ended at usage 1.406 where σ near
/// 0.26 gives 1.002), and 13 points put one within 0.05 of every minimum of the default
/// range.
///
/// [`tau_min`]: crate::scenario::OptimalOptions::tau_min
/// [`tau_max`]: crate::scenario::OptimalOptions::tau_max
pub const SIGMA_SCAN_POINTS: usize = 13;

/// Local searches [`FixedHoist::sigma_multistart`] starts from the best local minima of its
/// scan (each within one scan step either side).
pub const SIGMA_SCAN_STARTS: usize = 2;

/// A crossing parameter σ and u*(T, σ) there.
type SigmaValue = (f64, f64);

impl FixedHoist<'_> {
    /// Steps (1)–(3) of the module docs: the crossing parameter σ* and a T with
    /// |u*(T, σ*) − 1| ≤ [`USAGE_TOLERANCE`], with the LP optimum there; from the first
    /// guess `guess` and the lower end `lo` of the time search. Without obstacles σ does
    /// not enter and only T is searched.
    pub(super) fn crossing_and_time(
        &mut self,
        guess: f64,
        lo: f64,
    ) -> Result<(f64, f64, LpSolution)> {
        let ones = PerQuantity([1.0; Quantity::COUNT]);
        let sigma0 = self.sigma0();
        if self.problem.spans.is_empty() {
            let (t, sol) = self.approximate_time(sigma0, &[], ones, guess, lo, USAGE_TOLERANCE)?;
            return Ok((sigma0, t, sol));
        }
        let mut sigma = sigma0;
        let (a, b) = (self.opts.tau_min, self.opts.tau_max);
        let step = SIGMA_STEP.min(0.25 * (b - a));
        // (1) T0 ≈ T*(σ0). When no T up to search.upper is feasible at σ0, another σ may
        // have one: σ is chosen at search.upper ([`FixedHoist::sigma_multistart`]), and T0
        // is searched there (the error stands if no σ is feasible at search.upper).
        let (mut t_sigma, first) =
            match self.approximate_time(sigma0, &[], ones, guess, lo, COARSE_USAGE_TOLERANCE) {
                Err(e @ Error::Infeasible { .. }) => {
                    let upper = self.o.search.upper;
                    let ((s1, u1), _) = self.sigma_multistart(upper, a, b, &[sigma0], step)?;
                    if u1.is_nan() || u1 > 1.0 {
                        return Err(e);
                    }
                    sigma = s1;
                    let guess = guess.min(upper * u1.max(0.25).sqrt());
                    self.approximate_time(s1, &[], ones, guess, lo, COARSE_USAGE_TOLERANCE)?
                }
                other => other?,
            };
        let mut start = Some(first);
        // (2) σ* = argmin u*(T0, σ); (3) T*(σ*); again in a narrow bracket if T moved.
        let mut bracket = (a, b, step);
        let mut pass = 0;
        loop {
            crate::cancel::check(crate::cancel::Loop::CrossingSearch)?;
            let (best, u_best) = self.sigma_search(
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
            let (t, sol) = self.approximate_time(sigma, &[], ones, guess, lo, USAGE_TOLERANCE)?;
            pass += 1;
            if pass == MAX_PASSES || (t - t_sigma).abs() <= T_MOVED * t_sigma {
                return Ok((sigma, t, sol));
            }
            t_sigma = t;
            start = Some(sol);
            let narrow = (10.0 * self.opts.tau_tolerance).max(NARROW_STEP);
            bracket = (
                (sigma - NARROW_HALF_WIDTH * narrow).max(a),
                (sigma + NARROW_HALF_WIDTH * narrow).min(b),
                narrow,
            );
        }
    }

    /// At the fixed transport time `t` (`planner.duration`): the crossing parameters to
    /// certify at t, best LP value first. σ* = argmin_σ u*(t, σ) (step (2) of the module
    /// docs at t itself, from σ0, from `hint` (the σ of the searched plan, if known) and
    /// from a scan of the range: [`FixedHoist::sigma_multistart`]), then the local optimum
    /// from σ0 alone if it is another σ: the LP's value on its grid is not the certified
    /// usage, which can favour it (paper scenario at 10 s: 0.416 against 0.420). Without
    /// obstacles σ does not enter: σ0 only.
    pub(super) fn crossings_at(&mut self, t: f64, hint: Option<f64>) -> Result<Vec<f64>> {
        let sigma0 = self.sigma0();
        if self.problem.spans.is_empty() {
            return Ok(vec![sigma0]);
        }
        let (a, b) = (self.opts.tau_min, self.opts.tau_max);
        let step = SIGMA_STEP.min(0.25 * (b - a));
        let mut starts = vec![sigma0];
        starts.extend(hint.filter(|h| h.is_finite()).map(|h| h.clamp(a, b)));
        let (best, locals) = self.sigma_multistart(t, a, b, &starts, step)?;
        let mut out = vec![best.0];
        if (locals[0].0 - best.0).abs() > self.opts.tau_tolerance {
            out.push(locals[0].0);
        }
        Ok(out)
    }

    /// The LP optimum at the fixed transport time `t` for σ. A t at which the hoist
    /// profile of σ is singular is refused with [`crate::InfeasibleReason::Duration`].
    pub(super) fn lp_at(&mut self, sigma: f64, t: f64) -> Result<LpSolution> {
        let setup = self.setup(sigma, &[]);
        match self.evaluate(&setup, sigma, t)? {
            LpOutcome::Solved(sol) => Ok(sol),
            LpOutcome::Singular => Err(self.singular_at_duration(sigma, t)),
            LpOutcome::Infeasible => Err(Error::Solver(format!(
                "at planner.duration = {} s no x2 meets the rest conditions, the obstacle crossings and the corridor",
                format_value(t)
            ))),
            LpOutcome::Failed(msg) => Err(self.solver_error(format!(
                "the LP at planner.duration = {} s failed ({msg})",
                format_value(t)
            ))),
        }
    }

    /// The refusal of a T at which the hoist profile of σ is singular: the crate's dense
    /// check of that hoist profile (with the paper's x2; the singularity ÿ2 ≥ g is one of
    /// y2 alone) at T, as [`crate::search::duration_infeasible`] reports it.
    fn singular_at_duration(&self, sigma: f64, t: f64) -> Error {
        let profile = FlatProfile {
            x2: self.problem.polynomial_profile().x2,
            y2: self.hoist(sigma),
        };
        let check = Grid::new(profile, &self.problem.grid).check(t);
        crate::search::duration_infeasible(t, check)
    }

    /// u*(T, σ) and du*/dσ (+∞, 0 where singular or infeasible), for the τs search; where
    /// the optional hoist limits bind harder than the LP's limits, their usage and slope
    /// instead ([`FixedHoist::with_hoist`]).
    ///
    /// The slope is the envelope-theorem sensitivity of the LP optimum: with the dual
    /// values z_r of the final subset program, du*/dσ = Σ_r z_r ∂g_r/∂σ, where g_r is row
    /// r (quantity q(τ_r)/L_q ∓ u, or X(τ_k) − x_k for a crossing) evaluated at the optimal
    /// coefficients; ∂g_r/∂σ comes from central differences (±1e-6) of the hoist profile
    /// and of the crossing times.
    pub(super) fn usage_and_slope(&mut self, sigma: f64, t: f64) -> Result<(f64, f64)> {
        let setup = self.setup(sigma, &[]);
        if t <= setup.singular_time() * (1.0 + lp::SINGULAR_MARGIN) {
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
    pub(super) fn with_hoist(&self, sol: &LpSolution, sigma: f64, t: f64) -> Result<(f64, f64)> {
        let uh = self.hoist_usage(sigma, t);
        if uh > sol.usage {
            let eps = SIGMA_DIFFERENCE_STEP;
            let slope =
                (self.hoist_usage(sigma + eps, t) - self.hoist_usage(sigma - eps, t)) / (2.0 * eps);
            Ok((uh, slope))
        } else {
            Ok((sol.usage, self.slope(sol, sigma, t)?))
        }
    }

    /// Usage of the optional hoist limits that bound T ([`Quantity::time_bounding_hoist`])
    /// at T for σ: each exact τ-peak over Tᵏ times its limit (max |Y′|/(T l̇1max),
    /// max |Y″|/(T² l̈1max), max |Y‴|/(T³ l1⁽³⁾max)); 0 when none is set.
    pub(super) fn hoist_usage(&self, sigma: f64, t: f64) -> f64 {
        let e = self.hoist_extrema(sigma);
        let mut u: f64 = 0.0;
        for q in Quantity::time_bounding_hoist() {
            if let Some(limit) = self.problem.limits.get(q) {
                u = u.max(e.peaks[q] / (q.spec().time_scale(t) * limit));
            }
        }
        u
    }

    /// du*/dσ at the LP optimum `sol` (see [`FixedHoist::usage_and_slope`]).
    pub(super) fn slope(&self, sol: &LpSolution, sigma: f64, t: f64) -> Result<f64> {
        let curve = sol.curve(&self.basis)?;
        let big_g = self.problem.consts().gravity * t * t;
        let lim = lp::tau_limits(&self.problem.limits, t);
        let (c, l2) = (
            self.problem.consts().hook_ratio,
            self.problem.consts().sling_length,
        );
        let eps = SIGMA_DIFFERENCE_STEP;
        let g_sum = |sg: f64| -> f64 {
            let sp = sigma + sg * eps;
            let y2 = self.hoist(sp);
            let cr = self.crossings(sp);
            let mut acc = 0.0;
            for &(row, z) in &sol.duals {
                let g = match row {
                    lp::DualRow::Crossing(k) => {
                        curve.value(cr[k].tau) - (cr[k].x - self.problem.start)
                    }
                    lp::DualRow::Quantity { tau, row, crossing } => {
                        let tau = crossing.map_or(tau, |k| cr[k].tau);
                        let q = row.quantity;
                        let x: crate::jet::Jet<7> = curve.jet(tau);
                        let y: crate::jet::Jet<7> = y2.jet_side(tau, true);
                        let signed = lp::signed_quantities(&x.0, &y, big_g, c, l2);
                        let v = lp::signed(&signed, q) / lim[q];
                        match row.side {
                            lp::Side::Upper => v,
                            lp::Side::Lower => -v,
                        }
                    }
                };
                acc += z * g;
            }
            acc
        };
        Ok((g_sum(1.0) - g_sum(-1.0)) / (2.0 * eps))
    }

    /// argmin_σ u*(T, σ) on [a, b] and the minimum, from several starts: the local search
    /// [`FixedHoist::sigma_search`] from each of `starts` (step `step`), then a uniform scan
    /// of [`SIGMA_SCAN_POINTS`] points on [a, b], and the local search again from its
    /// best [`SIGMA_SCAN_STARTS`] local minima, each within one scan step either side.
    /// The best value of all wins (the first in that order on a tie); returned with the
    /// results of the local searches from `starts`, in their order.
    pub(super) fn sigma_multistart(
        &mut self,
        t: f64,
        a: f64,
        b: f64,
        starts: &[f64],
        step: f64,
    ) -> Result<(SigmaValue, Vec<SigmaValue>)> {
        let mut best = (starts.first().copied().unwrap_or(a), f64::INFINITY);
        let mut locals = Vec::with_capacity(starts.len());
        for &x0 in starts {
            let r = self.sigma_search(t, a, b, x0, None, step)?;
            locals.push(r);
            if r.1 < best.1 {
                best = r;
            }
        }
        let n = SIGMA_SCAN_POINTS;
        let h = (b - a) / (n - 1) as f64;
        let mut scan = Vec::with_capacity(n);
        for i in 0..n {
            let x = if i + 1 == n { b } else { a + h * i as f64 };
            let f = self.usage_and_slope(x, t)?.0;
            if f < best.1 {
                best = (x, f);
            }
            scan.push((x, f));
        }
        let mut minima: Vec<(f64, f64)> = (0..n)
            .filter(|&i| {
                let f = scan[i].1;
                f.is_finite()
                    && (i == 0 || f <= scan[i - 1].1)
                    && (i + 1 == n || f <= scan[i + 1].1)
            })
            .map(|i| scan[i])
            .collect();
        minima.sort_by(|p, q| p.1.total_cmp(&q.1));
        for &(x, _) in minima.iter().take(SIGMA_SCAN_STARTS) {
            let (lo, hi) = ((x - h).max(a), (x + h).min(b));
            let r = self.sigma_search(t, lo, hi, x, None, 0.25 * h)?;
            if r.1 < best.1 {
                best = r;
            }
        }
        Ok((best, locals))
    }

    /// argmin_σ u*(T, σ) on [a, b] and the minimum, starting from x0 (with its LP optimum
    /// at T when known), using the values
    /// and slopes of [`FixedHoist::usage_and_slope`]: bracket the sign change of the slope
    /// (steps of `step`, doubling, or secant steps on the slope), then shrink the bracket
    /// by intersecting the tangents at its ends (exact for a V-shaped minimum), with
    /// bisection as the safeguard, to `tau_tolerance`.
    pub(super) fn sigma_search(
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
            crate::cancel::check(crate::cancel::Loop::CrossingSearch)?;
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
        for _ in 0..MAX_SHRINK_STEPS {
            crate::cancel::check(crate::cancel::Loop::CrossingSearch)?;
            let w = r.0 - l.0;
            if w <= tol {
                break;
            }
            let mut x = 0.5 * (l.0 + r.0);
            if l.1.is_finite() && r.1.is_finite() && l.2 < 0.0 && r.2 > 0.0 && same < MAX_SAME_SIDE
            {
                let xi = (r.1 - l.1 + l.2 * l.0 - r.2 * r.0) / (l.2 - r.2);
                if xi.is_finite() {
                    x = xi.clamp(l.0 + TANGENT_CLAMP * w, r.0 - TANGENT_CLAMP * w);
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
