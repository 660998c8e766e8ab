//! The optimal planner: free-form x2 (a clamped B-spline) chosen by linear programming.
//!
//! This describes `planner.optimal.hoist = "fixed"`. The default, `"optimized"`,
//! co-optimizes y2 with x2 by sequential linear programming (`coopt.rs`, docs/coopt.md),
//! started from this planner's plan; with `planner.duration` it minimizes the peak usage
//! at that duration (`coopt::plan_at`).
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
//! **Necessary conditions first.** Before any LP, `FixedHoist::usage_floor` gives lower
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
//! 4. certifies (below), and brackets T*(σ*) to δ = `search.tolerance` on the final LP:
//!    the returned T* is feasible and T* − δ is not, for that LP (its σ, its rows, its
//!    limit factors ≤ 1). That proves nothing about other σ or the limits themselves (a
//!    fixed duration just below T* can plan), so the plan claims no infeasible end:
//!    `infeasible_below = 0`, `bracket_contains_optimum = false`. A positive
//!    `search.lower` that the bracket ends at is solved too; if it is feasible it is
//!    the plan.
//!
//! If no T up to `search.upper` is feasible at σ0, σ is chosen at `search.upper` by
//! `FixedHoist::sigma_multistart` (local searches and a uniform scan of σ) and step 1 runs
//! there; the planner reports [`crate::InfeasibleReason::NoFeasibleProgram`] (a search
//! result, not a proof) only when that finds no feasible σ either.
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
//! an infeasible end of the LP stays infeasible across rounds (of the LP, not of the
//! limits: the factors make it stricter than they are). If `max_refinements` rounds do not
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
//! **Layout.** The planners take a `Problem` (`problem.rs`) and `PlanOptions`. The
//! submodules follow these steps: `fixed` (the fixed-hoist planner on a problem, the σ
//! parametrization, the hoist profile and the LP of a σ), `bounds` (the necessary
//! conditions), `time_search` (the secant search on T), `crossing_search` (the σ search
//! and steps 1–3), `certify` (step 4: the loop's state is one `Certification`, advanced
//! by `Certification::step` to the next state or to a termination — a certified plan,
//! or `max_refinements` rounds without one) and [`lp`] (the linear program).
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

pub mod backend;
mod bounds;
mod certify;
mod coopt;
mod crossing_search;
mod fixed;
pub mod lp;
mod row_exchange;
pub mod sensitivity;
mod slp;
mod time_search;

use crate::error::{format_rounded, format_value, Error, InfeasibleReason, Result};
use crate::plan::Plan;
use crate::problem::{PlanOptions, Problem};
use crate::quantity::Quantity;
use crate::scenario::{HoistMode, Scenario};

use certify::{Certification, Step, Termination};
pub use certify::{
    CERT_TOLERANCE, DENSIFY_EVERY, MAX_MOVE_POINTS, MOVE_POINTS, REFINE_THRESHOLD, TARGET_MARGIN,
};
use fixed::FixedHoist;
pub use time_search::MAX_LP_FAILURES;

pub use crate::scenario::MAX_COEFFICIENTS;

/// The first T the time search tries is this × D/vmax (D the travel): the rest-to-rest
/// time at the velocity limit with smooth ramps is about that long; the secant corrects
/// it in a few LP solves.
pub const GUESS_FACTOR: f64 = 1.6;

/// Plans a scenario with the optimal planner (validates first). See the module docs; with
/// `planner.duration` set, T is that duration: the LP minimizes the peak usage there
/// (fixed hoist: σ chosen at that T, certified as in step 4, and compared with the
/// searched plan stretched to T, see `plan_fixed_duration`; optimized hoist: the SLP at
/// T of `coopt::plan_at`), and a T at which no candidate keeps the limits is refused with
/// [`crate::InfeasibleReason::Duration`] and its usage.
pub fn plan_optimal(s: &Scenario) -> Result<Plan> {
    s.validate()?;
    let p = Problem::new(s);
    plan_optimal_on(&p, &p.options)
}

/// [`plan_optimal`] of a problem (validated) with options `o`.
pub(crate) fn plan_optimal_on(p: &Problem<'_>, o: &PlanOptions) -> Result<Plan> {
    let Some(duration) = o.duration else {
        return plan_searched_or_fixed(p, o);
    };
    if o.optimal.hoist == HoistMode::Optimized {
        // The searched plan held at rest to the duration is one more start
        // (`coopt::held`): a duration at or above T* always plans.
        let searched = plan_searched_or_fixed(p, &o.with_duration(None)).ok();
        // The plans of the ladder below the duration, each held at rest to the next
        // (`ladder`): usage(duration) ≤ usage(g) for every ladder point g < duration.
        let mut prev: Option<Plan> = None;
        for g in ladder(searched.as_ref(), duration) {
            let og = o.with_duration(Some(g));
            let held_from = searched.as_ref().filter(|pl| pl.transport_time <= g);
            let stretched = held_from.and_then(|pl| certify::stretched(p, &og, pl, g));
            let plan = coopt::plan_at(
                p,
                &og,
                g,
                plan_searched_or_fixed(p, &og),
                stretched,
                held_from,
                prev.as_ref(),
            );
            if g == duration || matches!(plan, Err(Error::Cancelled)) {
                return plan;
            }
            prev = plan.ok().or(prev);
        }
        unreachable!("the ladder ends at the duration");
    }
    plan_fixed_duration(p, o, duration)
}

/// Ratio of the ladder of durations T*·√2^k that a plan at a fixed duration also
/// plans below it (docs/duration.md, "The ladder").
pub const LADDER_RATIO: f64 = std::f64::consts::SQRT_2;

/// Ladder points at most (so up to T* · √2⁶ = 8 T*).
pub const LADDER_POINTS: usize = 6;

/// The durations planned for `planner.duration` = `duration`, in order: the ladder
/// points g_k = T* · [`LADDER_RATIO`]^k, k = 1 … [`LADDER_POINTS`], below `duration`
/// (T* of `searched`, the plan without a duration), then `duration` itself. Each is
/// planned with the plan of the point before it held at rest (`coopt::held`) as one
/// candidate, so the usage of a ladder point's plan is at most that of the one before,
/// and the plan at `duration` has at most the usage of each ladder point's plan below it
/// (the ladder is one fixed set per scenario: the plan at a ladder point g is the plan
/// a call with `duration` = g returns). Without a searched plan, `duration` alone.
fn ladder(searched: Option<&Plan>, duration: f64) -> Vec<f64> {
    let mut out: Vec<f64> = searched
        .map(|p| p.transport_time)
        .filter(|t| t.is_finite() && *t > 0.0)
        .map(|t| {
            (1..=LADDER_POINTS as i32)
                .map(|k| t * LADDER_RATIO.powi(k))
                .take_while(|&g| g < duration)
                .collect()
        })
        .unwrap_or_default();
    out.push(duration);
    out
}

/// The fixed hoist at `planner.duration` = `duration`: the searched plan first (with
/// `search.upper` raised to the duration: any T* up to it serves), whose σ is one start
/// of the σ search at the duration ([`FixedHoist::crossing_at`]); then the plan at the
/// duration, compared with the searched plan stretched to it (when T* ≤ duration and the
/// dense check passes there): the lower peak usage wins, the planned one on a tie. The
/// stretched profile is no plan the LP at the duration is bound to find (σ is chosen at
/// that T, and the LP does not see the trolley jerk), and it is not always within the
/// limits either: the trolley and the hook are at x2 minus swing terms of order T⁻², so
/// their accelerations are not those of x2 scaled by (T*/T)² (two boxes: T* = 9.9258 s
/// stretched to 10 s has trolley acceleration usage 1.035).
fn plan_fixed_duration(p: &Problem<'_>, o: &PlanOptions, duration: f64) -> Result<Plan> {
    let free = o.with_duration(None);
    // The scenario's own search.upper first (the same T* for every duration, so that
    // the ladder is one fixed set); raised to the duration only when it finds no plan.
    let searched = plan_searched_or_fixed(p, &free).ok().or_else(|| {
        let raised = free.with_upper(free.search.upper.max(duration));
        plan_searched_or_fixed(p, &raised).ok()
    });
    let hint = searched
        .as_ref()
        .and_then(|p| p.obstacle_time.map(|ts| ts / p.transport_time));
    // The ladder of `ladder`: the plan of each point held at rest to the next is one
    // more candidate, so usage(duration) ≤ usage(g) for every ladder point g below it.
    let mut prev: Option<Plan> = None;
    for g in ladder(searched.as_ref(), duration) {
        let og = o.with_duration(Some(g));
        let stretched = searched
            .as_ref()
            .filter(|pl| pl.transport_time <= g)
            .and_then(|pl| certify::stretched(p, &og, pl, g));
        let held = prev
            .as_ref()
            .or(searched.as_ref().filter(|pl| pl.transport_time <= g))
            .and_then(|pl| coopt::held(p, &og, pl, g));
        let mut plan = match (plan_fixed_at(p, &og, g, hint), stretched) {
            (Ok(own), Some(st)) if st.usage.max() < own.usage.max() => Ok(st),
            (Err(Error::Infeasible { .. } | Error::Solver(_)), Some(st)) => Ok(st),
            (own, _) => own,
        };
        if let Some(h) = held {
            plan = match plan {
                Ok(own) if own.usage.max() <= h.usage.max() => Ok(own),
                Ok(_) | Err(Error::Infeasible { .. } | Error::Solver(_)) => Ok(h),
                Err(e) => Err(e),
            };
        }
        if g == duration || matches!(plan, Err(Error::Cancelled)) {
            return plan;
        }
        prev = plan.ok().or(prev);
    }
    unreachable!("the ladder ends at the duration");
}

/// The fixed hoist planned at `duration` (see [`plan_at`]), σ searched also from `hint`;
/// a trolley jerk limit is kept as in [`plan_searched_or_fixed`].
fn plan_fixed_at(
    p: &Problem<'_>,
    o: &PlanOptions,
    duration: f64,
    hint: Option<f64>,
) -> Result<Plan> {
    if p.limits_quantity(Quantity::TrolleyJerk) {
        let without = p.without_limit(Quantity::TrolleyJerk);
        return certify::slow_to_jerk_limit(p, o, plan_fixed_at(&without, o, duration, hint)?);
    }
    let mut f = FixedHoist::new(p, o)?;
    plan_at(&mut f, duration, hint)
}

/// [`plan_optimal`] without the fallback of a fixed duration to the searched plan.
fn plan_searched_or_fixed(pb: &Problem<'_>, o: &PlanOptions) -> Result<Plan> {
    if o.optimal.hoist == HoistMode::Optimized && o.duration.is_none() {
        return coopt::plan(pb, o);
    }
    // The trolley jerk is not a row of the LP: plan without it, then slow the certified
    // profile down to it.
    if pb.limits_quantity(Quantity::TrolleyJerk) {
        let without = pb.without_limit(Quantity::TrolleyJerk);
        return certify::slow_to_jerk_limit(pb, o, plan_searched_or_fixed(&without, o)?);
    }
    let mut p = FixedHoist::new(pb, o)?;
    if let Some(t) = o.duration {
        return plan_at(&mut p, t, None);
    }
    // Necessary conditions first: if a lower bound on some usage exceeds 1 at
    // search.upper, no T up to it is feasible (and no LP is solved); otherwise the search
    // starts above the largest T they rule out.
    let floor = p.usage_floor(o.search.upper);
    if floor.iter().any(|(_, &u)| u > 1.0) {
        return Err(p.floor_infeasible(floor));
    }
    let lo = o.search.lower.max(p.time_floor());
    let guess = GUESS_FACTOR * pb.distance() / pb.limits.required(Quantity::TrolleyVelocity);
    // (1)–(3): σ* and an approximate T*(σ*) with its LP optimum.
    let (sigma, t, solution) = p.crossing_and_time(guess, lo)?;
    // (4): certification, one round per step.
    let state = Certification::new(&p, sigma, t, solution, lo);
    certify(&mut p, state)
}

/// The plan at the fixed transport time `t` (`planner.duration`): the necessary bounds
/// at t first (one above 1 refuses t with those bounds as the usage), then for each
/// candidate σ of `FixedHoist::crossings_at` (σ* = argmin_σ u*(t, σ) from several starts,
/// values and dual slopes as in the τs search; the lower certified usage wins) the
/// certification rounds of step (4) at t itself: the LP minimizes the peak usage at t,
/// each round checks its optimum densely (exact peaks, corridor, the crate's dense
/// checker) and corrects the LP (points, limit factors, hull bounds, corridor margins)
/// as the time search's rounds do. The first candidate with every usage ≤ 1 within the
/// corridor is the plan, `bracket_contains_optimum = false`, `infeasible_below = 0`.
/// Otherwise t is refused with the usage of the best candidate
/// ([`InfeasibleReason::Duration`]), or, when the only fault left is the corridor, with
/// an [`Error::Solver`] naming the obstacle clearance.
fn plan_at(p: &mut FixedHoist<'_>, t: f64, hint: Option<f64>) -> Result<Plan> {
    let floor = p.usage_floor(t);
    if floor.iter().any(|(_, &u)| u > 1.0) {
        return Err(p.floor_infeasible(floor));
    }
    let sigmas = p.crossings_at(t, hint)?;
    let mut best = p.lp_at(sigmas[0], t).and_then(|solution| {
        let state = Certification::at_duration(p, sigmas[0], t, solution);
        certify(p, state)
    });
    // Another candidate σ is certified on a fresh problem (the rounds' corrections are
    // those of their σ); the lower certified usage wins, the first on a tie.
    for &sigma in &sigmas[1..] {
        let mut q = FixedHoist::new(p.problem, p.o)?;
        let other = q.lp_at(sigma, t).and_then(|sol| {
            let state = Certification::at_duration(&q, sigma, t, sol);
            certify(&mut q, state)
        });
        best = lower_usage(best, other)?;
    }
    best
}

/// The better of two results at one duration: a plan before a refusal, of two plans or
/// two `Infeasible` refusals the lower peak usage (`a` on a tie), otherwise `a`. An
/// error of `b` other than `Infeasible` or `Solver` is returned as the error.
fn lower_usage(a: Result<Plan>, b: Result<Plan>) -> Result<Result<Plan>> {
    let usage = |r: &Result<Plan>| match r {
        Err(Error::Infeasible { usage, .. }) => Some(usage.max()),
        _ => None,
    };
    Ok(match (a, b) {
        (Ok(x), Ok(y)) => Ok(if y.usage.max() < x.usage.max() { y } else { x }),
        (Err(_), Ok(y)) => Ok(y),
        (a, b @ Err(Error::Infeasible { .. })) if matches!((usage(&a), usage(&b)), (Some(ua), Some(ub)) if ub < ua) => {
            b
        }
        (a, Err(Error::Infeasible { .. } | Error::Solver(_))) => a,
        (_, Err(e)) => return Err(e),
    })
}

/// Runs the certification rounds from `state` to their end: the plan, or the error of
/// how they ended.
fn certify(p: &mut FixedHoist<'_>, mut state: Certification) -> Result<Plan> {
    loop {
        state = match state.step(p)? {
            Step::Next(next) => *next,
            Step::Done(Termination::Certified(plan)) => return Ok(*plan),
            Step::Done(Termination::Exceeded(best)) => {
                let duration = best.duration;
                return Err(match best.corridor {
                    Some((tau, excess)) if best.usage.max() <= 1.0 => Error::Solver(format!(
                        "planner.duration = {} s: no plan found that keeps the obstacle clearance (x2 is {} m past an obstacle edge or the start/target at t/T = {}; the usage is within the limits)",
                        format_value(duration),
                        format_rounded(excess, 3),
                        format_rounded(tau, 6)
                    )),
                    _ => Error::Infeasible {
                        reason: InfeasibleReason::Duration {
                            duration,
                            at_fraction: None,
                        },
                        usage: Box::new(best.usage),
                    },
                });
            }
            Step::Done(Termination::Exhausted {
                rounds,
                transport_time,
                worst,
                dense,
            }) => {
                return Err(Error::Solver(format!(
                    "optimal plan not certified after {rounds} refinement rounds: at T = {transport_time} s the dense check finds a peak usage of {worst} (dense peaks {:?} in {:?} order)",
                    lp::LP_QUANTITIES.map(|q| dense[q]),
                    lp::LP_QUANTITIES.map(|q| q.name())
                )))
            }
        };
    }
}
