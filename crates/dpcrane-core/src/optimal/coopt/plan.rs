//! The co-optimized plan of the shortest T: the start plans (fixed-hoist optimal,
//! polynomial, the default-size plan when the splines are finer), the SLP rounds from
//! them, and the verification on the nonlinear model.

use super::*;

/// Plans `s` (validated, no duration) with both flat outputs optimized, certified on the
/// linearized maps (21), (22), (11) ([`plan_linear`]) and verified on the nonlinear model:
/// prescribed to it (trolley and rope as planned, the swing integrated), a swing angle or
/// rate more than [`NONLINEAR_TOLERANCE`] above its limit tightens that limit by the
/// ratio (aiming a quarter of the tolerance below it) and `s` is planned again, at most
/// [`MAX_NONLINEAR_ROUNDS`] times; a plan still outside the tolerance is an
/// [`Error::Solver`]. The linearization's error grows with the swing and the hoist's
/// speed (a 12 m move over three boxes with 5° and 10°/s limits, hoist ≤ 0.5 m/s: the
/// payload swing rate reached 10.161°/s). A tightened plan's usage is against the limits
/// of `s`.
pub(in crate::optimal) fn plan(pb: &Problem<'_>, o: &PlanOptions) -> Result<Plan> {
    let mut p = plan_linear(pb, o)?;
    let mut limits = pb.limits_section.clone();
    for round in 0..=MAX_NONLINEAR_ROUNDS {
        let Some(usage) = nonlinear_swing_usage(pb, &p) else {
            break;
        };
        if usage.iter().all(|&u| u <= 1.0 + NONLINEAR_TOLERANCE) {
            break;
        }
        if round == MAX_NONLINEAR_ROUNDS {
            let worst = usage.iter().copied().fold(0.0, f64::max);
            return Err(Error::Solver(format!(
                "co-optimized plan not within {} % of the swing limits on the nonlinear model after {MAX_NONLINEAR_ROUNDS} rounds of tightening them: prescribed, its peak swing usage is {worst}",
                NONLINEAR_TOLERANCE * 100.0
            )));
        }
        for (limit, u) in swing_limits(&mut limits).into_iter().zip(usage) {
            if u > 1.0 + NONLINEAR_TOLERANCE {
                *limit *= (1.0 - 0.25 * NONLINEAR_TOLERANCE) / u;
            }
        }
        p = plan_linear(&pb.with_limits(limits.clone()), o)?;
        // The usage against the limits of the problem, on the certification's dense grid.
        let oo = &o.optimal;
        let spec = pb.grid.with_points(
            ((oo.hoist_grid_points - 1) * oo.certification_factor + 1).max(pb.grid.grid_points),
        );
        let check = Grid::new(p.profile.clone(), &spec).check(p.transport_time);
        p.usage = check.usage;
        p.active_constraint = check.usage.active();
    }
    Ok(p)
}

/// [`plan`] on the linearized maps only: the shortest certified plan of the co-optimizer
/// and its starts (the fixed-hoist optimal and the polynomial plan); only when neither
/// start plans, the fixed-hoist planner's error.
pub(super) fn plan_linear(pb: &Problem<'_>, o: &PlanOptions) -> Result<Plan> {
    let fixed = super::super::plan_searched_or_fixed(pb, &o.with_hoist(HoistMode::Fixed));
    let poly = pb.validate_as(Method::Polynomial).and_then(|()| {
        crate::plan::plan_polynomial_on(pb, &o.with_method(Method::Polynomial), &mut None)
    });
    let mut starts: Vec<&Plan> = [fixed.as_ref().ok(), poly.as_ref().ok()]
        .into_iter()
        .flatten()
        .collect();
    starts.sort_by(|a, b| a.transport_time.total_cmp(&b.transport_time));
    // Only an infeasible end (not an invalid scenario or a solver failure) is worth a
    // start from the polynomial shape.
    if starts.is_empty() && !matches!(fixed, Err(Error::Infeasible { .. })) {
        return fixed;
    }
    let mut setup = Setup::new(pb, o)?;
    let upper = o.search.upper;
    // Without a start plan (a tight hoist limit breaks both at every T up to
    // search.upper) the SLP starts from the polynomial shape at search.upper: the merit
    // test lowers its peak usage, and only a certified T ≤ search.upper makes a plan.
    let mut start = match starts.first() {
        Some(first) if first.method == Method::Polynomial => StartMethod::Polynomial,
        Some(_) => StartMethod::FixedHoist,
        None => StartMethod::PolynomialShape,
    };
    let (mut best, sh, t) = match starts.first() {
        Some(&first) => (
            Some(first.clone()),
            setup.fit(&first.profile),
            first.transport_time,
        ),
        None => (None, setup.fit(&pb.polynomial_profile()), upper),
    };
    if sh.is_finite() {
        slp_rounds(&mut setup, sh, t, &mut best)?;
    }
    // More coefficients than the defaults: the default-size plan is a candidate, and
    // when it is shorter than the SLP's plan, the SLP runs again from it.
    if let Some(coarse) = coarse_plan(pb, o) {
        if best
            .as_ref()
            .is_none_or(|b| coarse.transport_time < b.transport_time)
        {
            let mut again = Setup::new(pb, o)?;
            let sh = again.fit(&coarse.profile);
            let t = coarse.transport_time;
            best = Some(coarse);
            start = StartMethod::DefaultSizes;
            if sh.is_finite() {
                slp_rounds(&mut again, sh, t, &mut best)?;
            }
        }
    }
    // Neither a start nor the SLP planned: the fixed-hoist planner's error.
    let Some(mut best) = best else {
        return fixed;
    };
    if best.profile.y2.as_spline().is_some() {
        best.feasibility_checks += fixed.as_ref().map_or(0, |p| p.feasibility_checks);
        best.solves += fixed.as_ref().map_or(0, |p| p.solves);
    }
    best.start_method = Some(start);
    Ok(best)
}

/// The SLP of [`plan_linear`] from (`sh`, `t`) with its refinement rounds; every round's
/// certified plan shorter than `best` replaces it.
pub(super) fn slp_rounds(
    setup: &mut Setup<'_>,
    mut sh: Shape,
    mut t: f64,
    best: &mut Option<Plan>,
) -> Result<()> {
    let upper = setup.o.search.upper;
    let mut radius = Radii::initial(setup);
    for round in 0..=MAX_POINT_REFINEMENTS {
        crate::cancel::check(crate::cancel::Loop::Slp)?;
        let (next, tn) = setup.optimize(sh, t, &mut radius, TimeMode::Shortest);
        (sh, t) = (next, tn);
        // Every round's iterate is certified; the shortest certified T is kept.
        if let Some((tc, grid)) = setup.certified_time(&sh, t, upper) {
            if best.as_ref().is_none_or(|b| tc < b.transport_time) {
                *best = Some(setup.plan(&sh, tc, &grid, setup.solves));
            }
        }
        // Peaks between the LP points: the dense check's peak of every quantity more than
        // REFINE_BAND above 1 joins the LP grid, and the SLP goes on; smaller excesses
        // are left to the certification's time rescale.
        if round == MAX_POINT_REFINEMENTS {
            break;
        }
        if !setup.refine(&sh, t, 1.0) {
            break;
        }
    }
    Ok(())
}

/// With more coefficients than the defaults (`planner.optimal.coefficients`,
/// `hoist_coefficients`, each at least its default and one above it), the co-optimized
/// plan of the default sizes (same degrees): a candidate of [`plan_linear`], and, when it
/// is shorter than the SLP's plan from the usual start, a second start (fitted onto the
/// finer splines by least squares), so more freedom never lengthens the plan.
/// The SLP is local and its end depends on where it starts: from the fixed-hoist start,
/// 100 + 100 coefficients ended at 8.5946 s where 40 + 40 plan 5.7170 s (hoist limits
/// 1 m/s, 1 m/s²).
///
/// With both sizes above the defaults, the coarser plans are those of one size at its
/// default and the other as given (each of which has the default-size plan as its own
/// candidate), the shorter wins: so T(c, h) ≤ T(c, default) and ≤ T(default, h), each
/// ≤ T(default, default) (hoist limits 1/1: 100 + 100 coefficients planned 5.7170 s, the
/// default-size plan, while 100 + 40 planned 5.6993 s). Each coarser plan is planned
/// anew: with both sizes above the defaults, the default-size plan is planned twice.
pub(super) fn coarse_plan(pb: &Problem<'_>, opts: &PlanOptions) -> Option<Plan> {
    let o = &opts.optimal;
    let d = crate::scenario::OptimalOptions::default();
    let finer = o.coefficients >= d.coefficients
        && o.hoist_coefficients >= d.hoist_coefficients
        && (o.coefficients, o.hoist_coefficients) != (d.coefficients, d.hoist_coefficients);
    if !finer {
        return None;
    }
    let sizes = if o.coefficients > d.coefficients && o.hoist_coefficients > d.hoist_coefficients {
        vec![
            (o.coefficients, d.hoist_coefficients),
            (d.coefficients, o.hoist_coefficients),
        ]
    } else {
        vec![(d.coefficients, d.hoist_coefficients)]
    };
    sizes
        .into_iter()
        .filter_map(|(nx, ny)| {
            let mut c = opts.clone();
            c.optimal.coefficients = nx;
            c.optimal.hoist_coefficients = ny;
            c.optimal.sizes_valid().then_some(())?;
            plan(pb, &c).ok()
        })
        .min_by(|a, b| a.transport_time.total_cmp(&b.transport_time))
}

/// A co-optimized plan prescribed to the nonlinear model (the `prescribed` simulation on
/// the ideal plant, eqs (3)–(4)) keeps every swing limit to this fraction of it.
pub const NONLINEAR_TOLERANCE: f64 = 0.01;

/// Rounds of tightening the swing limits against the nonlinear model at most.
pub const MAX_NONLINEAR_ROUNDS: usize = 4;

/// The swing limits of a scenario, for the nonlinear verification of [`plan`].
pub(super) fn swing_limits(l: &mut crate::scenario::Limits) -> [&mut f64; 4] {
    [
        &mut l.hook_swing_deg,
        &mut l.payload_swing_deg,
        &mut l.hook_swing_rate_deg,
        &mut l.payload_swing_rate_deg,
    ]
}

/// The peak swing angles and rates of `p` prescribed to the nonlinear model (ideal plant),
/// each over its limit in `pb`, in the order of [`swing_limits`]; `None` for the single
/// pendulum or when the simulation does not run.
pub(super) fn nonlinear_swing_usage(pb: &Problem<'_>, p: &Plan) -> Option<[f64; 4]> {
    if pb.params.model == crate::scenario::CraneModel::Single {
        return None;
    }
    let ideal = pb.ideal_plant();
    let options = crate::simulate::SimOptions {
        controller: crate::simulate::Controller::Prescribed,
        record_every: 0,
        ..Default::default()
    };
    let m = crate::simulate::simulate(&ideal, p, &options).ok()?.metrics;
    let l = &pb.limits_section;
    Some([
        m.max_hook_swing_deg / l.hook_swing_deg,
        m.max_payload_swing_deg / l.payload_swing_deg,
        m.max_hook_swing_rate_deg / l.hook_swing_rate_deg,
        m.max_payload_swing_rate_deg / l.payload_swing_rate_deg,
    ])
}
