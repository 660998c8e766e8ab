//! The search on T at a fixed crossing parameter σ: safeguarded secant steps on
//! log u* against log T, bracketing T* with the invariant of Algorithm 1, and the errors
//! of a search that finds no feasible T.

use crate::constraints::Grid;
use crate::error::{Error, InfeasibleReason, Result};
use crate::quantity::PerQuantity;

use super::fixed::FixedHoist;
use super::lp::{self, LpOutcome, LpSetup, LpSolution};

/// Factor by which the time search raises T while no feasible T is known and no secant
/// estimate is available.
pub const GROWTH: f64 = 1.5;

/// log u* against log T must fall at least this steeply for a secant estimate to be
/// used (u* falls like T⁻¹ to T⁻⁴; a flatter secant is noise or a kink).
pub const MIN_SECANT_SLOPE: f64 = 1e-3;

/// The next T is aimed this fraction of the tolerance past the secant estimate, toward
/// the end of the bracket not yet closed, so that one step can close it.
pub const AIM_PAST: f64 = 0.45;

/// The first guess is at least this factor times the hoist's lower bound on T (at the
/// bound itself the maps are singular).
pub const ABOVE_BOUND: f64 = 1.01;

/// Smallest bracket width, relative to the guess, of a search that stops early at
/// |u* − 1| ≤ rel (`FixedHoist::approximate_time`): its T only needs to be near T*, and
/// 1e-4 is well below the ~rel/2 in T that the usage test allows (u* ∝ T⁻², rel ≥ 1e-3).
pub const APPROXIMATE_BRACKET: f64 = 1e-4;

/// LP failures one time search tolerates inside its bracket before it gives up with
/// [`Error::Solver`] (each failed T is probed around, never taken as infeasible).
pub const MAX_LP_FAILURES: usize = 8;

/// Result of the time search at one τs.
#[derive(Debug, Clone)]
pub(super) struct TimeOutcome {
    /// Feasible end, s.
    pub(super) hi: f64,
    /// Infeasible end, s.
    pub(super) lo: f64,
    /// LP optimum at `hi`. When `search.lower` (> 0) was the lower end, unproven, and
    /// the LP found it feasible, `hi` = `lo` = `search.lower`.
    pub(super) solution: LpSolution,
}

impl FixedHoist<'_> {
    /// One LP evaluation at T for crossing parameter σ (row generation seeded by the
    /// optimum at the nearest σ evaluated so far).
    pub(super) fn evaluate(&mut self, setup: &LpSetup, sigma: f64, t: f64) -> Result<LpOutcome> {
        // The rows of the nearest σ, moved with the crossing: τ ↦ τ σ/σ' before it and
        // σ + (τ − σ')(1 − σ)/(1 − σ') after it (features sit relative to the hoist).
        let hint: Option<lp::Hint> = self
            .hints
            .iter()
            .min_by(|a, b| (a.0 - sigma).abs().total_cmp(&(b.0 - sigma).abs()))
            .map(|(from, h)| {
                let from = *from;
                if self.problem.spans.is_empty() || from == sigma {
                    return h.clone();
                }
                let rows = h
                    .rows
                    .iter()
                    .map(|&lp::RowKey { tau, row }| {
                        let moved = if tau <= from {
                            tau * sigma / from
                        } else {
                            sigma + (tau - from) * (1.0 - sigma) / (1.0 - from)
                        };
                        lp::RowKey { tau: moved, row }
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
    pub(super) fn min_time(
        &mut self,
        setup: &LpSetup,
        sigma: f64,
        lo: f64,
        guess: f64,
        tol: f64,
        early: Option<f64>,
    ) -> Result<TimeOutcome> {
        let upper = self.o.search.upper;
        let lo0 = lo.max(self.o.search.lower);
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
            crate::cancel::check(crate::cancel::Loop::TimeSearch)?;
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
                    (_, Some(&(pt, _))) if pt != t => t * GROWTH,
                    (0, _) => t * GROWTH,
                    (1, Some(&(pt, pu))) => pt * pu.sqrt() + tol,
                    (_, Some(&(t2, u2))) => {
                        let (t1, u1) = pts[n - 2];
                        let slope = (u2.ln() - u1.ln()) / (t2.ln() - t1.ln());
                        let est = if slope < -MIN_SECANT_SLOPE {
                            (t2.ln() - u2.ln() / slope).exp()
                        } else {
                            f64::INFINITY
                        };
                        est.min(t2 + 2.0 * (t2 - t1).abs()).max(t2 * (1.0 + 1e-3)) + tol
                    }
                    _ => t * GROWTH,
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
                        self.o.search.tolerance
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
                    if slope < -MIN_SECANT_SLOPE {
                        (x2 - y2 / slope).exp()
                    } else {
                        t2 * u2.sqrt()
                    }
                }
            };
            // Aim a little past the estimate, toward the end not yet closed.
            let mut next = if feasible {
                est - AIM_PAST * tol
            } else {
                est + AIM_PAST * tol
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
        let lower = self.o.search.lower;
        if lower > 0.0 && lo == lower && h > lower && !infeasible.contains(&lower) {
            if let LpOutcome::Solved(sol) = self.evaluate(setup, sigma, lower)? {
                if sol.usage <= 1.0 {
                    return Ok(TimeOutcome {
                        hi: lower,
                        lo: lower,
                        solution: sol,
                    });
                }
            }
        }
        Ok(TimeOutcome {
            hi: h,
            lo,
            solution,
        })
    }

    /// [`Error::Solver`] for LPs clarabel could not finish: `what` happened, the first
    /// failure (status, T, and the size of each quantity's rows), and the scenario
    /// quantities that set the scales: the travel, the six limits by field, and the
    /// necessary lower bounds of `FixedHoist::usage_floor` at the T of the failure.
    pub(super) fn solver_error(&self, what: String) -> Error {
        let (at, msg) = match &self.failure {
            Some((t, m)) => (Some(*t), m.as_str()),
            None => (None, "none recorded"),
        };
        let t = self.problem;
        let limits = lp::LP_QUANTITIES
            .iter()
            .filter_map(|&q| {
                let v = self.problem.limits_section.get(q)?;
                Some(format!("{} = {v}", q.spec().limit_field))
            })
            .collect::<Vec<_>>()
            .join(", ");
        let floor = at.map_or(String::new(), |tf| {
            let f = self.usage_floor(tf);
            format!(
                "; necessary lower bounds on the usage at that T: {}",
                lp::LP_QUANTITIES
                    .iter()
                    .map(|&q| format!("{}={:.3e}", q.name(), f[q]))
                    .collect::<Vec<_>>()
                    .join(", ")
            )
        });
        Error::Solver(format!(
            "{what}; first failure: {msg}; scenario: task.start = {}, task.target = {} (travel {} m), crane.gravity = {}, {limits}{floor}",
            t.start, t.target, self.problem.distance(), self.problem.consts().gravity
        ))
    }

    pub(super) fn infeasible(&self) -> Error {
        // An LP that failed numerically may have hidden a feasible T: say so.
        if self.failure.is_some() {
            return self.solver_error(format!(
                "no feasible T found up to search.upper = {} s, and an LP failed on the way (its T is unknown, not infeasible)",
                self.o.search.upper
            ));
        }
        // Report the usage of the paper's polynomial plan at the upper end, which names
        // the limit in the way.
        let profile = self.problem.polynomial_profile();
        let check = Grid::new(profile, &self.problem.grid).check(self.o.search.upper);
        Error::Infeasible {
            reason: InfeasibleReason::NoFeasibleProgram {
                upper: self.o.search.upper,
            },
            usage: Box::new(check.usage),
        }
    }

    /// T*(σ) with its LP optimum (limits scaled by `targets`, LP grid plus `extras`),
    /// to bracket width `tol`.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn time_at(
        &mut self,
        sigma: f64,
        extras: &[f64],
        targets: PerQuantity<f64>,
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
            guess.max(bound * ABOVE_BOUND),
            tol,
            None,
        )
    }

    /// A T with |u*(T, σ) − 1| ≤ `rel` (the bracketing search of [`FixedHoist::min_time`],
    /// stopped early), with the LP optimum there; or the bracketed T* if that comes first.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn approximate_time(
        &mut self,
        sigma: f64,
        extras: &[f64],
        targets: PerQuantity<f64>,
        guess: f64,
        lo: f64,
        rel: f64,
    ) -> Result<(f64, LpSolution)> {
        let setup = self.setup(sigma, extras).with_targets(targets);
        let bound = self.hoist_bound(sigma).max(lo);
        let tol = self.o.search.tolerance.max(APPROXIMATE_BRACKET * guess);
        let out = self.min_time(
            &setup,
            sigma,
            bound,
            guess.max(bound * ABOVE_BOUND),
            tol,
            Some(rel),
        )?;
        Ok((out.hi, out.solution))
    }
}
