//! Time search, Algorithm 1 of the paper, and a faster bracketing variant.
//!
//! Both keep the invariant of Algorithm 1: `lo` infeasible (or the search's lower end),
//! `hi` feasible, and stop when `hi − lo ≤ δ`, returning `hi`. `upper` is checked first;
//! when it is infeasible the search fails with a typed error instead of returning it.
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
use crate::scenario::{Search, SearchAlgorithm};

/// What the time search found.
#[derive(Debug, Clone)]
pub struct SearchOutcome {
    /// T*: the feasible end of the final bracket, s.
    pub transport_time: f64,
    /// The infeasible end of the final bracket (or `search.lower`), s.
    pub infeasible_below: f64,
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
/// declared feasible by a dense check, so T* and its reported usage always come from the
/// full grid.
///
/// Bisection runs Algorithm 1's midpoint sequence with the probe as its oracle and then
/// verifies the final `hi` with one dense check ([`bisection_verified`]): the result is
/// the same T* as Algorithm 1 with a dense check at every midpoint, with a handful of
/// dense checks instead of one per feasible midpoint.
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
                    let c = grid.check(t);
                    dense += 1;
                    if c.singular_at.is_none() {
                        probes = ProbeSet::new();
                        for &tau in &c.peak_fraction[..6] {
                            grid.add_probe(&mut probes, tau);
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
    let top = grid.check(upper);
    let mut dense = 1;
    if !top.feasible() {
        return Err(upper_infeasible(upper, top));
    }
    let mut probes = ProbeSet::new();
    let learn = |probes: &mut ProbeSet, c: &Check| {
        if c.singular_at.is_none() {
            for &tau in &c.peak_fraction[..6] {
                grid.add_probe(probes, tau);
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
            let t = 0.5 * (lo + hi);
            if !grid.probe_set(t, &probes).feasible() {
                lo = t;
            } else if corrections >= MAX_CORRECTIONS {
                let c = grid.check(t);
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
        let c = grid.check(hi);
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
    Ok(SearchOutcome {
        transport_time: hi,
        infeasible_below: lo,
        checks: steps + 1,
        dense_checks: dense,
        at_optimum: best,
    })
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
            let n_max = n_half + 1.0;
            let k1 = 0.2 / (hi - lo);
            let mut j = 0.0;
            while hi - lo > tol {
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
    Ok(SearchOutcome {
        transport_time: hi,
        infeasible_below: lo,
        checks,
        dense_checks: checks,
        at_optimum: best,
    })
}
