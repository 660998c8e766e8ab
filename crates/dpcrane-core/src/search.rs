//! Time search, Algorithm 1 of the paper, and a faster bracketing variant.
//!
//! Both keep the invariant of Algorithm 1: `lo` infeasible, `hi` feasible, and stop when
//! `hi − lo ≤ δ`, returning `hi`. `upper` is checked first; when it is infeasible the
//! search fails with a typed error instead of returning it. The lower end is only assumed
//! infeasible when it is 0; a positive `search.lower` the search ends next to is checked,
//! and when it is feasible it is the result, flagged `bracket_contains_optimum = false`.
//! Every T declared feasible passed a dense check whose peaks are polished to the true
//! local peaks ([`dense_check`]).
//!
//! * [`SearchAlgorithm::Bisection`]: T = (T1 + T2)/2 each step (the paper's), run as
//!   [`bisection_verified`]: the midpoints are decided by exact probes at known peak
//!   locations and only the final `hi` (plus any step found wrong) gets a dense check —
//!   the same T* as a dense check at every midpoint, with ~2.6 instead of 19 dense checks.
//! * [`SearchAlgorithm::Itp`]: the ITP method (Oliveira & Takahashi 2020) on the peak
//!   usage minus one: regula-falsi steps truncated and projected into a shrinking interval
//!   around the midpoint, so it never needs more checks than bisection and usually needs
//!   far fewer. Feasibility stays the sign test, so under monotone feasibility both
//!   methods bracket the same threshold and their results differ by less than δ.

use crate::constraints::{Check, Grid, ProbeSet};
use crate::error::{Error, InfeasibleReason, Result};
use crate::kernel::KERNEL_QUANTITIES;
use crate::numeric::INV_GOLDEN_RATIO;
use crate::quantity::Quantity;
use crate::scenario::{Search, SearchAlgorithm};

pub use crate::scenario::MIN_GRID_POINTS;

/// What the time search found.
#[derive(Debug, Clone)]
pub struct SearchOutcome {
    /// T*: the feasible end of the final bracket, s.
    pub transport_time: f64,
    /// The infeasible end of the final bracket, s: a T the search found infeasible, or
    /// `search.lower` when that was found infeasible (or is 0: no motion takes no time).
    /// 0 when `search.lower` itself is feasible (see `bracket_contains_optimum`).
    pub infeasible_below: f64,
    /// False when `search.lower` > 0 is itself feasible: then `transport_time` is
    /// `search.lower`, T* may be shorter, and nothing below `search.lower` was checked.
    pub bracket_contains_optimum: bool,
    /// Number of transport times decided: the check at `upper` plus one per step of the
    /// search (the count of Algorithm 1).
    pub checks: usize,
    /// How many of those were dense checks (the rest were settled by probes).
    pub dense_checks: usize,
    /// The check at T*.
    pub at_optimum: Check,
}

/// Finds the smallest feasible transport time on `grid` within `search`.
///
/// Both algorithms first evaluate the quantities at the peak locations of earlier dense
/// checks ([`Grid::probe_set`]): those are exact values of the constrained quantities, so
/// a probe above a limit proves T infeasible without a dense check. A T is only ever
/// declared feasible by a dense check with polished peaks ([`dense_check`]), so T* and
/// its reported usage always come from the full grid and the exact peaks.
///
/// Bisection runs Algorithm 1's midpoint sequence with the probe as its oracle and then
/// verifies the final `hi` with one dense check ([`bisection_verified`]): the result is
/// the same T* as Algorithm 1 with a dense check at every midpoint, with a handful of
/// dense checks instead of one per feasible midpoint.
///
/// Algorithm 1 takes the lower end as infeasible. That holds for `search.lower = 0` (no
/// motion takes no time); a positive `search.lower` is checked when the search ends next
/// to it, and if it is feasible the result is `search.lower` itself with
/// `bracket_contains_optimum = false` and `infeasible_below = 0` (nothing below it was
/// checked).
pub fn minimal_time(grid: &Grid, search: &Search) -> Result<SearchOutcome> {
    match search.algorithm {
        SearchAlgorithm::Bisection => bisection_verified(grid, search),
        SearchAlgorithm::Itp => {
            let mut probes = ProbeSet::new();
            let mut dense = 0;
            let mut out = minimal_time_with(
                |t| {
                    if !probes.is_empty() {
                        let p = grid.probe_set(t, &probes);
                        if !p.feasible() {
                            return p;
                        }
                    }
                    let c = dense_check(grid, t, search);
                    dense += 1;
                    if c.singular_at.is_none() {
                        probes = ProbeSet::new();
                        for q in x2_kinds(grid) {
                            grid.add_probe(&mut probes, c.peak_fraction[q]);
                        }
                    }
                    c
                },
                search,
            )?;
            out.dense_checks = dense;
            Ok(out)
        }
    }
}

/// The x2-dependent constraints whose limit is set — the map kernel's quantities: the
/// paper's limits (30)–(32) and the trolley jerk: their peaks lie between grid points
/// (the hoist limits' extrema are located exactly when the grid is built). In reporting
/// order.
fn x2_kinds(grid: &Grid) -> impl Iterator<Item = Quantity> + '_ {
    Quantity::ALL
        .into_iter()
        .filter(|&q| KERNEL_QUANTITIES.contains(&q) && grid.limits().get(q).is_some())
}

/// Width in τ below which a polished peak's location is not narrowed further. The value
/// is then exact to about ½ |q″| (1e-8)², relative 2e-13 for |q″|/q up to 4e3 (peaks
/// ten times narrower than the order-15 polynomial's).
pub const POLISH_TOLERANCE: f64 = 1e-8;

/// Brent's relative term ε|x| of the stopping tolerance ([`brent_max`]): a few ulps
/// (4.5 `f64::EPSILON`), so that for τ ∈ [0, 1] the absolute [`POLISH_TOLERANCE`]
/// governs and the relative term only keeps the bracket above rounding.
const BRENT_RELATIVE_TOLERANCE: f64 = 1e-15;

/// Most exact evaluations of one peak's polish (Brent's method needs 6–12).
const POLISH_EVALUATIONS: usize = 40;

/// [`Grid::check`] with the peak of each x2-dependent constraint polished: the check
/// evaluates every sampled local maximum near the top exactly once, at the vertex of
/// the parabola through three samples, which on a coarse grid is below the true peak
/// (on 101 points the trolley velocity peak of the paper's plan by 2e-5). Each of the x2-dependent
/// peaks is located to [`POLISH_TOLERANCE`] by Brent's method (parabolic steps with
/// golden-section safeguard) on exact evaluations ([`Grid::probe`]) within one grid
/// interval either side of the check's peak location. Every value is an exact value of
/// the quantity, so a polished usage is never above the true peak, and is the true peak
/// of that local maximum. All are polished, also those well below their limit: the
/// polish can find a neighbouring local maximum above the limit (seen in fuzzed
/// scenarios), and the usage at T* is reported. Singular checks are returned as they are.
pub fn dense_check(grid: &Grid, t: f64, search: &Search) -> Check {
    let mut c = grid.check(t);
    polish(grid, &mut c, search);
    c
}

/// Polishes the peaks of the x2-dependent constraints of a dense check.
fn polish(grid: &Grid, c: &mut Check, search: &Search) {
    if c.singular_at.is_some() {
        return;
    }
    let t = c.transport_time;
    let h = 1.0 / (search.grid_points.max(3) - 1) as f64;
    for k in x2_kinds(grid) {
        let at = c.peak_fraction[k];
        let f = |tau: f64| grid.probe(t, &[tau]).usage.get(k);
        let (a, b) = ((at - h).max(0.0), (at + h).min(1.0));
        let (tau, value) = brent_max(f, a, b, at, POLISH_TOLERANCE, POLISH_EVALUATIONS);
        if value > c.usage.get(k) {
            c.usage.set(k, Some(value));
            c.peak_fraction[k] = tau;
        }
    }
}

/// A local maximum of `f` on [a, b] from `x0` ∈ [a, b] by Brent's method (successive
/// parabolic interpolation with golden-section steps as the safeguard; Brent 1973,
/// ch. 5), to a bracket of about 2·`tol`, with at most `max_eval` evaluations besides
/// f(x0). Returns the best point evaluated and its value.
fn brent_max(
    f: impl Fn(f64) -> f64,
    mut a: f64,
    mut b: f64,
    x0: f64,
    tol: f64,
    max_eval: usize,
) -> (f64, f64) {
    // (3 − √5)/2 = 1 − 1/φ (the subtraction is exact).
    const GOLDEN: f64 = 1.0 - INV_GOLDEN_RATIO;
    // Minimizes g = −f.
    let g = |x: f64| {
        let v = -f(x);
        // NaN is never a better point.
        if v.is_nan() {
            f64::INFINITY
        } else {
            v
        }
    };
    let (mut x, mut w, mut v) = (x0, x0, x0);
    let gx = g(x0);
    let (mut fx, mut fw, mut fv) = (gx, gx, gx);
    let (mut d, mut e) = (0.0f64, 0.0f64);
    for _ in 0..max_eval {
        let m = 0.5 * (a + b);
        let tol1 = tol + BRENT_RELATIVE_TOLERANCE * x.abs();
        let tol2 = 2.0 * tol1;
        if (x - m).abs() <= tol2 - 0.5 * (b - a) {
            break;
        }
        let mut golden = true;
        if e.abs() > tol1 {
            let r = (x - w) * (fx - fv);
            let mut q = (x - v) * (fx - fw);
            let mut p = (x - v) * q - (x - w) * r;
            q = 2.0 * (q - r);
            if q > 0.0 {
                p = -p;
            }
            q = q.abs();
            let e_prev = e;
            e = d;
            if p.abs() < (0.5 * q * e_prev).abs() && p > q * (a - x) && p < q * (b - x) {
                d = p / q;
                let u = x + d;
                if u - a < tol2 || b - u < tol2 {
                    d = if x < m { tol1 } else { -tol1 };
                }
                golden = false;
            }
        }
        if golden {
            e = if x < m { b - x } else { a - x };
            d = GOLDEN * e;
        }
        let u = if d.abs() >= tol1 {
            x + d
        } else {
            x + tol1.copysign(d)
        };
        let fu = g(u);
        if fu <= fx {
            if u < x {
                b = x;
            } else {
                a = x;
            }
            (v, fv) = (w, fw);
            (w, fw) = (x, fx);
            (x, fx) = (u, fu);
        } else {
            if u < x {
                a = u;
            } else {
                b = u;
            }
            if fu <= fw || w == x {
                (v, fv) = (w, fw);
                (w, fw) = (u, fu);
            } else if fu <= fv || v == x || v == w {
                (v, fv) = (u, fu);
            }
        }
    }
    (x, -fx)
}

/// A positive `search.lower` that the search ended next to (`lo` still at it) is not
/// known to be infeasible: decide it with `check` (which returns the check and how many
/// dense checks it took). If it is feasible, it is the result, with
/// `bracket_contains_optimum = false` and `infeasible_below = 0`.
fn settle_lower_end(
    out: SearchOutcome,
    search: &Search,
    check: impl FnOnce(f64) -> (Check, usize),
) -> SearchOutcome {
    let lower = search.lower;
    if !(lower > 0.0 && out.infeasible_below == lower) {
        return out;
    }
    let (c, dense) = check(lower);
    let dense_checks = out.dense_checks + dense;
    if !c.feasible() {
        return SearchOutcome {
            checks: out.checks + 1,
            dense_checks,
            ..out
        };
    }
    SearchOutcome {
        transport_time: lower,
        infeasible_below: 0.0,
        bracket_contains_optimum: false,
        checks: out.checks + 1,
        dense_checks,
        at_optimum: c,
    }
}

/// Algorithm 1 (bisection) with probes as the oracle and dense verification.
///
/// Every midpoint is decided by the probe set: "infeasible" is a proof (an exact value
/// above a limit); "feasible" is provisional. When the bracket is closed, its `hi` is
/// checked on the dense grid. If it passes, every provisional "feasible" on the path
/// was at a T ≥ `hi` and is feasible too under the monotone feasibility that Algorithm 1
/// itself assumes, so the path — and T* — is exactly the one a dense check at every
/// midpoint gives. If it fails, the dense check's peaks join the probe set, the step that
/// set `hi` is corrected (`lo = hi`, `hi` back to its previous value) and the midpoint
/// sequence continues from there; after three such corrections every remaining
/// midpoint gets a dense check, as in Algorithm 1. `checks` counts the midpoints of the final path plus
/// the check at `upper` (what Algorithm 1 would count); `dense_checks` the dense ones.
pub fn bisection_verified(grid: &Grid, search: &Search) -> Result<SearchOutcome> {
    /// After this many failed verifications the remaining midpoints get a dense check
    /// each (Algorithm 1 as written), so a probe set that keeps missing a peak cannot
    /// cost more dense checks than the plain search.
    const MAX_CORRECTIONS: usize = 3;
    let upper = search.upper;
    let top = dense_check(grid, upper, search);
    let mut dense = 1;
    if !top.feasible() {
        return Err(upper_infeasible(upper, top));
    }
    let mut probes = ProbeSet::new();
    let learn = |probes: &mut ProbeSet, c: &Check| {
        if c.singular_at.is_none() {
            for q in x2_kinds(grid) {
                grid.add_probe(probes, c.peak_fraction[q]);
            }
        }
    };
    learn(&mut probes, &top);
    let tol = search.tolerance;
    let (mut lo, mut hi) = (search.lower, upper);
    // The dense check of `hi` once it is verified (`upper` is).
    let mut hi_check = Some(top);
    // Each step that lowered hi: (the hi it replaced, its dense check if verified, path
    // length before the step).
    let mut replaced: Vec<(f64, Option<Check>, usize)> = Vec::new();
    let mut steps = 0usize;
    let mut corrections = 0usize;
    let best = loop {
        while hi - lo > tol {
            crate::cancel::check(crate::cancel::Loop::Bisection)?;
            let t = 0.5 * (lo + hi);
            if !grid.probe_set(t, &probes).feasible() {
                lo = t;
            } else if corrections >= MAX_CORRECTIONS {
                let c = dense_check(grid, t, search);
                dense += 1;
                if c.feasible() {
                    replaced.push((hi, hi_check.replace(c), steps));
                    hi = t;
                } else {
                    learn(&mut probes, &c);
                    lo = t;
                }
            } else {
                replaced.push((hi, hi_check.take(), steps));
                hi = t;
            }
            steps += 1;
        }
        if let Some(c) = hi_check {
            break c;
        }
        let c = dense_check(grid, hi, search);
        dense += 1;
        if c.feasible() {
            break c;
        }
        // The step that set `hi` had the wrong answer: correct it and go on from there.
        // (`hi` is unverified only if a step set it, so the stack is not empty.)
        learn(&mut probes, &c);
        corrections += 1;
        loop {
            let Some((previous, previous_check, before)) = replaced.pop() else {
                // Not reached (an unverified hi was set by a step), but never loop on it:
                // fall back to the verified `upper`.
                (hi, hi_check) = (upper, Some(top));
                break;
            };
            steps = before + 1;
            lo = hi;
            hi = previous;
            hi_check = previous_check;
            // An unverified hi that the grown probe set now proves infeasible was also a
            // wrong step: correct it the same way, without a dense check.
            if hi_check.is_some() || grid.probe_set(hi, &probes).feasible() {
                break;
            }
        }
    };
    let out = SearchOutcome {
        transport_time: hi,
        infeasible_below: lo,
        bracket_contains_optimum: true,
        checks: steps + 1,
        dense_checks: dense,
        at_optimum: best,
    };
    Ok(settle_lower_end(out, search, |t| {
        let p = grid.probe_set(t, &probes);
        if p.feasible() {
            (dense_check(grid, t, search), 1)
        } else {
            (p, 0)
        }
    }))
}

/// The plan at a given transport time (`planner.duration`) instead of a search: one dense
/// check with polished peaks ([`dense_check`]) at `duration`. Feasible: the outcome, with
/// `checks = dense_checks = 1`, `infeasible_below = 0` and `bracket_contains_optimum =
/// false` (nothing else was checked). Otherwise [`Error::Infeasible`] with
/// [`InfeasibleReason::Duration`] and the check's usage.
pub fn fixed_time(grid: &Grid, duration: f64, search: &Search) -> Result<SearchOutcome> {
    fixed_time_with(|t| dense_check(grid, t, search), duration)
}

/// [`fixed_time`] over any feasibility oracle (`check(T)` returns a [`Check`]).
pub fn fixed_time_with(check: impl FnOnce(f64) -> Check, duration: f64) -> Result<SearchOutcome> {
    let c = check(duration);
    if !c.feasible() {
        return Err(duration_infeasible(duration, c));
    }
    Ok(SearchOutcome {
        transport_time: duration,
        infeasible_below: 0.0,
        bracket_contains_optimum: false,
        checks: 1,
        dense_checks: 1,
        at_optimum: c,
    })
}

/// [`Error::Infeasible`] of a check at `planner.duration` that breaks a limit.
pub fn duration_infeasible(duration: f64, c: Check) -> Error {
    Error::Infeasible {
        reason: InfeasibleReason::Duration {
            duration,
            at_fraction: c.singular_at,
        },
        usage: Box::new(c.usage),
    }
}

fn upper_infeasible(upper: f64, top: Check) -> Error {
    let reason = match top.singular_at {
        Some(at) => InfeasibleReason::Singular {
            upper,
            at_fraction: at,
        },
        None => InfeasibleReason::UpperBoundInfeasible { upper },
    };
    Error::Infeasible {
        reason,
        usage: Box::new(top.usage),
    }
}

/// ITP's κ1 times the initial bracket width (Oliveira & Takahashi 2020 suggest
/// κ1 = 0.2/(b − a), with κ2 = 2, the power of the bracket width in the truncation
/// δ = κ1 (b − a)^κ2): the truncation starts at a fifth of the bracket and shrinks with
/// its square, so regula-falsi steps are trusted more as the bracket closes.
const ITP_KAPPA1: f64 = 0.2;

/// ITP's n0, the steps the method may spend beyond bisection's ⌈log2((b − a)/2ε)⌉ (the
/// authors' choice 1: at most one check more than bisection).
const ITP_SLACK_STEPS: f64 = 1.0;

/// The same search over any feasibility oracle (`check(T)` returns a [`Check`]).
pub fn minimal_time_with(
    mut check: impl FnMut(f64) -> Check,
    search: &Search,
) -> Result<SearchOutcome> {
    let upper = search.upper;
    let top = check(upper);
    let mut checks = 1;
    if !top.feasible() {
        return Err(upper_infeasible(upper, top));
    }
    let (mut lo, mut hi) = (search.lower, upper);
    let mut best = top;
    let tol = search.tolerance;
    match search.algorithm {
        SearchAlgorithm::Bisection => {
            while hi - lo > tol {
                crate::cancel::check(crate::cancel::Loop::Bisection)?;
                let t = 0.5 * (lo + hi);
                let c = check(t);
                checks += 1;
                if c.feasible() {
                    hi = t;
                    best = c;
                } else {
                    lo = t;
                }
            }
        }
        SearchAlgorithm::Itp => {
            let eps = 0.5 * tol;
            let mut f_lo = f64::INFINITY; // the lower end is treated as infeasible
            let mut f_hi = best.excess();
            let n_half = ((hi - lo) / (2.0 * eps)).log2().ceil().max(0.0);
            let n_max = n_half + ITP_SLACK_STEPS;
            let k1 = ITP_KAPPA1 / (hi - lo);
            let mut j = 0.0;
            while hi - lo > tol {
                crate::cancel::check(crate::cancel::Loop::Bisection)?;
                let mid = 0.5 * (lo + hi);
                let r = (eps * 2f64.powf(n_max - j) - 0.5 * (hi - lo)).max(0.0);
                let delta = k1 * (hi - lo) * (hi - lo);
                let xf = if f_lo.is_finite() && f_hi.is_finite() && f_lo != f_hi {
                    (f_hi * lo - f_lo * hi) / (f_hi - f_lo)
                } else {
                    mid
                };
                let sigma = (mid - xf).signum();
                let xt = if delta <= (mid - xf).abs() {
                    xf + sigma * delta
                } else {
                    mid
                };
                let mut t = if (xt - mid).abs() <= r {
                    xt
                } else {
                    mid - sigma * r
                };
                if !(t > lo && t < hi) {
                    t = mid;
                }
                let c = check(t);
                checks += 1;
                if c.feasible() {
                    hi = t;
                    f_hi = c.excess();
                    best = c;
                } else {
                    lo = t;
                    f_lo = c.excess();
                }
                j += 1.0;
            }
        }
    }
    let out = SearchOutcome {
        transport_time: hi,
        infeasible_below: lo,
        bracket_contains_optimum: true,
        checks,
        dense_checks: checks,
        at_optimum: best,
    };
    Ok(settle_lower_end(out, search, |t| (check(t), 1)))
}
