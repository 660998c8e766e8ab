//! Fixed-duration planning (`planner.duration`) and the
//! `planner.optimal.hoist` choice. The optimal method's cases here test the
//! fixed-hoist planner's fixed-T LP (σ chosen at T, its certification rounds, its
//! necessary bounds, the stretched searched plan), so they pin `hoist = "fixed"`; the
//! default co-optimizer at a duration is tested in `crates/dpcrane-core/tests/coopt.rs`
//! (`optimized_hoist_at_a_duration_minimizes_the_usage_at_that_duration`).

use dpcrane_core::scenario::{HoistMode, Method, Obstacle};
use dpcrane_core::{plan, Error, InfeasibleReason, Plan, Scenario, Usage};

/// A box with width between start and target, a payload box and a safety margin.
fn one_box() -> Scenario {
    let mut s = Scenario::paper();
    (s.task.obstacle_position, s.task.obstacle_top) = (None, None);
    s.task.payload_half_height = 0.1;
    s.task.clearance = 0.05;
    s.planner.hoist_order = 15;
    s.obstacles = vec![Obstacle {
        left: 0.5,
        right: 0.8,
        top: 1.2,
    }];
    s
}

/// The paper scenario planned by `method`; the optimal one with the fixed hoist.
fn paper(method: Method) -> Scenario {
    let mut s = Scenario::paper();
    s.planner.method = method;
    s.planner.optimal.hoist = HoistMode::Fixed;
    s
}

fn at(base: &Scenario, duration: f64) -> Result<Plan, Error> {
    let mut s = base.clone();
    s.planner.duration = Some(duration);
    plan(&s)
}

/// The usage a fixed-duration result reports: the plan's, or the refusal's. Anything
/// else (another error, another reason) fails the test.
fn usage_of(r: &Result<Plan, Error>, duration: f64) -> (bool, Usage) {
    match r {
        Ok(p) => {
            assert_eq!(p.transport_time, duration, "T is the duration given");
            assert!(!p.bracket_contains_optimum && p.infeasible_below == 0.0);
            (true, p.usage)
        }
        Err(Error::Infeasible {
            reason:
                InfeasibleReason::Duration {
                    duration: d,
                    at_fraction: None,
                },
            usage,
        }) => {
            assert_eq!(*d, duration);
            (false, **usage)
        }
        Err(e) => panic!("T = {duration}: unexpected error {e}"),
    }
}

/// Durations 5, 5.5, …, 12 s on the paper scenario: the largest usage falls strictly
/// with T; the plans at T ≥ T* (the searched optimum) keep every limit, and those below
/// are refused with a usage above 1 that still falls.
fn usage_falls_with_duration(method: Method) {
    let base = paper(method);
    let searched = plan(&base).unwrap().transport_time;
    let mut last = f64::INFINITY;
    for k in 0..=14 {
        let t = 5.0 + 0.5 * k as f64;
        let (ok, usage) = usage_of(&at(&base, t), t);
        let u = usage.max();
        println!("{} T = {t}: usage {u} ({})", method.name(), usage.active());
        assert!(u.is_finite() && u < last, "T = {t}: usage {u} after {last}");
        assert_eq!(ok, t >= searched, "T = {t}, searched T* = {searched}");
        assert_eq!(ok, u <= 1.0, "T = {t}: usage {u}");
        last = u;
    }
}

#[test]
fn polynomial_usage_falls_monotonically_with_the_duration() {
    usage_falls_with_duration(Method::Polynomial);
}

#[test]
fn optimal_usage_falls_monotonically_with_the_duration() {
    usage_falls_with_duration(Method::Optimal);
}

/// The polynomial plan at its searched T* is the searched plan: the same dense check at
/// the same T, bit for bit.
#[test]
fn polynomial_duration_at_the_searched_optimum_is_the_searched_plan() {
    let base = paper(Method::Polynomial);
    let searched = plan(&base).unwrap();
    let fixed = at(&base, searched.transport_time).unwrap();
    assert_eq!(fixed.usage, searched.usage);
    assert_eq!(fixed.active_constraint, searched.active_constraint);
    assert_eq!(fixed.crossings, searched.crossings);
    assert_eq!(fixed.feasibility_checks, 1);
    // The polynomial scales one shape: at 2T* the payload is where it was at T* at half
    // the time fraction's time, with half the speed.
    let double = at(&base, 2.0 * searched.transport_time).unwrap();
    for k in 1..10 {
        let t = 0.1 * k as f64 * searched.transport_time;
        let (a, b) = (searched.state(t), double.state(2.0 * t));
        assert!((a.x2[0] - b.x2[0]).abs() < 1e-12 && (a.y2[0] - b.y2[0]).abs() < 1e-12);
        assert!(
            (a.x2[1] - 2.0 * b.x2[1]).abs() < 1e-12,
            "{} vs {}",
            a.x2[1],
            b.x2[1]
        );
    }
}

/// The optimal plan at its searched T* keeps every limit and has about the searched
/// plan's usage: ≈ 1 on the active constraint (the LP minimizes the peak usage at T,
/// with σ chosen at T itself, so it may be a little lower).
#[test]
fn optimal_duration_at_the_searched_optimum_reproduces_its_usage() {
    let base = paper(Method::Optimal);
    let searched = plan(&base).unwrap();
    let fixed = at(&base, searched.transport_time).unwrap();
    let (us, uf) = (searched.usage.max(), fixed.usage.max());
    println!(
        "searched T* = {} s: usage {us} ({}); fixed: {uf} ({})",
        searched.transport_time, searched.active_constraint, fixed.active_constraint
    );
    assert!(uf <= 1.0 && us <= 1.0);
    assert!(uf > 0.99 && (uf - us).abs() < 0.01, "{uf} vs {us}");
    // The plan's usage is what a dense check of it finds (certified, not the LP's).
    let dense = fixed.certify(&base, 40_001);
    for (k, u) in dense.iter() {
        assert!(u <= fixed.usage.get(k) + 1e-6, "{}: {u}", k.name());
    }
}

/// A duration below the optimum is refused with its usage (above 1, on the limit named
/// in the message), by both methods.
#[test]
fn a_duration_below_the_optimum_is_refused_with_the_usage() {
    for method in [Method::Polynomial, Method::Optimal] {
        let base = paper(method);
        let t = 0.97 * plan(&base).unwrap().transport_time;
        let e = at(&base, t).unwrap_err();
        let (_, usage) = usage_of(&Err(e.clone()), t);
        assert!(usage.max() > 1.0, "{}: {}", method.name(), usage.max());
        let msg = e.to_string();
        assert!(
            msg.starts_with(&format!(
                "infeasible: planner.duration = {t} s breaks a limit"
            )) && msg.contains(usage.active().name())
                && !msg.contains('\n'),
            "{msg}"
        );
    }
}

/// So short a duration that the hoist move reaches g is refused as singular.
#[test]
fn a_duration_at_which_the_hoist_is_singular_is_refused_as_such() {
    let base = paper(Method::Polynomial);
    let e = at(&base, 0.5).unwrap_err();
    match &e {
        Error::Infeasible {
            reason:
                InfeasibleReason::Duration {
                    duration,
                    at_fraction: Some(f),
                },
            ..
        } => assert!(*duration == 0.5 && *f > 0.0 && *f < 1.0, "{e}"),
        _ => panic!("{e}"),
    }
    assert!(e.to_string().contains("singular"), "{e}");
    // The optimal method's necessary bounds refuse it before any LP, with those bounds.
    let e = at(&paper(Method::Optimal), 0.5).unwrap_err();
    let (_, usage) = usage_of(&Err(e), 0.5);
    assert!(usage.max() > 1.0);
}

#[test]
fn bad_durations_are_refused_naming_the_field() {
    for v in [0.0, -1.0, f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let mut s = Scenario::paper();
        s.planner.duration = Some(v);
        let e = plan(&s).unwrap_err();
        assert!(matches!(e, Error::Invalid(_)), "{e}");
        let msg = e.to_string();
        assert!(
            msg.contains("planner.duration = ") && msg.contains("must be finite and > 0"),
            "{msg}"
        );
    }
    // As for search.upper, T² of shorter times underflows in the limit checks.
    let mut s = Scenario::paper();
    s.planner.duration = Some(1e-10);
    let msg = plan(&s).unwrap_err().to_string();
    assert!(
        msg.contains("planner.duration = 1e-10: must be >= 1e-9 s"),
        "{msg}"
    );
    // A long duration is planned (every usage tiny), and so is the largest double.
    for t in [1e6, f64::MAX] {
        s.planner.duration = Some(t);
        let p = plan(&s).unwrap();
        assert_eq!(p.transport_time, t);
        assert!(p.usage.max() < 1e-5, "{}", p.usage.max());
    }
    // The dotted-path setter reads and unsets it.
    let mut s = Scenario::paper();
    s.set("planner.duration", "9.5").unwrap();
    assert_eq!(s.planner.duration, Some(9.5));
    s.set("planner.duration", "none").unwrap();
    assert_eq!(s.planner.duration, None);
}

/// With obstacles the fixed-T optimal plan keeps the clearance over every box, as the
/// searched plan does (sampled densely), and so does the polynomial one.
#[test]
fn fixed_duration_plans_keep_the_obstacle_clearance() {
    for method in [Method::Polynomial, Method::Optimal] {
        let mut base = one_box();
        base.planner.method = method;
        base.planner.optimal.hoist = HoistMode::Fixed;
        let searched = plan(&base).unwrap().transport_time;
        for factor in [1.0, 1.1, 1.5] {
            let t = searched * factor;
            let p = at(&base, t).unwrap();
            assert_eq!(p.transport_time, t);
            assert!(p.usage.max() <= 1.0);
            let mut over = 0;
            for time in p.sample_times(0.002).unwrap() {
                let st = p.state(time);
                for o in &base.obstacles {
                    if st.x2[0] >= o.left && st.x2[0] <= o.right {
                        over += 1;
                        let clearance = o.top - (st.y2[0] + base.task.payload_half_height);
                        assert!(
                            clearance >= base.task.clearance - 1e-9,
                            "{} T = {t}, t = {time}: planned clearance {clearance}",
                            method.name()
                        );
                    }
                }
            }
            assert!(over > 0, "the payload passes over the boxes");
        }
    }
}

/// `optimized` is the default; it (the co-optimizer) plans the optimal method no longer
/// than `fixed`, and the polynomial method ignores it.
#[test]
fn optimal_hoist_optimized_is_the_default_and_no_longer_than_fixed() {
    let s = Scenario::paper();
    assert_eq!(s.planner.optimal.hoist, HoistMode::Optimized);
    let mut fixed = Scenario::paper();
    fixed.planner.method = Method::Optimal;
    fixed.set("planner.optimal.hoist", "fixed").unwrap();
    let t_fixed = plan(&fixed).unwrap().transport_time;
    let mut default = Scenario::paper();
    default.planner.method = Method::Optimal;
    let t_default = plan(&default).unwrap().transport_time;
    let mut optimized = default.clone();
    optimized.set("planner.optimal.hoist", "optimized").unwrap();
    assert_eq!(
        plan(&optimized).unwrap().transport_time.to_bits(),
        t_default.to_bits()
    );
    assert!(t_default <= t_fixed, "{t_default} > fixed {t_fixed}");
    let mut poly = paper(Method::Polynomial);
    poly.set("planner.optimal.hoist", "optimized").unwrap();
    assert_eq!(
        plan(&poly).unwrap().transport_time,
        plan(&paper(Method::Polynomial)).unwrap().transport_time
    );
    let e = Scenario::paper()
        .set("planner.optimal.hoist", "free")
        .unwrap_err()
        .to_string();
    assert!(e.contains("`optimized` or `fixed`"), "{e}");
}

/// Every duration at or above the searched T* gives a plan within the limits, also where
/// the LP at a fixed T does not see a limit (the trolley jerk) or chooses σ against the
/// x2 quantities only (a hoist limit binding at T*): the searched profile stretched to the
/// duration keeps them.
#[test]
fn every_duration_at_or_above_the_searched_optimum_is_planned() {
    let mut jerk = paper(Method::Optimal);
    jerk.limits.trolley_jerk = Some(1.0);
    let mut hoist = paper(Method::Optimal);
    hoist.limits.hoist_velocity = Some(1.0);
    let mut both = paper(Method::Optimal);
    both.planner.hoist_order = 15;
    both.limits.trolley_jerk = Some(1.0);
    both.limits.hoist_jerk = Some(2.0);
    for (name, s) in [("jerk", jerk), ("hoist", hoist), ("both", both)] {
        let searched = plan(&s).unwrap();
        let t = searched.transport_time;
        for d in [t, t * 1.0001, t * 1.1, t * 1.4] {
            let (ok, usage) = usage_of(&at(&s, d), d);
            assert!(ok, "{name}: T* = {t}, duration {d} refused: {usage:?}");
            let worst = usage.iter().map(|(_, u)| u).fold(0.0f64, f64::max);
            assert!(worst <= 1.0 + 1e-9, "{name}: duration {d}: usage {worst}");
        }
    }
}
