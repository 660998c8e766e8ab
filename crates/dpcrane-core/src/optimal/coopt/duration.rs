//! The co-optimized plan at a given duration: a shorter plan held at rest to it
//! ([`held`]), and the SLP that lowers the peak usage at that T ([`plan_at`]).

use super::plan::{nonlinear_swing_usage, NONLINEAR_TOLERANCE};
use super::*;

/// Most dense-grid points of a held plan's check ([`held`]).
pub const MAX_HELD_POINTS: usize = 200_001;

/// The plan `p` (of T* ≤ `t`) held at rest from T* to `t`: the same motion in physical
/// time, then the crane at rest at the target, so it keeps every limit `p` keeps (its
/// usage is `p`'s, checked again on a grid as dense over the motion as the
/// co-optimizer's certification grid). Stretching a plan in time does not: with gravity
/// the swing and the trolley's motion do not scale with T (the paper's co-optimized
/// plan of 5.4698 s stretched to 5.475 s has a trolley acceleration usage of 1.0198, at
/// 6 s of 5.8). The knots of both splines are compressed by r = T*/t onto [0, r] and a
/// rest piece on [r, 1] (a knot of multiplicity p + 1 at r, its coefficients the end
/// value) follows: x2′…x2⁽⁷⁾ vanish at the end of `p` (33), so every map (21), (22),
/// (11) is continuous there; y2‴ may jump to 0, which no limit's peak sees. A piecewise
/// y2 (the fixed hoist) keeps its moves, their τ compressed by r. `None` unless x2 is a
/// spline (an optimal plan) and the held profile's check passes.
pub(in crate::optimal) fn held(
    pb: &Problem<'_>,
    opts: &PlanOptions,
    p: &Plan,
    t: f64,
) -> Option<Plan> {
    let r = p.transport_time / t;
    if !(r > 0.0 && r <= 1.0) {
        return None;
    }
    let X2Profile::Spline { start, curve } = &p.profile.x2 else {
        return None;
    };
    let profile = if r == 1.0 {
        p.profile.clone()
    } else {
        let hold = |c: &BSplineCurve| -> Option<BSplineCurve> {
            let b = c.basis();
            let deg = b.degree();
            let mut knots: Vec<f64> = b.knots().iter().map(|k| k * r).collect();
            knots.extend(std::iter::repeat_n(1.0, deg + 1));
            let last = *c.coefficients().last()?;
            let mut coeffs = c.coefficients().to_vec();
            coeffs.extend(std::iter::repeat_n(last, deg + 1));
            BSplineCurve::new(BSplineBasis::with_knots(deg, knots).ok()?, coeffs).ok()
        };
        let depth = p.profile.y2.depth();
        let y2 = match (p.profile.y2.as_spline(), p.profile.y2.piecewise_parts()) {
            (Some(y2), _) => HoistProfile::spline(depth, hold(y2)?)?,
            (None, Some((moves, k))) => {
                let moves: Vec<[f64; 4]> = moves
                    .iter()
                    .map(|m| [m[0] * r, m[1] * r, m[2], m[3]])
                    .collect();
                HoistProfile::from_piecewise_parts(depth, &moves, k)
            }
            (None, None) => return None,
        };
        FlatProfile {
            x2: X2Profile::Spline {
                start: *start,
                curve: hold(curve)?,
            },
            y2,
        }
    };
    let o = &opts.optimal;
    let dense = (o.hoist_grid_points.max(o.lp_grid_points) - 1) * o.certification_factor + 1;
    let spec = pb.grid.with_points(
        (((dense - 1) as f64 / r).ceil() as usize + 1)
            .max(pb.grid.grid_points)
            .min(MAX_HELD_POINTS),
    );
    let check = Grid::new(profile.clone(), &spec).check(t);
    if check.singular_at.is_some() || !check.feasible() {
        return None;
    }
    let crossings = pb.crossings_of(&profile.x2, t);
    Some(Plan {
        transport_time: t,
        obstacle_time: crossings.first().map(|c| c.entry_time),
        crossings,
        usage: check.usage,
        active_constraint: check.usage.active(),
        infeasible_below: 0.0,
        bracket_contains_optimum: false,
        profile,
        ..p.clone()
    })
}

/// Plans `s` (validated) at the fixed transport time `t` (`planner.duration`) with both
/// flat outputs optimized: the SLP of [`Setup::optimize`] in [`TimeMode::Fixed`] lowers
/// the peak usage at `t`, with the refinement rounds of [`plan`]. It starts from the
/// lowest-usage of the certified plans at `t` it is given or makes (`fixed`: the fixed
/// hoist planned at `t`; `stretched`: the co-optimized plan of the shortest T stretched to
/// `t`; `searched`, that plan of T ≤ `t`, held at rest to `t` by [`held`], which keeps its
/// usage, so every `t` ≥ T* plans), so the result is never worse than any of them; when
/// none exists (and `fixed` is [`Error::Infeasible`]), from the polynomial shape at `t`. Each round's shape is
/// certified at `t` ([`Setup::shape_certified`], then [`Grid::check`] on the dense
/// grid, whose usage is the plan's); the plan is the lowest-usage certified candidate.
/// If its peak usage exceeds 1, `t` is refused with [`InfeasibleReason::Duration`] and
/// the lowest usage found (that of `fixed`'s error when it is lower); with no certified
/// candidate at all, `fixed`'s error.
pub(in crate::optimal) fn plan_at(
    pb: &Problem<'_>,
    o: &PlanOptions,
    t: f64,
    fixed: Result<Plan>,
    stretched: Option<Plan>,
    searched: Option<&Plan>,
    prev: Option<&Plan>,
) -> Result<Plan> {
    let held = prev.or(searched).and_then(|p| held(pb, o, p, t));
    let mut starts: Vec<Plan> = fixed
        .iter()
        .cloned()
        .chain(stretched)
        .chain(held.clone())
        .collect();
    starts.sort_by(|a, b| a.usage.max().total_cmp(&b.usage.max()));
    // Only an infeasible T (not an invalid scenario or a solver failure) is worth a start
    // from the polynomial shape.
    if starts.is_empty() && !matches!(fixed, Err(Error::Infeasible { .. })) {
        return fixed;
    }
    let mut setup = Setup::new(pb, o)?;
    let best = starts.first().cloned();
    // The SLP starts from the shape of least merit at t among the start plans' and the
    // searched and previous plans' own shapes (time-scaled to t, certified or not): a
    // held plan's rest piece is not in the uniform basis, and its fit can be far off (two
    // boxes at 7.5 s: usage 13.8 and a clearance violation of 0.12 m on the LP grid).
    let mut shapes: Vec<Shape> = starts
        .iter()
        .chain(searched)
        .chain(prev)
        .map(|p| setup.fit(&p.profile))
        .filter(Shape::is_finite)
        .collect();
    if starts.is_empty() {
        shapes.push(setup.fit(&pb.polynomial_profile()));
    }
    let mut sh = shapes
        .iter()
        .map(|sh| (setup.eval(sh, t).merit(), sh))
        .filter(|(m, _)| !m.is_nan())
        .min_by(|a, b| a.0.total_cmp(&b.0))
        .map_or_else(|| setup.fit(&pb.polynomial_profile()), |(_, sh)| sh.clone());
    let mut best = best;
    if !sh.is_finite() {
        // Only a start plan (or, without one, the fixed-hoist planner's error).
        return best.map_or(fixed, Ok);
    }
    let mut radius = Radii::initial(&setup);
    for round in 0..=MAX_POINT_REFINEMENTS {
        crate::cancel::check(crate::cancel::Loop::Slp)?;
        (sh, _) = setup.optimize(sh, t, &mut radius, TimeMode::Fixed);
        if setup.shape_certified(&sh, setup.dense_points()) {
            let grid = setup.dense_grid(&sh);
            let check = grid.check(t);
            if check.singular_at.is_none()
                && best
                    .as_ref()
                    .is_none_or(|b| check.usage.max() < b.usage.max())
            {
                best = Some(setup.plan(&sh, t, &grid, setup.solves));
            }
        }
        if round == MAX_POINT_REFINEMENTS {
            break;
        }
        let level = setup.eval(&sh, t).usage;
        if !setup.refine(&sh, t, level) {
            break;
        }
    }
    let refused = |usage: Box<Usage>| Error::Infeasible {
        reason: InfeasibleReason::Duration {
            duration: t,
            at_fraction: None,
        },
        usage,
    };
    match (best, fixed) {
        (Some(mut p), fixed) if p.usage.max() <= 1.0 => {
            if p.profile.y2.as_spline().is_some() {
                p.feasibility_checks += fixed.as_ref().map_or(0, |f| f.feasibility_checks);
                p.solves += fixed.as_ref().map_or(0, |f| f.solves);
            }
            // Prescribed to the nonlinear model, a plan more than NONLINEAR_TOLERANCE
            // over a swing limit gives way to the held T* plan (verified by `plan`: the
            // same motion).
            let within = |p: &Plan| {
                nonlinear_swing_usage(pb, p)
                    .is_none_or(|u| u.iter().all(|&u| u <= 1.0 + NONLINEAR_TOLERANCE))
            };
            match held {
                Some(h) if !within(&p) => Ok(h),
                _ => Ok(p),
            }
        }
        // Over the limits: the lowest usage found at t, the fixed hoist's included.
        (
            Some(p),
            Err(Error::Infeasible {
                reason: reason @ InfeasibleReason::Duration { .. },
                usage,
            }),
        ) if usage.max() < p.usage.max() => Err(Error::Infeasible { reason, usage }),
        (Some(p), _) => Err(refused(Box::new(p.usage))),
        (None, fixed) => fixed,
    }
}
