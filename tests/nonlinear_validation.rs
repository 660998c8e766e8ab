//! The plan proven on the nonlinear model: the planned x(t), l1(t) are prescribed as
//! kinematic inputs to the swing equations (3)–(4), integrated with RK4, and the swing
//! must follow the planned (linearized, flatness) angles.

use dpcrane_core::{plan, simulate, Controller, Scenario, SimOptions};

#[test]
fn prescribed_swing_follows_the_plan_on_the_nonlinear_model() {
    let s = Scenario::paper();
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
    let t = sim.column("t").unwrap();
    let th1 = sim.column("theta1_deg").unwrap();
    let th2 = sim.column("theta2_deg").unwrap();
    let r1 = sim.column("theta1_r_deg").unwrap();
    let r2 = sim.column("theta2_r_deg").unwrap();
    let mut worst = 0.0f64;
    for i in 0..t.len() {
        worst = worst
            .max((th1[i] - r1[i]).abs())
            .max((th2[i] - r2[i]).abs());
    }
    assert!(worst < 0.05, "max deviation from planned angles {worst}°");
    let m = &sim.metrics;
    assert!(
        m.residual_hook_swing_deg < 0.02,
        "{}",
        m.residual_hook_swing_deg
    );
    assert!(
        m.residual_payload_swing_deg < 0.02,
        "{}",
        m.residual_payload_swing_deg
    );
    // The plan's limits hold on the nonlinear swing too (within the linearization gap).
    assert!(m.max_payload_swing_deg <= 2.0 * 1.01 && m.max_hook_swing_deg <= 2.0 * 1.01);
    assert!(m.min_obstacle_clearance.unwrap() > -1e-3);
    println!(
        "prescribed: max deviation {worst:.5}°, residual {:.5}° / {:.5}°",
        m.residual_hook_swing_deg, m.residual_payload_swing_deg
    );
}

#[test]
fn closed_loop_pd_reaches_the_target_and_clears_the_obstacle() {
    let s = Scenario::paper();
    let p = plan(&s).unwrap();
    let pd = simulate(&s, &p, &SimOptions::default()).unwrap().metrics;
    assert!(pd.final_trolley_error < 0.01, "{}", pd.final_trolley_error);
    // The paper's PD lags the reference: the swing comes near the 2° limits.
    assert!(pd.max_hook_swing_deg < 2.5 && pd.max_payload_swing_deg < 2.5);
    assert!(pd.max_payload_swing_deg > 1.5);
    let ff = simulate(
        &s,
        &p,
        &SimOptions {
            controller: Controller::FlatnessPd,
            ..Default::default()
        },
    )
    .unwrap()
    .metrics;
    assert!(
        ff.max_trolley_tracking_error * 10.0 <= pd.max_trolley_tracking_error,
        "flatness_pd {} vs pd {}",
        ff.max_trolley_tracking_error,
        pd.max_trolley_tracking_error
    );
    assert!(ff.final_trolley_error < 1e-3);
    assert!(ff.min_obstacle_clearance.unwrap() > -1e-3);
}

#[test]
fn planned_identities_hold_along_the_plan() {
    // x2 = x + l1 θ1 + l2 θ2 (11) and y2 = l1 + l2 (12), at every sample.
    let s = Scenario::paper();
    let p = plan(&s).unwrap();
    for t in p.sample_times(0.01).unwrap() {
        let st = p.state(t);
        let x2 = st.x[0] + st.l1[0] * st.theta1[0] + s.crane.sling_length * st.theta2[0];
        assert!((x2 - st.x2[0]).abs() < 1e-12, "t={t}");
        assert!(
            (st.l1[0] + s.crane.sling_length - st.y2[0]).abs() < 1e-12,
            "t={t}"
        );
    }
    // Boundary conditions (25)–(29): rest at both ends, at the target after T*.
    let a = p.state(0.0);
    let b = p.state(p.transport_time);
    for v in [
        a.x[1],
        a.x[2],
        a.theta1[0],
        a.theta2[0],
        a.theta1[1],
        a.theta2[1],
        b.x[1],
        b.x[2],
        b.theta1[0],
        b.theta2[0],
    ] {
        assert!(v.abs() < 1e-12, "{v}");
    }
    assert!((b.x[0] - s.task.target).abs() < 1e-12);
    let ts = p.obstacle_time.unwrap();
    let c = p.state(ts);
    assert!((c.x2[0] - 0.6).abs() < 1e-9 && (c.y2[0] - 0.8).abs() < 1e-12);
}

#[test]
fn bad_simulation_options_are_rejected_with_the_option_named() {
    let s = Scenario::paper();
    let p = plan(&s).unwrap();
    let cases: Vec<(SimOptions, &str)> = vec![
        (
            SimOptions {
                dt: 0.0,
                ..Default::default()
            },
            "dt = 0: must be finite and > 0",
        ),
        (
            SimOptions {
                dt: -1e-3,
                ..Default::default()
            },
            "dt = -0.001: must be finite and > 0",
        ),
        (
            SimOptions {
                dt: f64::NAN,
                ..Default::default()
            },
            "dt = NaN",
        ),
        (
            SimOptions {
                dt: 20.0,
                ..Default::default()
            },
            "dt = 20: must not exceed the plan's transport time",
        ),
        (
            SimOptions {
                settle: -1.0,
                ..Default::default()
            },
            "settle = -1",
        ),
        (
            SimOptions {
                duration: Some(1.0),
                ..Default::default()
            },
            "duration = 1: must be finite and >= the plan's transport time",
        ),
    ];
    for (o, expect) in cases {
        let e = simulate(&s, &p, &o).unwrap_err().to_string();
        assert!(
            e.starts_with("invalid options: ") && e.contains(expect),
            "{e}"
        );
    }
    let mut bad = s.clone();
    bad.control.kd1 = -1.0;
    let e = simulate(&bad, &p, &SimOptions::default())
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("control.kd1 = -1: must be finite and >= 0"),
        "{e}"
    );
}

#[test]
fn a_diverging_run_stops_with_when_and_why() {
    // A hoist gain far beyond what RK4 at dt = 1 ms can integrate: the rope loop is
    // numerically unstable. The step check refuses it up front, naming dt; with a force
    // saturation (a nonlinear loop, not checked) it runs and blows up, and the simulator
    // must stop with a reason, not NaN.
    let mut s = Scenario::paper();
    s.control.kp2 = 1e9;
    s.control.kd2 = 0.0;
    let p = plan(&s).unwrap();
    let e = simulate(&s, &p, &SimOptions::default()).unwrap_err();
    assert!(
        e.to_string()
            .starts_with("invalid options: dt = 0.001: must be below"),
        "{e}"
    );
    s.control.max_hoist_force = Some(1e12);
    let e = simulate(&s, &p, &SimOptions::default()).unwrap_err();
    match &e {
        dpcrane_core::Error::Diverged { time, reason } => {
            assert!(time.is_finite() && *time >= 0.0 && *time < p.transport_time + 5.0);
            assert!(!reason.is_empty());
        }
        other => panic!("expected Diverged, got {other}"),
    }
    assert!(
        e.to_string().starts_with("simulation diverged at t = "),
        "{e}"
    );
}
