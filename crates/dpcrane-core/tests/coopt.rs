//! The co-optimizing planner (`planner.optimal.hoist = "optimized"`):
//! every plan keeps every limit on a dense reference check and in the prescribed
//! nonlinear simulation, and is never longer than the fixed-hoist optimal plan or the
//! polynomial plan.

use dpcrane_core::constraints::{Grid, GridSpec};
use dpcrane_core::dynamics::Params;
use dpcrane_core::optimal::LADDER_RATIO;
use dpcrane_core::random::Stream;
use dpcrane_core::scenario::{HoistMode, Method, Obstacle};
use dpcrane_core::{plan, simulate, Controller, Plan, Quantity, Scenario, SimOptions};

mod common;
use common::assert_doc_says;

/// The paper scenario planned by the optimal method with hoist mode `mode`.
fn optimal(mut s: Scenario, mode: HoistMode) -> Scenario {
    s.planner.method = Method::Optimal;
    s.planner.optimal.hoist = mode;
    s
}

/// The reference hoist cases: `Some(vh)` sets the hoist velocity and acceleration limits to
/// vh; `None` leaves the hoist free with `limits.min_rope_length = 0.2`; `jerk` adds
/// |x⁽³⁾|, |l1⁽³⁾| ≤ 5 m/s³.
fn hoist_case(vh: Option<f64>, jerk: bool) -> Scenario {
    let mut s = Scenario::paper();
    match vh {
        Some(v) => {
            s.limits.hoist_velocity = Some(v);
            s.limits.hoist_acceleration = Some(v);
        }
        None => s.limits.min_rope_length = Some(0.2),
    }
    if jerk {
        s.limits.trolley_jerk = Some(5.0);
        s.limits.hoist_jerk = Some(5.0);
        // The polynomial planner needs a C7 hoist for a trolley jerk limit.
        s.planner.hoist_order = 15;
    }
    s
}

/// Every usage of the plan ≤ 1, also on a reference check (20,001 points through the
/// jet oracle, every local peak refined) of the plan's profile at its T.
fn assert_within_limits_densely(s: &Scenario, p: &Plan) {
    for (k, u) in p.usage.iter() {
        assert!(u <= 1.0, "{k}: {u}");
    }
    let mut dense = s.clone();
    dense.search.grid_points = 20_001;
    let grid = Grid::new(p.profile.clone(), &GridSpec::from_scenario(&dense));
    let reference = grid.check_reference(p.transport_time, &Params::from(&s.crane));
    for (k, u) in reference.iter() {
        assert!(u <= 1.0 + 1e-6, "{k}: dense reference usage {u}");
    }
}

/// The prescribed nonlinear simulation keeps every limit to 2 % and leaves a residual
/// swing below 0.02°.
fn assert_within_limits_simulated(s: &Scenario, p: &Plan) {
    let sim = simulate(
        s,
        p,
        &SimOptions {
            controller: Controller::Prescribed,
            record_every: 0,
            ..SimOptions::default()
        },
    )
    .expect("the prescribed simulation runs");
    let m = &sim.metrics;
    let l = &s.limits;
    for (name, value, limit) in [
        (
            "max_trolley_velocity",
            m.max_trolley_velocity,
            Some(l.trolley_velocity),
        ),
        (
            "max_trolley_acceleration",
            m.max_trolley_acceleration,
            Some(l.trolley_acceleration),
        ),
        (
            "max_hook_swing_deg",
            m.max_hook_swing_deg,
            Some(l.hook_swing_deg),
        ),
        (
            "max_payload_swing_deg",
            m.max_payload_swing_deg,
            Some(l.payload_swing_deg),
        ),
        (
            "max_hook_swing_rate_deg",
            m.max_hook_swing_rate_deg,
            Some(l.hook_swing_rate_deg),
        ),
        (
            "max_payload_swing_rate_deg",
            m.max_payload_swing_rate_deg,
            Some(l.payload_swing_rate_deg),
        ),
        ("max_hoist_velocity", m.max_hoist_velocity, l.hoist_velocity),
        (
            "max_hoist_acceleration",
            m.max_hoist_acceleration,
            l.hoist_acceleration,
        ),
        ("max_trolley_jerk", m.max_trolley_jerk, l.trolley_jerk),
        ("max_hoist_jerk", m.max_hoist_jerk, l.hoist_jerk),
    ] {
        if let Some(limit) = limit {
            assert!(value <= limit * 1.02, "{name}: {value} vs limit {limit}");
        }
    }
    if let Some(lmin) = l.min_rope_length {
        assert!(
            m.min_rope_length >= lmin * 0.98,
            "min rope {}",
            m.min_rope_length
        );
    }
    for r in [m.residual_hook_swing_deg, m.residual_payload_swing_deg] {
        assert!(r.abs() < 0.02, "residual swing {r}°");
    }
}

/// The simulated clearance over each obstacle of the plan tracked by `flatness_pd`.
fn flatness_pd_clearances(s: &Scenario, p: &Plan) -> Vec<Option<f64>> {
    let options = SimOptions {
        controller: Controller::FlatnessPd,
        ..Default::default()
    };
    simulate(s, p, &options)
        .expect("the flatness_pd simulation runs")
        .metrics
        .obstacle_clearance
}

/// The six reference hoist cases and the jerk case: the co-optimized plan keeps every limit
/// (dense reference check, prescribed simulation), its y2 is the free-form spline, its T
/// is no longer than the fixed-hoist optimal plan's and the polynomial plan's, and
/// within the stated bar of the direct-multiple-shooting optimum (IPOPT, 300
/// intervals, measured on this machine; the README's table): 1.03× for the hoist- and
/// jerk-limited cases, ≤ 5.40 s for the unlimited one. With vh = 1 no plan can be
/// shorter than 5.6 s: the hoist alone needs 2.8 s to rise 1.8 m at ≤ 1 m/s, ≤ 1 m/s²
/// and as long to come back.
#[test]
fn hoist_cases_keep_every_limit_and_are_never_longer_than_the_other_planners() {
    // (vh, jerk limits, the largest T accepted)
    let cases: [(Option<f64>, bool, f64); 7] = [
        (Some(0.5), false, 1.03 * 9.1985),
        (Some(0.75), false, 1.03 * 6.7988),
        (Some(1.0), false, 1.03 * 5.6191),
        (Some(1.5), false, 1.03 * 5.3817),
        (Some(2.0), false, 1.03 * 5.3473),
        (None, false, 5.40),
        (Some(1.0), true, 1.03 * 5.7927),
    ];
    for (vh, jerk, bar) in cases {
        let base = hoist_case(vh, jerk);
        let p = plan(&optimal(base.clone(), HoistMode::Optimized))
            .unwrap_or_else(|e| panic!("vh={vh:?} jerk={jerk}: {e}"));
        let poly = plan(&base).expect("the polynomial planner plans every case");
        assert!(
            p.transport_time <= poly.transport_time,
            "vh={vh:?}: {} > polynomial {}",
            p.transport_time,
            poly.transport_time
        );
        if let Ok(fixed) = plan(&optimal(base.clone(), HoistMode::Fixed)) {
            assert!(
                p.transport_time <= fixed.transport_time,
                "vh={vh:?}: {} > fixed hoist {}",
                p.transport_time,
                fixed.transport_time
            );
        }
        assert!(
            p.profile.y2.as_spline().is_some(),
            "vh={vh:?}: not co-optimized"
        );
        assert!(
            p.transport_time <= bar,
            "vh={vh:?}: {} > {bar}",
            p.transport_time
        );
        if vh == Some(1.0) {
            assert!(p.transport_time >= 5.6, "{}", p.transport_time);
        }
        let s = optimal(base, HoistMode::Optimized);
        assert_within_limits_densely(&s, &p);
        assert_within_limits_simulated(&s, &p);
        eprintln!(
            "vh={vh:?} jerk={jerk}: T = {:.4} s ({}), LPs {}, spline y2 {}",
            p.transport_time,
            p.active_constraint,
            p.feasibility_checks,
            p.profile.y2.as_spline().is_some()
        );
    }
}

/// Seeded random valid scenarios with hoist limits: the co-optimized T is never longer
/// than the polynomial planner's, and its plan keeps every limit.
#[test]
fn random_hoist_limited_scenarios_are_never_longer_than_the_polynomial_plan() {
    let mut rng = Stream::new(2020, 0);
    let mut planned = 0;
    for _ in 0..4 {
        let mut s = Scenario::paper();
        s.task.target = rng.uniform_in(1.0, 2.5);
        s.task.obstacle_position = Some(rng.uniform_in(0.3, 0.7) * s.task.target);
        s.task.obstacle_top = Some(rng.uniform_in(0.8, 1.6));
        s.limits.hoist_velocity = Some(rng.uniform_in(0.5, 2.0));
        s.limits.hoist_acceleration = Some(rng.uniform_in(0.5, 2.0));
        s.limits.trolley_velocity = rng.uniform_in(0.4, 0.8);
        s.limits.trolley_acceleration = rng.uniform_in(0.3, 0.8);
        s.validate().expect("the drawn scenario is valid");
        let Ok(poly) = plan(&s) else {
            continue;
        };
        let o = optimal(s, HoistMode::Optimized);
        let p = plan(&o).unwrap();
        assert!(
            p.transport_time <= poly.transport_time,
            "{} > {}",
            p.transport_time,
            poly.transport_time
        );
        for (k, u) in p.usage.iter() {
            assert!(u <= 1.0, "{k}: {u}");
        }
        planned += 1;
    }
    assert!(planned >= 3, "only {planned} random scenarios planned");
}

/// The README's two boxes with hoist limits 1 m/s, 1 m/s² and `task.clearance = 0.05`:
/// T no longer than the fixed-hoist optimal and the polynomial plan, and the payload
/// passes over both boxes with positive clearance under `flatness_pd`.
#[test]
fn two_boxes_with_hoist_limits_clear_both_boxes() {
    let mut s = Scenario::paper();
    s.task.target = 2.0;
    s.task.obstacle_position = None;
    s.task.obstacle_top = None;
    s.task.payload_half_height = 0.1;
    s.task.clearance = 0.05;
    s.planner.hoist_order = 15;
    s.limits.hoist_velocity = Some(1.0);
    s.limits.hoist_acceleration = Some(1.0);
    s.obstacles = vec![
        Obstacle {
            left: 0.4,
            right: 0.6,
            top: 1.5,
        },
        Obstacle {
            left: 1.3,
            right: 1.6,
            top: 1.3,
        },
    ];
    let poly = plan(&s).unwrap();
    let fixed = plan(&optimal(s.clone(), HoistMode::Fixed)).unwrap();
    let o = optimal(s, HoistMode::Optimized);
    let p = plan(&o).unwrap();
    eprintln!(
        "two boxes: optimized {:.4} s, fixed {:.4} s, polynomial {:.4} s",
        p.transport_time, fixed.transport_time, poly.transport_time
    );
    assert!(p.transport_time <= fixed.transport_time);
    assert!(p.transport_time <= poly.transport_time);
    assert_within_limits_densely(&o, &p);
    let clear = &flatness_pd_clearances(&o, &p);
    assert_eq!(clear.len(), 2);
    let mut least = f64::INFINITY;
    for c in clear {
        let c = c.expect("the payload passes over every obstacle");
        assert!(c > 0.0, "simulated clearance {c}");
        eprintln!("  simulated clearance {c:.4} m");
        least = least.min(c);
    }
    assert_doc_says(
        "guide.md",
        &format!(
            "it plans {:.4} s (fixed hoist {:.4} s, polynomial {:.4} s), simulated clearance ≥ {least:.3} m over both boxes",
            p.transport_time, fixed.transport_time, poly.transport_time
        ),
    );
    assert_doc_says(
        "coopt.md",
        &format!(
            "hoist limits 1 m/s, 1 m/s²: {:.4} s against {:.4} s fixed-hoist and {:.4} s \
             polynomial, simulated clearance (flatness_pd) ≥ {:.4} m over both boxes",
            p.transport_time,
            fixed.transport_time,
            poly.transport_time,
            // A lower bound: the least clearance cut (not rounded) to 0.1 mm.
            (least * 1e4).floor() / 1e4
        ),
    );
}

/// A hoist limit so tight that neither start plans (fixed-hoist optimal and polynomial
/// both break vh = 0.3 m/s, 0.3 m/s² at every T up to search.upper = 20 s): the
/// co-optimizer starts from the polynomial shape at search.upper and still plans. No plan
/// can be shorter than 14 s (the payload rises 1.8 m to the wall top and comes back, each
/// way at least d/vh + vh/ah = 7 s). With vh = 0.2 that bound is 20 s = search.upper, and
/// the planner refuses.
#[test]
fn a_hoist_limit_that_breaks_both_starts_is_still_planned() {
    let s = hoist_case(Some(0.3), false);
    assert!(matches!(
        plan(&s),
        Err(dpcrane_core::Error::Infeasible { .. })
    ));
    assert!(matches!(
        plan(&optimal(s.clone(), HoistMode::Fixed)),
        Err(dpcrane_core::Error::Infeasible { .. })
    ));
    let o = optimal(s, HoistMode::Optimized);
    let p = plan(&o).expect("the co-optimizer plans vh = 0.3");
    eprintln!("vh = 0.3: optimized {:.4} s", p.transport_time);
    assert!(p.profile.y2.as_spline().is_some());
    assert!(p.transport_time >= 14.0 && p.transport_time <= o.search.upper);
    assert_within_limits_densely(&o, &p);
    assert_within_limits_simulated(&o, &p);
    for c in &flatness_pd_clearances(&o, &p) {
        let c = c.expect("the payload passes over the wall");
        assert!(c >= -1e-3, "simulated clearance {c}");
    }
    let tighter = optimal(hoist_case(Some(0.2), false), HoistMode::Optimized);
    assert!(matches!(
        plan(&tighter),
        Err(dpcrane_core::Error::Infeasible { .. })
    ));
}

/// `planner.duration` with the optimized hoist (vh = 1): the SLP at the fixed T plans
/// exactly T with a peak usage no higher than either candidate it starts from (the fixed
/// hoist planned at T, and the co-optimized plan of the shortest T* stretched to T, its
/// usage computed here independently by the dense check), falling monotonically with the
/// duration; every plan keeps every limit on the dense reference check. A duration below
/// T* (5 s) is refused with a usage above 1. One fixed-T plan, prescribed to the nonlinear
/// model, keeps the limits scaled by its usage to 2 %.
#[test]
fn optimized_hoist_at_a_duration_minimizes_the_usage_at_that_duration() {
    let s = optimal(hoist_case(Some(1.0), false), HoistMode::Optimized);
    let shortest = plan(&s).unwrap();
    let mut last = f64::INFINITY;
    let mut usages = Vec::new();
    for d in [6.0, 7.0, 8.0, 10.0, 12.0] {
        let mut at = s.clone();
        at.planner.duration = Some(d);
        let p = plan(&at).unwrap();
        assert_eq!(p.transport_time, d);
        let u = p.usage.max();
        usages.push(u);
        let mut fixed = optimal(hoist_case(Some(1.0), false), HoistMode::Fixed);
        fixed.planner.duration = Some(d);
        let fixed_u = plan(&fixed).map_or(f64::INFINITY, |f| f.usage.max());
        let stretched_u = Grid::new(shortest.profile.clone(), &GridSpec::from_scenario(&s))
            .check(d)
            .usage
            .max();
        eprintln!(
            "duration {d} s: peak usage {u:.4} ({}); candidates: fixed hoist {fixed_u:.4}, stretched T* = {:.4} s {stretched_u:.4}; LPs {}",
            p.usage.active(),
            shortest.transport_time,
            p.feasibility_checks
        );
        assert!(u <= fixed_u && u <= stretched_u, "{u} at {d} s");
        // The row of docs/coopt.md's table at this duration.
        let fixed_cell = if fixed_u.is_finite() {
            format!("{fixed_u:.4}")
        } else {
            "no plan".to_string()
        };
        assert_doc_says(
            "coopt.md",
            &format!(
                "| {d} s | {fixed_cell} | {stretched_u:.4} | {u:.4} | {} |",
                p.usage.active()
            ),
        );
        assert!(
            u < last,
            "usage {u} at {d} s, {last} at the shorter duration"
        );
        assert_within_limits_densely(&at, &p);
        if d == 7.0 {
            // The limits scaled by the usage: the plan at d is within u × every limit.
            let mut scaled = at.clone();
            let l = &mut scaled.limits;
            l.trolley_velocity *= u;
            l.trolley_acceleration *= u;
            l.hook_swing_deg *= u;
            l.payload_swing_deg *= u;
            l.hook_swing_rate_deg *= u;
            l.payload_swing_rate_deg *= u;
            l.hoist_velocity = l.hoist_velocity.map(|v| v * u);
            l.hoist_acceleration = l.hoist_acceleration.map(|v| v * u);
            assert_within_limits_simulated(&scaled, &p);
        }
        last = u;
    }
    assert_doc_says(
        "duration.md",
        &format!(
            "limits 1 m/s, 1 m/s² the usage is {:.4} at 6 s, {:.4} at 8 s and {:.4} at 12 s",
            usages[0], usages[2], usages[4]
        ),
    );
    // 5 s, below T*: refused with the usage (above 1, and above the 6 s plan's); the
    // fixed hoist has no plan either.
    assert!(5.0 < shortest.transport_time);
    let mut fixed = optimal(hoist_case(Some(1.0), false), HoistMode::Fixed);
    fixed.planner.duration = Some(5.0);
    assert!(plan(&fixed).is_err());
    assert_doc_says(
        "coopt.md",
        &format!(
            "(`optimized_hoist_at_a_duration_minimizes_the_usage_at_that_duration`; T* = {:.4} s)",
            shortest.transport_time
        ),
    );
    assert_doc_says(
        "coopt.md",
        "| 5 s | no plan | no plan (5 s < T*) | refused, usage > 1 | |",
    );
    let mut short = s.clone();
    short.planner.duration = Some(5.0);
    match plan(&short) {
        Err(dpcrane_core::Error::Infeasible {
            reason: dpcrane_core::InfeasibleReason::Duration { duration, .. },
            usage,
        }) => {
            eprintln!("duration 5 s: refused with usage {:.4}", usage.max());
            assert_doc_says(
                "guide.md",
                &format!("and 5 s is refused with usage {:.4}.", usage.max()),
            );
            assert_eq!(duration, 5.0);
            assert!(usage.max() > 1.0, "{}", usage.max())
        }
        other => panic!("{other:?}"),
    }
}

/// Co-optimizer: on the paper scenario every duration at or above the
/// searched T* (5.4698 s) plans, with a peak usage no higher than the T* plan's (held at
/// rest to the duration, `coopt::held`), falling with the duration over the
/// durations tried. Before, 5.475 s was refused (trolley acceleration 1.00044: the T* plan
/// stretched in time breaks it, 1.0198) and 5.47 / 5.48 / 5.5 s planned at 0.9765 /
/// 0.9945 / 0.987.
#[test]
fn a_duration_at_or_above_t_star_plans_and_its_usage_does_not_rise() {
    let mut s = Scenario::paper();
    s.planner.method = Method::Optimal;
    let shortest = plan(&s).unwrap();
    let bound = shortest.usage.max();
    assert!(bound <= 1.0);
    // The T* plan stretched in time breaks the trolley acceleration (docs/coopt.md), and
    // the ladder below 8 and 12 s has one and two points (docs/duration.md).
    let t = shortest.transport_time;
    let grid = Grid::new(shortest.profile.clone(), &GridSpec::from_scenario(&s));
    let stretched = |d: f64| grid.check(d).usage.get(Quantity::TrolleyAcceleration);
    assert_doc_says(
        "coopt.md",
        &format!(
            "the paper's {t:.4} s plan stretched to 5.475 s has a trolley acceleration usage \
             of {:.4}, at 6 s of {:.1}",
            stretched(5.475),
            stretched(6.0)
        ),
    );
    let below = |d: f64| (1..=6).filter(|&k| t * LADDER_RATIO.powi(k) < d).count();
    assert_eq!((below(8.0), below(12.0)), (1, 2));
    assert_doc_says(
        "duration.md",
        &format!(
            "(paper scenario, co-optimized, T* = {t:.4} s: one extra plan at 8 s, two at 12 s)"
        ),
    );
    let mut last = bound;
    for d in [5.47, 5.475, 5.48, 5.5] {
        assert!(d >= shortest.transport_time);
        let mut at = s.clone();
        at.planner.duration = Some(d);
        let p = plan(&at).unwrap_or_else(|e| panic!("duration {d} s: {e}"));
        let u = p.usage.max();
        eprintln!("duration {d} s: usage {u:.6} ({})", p.usage.active());
        assert_eq!(p.transport_time, d);
        assert!(
            u <= last,
            "usage {u} at {d} s above {last} (T* plan {bound})"
        );
        assert_within_limits_densely(&at, &p);
        last = u;
    }
}

/// More coefficients never lengthen the co-optimized plan. Hoist limits
/// 1 m/s, 1 m/s²: the defaults (40 + 40 coefficients) plan 5.7170 s; 100 + 100 planned
/// 8.5946 s before (the SLP from the fixed-hoist start); now the default-size plan is a
/// start and a candidate. The fourth hostile pass's W4: 100 + 100 then planned 5.7170 s
/// (the default-size plan) while 100 + 40 planned 5.6993 s; with both sizes above the
/// defaults the plans of 100 + 40 and 40 + 100 are candidates too (nested). Slow (the
/// finer plans take about a minute each in release).
#[test]
fn more_coefficients_never_lengthen_the_plan() {
    let s = optimal(hoist_case(Some(1.0), false), HoistMode::Optimized);
    let default = plan(&s).unwrap();
    let mut fine = s.clone();
    fine.planner.optimal.coefficients = 100;
    fine.planner.optimal.hoist_coefficients = 100;
    fine.planner.optimal.lp_grid_points = 300;
    let p = plan(&fine).unwrap();
    let mut trolley = fine.clone();
    trolley.planner.optimal.hoist_coefficients = 40;
    let x = plan(&trolley).unwrap();
    eprintln!(
        "defaults {:.4} s, 100 + 40 coefficients {:.4} s, 100 + 100 coefficients {:.4} s",
        default.transport_time, x.transport_time, p.transport_time
    );
    assert!(
        p.transport_time <= x.transport_time && x.transport_time <= default.transport_time,
        "100 + 100: {}, 100 + 40: {}, defaults: {}",
        p.transport_time,
        x.transport_time,
        default.transport_time
    );
    assert_doc_says(
        "coopt.md",
        &format!(
            "(hoist limits 1/1, 100 + 100 coefficients: 8.5946 s before, now {:.4} s)",
            p.transport_time
        ),
    );
    assert_doc_says(
        "coopt.md",
        &format!("while 100 + 40 plans {:.4} s)", x.transport_time),
    );
    assert_within_limits_densely(&fine, &p);
}

/// A 12 m move over three boxes with 5° swing and 10°/s swing-rate
/// limits, hoist ≤ 0.5 m/s, trolley ≤ 2 m/s, 2 m/s²: the co-optimized plan prescribed to
/// the nonlinear model keeps every swing limit to `NONLINEAR_TOLERANCE` (1 %). Before,
/// the payload swing rate reached 1.0122 × its limit (the plan certified on the
/// linearized maps only).
#[test]
fn three_boxes_keep_the_swing_limits_on_the_nonlinear_model() {
    let mut s = Scenario::paper();
    s.task.target = 12.0;
    s.task.obstacle_position = None;
    s.task.obstacle_top = None;
    s.limits.trolley_velocity = 2.0;
    s.limits.trolley_acceleration = 2.0;
    s.limits.hook_swing_deg = 5.0;
    s.limits.payload_swing_deg = 5.0;
    s.limits.hook_swing_rate_deg = 10.0;
    s.limits.payload_swing_rate_deg = 10.0;
    s.limits.hoist_velocity = Some(0.5);
    s.planner.hoist_order = 15;
    s.search.upper = 80.0;
    s.obstacles = vec![
        Obstacle {
            left: 2.0,
            right: 3.0,
            top: 1.5,
        },
        Obstacle {
            left: 5.5,
            right: 6.5,
            top: 1.2,
        },
        Obstacle {
            left: 9.0,
            right: 10.0,
            top: 1.6,
        },
    ];
    let o = optimal(s, HoistMode::Optimized);
    let p = plan(&o).unwrap();
    let sim = simulate(
        &o,
        &p,
        &SimOptions {
            controller: Controller::Prescribed,
            record_every: 0,
            ..SimOptions::default()
        },
    )
    .unwrap();
    let m = &sim.metrics;
    let l = &o.limits;
    let usage = [
        m.max_hook_swing_deg / l.hook_swing_deg,
        m.max_payload_swing_deg / l.payload_swing_deg,
        m.max_hook_swing_rate_deg / l.hook_swing_rate_deg,
        m.max_payload_swing_rate_deg / l.payload_swing_rate_deg,
    ];
    eprintln!(
        "three boxes: T = {:.4} s ({}), prescribed swing usage {usage:?}",
        p.transport_time,
        p.usage.active()
    );
    for u in usage {
        assert!(u <= 1.01, "prescribed swing usage {u}");
    }
    assert_doc_says(
        "coopt.md",
        &format!(
            "the payload swing rate was 1.0122 × its limit at 9.4675 s, and is {:.4} × at {:.4} s.",
            usage[3], p.transport_time
        ),
    );
    assert_within_limits_densely(&o, &p);
}

/// The same plan for the same problem: gravity or the sling length changed in its 12th
/// digit moves the co-optimized T by at most 1e-6 relative on the hoist-limited cases of
/// docs/coopt.md's table (the step program's proximal term makes each step the one
/// optimum of a strictly convex program; `optimal::coopt`, "Unique steps"). The vh = 1.5
/// case stays within 5e-5 only: its rounds of refinement certify T a few 1e-5 apart
/// (5.49333 to 5.49344 s over six perturbations), and the plan is the shortest of them.
/// Without a hoist limit (usage steps only, the plain LP) the plan still moves: not
/// tested here.
#[test]
fn a_change_in_the_twelfth_digit_leaves_the_plan() {
    let cases = [
        (Some(0.5), false),
        (Some(0.75), false),
        (Some(1.0), false),
        (Some(1.5), false),
        (Some(2.0), false),
        (Some(1.0), true),
    ];
    for (vh, jerk) in cases {
        let tol = if vh == Some(1.5) { 5e-5 } else { 1e-6 };
        let s = optimal(hoist_case(vh, jerk), HoistMode::Optimized);
        let t = plan(&s).unwrap().transport_time;
        let mut g = s.clone();
        g.crane.gravity *= 1.0 + 1e-12;
        let mut l = s.clone();
        l.crane.sling_length *= 1.0 - 1e-12;
        for (what, other) in [("gravity", g), ("sling", l)] {
            let u = plan(&other).unwrap().transport_time;
            assert!(
                ((u - t) / t).abs() <= tol,
                "vh={vh:?} jerk={jerk}: {what} in its 12th digit moves T from {t} to {u}"
            );
        }
    }
}
