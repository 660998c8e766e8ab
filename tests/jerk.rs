//! Jerk limits (`limits.trolley_jerk`, `limits.hoist_jerk`): both
//! planners keep them, on a dense check and in the prescribed nonlinear simulation, and
//! report them in `usage`; the polynomial planner's T is the shortest for them.

use dpcrane_core::constraints::{Grid, GridSpec};
use dpcrane_core::dynamics::Params;
use dpcrane_core::scenario::{HoistMode, Method};
use dpcrane_core::{plan, simulate, ConstraintKind, Controller, Plan, Scenario, SimOptions};

/// The reference jerk case: the paper scenario with |x⁽³⁾| ≤ 5, |l1⁽³⁾| ≤ 5 m/s³ and
/// hoist velocity and acceleration limits 1 m/s, 1 m/s² (the polynomial planner's hoist
/// of order 15, which a trolley jerk limit needs).
fn jerk_case(method: Method) -> Scenario {
    let mut s = Scenario::paper();
    s.planner.method = method;
    // The fixed-hoist planner's jerk handling (the co-optimizer's jerk case, the same
    // scenario, is checked alike in crates/dpcrane-core/tests/coopt.rs).
    s.planner.optimal.hoist = HoistMode::Fixed;
    s.planner.hoist_order = 15;
    s.limits.trolley_jerk = Some(5.0);
    s.limits.hoist_jerk = Some(5.0);
    s.limits.hoist_velocity = Some(1.0);
    s.limits.hoist_acceleration = Some(1.0);
    s
}

/// Every usage of the plan ≤ 1, and the same on a dense reference check (20,001 points
/// through the jet oracle, every local peak refined) of the plan's profile at its T.
fn assert_within_limits_densely(s: &Scenario, p: &Plan) {
    for (k, u) in p.usage.iter() {
        assert!(u <= 1.0, "{k}: {u}");
    }
    let mut dense = s.clone();
    dense.search.grid_points = 20_001;
    let grid = Grid::new(p.profile.clone(), &GridSpec::from_scenario(&dense));
    let reference = grid.check_reference(p.transport_time, &Params::from(&s.crane));
    for (k, u) in reference.iter() {
        assert!(u <= 1.0 + 1e-9, "{k}: dense reference usage {u}");
        assert!(
            (u - p.usage.get(k)).abs() <= 1e-6 * u.max(1e-3),
            "{k}: reference {u} vs plan {}",
            p.usage.get(k)
        );
    }
    for k in [ConstraintKind::TrolleyJerk, ConstraintKind::HoistJerk] {
        if s.limits.get(k).is_some() {
            assert!(reference.try_get(k).is_some(), "{k} is checked");
        }
    }
}

/// The prescribed nonlinear simulation of the plan keeps every limit to 2 %.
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
    let within = |name: &str, value: f64, limit: Option<f64>| {
        if let Some(limit) = limit {
            assert!(value <= limit * 1.02, "{name}: {value} vs limit {limit}");
        }
    };
    within(
        "max_trolley_velocity",
        m.max_trolley_velocity,
        Some(l.trolley_velocity),
    );
    within(
        "max_trolley_acceleration",
        m.max_trolley_acceleration,
        Some(l.trolley_acceleration),
    );
    within(
        "max_hook_swing_deg",
        m.max_hook_swing_deg,
        Some(l.hook_swing_deg),
    );
    within(
        "max_payload_swing_deg",
        m.max_payload_swing_deg,
        Some(l.payload_swing_deg),
    );
    within(
        "max_hook_swing_rate_deg",
        m.max_hook_swing_rate_deg,
        Some(l.hook_swing_rate_deg),
    );
    within(
        "max_payload_swing_rate_deg",
        m.max_payload_swing_rate_deg,
        Some(l.payload_swing_rate_deg),
    );
    within("max_hoist_velocity", m.max_hoist_velocity, l.hoist_velocity);
    within(
        "max_hoist_acceleration",
        m.max_hoist_acceleration,
        l.hoist_acceleration,
    );
    within("max_trolley_jerk", m.max_trolley_jerk, l.trolley_jerk);
    within("max_hoist_jerk", m.max_hoist_jerk, l.hoist_jerk);
    // The metrics measure the plan's jerks: the simulated peaks are those the plan
    // reports (the finite difference over 1 ms is within 0.2 % of the peak here).
    for (k, metric) in [
        (ConstraintKind::TrolleyJerk, m.max_trolley_jerk),
        (ConstraintKind::HoistJerk, m.max_hoist_jerk),
    ] {
        if let Some(limit) = s.limits.get(k) {
            let planned = p.usage.get(k) * limit;
            assert!(
                (metric - planned).abs() <= 2e-3 * planned,
                "{k}: simulated {metric} vs planned {planned}"
            );
        }
    }
}

#[test]
fn jerk_case_keeps_every_limit_with_both_planners() {
    for method in [Method::Polynomial, Method::Optimal] {
        let s = jerk_case(method);
        let p = plan(&s).unwrap_or_else(|e| panic!("{method:?}: {e}"));
        assert!(p.usage.try_get(ConstraintKind::TrolleyJerk).is_some());
        assert!(p.usage.try_get(ConstraintKind::HoistJerk).is_some());
        assert_within_limits_densely(&s, &p);
        assert_within_limits_simulated(&s, &p);
    }
}

/// A binding jerk limit is active at the polynomial planner's T*, and T*·(1 − ε) is
/// infeasible on the dense check.
#[test]
fn binding_jerk_limits_are_active_and_tight_for_the_polynomial_planner() {
    for (k, limit) in [
        (ConstraintKind::TrolleyJerk, 0.3),
        (ConstraintKind::HoistJerk, 0.5),
    ] {
        let mut s = Scenario::paper();
        s.planner.hoist_order = 15;
        let free = plan(&s).unwrap();
        match k {
            ConstraintKind::TrolleyJerk => s.limits.trolley_jerk = Some(limit),
            _ => s.limits.hoist_jerk = Some(limit),
        }
        let p = plan(&s).unwrap();
        assert_eq!(p.active_constraint, k, "{}", p.usage.summary());
        assert!(p.usage.get(k) >= 0.99 && p.usage.get(k) <= 1.0);
        assert!(p.transport_time > free.transport_time);
        let grid = Grid::new(p.profile.clone(), &GridSpec::from_scenario(&s));
        let below = grid.check(p.transport_time * (1.0 - 1e-4));
        assert!(!below.feasible(), "{k}: {}", below.usage.summary());
        assert!(below.usage.get(k) > 1.0);
        assert_within_limits_densely(&s, &p);
        assert_within_limits_simulated(&s, &p);
    }
}

/// The fixed-hoist optimal planner keeps binding jerk limits: the hoist jerk as a floor on
/// T of the fixed hoist profile, the trolley jerk by the dense check.
#[test]
fn binding_jerk_limits_hold_for_the_optimal_planner() {
    for (k, limit) in [
        (ConstraintKind::HoistJerk, 5.0),
        (ConstraintKind::TrolleyJerk, 3.0),
    ] {
        let mut s = Scenario::paper();
        s.planner.method = Method::Optimal;
        s.planner.optimal.hoist = HoistMode::Fixed;
        match k {
            ConstraintKind::TrolleyJerk => s.limits.trolley_jerk = Some(limit),
            _ => s.limits.hoist_jerk = Some(limit),
        }
        let p = plan(&s).unwrap_or_else(|e| panic!("{k}: {e}"));
        assert_eq!(p.active_constraint, k, "{}", p.usage.summary());
        assert!(p.usage.get(k) >= 0.99, "{}", p.usage.summary());
        assert_within_limits_densely(&s, &p);
        assert_within_limits_simulated(&s, &p);
    }
}

/// Unset jerk limits are not reported, and setting one that does not bind leaves T*.
#[test]
fn unset_jerk_limits_are_not_reported() {
    let mut s = Scenario::paper();
    s.planner.hoist_order = 15;
    let p = plan(&s).unwrap();
    assert_eq!(p.usage.try_get(ConstraintKind::TrolleyJerk), None);
    assert_eq!(p.usage.try_get(ConstraintKind::HoistJerk), None);
    let mut loose = s.clone();
    loose.limits.trolley_jerk = Some(100.0);
    loose.limits.hoist_jerk = Some(100.0);
    let q = plan(&loose).unwrap();
    assert_eq!(q.transport_time.to_bits(), p.transport_time.to_bits());
    for k in dpcrane_core::quantity::Quantity::PAPER {
        assert_eq!(q.usage.get(k).to_bits(), p.usage.get(k).to_bits(), "{k}");
    }
}

/// A trolley jerk limit with the paper's hoist of order 7 (C3: ẍ jumps at the hoist's
/// breakpoints) is refused in one line naming the field, its value and the rule.
#[test]
fn trolley_jerk_needs_a_c7_hoist() {
    let mut s = Scenario::paper();
    s.limits.trolley_jerk = Some(5.0);
    let e = plan(&s).unwrap_err().to_string();
    assert!(
        e.contains("planner.hoist_order = 7") && e.contains("at least 15"),
        "{e}"
    );
    s.planner.hoist_order = 15;
    assert!(plan(&s).is_ok());
}
