//! The `lqr` tracking controller on the paper scenario: nominal tracking keeps the limits,
//! a perturbed swing is damped, the saturations hold (docs/lqr.md).

#[path = "../crates/dpcrane-core/tests/common/mod.rs"]
mod common;

use common::assert_doc_says;
use dpcrane_core::dynamics::Params;
use dpcrane_core::simulate::lqr::{self, gain, Schedule};
use dpcrane_core::simulate::tracker::reference_state;
use dpcrane_core::simulate::Tracker;
use dpcrane_core::{dynamics, plan, simulate, Controller, Plan, Scenario, SimOptions};

fn metrics(s: &Scenario, p: &Plan, controller: Controller) -> dpcrane_core::simulate::Metrics {
    let o = SimOptions {
        controller,
        record_every: 0,
        ..SimOptions::default()
    };
    simulate(s, p, &o).unwrap().metrics
}

#[test]
fn nominal_lqr_tracking_keeps_every_limit_and_leaves_no_more_swing_than_flatness_pd() {
    let s = Scenario::paper();
    let p = plan(&s).unwrap();
    let lqr = metrics(&s, &p, Controller::Lqr);
    let ff = metrics(&s, &p, Controller::FlatnessPd);
    let l = &s.limits;
    for (name, got, limit) in [
        (
            "trolley velocity",
            lqr.max_trolley_velocity,
            l.trolley_velocity,
        ),
        (
            "trolley acceleration",
            lqr.max_trolley_acceleration,
            l.trolley_acceleration,
        ),
        ("hook swing", lqr.max_hook_swing_deg, l.hook_swing_deg),
        (
            "payload swing",
            lqr.max_payload_swing_deg,
            l.payload_swing_deg,
        ),
        (
            "hook swing rate",
            lqr.max_hook_swing_rate_deg,
            l.hook_swing_rate_deg,
        ),
        (
            "payload swing rate",
            lqr.max_payload_swing_rate_deg,
            l.payload_swing_rate_deg,
        ),
    ] {
        assert!(got <= limit, "{name}: {got} > {limit}");
    }
    assert!(lqr.min_obstacle_clearance.unwrap() >= 0.0);
    assert!(
        lqr.residual_payload_swing_deg <= ff.residual_payload_swing_deg,
        "lqr {} vs flatness_pd {}",
        lqr.residual_payload_swing_deg,
        ff.residual_payload_swing_deg
    );
    assert!(lqr.residual_hook_swing_deg <= ff.residual_hook_swing_deg);
    assert!(
        lqr.final_trolley_error < 1e-5,
        "{}",
        lqr.final_trolley_error
    );
    assert!(lqr.max_trolley_tracking_error < 1e-4);
    assert!(lqr.max_rope_tracking_error < 1e-6);
}

/// A plain RK4 run (dt = 1 ms) of the nonlinear model, eqs (1)–(4) through
/// `dynamics::accelerations`, driven by `tr` from the plan's start state plus `kick`
/// (tracker state order) up to T* + 10 s: (max |θ2| over the last 5 s, peak |θ2|), deg.
fn kicked_run(tr: &Tracker, kick: [f64; 8]) -> (f64, f64) {
    let p = tr.plan().params;
    let tt = tr.plan().transport_time;
    let start = reference_state(&tr.reference(0.0));
    let mut y: [f64; 8] = std::array::from_fn(|i| start[i] + kick[i]);
    let f = |t: f64, y: &[f64; 8]| -> [f64; 8] {
        let (fx, fl) = tr.control(t, y).unwrap();
        let q = [y[0], y[2], y[4], y[6]];
        let qd = [y[1], y[3], y[5], y[7]];
        let a = dynamics::accelerations(&p, &q, &qd, fx, fl).unwrap();
        [y[1], a[0], y[3], a[1], y[5], a[2], y[7], a[3]]
    };
    let dt = 1e-3;
    let end = tt + 10.0;
    let steps = (end / dt).ceil() as usize;
    let (mut late, mut peak) = (0.0f64, 0.0f64);
    for n in 0..=steps {
        let t = n as f64 * dt;
        let th2 = y[6].abs().to_degrees();
        peak = peak.max(th2);
        if t >= end - 5.0 {
            late = late.max(th2);
        }
        let at = |k: &[f64; 8], h: f64| -> [f64; 8] { std::array::from_fn(|i| y[i] + h * k[i]) };
        let k1 = f(t, &y);
        let k2 = f(t + 0.5 * dt, &at(&k1, 0.5 * dt));
        let k3 = f(t + 0.5 * dt, &at(&k2, 0.5 * dt));
        let k4 = f(t + dt, &at(&k3, dt));
        y = std::array::from_fn(|i| y[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]));
    }
    (late, peak)
}

#[test]
fn lqr_damps_a_perturbed_swing_that_flatness_pd_leaves() {
    let s = Scenario::paper();
    let p = plan(&s).unwrap();
    let d = 1f64.to_radians();
    // The crane starts with the hook 0.5° and the payload 1° out, both at rest, and
    // with the payload swinging at 2°/s.
    for (label, kick) in [
        (
            "θ1 = 0.5°, θ2 = 1°",
            [0.0, 0.0, 0.0, 0.0, 0.5 * d, 0.0, d, 0.0],
        ),
        ("θ̇2 = 2°/s", [0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 2.0 * d]),
    ] {
        let ff = kicked_run(
            &Tracker::new(&p, Controller::FlatnessPd, &s.control).unwrap(),
            kick,
        );
        let lqr = kicked_run(
            &Tracker::new(&p, Controller::Lqr, &s.control).unwrap(),
            kick,
        );
        eprintln!("[lqr] kick {kick:?}: late |θ2| flatness_pd {:.3e}°, lqr {:.3e}°; peak {:.3}° vs {:.3}°", ff.0, lqr.0, ff.1, lqr.1);
        // flatness_pd does not feed the angles back: the swing stays (no damping in the
        // model); lqr damps it to a small fraction.
        assert!(ff.0 > 0.1, "flatness_pd late swing {}", ff.0);
        assert!(lqr.0 < 1e-2 * ff.0, "lqr {} vs flatness_pd {}", lqr.0, ff.0);
        assert!(lqr.0 < 1e-3, "{}", lqr.0);
        assert!(lqr.1 <= ff.1, "peak: lqr {} vs flatness_pd {}", lqr.1, ff.1);
        assert_doc_says(
            "lqr.md",
            &format!(
                "| {label} | {:.3}° | {:.1e}° | {:.2}° / {:.2}° |",
                ff.0, lqr.0, ff.1, lqr.1
            ),
        );
        assert_eq!((ff.0 / lqr.0).log10().floor(), 4.0, "{label}");
    }
}

#[test]
fn lqr_respects_the_actuator_saturations() {
    let mut s = Scenario::paper();
    let p = plan(&s).unwrap();
    let free = metrics(&s, &p, Controller::Lqr);
    assert!(free.max_trolley_force > 5.0 && free.max_hoist_force > 62.0);
    s.control.max_trolley_force = Some(5.0);
    s.control.max_hoist_force = Some(62.0);
    let sat = metrics(&s, &p, Controller::Lqr);
    assert!(sat.max_trolley_force <= 5.0, "{}", sat.max_trolley_force);
    assert!(sat.max_hoist_force <= 62.0, "{}", sat.max_hoist_force);
    let tr = Tracker::new(&p, Controller::Lqr, &s.control).unwrap();
    let r = tr.reference(1.0);
    let far = [r.x[0] - 1.0, 0.0, r.l1[0] + 1.0, 0.0, 0.0, 0.0, 0.0, 0.0];
    let (fx, fl) = tr.control(1.0, &far).unwrap();
    assert_eq!((fx, fl.abs()), (5.0, 62.0));
}

#[test]
fn on_the_reference_lqr_applies_the_feedforward_and_bad_weights_are_named() {
    let s = Scenario::paper();
    let p = plan(&s).unwrap();
    let tr = Tracker::new(&p, Controller::Lqr, &s.control).unwrap();
    for t in [0.0, 1.3, 4.4, 20.0] {
        let r = tr.reference(t);
        let on = reference_state(&r);
        assert_eq!(tr.control(t, &on).unwrap(), (r.force[0], r.force[1]));
        // A payload angle off the reference moves the trolley (the angles are fed back).
        let mut off = on;
        off[6] += 1e-3;
        assert_ne!(tr.control(t, &off).unwrap().0, r.force[0]);
    }
    let mut g = s.control.clone();
    g.lqr_q_payload_swing = -1.0;
    let e = Tracker::new(&p, Controller::Lqr, &g)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("control.lqr_q_payload_swing = -1: must be finite and > 0"),
        "{e}"
    );
    let mut bad = s.clone();
    bad.control.lqr_r_hoist = f64::NAN;
    let o = SimOptions {
        controller: Controller::Lqr,
        ..SimOptions::default()
    };
    let e = simulate(&bad, &p, &o).unwrap_err().to_string();
    assert!(e.contains("control.lqr_r_hoist = NaN"), "{e}");
}

/// docs/lqr.md's gains: the fx row at three rope lengths, the trolley position gain, the
/// hoist gains, and how closely the 17-point schedule (and 9 or 33 points) interpolates
/// the exact gain midway between its points.
#[test]
fn the_paper_cranes_gains_and_their_schedule_are_the_docs() {
    let s = Scenario::paper();
    let p = Params::from(&s.crane);
    let k = &s.control;
    let (lo, hi) = lqr::rope_range(&plan(&s).unwrap());
    assert_eq!(format!("{lo:.1} – {hi:.1}"), "0.4 – 2.2");
    for l1 in [0.4, 1.3, 2.2] {
        let g = gain(&p, l1, k).unwrap()[0];
        let row: Vec<String> = [0, 1, 4, 5, 6, 7]
            .iter()
            .map(|&c| format!("{:.1}", g[c]))
            .collect();
        // The hoist channel is decoupled: its entries of the fx row vanish to rounding.
        assert!(g[2].abs().max(g[3].abs()) < 1e-9 * g[0], "{g:?}");
        let row = row.join(" | ").replace('-', "−");
        assert_doc_says("lqr.md", &format!("| {l1:.1} m | {row} |"));
    }
    let g = gain(&p, 1.3, k).unwrap();
    assert_doc_says(
        "lqr.md",
        &format!(
            "trolley position gain √(q_x/r_x) = {:.0} N/m (the paper's PD has 200) and a hoist \
             gain of {:.0e} N/m with {:.0} N·s/m",
            g[0][0], g[1][2], g[1][3]
        ),
    );
    // Midway between schedule points, the largest error of the interpolated gain relative
    // to the largest gain of its row.
    let midway_error = |at: &dyn Fn(f64) -> [[f64; 8]; 2], points: usize| -> f64 {
        let step = (2.2 - 0.4) / (points - 1) as f64;
        let mut worst = 0.0f64;
        for i in 0..points - 1 {
            let l1 = 0.4 + (i as f64 + 0.5) * step;
            let (got, want) = (at(l1), gain(&p, l1, k).unwrap());
            for r in 0..2 {
                let scale = want[r].iter().fold(0.0f64, |m, v| m.max(v.abs()));
                for c in 0..8 {
                    worst = worst.max((got[r][c] - want[r][c]).abs() / scale);
                }
            }
        }
        100.0 * worst
    };
    let schedule = Schedule::over(&p, 0.4, 2.2, k).unwrap();
    assert_eq!(schedule.lengths().len(), lqr::SCHEDULE_POINTS);
    let of_17 = midway_error(&|l1| schedule.at(l1), lqr::SCHEDULE_POINTS);
    // The same linear interpolation between `points` exact gains.
    let linear = |points: usize| {
        let step = (2.2 - 0.4) / (points - 1) as f64;
        let grid: Vec<_> = (0..points)
            .map(|i| gain(&p, 0.4 + i as f64 * step, k).unwrap())
            .collect();
        midway_error(
            &|l1| {
                let i = (((l1 - 0.4) / step) as usize).min(points - 2);
                let w = (l1 - 0.4) / step - i as f64;
                std::array::from_fn(|r| {
                    std::array::from_fn(|c| grid[i][r][c] + w * (grid[i + 1][r][c] - grid[i][r][c]))
                })
            },
            points,
        )
    };
    let (of_9, of_33) = (linear(9), linear(33));
    eprintln!("[lqr] midway interpolation error: 9 points {of_9:.3} %, 17 points {of_17:.3} %, 33 points {of_33:.4} %");
    assert_doc_says(
        "lqr.md",
        &format!(
            "within {of_17:.2} % of the exact gain at that length (paper crane, range \
             0.4–2.2 m; 9 points would give {of_9:.2} %, 33 points {of_33:.3} %)"
        ),
    );
    assert_doc_says(
        "lqr.md",
        &format!("at {of_9:.2} % instead of {of_17:.2} % interpolation error"),
    );
}
