//! The optimal planner with the fixed hoist (`planner.optimal.hoist = "fixed"`: free-form
//! B-spline x2 chosen by linear programming, y2 the profile of eq (44)): the paper's
//! scenario, its mirror image, general obstacles, the nonlinear model, and the options'
//! validation. These are the fixed-hoist planner's own properties (certified plans that
//! claim no infeasible end, the C7 hoist at ts, the LP's certification rounds), so the
//! scenarios pin that mode; the default (`optimized`) has its invariant tested in
//! `the_default_optimized_hoist_is_certified_and_no_longer_than_the_others` and in
//! `coopt.rs`.

use dpcrane_core::constraints::{Grid, GridSpec};
use dpcrane_core::dynamics::Params;
use dpcrane_core::optimal::CERT_TOLERANCE;
use dpcrane_core::scenario::{HoistMode, Method, Obstacle};
use dpcrane_core::{plan, simulate, Controller, Plan, Scenario, SimOptions, StartMethod};

mod common;

/// The optimal method with the fixed hoist profile.
fn optimal(mut s: Scenario) -> Scenario {
    s.planner.method = Method::Optimal;
    s.planner.optimal.hoist = HoistMode::Fixed;
    s
}

/// The default hoist mode is `optimized`, and the invariant it has (it is local and
/// proves no infeasible end): the plan is certified (every usage ≤ 1, and ≤ 1 + 1e-6 on a
/// 20,001-point reference check through the jet oracle at its T), it claims no bracket
/// (`bracket_contains_optimum = false`, `infeasible_below = 0`), and its T is no longer
/// than the fixed-hoist plan's and the polynomial plan's. On the paper scenario and
/// without the obstacle.
#[test]
fn the_default_optimized_hoist_is_certified_and_no_longer_than_the_others() {
    assert_eq!(
        Scenario::paper().planner.optimal.hoist,
        HoistMode::Optimized
    );
    let mut free = Scenario::paper();
    (free.task.obstacle_position, free.task.obstacle_top) = (None, None);
    for (name, base) in [("paper", Scenario::paper()), ("no obstacle", free)] {
        let mut s = base.clone();
        s.planner.method = Method::Optimal;
        let p = plan(&s).unwrap();
        let fixed = plan(&optimal(base.clone())).unwrap();
        let poly = plan(&base).unwrap();
        println!(
            "{name}: optimized T = {:.5} s, fixed hoist {:.5} s, polynomial {:.5} s",
            p.transport_time, fixed.transport_time, poly.transport_time
        );
        assert!(p.usage.max() <= 1.0, "{name}: {}", p.usage.summary());
        let mut dense = s.clone();
        dense.search.grid_points = 20_001;
        let grid = Grid::new(p.profile.clone(), &GridSpec::from_scenario(&dense));
        let reference = grid.check_reference(p.transport_time, &Params::from(&s.crane));
        assert!(
            reference.max() <= 1.0 + 1e-6,
            "{name}: reference check {}",
            reference.summary()
        );
        assert!(!p.bracket_contains_optimum && p.infeasible_below == 0.0);
        assert!(p.transport_time <= fixed.transport_time, "{name}");
        assert!(p.transport_time <= poly.transport_time, "{name}");
        // The solver counts and the start: the co-optimizer starts from the shorter of
        // the fixed-hoist and polynomial plans and counts its own and that start's solves.
        assert_eq!(p.start_method, Some(StartMethod::FixedHoist), "{name}");
        assert!(
            p.solves > fixed.solves && p.solves == p.feasibility_checks,
            "{name}"
        );
        assert_eq!(
            (fixed.start_method, fixed.solves),
            (None, fixed.feasibility_checks)
        );
        assert_eq!((poly.start_method, poly.solves), (None, 0));
        let report = serde_json::to_value(p.report()).unwrap();
        assert_eq!(report["start_method"], "fixed_hoist");
        assert_eq!(report["solves"], p.solves);
    }
}

/// Every limit kept on the planner's certification grid and on an independent
/// reference check (full time-domain maps, golden refinement of every local maximum).
fn assert_certified(s: &Scenario, p: &Plan) {
    assert_eq!(p.method, Method::Optimal);
    assert!(
        p.usage.max() <= 1.0 + CERT_TOLERANCE,
        "certification usage: {}",
        p.usage.summary()
    );
    let reference = p.certify(s, 20001);
    for (k, v) in reference.iter() {
        assert!(v <= 1.0 + 1e-5, "reference check: {k} = {v}");
    }
    // Optimal means some limit is active.
    assert!(reference.max() > 0.999, "{}", reference.summary());
    // The fixed hoist proves no infeasible end: its bracket is one of
    // the LP at one σ with tightened limits, not of the plans at shorter T.
    assert!(!p.bracket_contains_optimum && p.infeasible_below == 0.0);
    assert!(p.feasibility_checks > 0);
}

/// At rest at both ends (the rest conditions (33) carry over to the trolley and swing).
fn assert_rest_to_rest(s: &Scenario, p: &Plan) {
    for (t, x) in [(0.0, s.task.start), (p.transport_time, s.task.target)] {
        let st = p.state(t);
        assert!((st.x[0] - x).abs() < 1e-9, "x({t}) = {}", st.x[0]);
        assert!((st.x2[0] - x).abs() < 1e-9);
        for v in [
            st.x[1],
            st.x[2],
            st.theta1[0],
            st.theta1[1],
            st.theta2[0],
            st.theta2[1],
        ] {
            assert!(v.abs() < 1e-7, "not at rest at t = {t}: {v}");
        }
        assert!((st.y2[0] - s.task.depth).abs() < 1e-12);
    }
}

#[test]
fn paper_scenario_is_far_shorter_and_keeps_every_limit() {
    let s = optimal(Scenario::paper());
    let polynomial = plan(&Scenario::paper()).unwrap();
    let p = plan(&s).unwrap();
    let t = p.transport_time;
    println!(
        "optimal T* = {t:.5} s (polynomial {:.5} s), ts = {:.5} s, LP solves {}, usage: {}",
        polynomial.transport_time,
        p.obstacle_time.unwrap(),
        p.feasibility_checks,
        p.usage.summary()
    );
    assert!(t <= 5.8, "T* = {t}");
    assert!(t < 0.7 * polynomial.transport_time);
    assert_certified(&s, &p);
    common::assert_doc_says(
        "guide.md",
        &format!(
            "certified on 20,001 points (max usage {:.6})",
            p.certify(&s, 20001).max()
        ),
    );
    assert_rest_to_rest(&s, &p);
    // The obstacle: at ts the payload is over the wall at the wall's top, before ts on
    // the near side and after ts on the far side.
    let ts = p.obstacle_time.unwrap();
    let frac = ts / t;
    let o = &s.planner.optimal;
    assert!(frac > o.tau_min && frac < o.tau_max, "ts/T = {frac}");
    let at = p.state(ts);
    assert!((at.x2[0] - 0.6).abs() < 1e-9, "x2(ts) = {}", at.x2[0]);
    assert!((at.y2[0] - 0.8).abs() < 1e-9, "y2(ts) = {}", at.y2[0]);
    for i in 0..=4000 {
        let ti = t * i as f64 / 4000.0;
        let x2 = p.state(ti).x2[0];
        if ti < ts - 1e-6 {
            assert!(x2 < 0.6, "t = {ti}: x2 = {x2} already past the wall");
        } else if ti > ts + 1e-6 {
            assert!(x2 > 0.6, "t = {ti}: x2 = {x2} back behind the wall");
        }
    }
    // y2 is C7 (order-15 hoist pieces), so no constrained quantity jumps at ts.
    let (l, r) = (p.state(ts - 1e-9), p.state(ts + 1e-9));
    assert!(
        (l.x[2] - r.x[2]).abs() < 1e-5,
        "ẍ jumps: {} vs {}",
        l.x[2],
        r.x[2]
    );
    assert!((l.theta1[1] - r.theta1[1]).abs() < 1e-6);
    // Sampling goes through the same flat-output jets.
    for ti in p.sample_times(0.05).unwrap() {
        assert!(p.sample_row(ti).iter().all(|v| v.is_finite()));
    }
}

#[test]
fn optimal_plan_holds_on_the_nonlinear_model() {
    let s = optimal(Scenario::paper());
    let p = plan(&s).unwrap();
    let sim = simulate(
        &s,
        &p,
        &SimOptions {
            controller: Controller::Prescribed,
            ..Default::default()
        },
    )
    .unwrap();
    let th1 = sim.column("theta1_deg").unwrap();
    let th2 = sim.column("theta2_deg").unwrap();
    let r1 = sim.column("theta1_r_deg").unwrap();
    let r2 = sim.column("theta2_r_deg").unwrap();
    let worst = (0..th1.len())
        .map(|i| (th1[i] - r1[i]).abs().max((th2[i] - r2[i]).abs()))
        .fold(0.0f64, f64::max);
    let m = &sim.metrics;
    println!(
        "optimal, prescribed: max deviation {worst:.5}°, residual {:.5}° / {:.5}°, clearance {:?}",
        m.residual_hook_swing_deg, m.residual_payload_swing_deg, m.min_obstacle_clearance
    );
    // The faster plan swings and hoists harder; the linearization gap stays a small
    // fraction of the 2° limits (measured: ≈ 0.005° deviation, ≤ 0.005° residual).
    assert!(worst < 0.03, "max deviation from planned angles {worst}°");
    assert!(m.residual_hook_swing_deg < 0.02 && m.residual_payload_swing_deg < 0.02);
    assert!(m.max_payload_swing_deg <= 2.0 * 1.02 && m.max_hook_swing_deg <= 2.0 * 1.02);
    assert!(m.min_obstacle_clearance.unwrap() > -1e-3);
    let residual = m.residual_hook_swing_deg.max(m.residual_payload_swing_deg);
    common::assert_doc_says(
        "guide.md",
        &format!(
            "it follows the planned angles within {worst:.3}° with {residual:.3}° residual swing"
        ),
    );
}

#[test]
fn mirrored_task_gives_the_mirrored_plan() {
    let fwd = plan(&optimal(Scenario::paper())).unwrap();
    let mut s = optimal(Scenario::paper());
    s.task.start = 1.5;
    s.task.target = 0.0;
    s.task.obstacle_position = Some(0.9);
    let rev = plan(&s).unwrap();
    assert_certified(&s, &rev);
    assert_rest_to_rest(&s, &rev);
    let (a, b) = (fwd.transport_time, rev.transport_time);
    println!("forward T* = {a:.5} s, mirrored T* = {b:.5} s");
    assert!((a - b).abs() <= 1e-3 * a, "forward {a} s, mirrored {b} s");
    let (ta, tb) = (fwd.obstacle_time.unwrap(), rev.obstacle_time.unwrap());
    assert!((ta / a - tb / b).abs() < 1e-3);
}

#[test]
fn no_obstacle_and_two_boxes() {
    // Without obstacle: constant hoist, still far shorter than the polynomial.
    let mut free = Scenario::paper();
    free.task.obstacle_position = None;
    free.task.obstacle_top = None;
    let poly = plan(&free).unwrap();
    let s = optimal(free);
    let p = plan(&s).unwrap();
    assert!(p.obstacle_time.is_none() && p.crossings.is_empty());
    println!(
        "no obstacle: optimal T* = {:.5} s, polynomial {:.5} s",
        p.transport_time, poly.transport_time
    );
    assert!(p.transport_time < 0.7 * poly.transport_time);
    assert_certified(&s, &p);
    assert_rest_to_rest(&s, &p);

    // Two boxes with a payload half height and a clearance: several crossings.
    let mut s = optimal(Scenario::paper());
    s.task.target = 2.0;
    s.task.obstacle_position = None;
    s.task.obstacle_top = None;
    s.task.payload_half_height = 0.1;
    s.task.clearance = 0.05;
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
    let p = plan(&s).unwrap();
    println!("two boxes: optimal T* = {:.5} s", p.transport_time);
    assert_eq!(p.crossings.len(), 2);
    assert_certified(&s, &p);
    assert_rest_to_rest(&s, &p);
    for i in 0..=4000 {
        let st = p.state(p.transport_time * i as f64 / 4000.0);
        for o in &s.obstacles {
            if st.x2[0] >= o.left && st.x2[0] <= o.right {
                let clearance = o.top - (st.y2[0] + s.task.payload_half_height);
                assert!(
                    clearance >= s.task.clearance - 1e-9,
                    "x2 = {}: planned clearance {clearance}",
                    st.x2[0]
                );
            }
        }
    }
}

#[test]
fn optimal_options_are_validated_with_field_value_and_rule() {
    let cases = [
        (
            "planner.optimal.degree",
            "8",
            "planner.optimal.degree = 8: must be in 9..=15",
        ),
        (
            "planner.optimal.coefficients",
            "10",
            "planner.optimal.coefficients = 10: must be in 20..=200",
        ),
        (
            "planner.optimal.lp_grid_points",
            "50",
            "planner.optimal.lp_grid_points = 50: must be in 3 × planner.optimal.coefficients",
        ),
        (
            "planner.optimal.hoist_order",
            "7",
            "planner.optimal.hoist_order = 7: must be odd and in 15..=31",
        ),
        (
            "planner.optimal.tau_min",
            "0.9",
            "planner.optimal.tau_min = 0.9: must be < planner.optimal.tau_max",
        ),
        (
            "planner.optimal.tau_max",
            "1",
            "planner.optimal.tau_max = 1: must be finite and in (0, 1)",
        ),
        (
            "planner.optimal.tau_tolerance",
            "0",
            "planner.optimal.tau_tolerance = 0: must be finite and >= 1e-9",
        ),
        (
            "planner.optimal.certification_factor",
            "1",
            "planner.optimal.certification_factor = 1: must be in 2..=1000",
        ),
        (
            "planner.optimal.max_refinements",
            "101",
            "planner.optimal.max_refinements = 101: must be <= 100",
        ),
    ];
    for (path, value, expect) in cases {
        let mut s = optimal(Scenario::paper());
        s.set(path, value).unwrap();
        let msg = s
            .violations()
            .iter()
            .map(|v| v.to_string())
            .collect::<Vec<_>>()
            .join("\n");
        assert!(msg.contains(expect), "{path} = {value}: {msg}");
        let e = plan(&s).unwrap_err().to_string();
        assert!(e.starts_with("invalid scenario: "), "{e}");
    }
    // The defaults are valid and survive a round trip through TOML.
    let s = optimal(Scenario::paper());
    assert!(s.violations().is_empty());
    assert_eq!(Scenario::from_toml_str(&s.to_toml_string()).unwrap(), s);
}

/// Valid scenarios that no motion of the planner can serve before `search.upper` are
/// `Error::Infeasible` with the polynomial planner's reason and the necessary lower bounds
/// as usage, decided before any LP: the paper's travel in 2 s needs a mean speed of
/// 0.75 m/s (usage ≥ 1.5) and a bang–bang acceleration of 1.5 m/s² (usage ≥ 3); a travel of
/// f64::MAX metres needs an infinite speed; a swing rate limit of f64::MIN_POSITIVE degrees
/// per second, or gravity 1e-300, cannot move the payload at all (these made clarabel fail
/// with NumericalError before).
#[test]
fn unreachable_scenarios_are_infeasible_with_the_bounds_as_usage() {
    use dpcrane_core::constraints::ConstraintKind;
    use dpcrane_core::{Error, InfeasibleReason};
    let mut s = optimal(Scenario::paper());
    s.search.upper = 2.0;
    let Err(e @ Error::Infeasible { .. }) = plan(&s) else {
        panic!("paper in 2 s was not infeasible");
    };
    let Error::Infeasible { reason, usage } = &e else {
        unreachable!()
    };
    assert_eq!(
        *reason,
        InfeasibleReason::UpperBoundInfeasible { upper: 2.0 }
    );
    let (v, a) = (
        usage.get(ConstraintKind::TrolleyVelocity),
        usage.get(ConstraintKind::TrolleyAcceleration),
    );
    assert!((v - 1.5).abs() < 1e-8 && (a - 3.0).abs() < 1e-8, "{v} {a}");
    assert_eq!(usage.active(), ConstraintKind::TrolleyAcceleration);
    let msg = e.to_string();
    assert!(msg.contains("search.upper = 2 s"), "{msg}");
    let extreme: [(&str, f64); 5] = [
        ("task.start", f64::MAX),
        ("task.start", -1e300),
        ("limits.payload_swing_rate_deg", f64::MIN_POSITIVE),
        ("limits.hook_swing_rate_deg", f64::MIN_POSITIVE),
        ("crane.gravity", 1e-300),
    ];
    for (obstacle, (path, value)) in [false, true]
        .into_iter()
        .flat_map(|o| extreme.map(|x| (o, x)))
    {
        let mut s = optimal(Scenario::paper());
        if !obstacle {
            (s.task.obstacle_position, s.task.obstacle_top) = (None, None);
        }
        s.set_number(path, value).unwrap();
        if s.violations().is_empty() {
            match plan(&s) {
                Err(Error::Infeasible { usage, .. }) => {
                    assert!(usage.iter().all(|(_, u)| !u.is_nan()), "{path}: {usage:?}");
                    assert!(usage.max() > 1.0, "{path}: {}", usage.summary());
                }
                other => panic!("{path} = {value} (obstacle {obstacle}): {other:?}"),
            }
        }
    }
}

/// The LP is solved in coordinates normalized by the travel, so the plan does not depend
/// on where the travel is: the paper's move shifted by 100 m, and by −1e4 m, gives the
/// same T* (within the search tolerance).
#[test]
fn the_plan_does_not_depend_on_the_position_of_the_travel() {
    let reference = plan(&optimal(Scenario::paper())).unwrap().transport_time;
    for shift in [100.0, -1e4] {
        let mut s = optimal(Scenario::paper());
        s.task.start += shift;
        s.task.target += shift;
        s.task.obstacle_position = s.task.obstacle_position.map(|x| x + shift);
        let p = plan(&s).unwrap();
        assert_certified(&s, &p);
        let t = p.transport_time;
        assert!(
            (t - reference).abs() <= 2.0 * s.search.tolerance,
            "shift {shift}: T* = {t} s, unshifted {reference} s"
        );
    }
}

/// T* got longer with more coefficients (40 → 5.54 s, 80 → 5.79,
/// 200 → 11.21, 400 → infeasible): the LP's rows were divided by their largest
/// coefficient (growing like n⁶), which shrank u's coefficient alike and let clarabel
/// violate them. Uniform knot vectors of 11 + 9·2ᵏ coefficients are nested (every knot
/// interval is halved), and so are the LP grids of 120·2ᵏ intervals, so each spline space
/// contains the previous one: T* must not grow beyond the search tolerance. 200 (the most
/// accepted, not nested with 155) must not be longer than 155 either; 201 is refused.
/// Takes about 30 s in release on a loaded 2-core machine (the 155 and 200 plans).
#[test]
fn more_coefficients_never_lengthen_the_plan() {
    let mut previous = f64::INFINITY;
    let mut measured = [(0, 0.0); 6];
    for (k, (n, lp)) in [
        (20, 121),
        (29, 121),
        (47, 241),
        (83, 481),
        (155, 961),
        (200, 601),
    ]
    .into_iter()
    .enumerate()
    {
        let mut s = optimal(Scenario::paper());
        s.planner.optimal.coefficients = n;
        s.planner.optimal.lp_grid_points = lp;
        let p = plan(&s).unwrap_or_else(|e| panic!("{n} coefficients: {e}"));
        assert_certified(&s, &p);
        let t = p.transport_time;
        measured[k] = (n, t);
        assert!(
            t <= previous + s.search.tolerance,
            "{n} coefficients: T* = {t} s, fewer gave {previous} s ({measured:?})"
        );
        previous = previous.min(t);
    }
    println!("T* by coefficients: {measured:?}");
    let default = plan(&optimal(Scenario::paper())).unwrap().transport_time;
    let [t20, t29, t47, t83, t155, t200] = measured.map(|(_, t)| t);
    common::assert_doc_says(
        "guide.md",
        &format!(
            "the fixed-hoist T* is {t20:.3} s at 20 coefficients, {t29:.3} s at 29, \
             {default:.3} s at 40 (the default), {t47:.3} s at 47, {t83:.3} s at 83, {t155:.3} s at 155 and {t200:.3} s at 200"
        ),
    );
    // The gain is real, not within the tolerance: measured 6.5353 s at 20, 5.3897 s at 200.
    assert!(measured[5].1 < 0.85 * measured[0].1, "{measured:?}");
    let mut s = optimal(Scenario::paper());
    s.planner.optimal.coefficients = dpcrane_core::optimal::MAX_COEFFICIENTS + 1;
    s.planner.optimal.lp_grid_points = 3 * s.planner.optimal.coefficients;
    let e = plan(&s).unwrap_err().to_string();
    assert!(
        e.contains("planner.optimal.coefficients = 201") && e.contains("must be in 20..=200"),
        "{e}"
    );
}

/// A 1e-9 m move at x = 1e6 failed with `Error::Solver` (the
/// B-spline's coefficients in absolute metres differed only in their last bits, so its
/// derivatives were rounding noise). The curve is kept relative to the start: the move
/// plans and certifies, with the T* of the same travel at the origin.
#[test]
fn a_tiny_move_far_from_the_origin_is_planned() {
    let mut far = optimal(Scenario::paper());
    (far.task.obstacle_position, far.task.obstacle_top) = (None, None);
    far.task.start = 1e6;
    far.task.target = 1e6 + 1e-9;
    let p = plan(&far).unwrap_or_else(|e| panic!("{e}"));
    // Certified (the plan's own usage and an independent reference check; this plan's
    // peak usage is 0.998, as at the origin, so `assert_certified`'s "some limit is
    // active" does not apply).
    assert!(p.usage.max() <= 1.0, "{}", p.usage.summary());
    let reference = p.certify(&far, 20001);
    assert!(reference.max() <= 1.0 + 1e-5, "{}", reference.summary());
    // The travel as the crane sees it (1e6 + 1e-9 rounds to 1e6 + 9 ulp).
    let mut near = far.clone();
    near.task.start = 0.0;
    near.task.target = far.task.target - far.task.start;
    let q = plan(&near).unwrap();
    println!(
        "1e-9 m at 1e6: T* = {} s; the same travel at 0: {} s",
        p.transport_time, q.transport_time
    );
    assert!(
        (p.transport_time - q.transport_time).abs() <= 1e-3 * q.transport_time,
        "{} vs {}",
        p.transport_time,
        q.transport_time
    );
    // The polynomial planner plans it too.
    far.planner.method = Method::Polynomial;
    assert!(plan(&far).is_ok());
}

/// For the optimal planner, a feasible `search.lower` is the plan,
/// reported as such (not claimed infeasible).
#[test]
fn a_feasible_lower_end_is_the_optimal_plan_and_said_so() {
    let mut s = optimal(Scenario::paper());
    s.search.lower = 8.8;
    let p = plan(&s).unwrap();
    assert_eq!(p.transport_time, 8.8);
    assert!(!p.bracket_contains_optimum);
    assert_eq!(p.infeasible_below, 0.0);
    assert!(p.usage.max() <= 1.0);
    assert!(p.certify(&s, 20001).max() <= 1.0 + 1e-9);
    s.search.lower = 5.0;
    let q = plan(&s).unwrap();
    assert!(q.transport_time > 5.0 && q.transport_time < 8.8);
    // Nothing below the fixed hoist's T* is proven infeasible.
    assert!(!q.bracket_contains_optimum);
    assert_eq!(q.infeasible_below, 0.0);
}

/// The certification loop ends in one of two ways: a certified plan, or after
/// `planner.optimal.max_refinements` rounds without one a solver error naming the rounds,
/// the last T and its dense peaks by quantity. With n rounds allowed for n = 0, 1, … the
/// plan fails until enough rounds are allowed (no round is enough: the first candidate is
/// never bracketed yet), and the first n that certifies gives the default plan bit for bit.
#[test]
fn certification_ends_with_a_plan_or_a_solver_error_naming_the_rounds() {
    let default = plan(&optimal(Scenario::paper())).unwrap();
    let mut certified = None;
    for n in 0..=10 {
        let mut s = optimal(Scenario::paper());
        s.planner.optimal.max_refinements = n;
        match plan(&s) {
            Ok(p) => {
                certified = Some((n, p));
                break;
            }
            Err(dpcrane_core::Error::Solver(msg)) => {
                assert!(
                    msg.contains(&format!("not certified after {n} refinement rounds")),
                    "{msg}"
                );
                assert!(
                    msg.contains("trolley_velocity") && msg.contains("payload_swing_rate"),
                    "{msg}"
                );
            }
            Err(e) => panic!("max_refinements = {n}: {e}"),
        }
    }
    let (n, p) = certified.expect("the paper scenario certifies within the default rounds");
    assert!(n >= 1, "a plan before any round");
    assert_eq!(p.transport_time.to_bits(), default.transport_time.to_bits());
    assert_eq!(p.feasibility_checks, default.feasibility_checks);
    assert_certified(&optimal(Scenario::paper()), &p);
}

/// The fixed hoist's time bracket is one of the LP at one crossing
/// parameter with tightened limit factors, so it proves nothing about the limits: the
/// paper scenario claimed `infeasible_below` = 5.540393 s while a duration of 5.53 s plans
/// within every limit. The plan claims no infeasible end, also with another
/// `search.upper` (which moves T*). And on the README's two boxes, `search.upper = 11`
/// said "no solution for any T up to 11 s" (σ0 has none there) while other σ have: the
/// planner now finds one.
#[test]
fn the_fixed_hoist_claims_no_infeasible_end_it_has_not_proven() {
    let s = optimal(Scenario::paper());
    let p = plan(&s).unwrap();
    assert!(!p.bracket_contains_optimum && p.infeasible_below == 0.0);
    let mut short = s.clone();
    short.planner.duration = Some(5.53);
    let q = plan(&short).expect("5.53 s plans with the fixed hoist");
    assert!(q.usage.max() <= 1.0, "{}", q.usage.summary());
    assert!(q.transport_time < p.transport_time);
    let mut upper = s.clone();
    upper.search.upper = 5.6;
    let r = plan(&upper).unwrap();
    assert!(!r.bracket_contains_optimum && r.infeasible_below == 0.0);
    assert!(r.transport_time <= 5.6 && r.usage.max() <= 1.0);

    let mut boxes = two_boxes();
    boxes.search.upper = 11.0;
    let b = plan(&boxes).expect("a plan up to 11 s");
    println!("two boxes, search.upper = 11: T* = {} s", b.transport_time);
    assert!(b.transport_time <= 11.0);
    assert_certified(&boxes, &b);
}

/// The README's two boxes with the fixed hoist.
fn two_boxes() -> Scenario {
    optimal(common::two_boxes())
}

/// The peak usage of the fixed-duration plan at `d`, or of its refusal.
fn usage_at(s: &Scenario, d: f64) -> (bool, f64) {
    let mut at = s.clone();
    at.planner.duration = Some(d);
    match plan(&at) {
        Ok(p) => {
            assert_eq!(p.transport_time, d);
            (true, p.usage.max())
        }
        Err(dpcrane_core::Error::Infeasible { usage, .. }) => (false, usage.max()),
        Err(e) => panic!("duration {d}: {e}"),
    }
}

/// Fixed hoist: a duration at or above the searched T* plans, and the
/// usage does not rise with the duration. Two boxes: T* = 9.9258 s, and 10 s was refused
/// with usage 1.135 (σ chosen at 10 s from σ0 alone; the T* plan stretched to 10 s has
/// trolley acceleration usage 1.035, the swing terms of the trolley do not scale with
/// (T*/T)²). A 12 m move over a box with hoist limits: the crossing search at 53.33 s
/// ended at usage 1.406 while σ near 0.26 gives 1.002, and 53.34 s planned at 0.9999; at
/// 40 s it gave 1.766 where 1.325 is found.
#[test]
fn fixed_hoist_durations_above_the_optimum_plan_and_usage_falls() {
    let s = two_boxes();
    let star = plan(&s).unwrap();
    let t = star.transport_time;
    // The T* plan stretched to 10 s breaks the trolley acceleration; the plan at 10 s
    // does not (docs/duration.md).
    let stretched = Grid::new(star.profile.clone(), &GridSpec::from_scenario(&s))
        .check(10.0)
        .usage
        .max();
    let mut last = f64::INFINITY;
    for d in [t, 10.0, 10.1, 10.5, 12.0] {
        let (ok, u) = usage_at(&s, d);
        println!("two boxes, T* = {t} s: duration {d} s: usage {u}");
        assert!(ok && u <= 1.0, "duration {d}: usage {u}");
        if d == 10.0 {
            common::assert_doc_says(
                "duration.md",
                &format!(
                    "(two boxes, T* = {t:.4} s stretched to 10 s: usage {stretched:.3}; the plan at 10 s has {u:.3})"
                ),
            );
        }
        assert!(u <= last, "duration {d}: usage {u} after {last}");
        last = u;
    }

    let mut long = optimal(Scenario::paper());
    long.task.target = 12.0;
    long.task.depth = 1.9;
    (long.task.obstacle_position, long.task.obstacle_top) = (None, None);
    long.obstacles = vec![Obstacle {
        left: 5.0,
        right: 6.0,
        top: 0.7,
    }];
    long.limits.hoist_velocity = Some(0.8);
    long.limits.hoist_acceleration = Some(0.8);
    long.search.upper = 80.0;
    let t = plan(&long).unwrap().transport_time;
    let (_, u40) = usage_at(&long, 40.0);
    let (_, u5333) = usage_at(&long, 53.33);
    let (ok5334, u5334) = usage_at(&long, 53.34);
    let (ok60, u60) = usage_at(&long, 60.0);
    println!(
        "12 m box, T* = {t} s: usage 40 s {u40}, 53.33 s {u5333}, 53.34 s {u5334}, 60 s {u60}"
    );
    assert!(u40 < 1.35, "40 s: {u40}");
    assert!(u5333 < 1.01, "53.33 s: {u5333}");
    assert!(ok5334 && ok60 && u5334 <= 1.0 && u60 <= u5334);
    assert!(u40 >= u5333 && u5333 >= u5334);
}

/// `limits.min_rope_length` = obstacle top − sling length (0.4 on the
/// paper scenario) was accepted, and `--method optimal` failed with a solver error after
/// 10 rounds at peak usage 1 + 7e-11, never naming the field. Over the top the rope is
/// l1 ≥ y2 − l2·cos θ2 ≥ top − l2, equal only without any swing, so the limit can only
/// be met exactly: validation refuses it naming both fields; a little less plans. The
/// same for a box of `[[obstacles]]` (top − payload_half_height − clearance − l2).
#[test]
fn a_minimum_rope_length_reached_over_the_obstacle_top_is_refused_up_front() {
    let mut s = Scenario::paper();
    s.planner.method = Method::Optimal;
    s.limits.min_rope_length = Some(0.4);
    let e = plan(&s).unwrap_err();
    assert!(matches!(e, dpcrane_core::Error::Invalid(_)), "{e}");
    let m = e.to_string();
    assert!(
        m.contains("task.obstacle_top = 0.8")
            && m.contains("must be > limits.min_rope_length = 0.4"),
        "{m}"
    );
    s.limits.min_rope_length = Some(0.35);
    let p = plan(&s).unwrap();
    assert!(p.usage.max() <= 1.0, "{}", p.usage.summary());

    let mut boxes = two_boxes();
    // The higher box: 1.3 − 0.1 − 0.05 − 0.4 = 0.75.
    boxes.limits.min_rope_length = Some(0.75);
    let m = plan(&boxes).unwrap_err().to_string();
    assert!(
        m.contains("obstacles.1.top = 1.3")
            && m.contains("must be > limits.min_rope_length = 0.75"),
        "{m}"
    );
}
