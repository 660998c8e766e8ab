//! Real obstacles and hoist limits (boxes with width, several obstacles, clearance).

use dpcrane_core::scenario::Obstacle;
use dpcrane_core::{plan, simulate, ConstraintKind, Controller, Scenario, SimOptions};

/// Two boxes of different heights with a payload box and a safety margin.
pub fn two_obstacles() -> Scenario {
    let mut s = Scenario::paper();
    s.task.target = 2.0;
    s.task.obstacle_position = None;
    s.task.obstacle_top = None;
    s.task.payload_half_height = 0.1;
    s.task.clearance = 0.05;
    s.planner.hoist_order = 15;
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
    s
}

#[test]
fn two_obstacles_plan_and_simulate_with_positive_clearance() {
    let s = two_obstacles();
    let p = plan(&s).unwrap();
    assert_eq!(p.crossings.len(), 2);
    // The plan keeps the required level over each box: sample it densely.
    for t in p.sample_times(0.002).unwrap() {
        let st = p.state(t);
        for o in &s.obstacles {
            if st.x2[0] >= o.left && st.x2[0] <= o.right {
                let clearance = o.top - (st.y2[0] + s.task.payload_half_height);
                assert!(
                    clearance >= s.task.clearance - 1e-9,
                    "t={t}: planned clearance {clearance}"
                );
            }
        }
    }
    let sim = simulate(
        &s,
        &p,
        &SimOptions {
            controller: Controller::FlatnessPd,
            ..Default::default()
        },
    )
    .unwrap();
    let m = &sim.metrics;
    assert_eq!(m.obstacle_clearance.len(), 2);
    for c in &m.obstacle_clearance {
        let c = c.expect("the payload passes over every obstacle");
        assert!(c > 0.0, "simulated clearance {c}");
    }
    assert!(m.final_trolley_error < 1e-3);
    println!(
        "T* = {:.4} s, clearances {:?}",
        p.transport_time, m.obstacle_clearance
    );
}

#[test]
fn paper_form_equals_a_zero_width_obstacle_list() {
    let paper = Scenario::paper();
    let a = plan(&paper).unwrap();
    let mut s = paper.clone();
    s.task.obstacle_position = None;
    s.task.obstacle_top = None;
    s.obstacles = vec![Obstacle {
        left: 0.6,
        right: 0.6,
        top: 0.8,
    }];
    let b = plan(&s).unwrap();
    assert_eq!(a.transport_time, b.transport_time);
    assert_eq!(a.obstacle_time, b.obstacle_time);
    assert_eq!(a.usage, b.usage);
}

#[test]
fn an_obstacle_too_tall_for_the_rope_is_rejected() {
    let mut s = two_obstacles();
    s.obstacles[1].top = 0.5; // level 0.35 < sling length 0.4
    let e = plan(&s).unwrap_err().to_string();
    assert!(
        e.contains("obstacles.1.top") && e.contains("too tall for the rope"),
        "{e}"
    );
}

#[test]
fn tight_hoist_limits_become_active_and_hold_in_simulation() {
    let mut s = Scenario::paper();
    s.planner.hoist_order = 15;
    let free = plan(&s).unwrap();
    s.limits.hoist_velocity = Some(1.0);
    let p = plan(&s).unwrap();
    assert_eq!(p.active_constraint, ConstraintKind::HoistVelocity);
    assert!(p.transport_time > free.transport_time);
    let sim = simulate(
        &s,
        &p,
        &SimOptions {
            controller: Controller::FlatnessPd,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(
        sim.metrics.max_hoist_velocity <= 1.0 * 1.001,
        "{}",
        sim.metrics.max_hoist_velocity
    );

    let mut s = Scenario::paper();
    s.planner.hoist_order = 15;
    s.limits.hoist_acceleration = Some(0.5);
    let p = plan(&s).unwrap();
    assert_eq!(p.active_constraint, ConstraintKind::HoistAcceleration);
    let sim = simulate(
        &s,
        &p,
        &SimOptions {
            controller: Controller::Prescribed,
            ..Default::default()
        },
    )
    .unwrap();
    assert!(
        sim.metrics.max_hoist_acceleration <= 0.5 * 1.001,
        "{}",
        sim.metrics.max_hoist_acceleration
    );
}

#[test]
fn sweeps_can_vary_obstacle_fields() {
    use dpcrane_core::sweep::{sweep, Axis, SweepOptions};
    let s = two_obstacles();
    let axes = vec![Axis::parse("obstacles.0.top=1.4,1.6,0.3").unwrap()];
    let mut rows = Vec::new();
    sweep(&s, &axes, &SweepOptions::default(), 0, |r| {
        rows.push(r);
        Ok::<(), ()>(())
    })
    .unwrap();
    let st: Vec<&str> = rows.iter().map(|r| r.status.name()).collect();
    assert_eq!(st, vec!["ok", "ok", "invalid"]);
    assert!(rows[2].error.contains("obstacles.0.top"));
}

/// A tall thin box 10 cm before the target (issue 31 item 5): the optimal plan lowers the
/// payload right past it, and the end of its rope passes the box's side closer than
/// `task.clearance`; the payload clears the box's top.
fn rope_clipping_box(clearance: f64) -> Scenario {
    let mut s = Scenario::paper();
    s.task.obstacle_position = None;
    s.task.obstacle_top = None;
    s.task.payload_half_height = 0.05;
    s.task.clearance = clearance;
    s.planner.method = dpcrane_core::Method::Optimal;
    s.obstacles = vec![Obstacle {
        left: 1.38,
        right: 1.40,
        top: 1.5,
    }];
    s
}

/// Asserts that `docs/<page>` contains `text` (whitespace squashed).
fn assert_doc_says(page: &str, text: &str) {
    let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("docs")
        .join(page);
    let doc = std::fs::read_to_string(&path).unwrap();
    let squash = |s: &str| s.split_whitespace().collect::<Vec<_>>().join(" ");
    let (doc, text) = (squash(&doc), squash(text));
    assert!(doc.contains(&text), "docs/{page} does not say: {text}");
}

/// The metrics of `plan` run `prescribed` (the planned trolley and hoist, the nonlinear
/// swing).
fn prescribed(s: &Scenario, p: &dpcrane_core::Plan) -> dpcrane_core::simulate::Metrics {
    let o = SimOptions {
        controller: Controller::Prescribed,
        record_every: 0,
        ..SimOptions::default()
    };
    simulate(s, p, &o).unwrap().metrics
}

#[test]
fn a_plan_whose_rope_clips_a_box_edge_is_planned_again_clear() {
    use dpcrane_core::rope::rope_clearance;
    let s = rope_clipping_box(0.05);
    let c = s.task.clearance;
    // The payload-only plan: the payload clears the box, the rope does not, both in the
    // planner's dense check and in the simulator.
    let old = dpcrane_core::plan_payload_clearance_only(&s).unwrap();
    let checked = rope_clearance(&old, &s).unwrap();
    let m = prescribed(&s, &old);
    eprintln!(
        "payload-only plan: T = {} s, planned rope {:.4} m at t/T = {:.4}, hook {:.4} m; simulated payload {:.4}, rope {:.4}, hook {:.4} m",
        old.transport_time,
        checked.rope,
        checked.rope_tau,
        checked.hook,
        m.min_obstacle_clearance.unwrap(),
        m.min_rope_clearance.unwrap(),
        m.min_hook_clearance.unwrap()
    );
    assert!(checked.rope < c, "{checked:?}");
    assert_doc_says(
        "guide.md",
        &format!(
            "the payload-only plan (`plan_payload_clearance_only`) takes {:.4} s and keeps {:.4} m over the top in the simulator, but its rope comes within {:.4} m of the box (simulated, prescribed: {:.4} m)",
            old.transport_time,
            m.min_obstacle_clearance.unwrap(),
            checked.rope,
            m.min_rope_clearance.unwrap()
        ),
    );
    // The nearest point of the rope is its end, the payload centre, lowered past the
    // box's corner with the payload's bottom below the top: the payload check, which
    // looks only over the box, does not see it.
    let [_, _, payload] = dpcrane_core::rope::planned_points(&old, checked.rope_tau);
    let o = &s.obstacles[0];
    let centre = dpcrane_core::obstacle::point_box_distance(o, payload);
    eprintln!("payload centre then: {payload:?}, {centre:.4} m from the box");
    assert!((centre - checked.rope).abs() < 1e-12);
    assert!(payload[0] > o.right && payload[1] + s.task.payload_half_height > o.top);
    assert!(m.min_obstacle_clearance.unwrap() >= c);
    assert!(m.min_rope_clearance.unwrap() < c);
    // The planner and the simulator agree on it (the swing of the prescribed run is the
    // nonlinear model's, the plan's the linearized maps').
    assert!((m.min_rope_clearance.unwrap() - checked.rope).abs() < 2e-3);
    // The plan: the box widened for the planner until the rope keeps the clearance.
    let new = plan(&s).unwrap();
    let checked = rope_clearance(&new, &s).unwrap();
    let m = prescribed(&s, &new);
    eprintln!(
        "plan: T = {} s, planned rope {:.4} m, hook {:.4} m; simulated payload {:.4}, rope {:.4}, hook {:.4} m",
        new.transport_time,
        checked.rope,
        checked.hook,
        m.min_obstacle_clearance.unwrap(),
        m.min_rope_clearance.unwrap(),
        m.min_hook_clearance.unwrap()
    );
    assert!(checked.rope >= c && checked.hook >= c, "{checked:?}");
    assert!(m.min_obstacle_clearance.unwrap() >= c);
    assert!(m.min_rope_clearance.unwrap() >= c);
    assert!(m.min_hook_clearance.unwrap() >= c);
    assert!(new.transport_time > old.transport_time);
    assert_doc_says(
        "guide.md",
        &format!(
            "The plan takes {:.4} s with the rope {:.4} m and the hook {:.4} m from the box in the simulator.",
            new.transport_time,
            m.min_rope_clearance.unwrap(),
            m.min_hook_clearance.unwrap()
        ),
    );
    // Without a violation the plan is the payload-only plan, bit for bit.
    let two = two_obstacles();
    let (a, b) = (
        plan(&two).unwrap(),
        dpcrane_core::plan_payload_clearance_only(&two).unwrap(),
    );
    assert_eq!(a.transport_time.to_bits(), b.transport_time.to_bits());
    assert!(rope_clearance(&a, &two).unwrap().rope >= two.task.clearance);
}

#[test]
fn a_rope_clearance_that_widening_cannot_reach_is_refused() {
    // 0.1 m of clearance from a box whose right edge is 0.1 m before the target: the
    // widened box would reach the target.
    let e = plan(&rope_clipping_box(0.1)).unwrap_err().to_string();
    assert!(e.contains("the plan breaks the rope clearance"), "{e}");
    assert!(e.contains("must lie strictly between"), "{e}");
}
