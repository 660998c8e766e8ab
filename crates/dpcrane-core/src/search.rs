//! Time search, Algorithm 1 of the paper, and a faster bracketing variant.
//!
//! Both keep the invariant of Algorithm 1: `lo` infeasible (or the search's lower end),
//! `hi` feasible, and stop when `hi − lo ≤ δ`, returning `hi`. `upper` is checked first;
//! when it is infeasible the search fails with a typed error instead of returning it.
//!
//! * [`SearchAlgorithm::Bisection`]: T = (T1 + T2)/2 each step (the paper's).
//! * [`SearchAlgorithm::Itp`]: the ITP method (Oliveira & Takahashi 2020) on the peak
//!   usage minus one: regula-falsi steps truncated and projected into a shrinking interval
//!   around the midpoint, so it never needs more checks than bisection and usually needs
//!   far fewer. Feasibility stays the sign test, so under monotone feasibility both
//!   methods bracket the same threshold and their results differ by less than δ.

use crate::constraints::{Check, Grid};
use crate::error::{Error, InfeasibleReason, Result};
use crate::scenario::{Search, SearchAlgorithm};

/// What the time search found.
#[derive(Debug, Clone)]
pub struct SearchOutcome {
    /// T*: the feasible end of the final bracket, s.
    pub transport_time: f64,
    /// The infeasible end of the final bracket (or `search.lower`), s.
    pub infeasible_below: f64,
    /// Number of dense feasibility checks made.
    pub checks: usize,
    /// The check at T*.
    pub at_optimum: Check,
}

/// Finds the smallest feasible transport time on `grid` within `search`.
///
/// Before each dense check, the quantities are evaluated at the peak locations of the
/// previous dense check ([`Grid::probe`]); if one of them already breaks a limit, T is
/// infeasible and the dense check is skipped. A T is only ever declared feasible by a
/// dense check, so T* and its reported usage always come from the full grid.
pub fn minimal_time(grid: &Grid, search: &Search) -> Result<SearchOutcome> {
    let mut probes: Vec<f64> = Vec::new();
    minimal_time_with(
        |t| {
            if !probes.is_empty() {
                let p = grid.probe(t, &probes);
                if !p.feasible() {
                    return p;
                }
            }
            let c = grid.check(t);
            if c.singular_at.is_none() {
                probes.clear();
                probes.extend_from_slice(&c.peak_fraction[..6]);
            }
            c
        },
        search,
    )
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
        let reason = match top.singular_at {
            Some(at) => InfeasibleReason::Singular {
                upper,
                at_fraction: at,
            },
            None => InfeasibleReason::UpperBoundInfeasible { upper },
        };
        return Err(Error::Infeasible {
            reason,
            usage: Box::new(top.usage),
        });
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
        at_optimum: best,
    })
}
