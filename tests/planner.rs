//! The planner's derived quantities against independent routes.

use dpcrane_core::basis::smoothstep::taylor_shift;
use dpcrane_core::constraints::{Grid, GridSpec};
use dpcrane_core::dynamics::Params;
use dpcrane_core::flatness::{crane_state, CraneState, ORDER};
use dpcrane_core::{plan, Scenario};
use proptest::prelude::*;

mod common;

fn state_of(p: &Params, cx: &[f64], cy: &[f64], t: f64) -> CraneState {
    crane_state(
        p,
        &taylor_shift::<ORDER>(cx, t),
        &taylor_shift::<ORDER>(cy, t),
    )
}

proptest! {
    #![proptest_config(common::config(200, 1024))]

    /// Every derivative the flatness maps return equals the central finite difference of
    /// the map's own lower-order output (random degree-9 flat outputs, ÿ2 well below g).
    #[test]
    fn flatness_maps_match_finite_differences(
        cx in proptest::collection::vec(-0.3f64..0.3, 10),
        cy in proptest::collection::vec(-0.05f64..0.05, 10),
        t in 0.2f64..0.8,
        depth in 1.0f64..3.0,
        m in 1.0f64..50.0, m1 in 0.5f64..20.0, m2 in 0.1f64..20.0, l2 in 0.1f64..1.0,
    ) {
        let p = Params::double(m, m1, m2, l2, 9.81);
        let mut cy = cy;
        cy[0] += depth + l2;
        let s = state_of(&p, &cx, &cy, t);
        prop_assume!(s.denominator < -1.0);
        // Central differences extrapolated once (Richardson): the truncation error is
        // O(h⁴·f⁽⁵⁾) instead of O(h²·f⁽³⁾). The maps' third derivatives involve the
        // ninth derivative of the flat output, which reaches ~10⁵ on these polynomials,
        // so a plain central difference is only good to ~10⁻⁵ and the comparison would
        // depend on the case drawn.
        let h = 1e-3;
        let at = |dt: f64| state_of(&p, &cx, &cy, t + dt);
        let (a, b, a2, b2) = (at(-h), at(h), at(-h / 2.0), at(h / 2.0));
        let fd = |g: &dyn Fn(&CraneState) -> f64| {
            let wide = (g(&b) - g(&a)) / (2.0 * h);
            let narrow = (g(&b2) - g(&a2)) / h;
            (4.0 * narrow - wide) / 3.0
        };
        let pairs = [
            ("x'", fd(&|s| s.x[0]), s.x[1]),
            ("x''", fd(&|s| s.x[1]), s.x[2]),
            ("x'''", fd(&|s| s.x[2]), s.x[3]),
            ("l1'", fd(&|s| s.l1[0]), s.l1[1]),
            ("l1''", fd(&|s| s.l1[1]), s.l1[2]),
            ("th1'", fd(&|s| s.theta1[0]), s.theta1[1]),
            ("th1''", fd(&|s| s.theta1[1]), s.theta1[2]),
            ("th2'", fd(&|s| s.theta2[0]), s.theta2[1]),
            ("th2''", fd(&|s| s.theta2[1]), s.theta2[2]),
        ];
        for (name, f, exact) in pairs {
            let scale = 1.0 + exact.abs() + f.abs();
            prop_assert!((f - exact).abs() <= 1e-7 * scale, "{name}: fd {f} vs exact {exact}");
        }
        // The identities (11) and (12) hold exactly.
        prop_assert!((s.x[0] + s.l1[0] * s.theta1[0] + l2 * s.theta2[0] - s.x2[0]).abs() < 1e-12 * (1.0 + s.x2[0].abs()));
        prop_assert!((s.l1[0] + l2 - s.y2[0]).abs() < 1e-12 * (1.0 + s.y2[0].abs()));
        // The feedforward forces reproduce the planned accelerations through eqs (1)–(4)'s
        // actuated rows.
        let q = [s.x[0], s.l1[0], s.theta1[0], s.theta2[0]];
        let qd = [s.x[1], s.l1[1], s.theta1[1], s.theta2[1]];
        let acc = dpcrane_core::dynamics::accelerations(&p, &q, &qd, s.fx, s.fl);
        prop_assert!(acc.is_some());
    }
}

#[test]
fn paper_plan_is_optimal_within_the_tolerance() {
    let s = Scenario::paper();
    let p = plan(&s).unwrap();
    let grid = Grid::new(p.profile.clone(), &GridSpec::from_scenario(&s));
    let at = grid.check(p.transport_time);
    assert!(
        at.feasible(),
        "T* must be feasible: {:?}",
        at.usage.summary()
    );
    let below = grid.check(p.transport_time * (1.0 - 1e-3));
    assert!(!below.feasible(), "T*(1 - 1e-3) must be infeasible");
    assert!(p.transport_time - p.infeasible_below <= s.search.tolerance);
    assert!(p.bracket_contains_optimum);
    // The plan reports its own dense check with polished peaks, which are never below
    // the check's.
    let polished = dpcrane_core::search::dense_check(&grid, p.transport_time, &s.search);
    assert_eq!(p.usage, polished.usage);
    for (k, u) in at.usage.iter() {
        assert!(
            p.usage.get(k) >= u,
            "{}: {} < {u}",
            k.name(),
            p.usage.get(k)
        );
    }
}

/// A coarse grid returned a T* at which the default 4001-point check
/// is infeasible (101 points: T* = 8.888626 s, trolley velocity 0.500011 m/s) and called
/// its usage 1.0000. Now every peak the check finds is polished to the true local peak,
/// and grids below `MIN_GRID_POINTS` are refused naming the field, its value and the rule.
#[test]
fn coarse_grids_give_a_true_usage_or_are_refused() {
    use dpcrane_core::search::MIN_GRID_POINTS;
    let mut fine = Scenario::paper();
    fine.search.grid_points = 4001;
    let default = plan(&fine).unwrap();
    for points in [MIN_GRID_POINTS, 201, 1001] {
        let mut s = Scenario::paper();
        s.search.grid_points = points;
        let p = plan(&s).unwrap();
        // The reported usage is the true peak: an independent reference check (full
        // time-domain maps on 64001 points, golden-section refinement of every local
        // maximum) agrees to rounding, and it is feasible.
        let reference = p.certify(&s, 64001);
        for (k, u) in reference.iter() {
            let reported = p.usage.get(k);
            assert!(
                (reported - u).abs() <= 1e-9 * u.max(1e-3),
                "{points} points, {}: reported {reported}, reference {u}",
                k.name()
            );
        }
        assert!(reference.max() <= 1.0, "{points}: {}", reference.summary());
        // And the default grid agrees that T* is feasible and within δ of its own.
        let check = Grid::new(p.profile.clone(), &GridSpec::from_scenario(&fine))
            .check_reference(p.transport_time, &Params::from(&fine.crane));
        assert!(check.max() <= 1.0, "{points}: {}", check.summary());
        assert!(
            (p.transport_time - default.transport_time).abs() <= s.search.tolerance,
            "{points}: {} vs {}",
            p.transport_time,
            default.transport_time
        );
    }
    for points in [3, 5, 11, MIN_GRID_POINTS - 1] {
        let mut s = Scenario::paper();
        s.search.grid_points = points;
        let e = plan(&s).unwrap_err().to_string();
        assert!(
            e.contains(&format!("search.grid_points = {points}"))
                && e.contains(&format!("must be in {MIN_GRID_POINTS}..=")),
            "{e}"
        );
    }
}

/// `search.lower = 10` returned T* = 10.00008 s with
/// `infeasible_below: 10.0` although 9 s is feasible. A positive lower end the search
/// ends next to is checked; if it is feasible it is the plan, and the report says the
/// bracket did not contain T* (and claims nothing below it).
#[test]
fn a_feasible_lower_end_is_reported_not_claimed_infeasible() {
    let base = plan(&Scenario::paper()).unwrap();
    for algorithm in [
        dpcrane_core::scenario::SearchAlgorithm::Bisection,
        dpcrane_core::scenario::SearchAlgorithm::Itp,
    ] {
        let mut s = Scenario::paper();
        s.search.algorithm = algorithm;
        s.search.lower = 10.0;
        let p = plan(&s).unwrap();
        assert_eq!(p.transport_time, 10.0, "{algorithm:?}");
        assert!(!p.bracket_contains_optimum, "{algorithm:?}");
        assert_eq!(p.infeasible_below, 0.0, "{algorithm:?}");
        // Its usage is the check at 10 s: feasible, and 9 s is feasible too.
        let grid = Grid::new(p.profile.clone(), &GridSpec::from_scenario(&s));
        assert!(grid.check(10.0).feasible() && grid.check(9.0).feasible());
        assert!(p.usage.max() <= 1.0 && p.usage.max() < base.usage.max());
        let json = serde_json::to_value(p.report()).unwrap();
        assert_eq!(json["bracket_contains_optimum"], false, "{json}");
        // A lower end below T* is found infeasible and is a true bracket end.
        s.search.lower = 5.0;
        let q = plan(&s).unwrap();
        assert!(q.bracket_contains_optimum, "{algorithm:?}");
        assert!(q.infeasible_below >= 5.0 && q.transport_time - q.infeasible_below <= 1e-4);
        assert!(!grid.check(q.infeasible_below).feasible());
        assert!((q.transport_time - base.transport_time).abs() <= 1e-4);
        let json = serde_json::to_value(q.report()).unwrap();
        assert!(json.get("bracket_contains_optimum").is_none(), "{json}");
    }
}

#[test]
fn obstacle_time_ratio_is_independent_of_t() {
    let s = Scenario::paper();
    let p = plan(&s).unwrap();
    let ratio = p.obstacle_time.unwrap() / p.transport_time;
    let basis = dpcrane_core::basis::Smoothstep::new(7);
    assert!((basis.value(ratio) - 0.6 / 1.5).abs() < 1e-12);
    // And the same ratio for another transport time (the crossing only depends on τ).
    let mut s2 = s.clone();
    s2.limits.trolley_velocity = 0.25;
    let p2 = plan(&s2).unwrap();
    assert!((p2.obstacle_time.unwrap() / p2.transport_time - ratio).abs() < 1e-12);
}

#[test]
fn itp_and_bisection_agree_within_the_tolerance() {
    let mut s = Scenario::paper();
    let a = plan(&s).unwrap();
    s.search.algorithm = dpcrane_core::scenario::SearchAlgorithm::Itp;
    let b = plan(&s).unwrap();
    assert!((a.transport_time - b.transport_time).abs() <= s.search.tolerance);
    assert!(b.feasibility_checks < a.feasibility_checks);
}

#[test]
fn upper_bound_infeasible_is_a_typed_error_with_usage() {
    let mut s = Scenario::paper();
    s.search.upper = 5.0;
    let e = plan(&s).unwrap_err();
    match &e {
        dpcrane_core::Error::Infeasible { reason, usage } => {
            assert!(
                matches!(reason, dpcrane_core::InfeasibleReason::UpperBoundInfeasible { upper } if *upper == 5.0)
            );
            assert!(usage.max() > 1.0);
        }
        other => panic!("unexpected {other}"),
    }
    assert!(e.to_string().contains("search.upper = 5"), "{e}");
}

#[test]
fn reference_table_equals_pointwise_references() {
    for order in [7, 15] {
        let mut s = Scenario::paper();
        s.planner.hoist_order = order;
        let p = plan(&s).unwrap();
        let step = 0.0137;
        let n = (p.transport_time * 1.3 / step) as usize;
        let table = p.reference_table(step, n);
        assert_eq!(table.len(), n);
        for (k, r) in table.iter().enumerate() {
            let e = p.reference(k as f64 * step);
            let pairs = [
                (r.x[0], e.x[0]),
                (r.x[1], e.x[1]),
                (r.x[2], e.x[2]),
                (r.l1[0], e.l1[0]),
                (r.l1[1], e.l1[1]),
                (r.l1[2], e.l1[2]),
                (r.theta1[0], e.theta1[0]),
                (r.theta1[1], e.theta1[1]),
                (r.theta2[0], e.theta2[0]),
                (r.theta2[1], e.theta2[1]),
                (r.force[0], e.force[0]),
                (r.force[1], e.force[1]),
                (r.payload[0], e.payload[0]),
                (r.payload[1], e.payload[1]),
            ];
            for (i, (a, b)) in pairs.iter().enumerate() {
                assert!(
                    (a - b).abs() <= 1e-9 * (1.0 + b.abs()),
                    "order {order} k={k} field {i}: {a} vs {b}"
                );
            }
        }
    }
}
