//! The optimal plan on the nonlinear model: swing angles and rates stay within 2 % of their
//! limits when the plan is prescribed, and `flatness_pd` delivers the payload over the
//! obstacle and to the target.

use dpcrane_core::scenario::Method;
use dpcrane_core::{plan, simulate, Controller, Scenario, SimOptions};

#[test]
fn optimal_plan_keeps_limits_and_flatness_pd_delivers() {
    let mut s = Scenario::paper();
    s.planner.method = Method::Optimal;
    let p = plan(&s).unwrap();
    assert!(p.transport_time <= 5.8);
    let pre = simulate(
        &s,
        &p,
        &SimOptions {
            controller: Controller::Prescribed,
            ..Default::default()
        },
    )
    .unwrap()
    .metrics;
    let l = &s.limits;
    assert!(
        pre.max_hook_swing_deg <= l.hook_swing_deg * 1.02,
        "{}",
        pre.max_hook_swing_deg
    );
    assert!(
        pre.max_payload_swing_deg <= l.payload_swing_deg * 1.02,
        "{}",
        pre.max_payload_swing_deg
    );
    assert!(
        pre.max_hook_swing_rate_deg <= l.hook_swing_rate_deg * 1.02,
        "{}",
        pre.max_hook_swing_rate_deg
    );
    assert!(
        pre.max_payload_swing_rate_deg <= l.payload_swing_rate_deg * 1.02,
        "{}",
        pre.max_payload_swing_rate_deg
    );
    assert!(pre.residual_hook_swing_deg < 0.02 && pre.residual_payload_swing_deg < 0.02);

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
    println!(
        "optimal T* = {:.4} s; flatness_pd: final error {:.2e} m, clearance {:?}, swing {:.3}/{:.3} deg",
        p.transport_time, ff.final_trolley_error, ff.min_obstacle_clearance, ff.max_hook_swing_deg, ff.max_payload_swing_deg
    );
    assert!(ff.final_trolley_error < 1e-3, "{}", ff.final_trolley_error);
    // The paper-form obstacle is grazed by design (zero clearance planned): the tracked
    // payload must not dip below its top by more than 1 mm.
    assert!(
        ff.min_obstacle_clearance.unwrap() > -1e-3,
        "{:?}",
        ff.min_obstacle_clearance
    );
    assert!(ff.residual_payload_swing_deg < 0.05);
}
