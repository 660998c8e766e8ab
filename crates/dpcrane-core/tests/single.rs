//! Single-pendulum cranes (`crane.model = "single"`): the exact maps against finite
//! differences and the geometry, the simulator's energy, the plan on its nonlinear model,
//! the double pendulum's limit of a vanishing hook, and the rules.

use dpcrane_core::dynamics::{Loads, Params};
use dpcrane_core::scenario::CraneModel;
use dpcrane_core::simulate::{simulate, Controller, SimOptions};
use dpcrane_core::{plan, single, Error, Quantity, Scenario};

mod common;
use common::assert_doc_says;

fn single() -> Scenario {
    let mut s = Scenario::paper();
    s.crane.model = CraneModel::Single;
    s
}

/// The metrics of `plan` simulated on `s` under controller `c` (default options, no
/// series).
fn metrics(
    s: &Scenario,
    plan: &dpcrane_core::Plan,
    c: Controller,
) -> dpcrane_core::simulate::Metrics {
    let opts = SimOptions {
        controller: c,
        record_every: 0,
        ..Default::default()
    };
    simulate(s, plan, &opts).unwrap().metrics
}

/// The plan's states (jets of the exact maps) against central differences of the state
/// values along the plan, against the geometry x2 = x + l sin θ, y2 = l cos θ, and
/// against the θ equation of the Lagrange dynamics, l θ̈ + 2 l̇ θ̇ + ẍ cos θ + g sin θ = 0
/// (an independent route: the maps come from the rope force along the rope).
#[test]
fn maps_match_finite_differences_geometry_and_dynamics() {
    // A faster, harsher move than the paper's (larger swing, so tan θ ≠ θ matters).
    let mut s = single();
    s.planner.duration = Some(6.0);
    s.limits.trolley_velocity = 1.0;
    s.limits.trolley_acceleration = 2.0;
    s.limits.payload_swing_deg = 10.0;
    s.limits.payload_swing_rate_deg = 30.0;
    s.planner.hoist_order = 15;
    let p = plan(&s).unwrap();
    let tt = p.transport_time;
    let g = s.crane.gravity;
    let mut worst_theta = 0.0f64;
    let mut worst = [0.0f64; 7];
    for i in 1..60 {
        let t = tt * i as f64 / 60.0;
        let st = p.state(t);
        // Geometry of the payload.
        let (sn, cs) = st.theta2[0].sin_cos();
        assert!(
            (st.x[0] + st.l1[0] * sn - st.x2[0]).abs() < 1e-12,
            "x2 at {t}"
        );
        assert!((st.l1[0] * cs - st.y2[0]).abs() < 1e-12, "y2 at {t}");
        assert_eq!(st.theta1, st.theta2);
        // The θ equation of motion.
        let res = st.l1[0] * st.theta2[2] + 2.0 * st.l1[1] * st.theta2[1] + st.x[2] * cs + g * sn;
        assert!(res.abs() < 1e-11, "θ equation residual {res:e} at {t}");
        worst_theta = worst_theta.max(st.theta2[0].abs());
        // Derivatives: central differences at h = 1 ms with one Richardson step. On this
        // fast move the O(h⁴) remainder is up to ~3e-8 for the first derivatives and
        // ~1e-7 for the second (measured); the tolerances are 3–10 times that.
        let h = 1e-3;
        let d = |f: &dyn Fn(f64) -> f64| {
            let c = |h: f64| (f(t + h) - f(t - h)) / (2.0 * h);
            (4.0 * c(h / 2.0) - c(h)) / 3.0
        };
        let pairs: [(f64, f64, f64, &str); 7] = [
            (st.theta2[1], d(&|t| p.state(t).theta2[0]), 1e-7, "θ̇"),
            (st.theta2[2], d(&|t| p.state(t).theta2[1]), 1e-7, "θ̈"),
            (st.x[1], d(&|t| p.state(t).x[0]), 1e-7, "ẋ"),
            (st.x[2], d(&|t| p.state(t).x[1]), 3e-7, "ẍ"),
            (st.x[3], d(&|t| p.state(t).x[2]), 1e-5, "x⁽³⁾"),
            (st.l1[1], d(&|t| p.state(t).l1[0]), 1e-7, "l̇"),
            (st.l1[2], d(&|t| p.state(t).l1[1]), 1e-6, "l̈"),
        ];
        for (k, (jet, fd, tol, name)) in pairs.into_iter().enumerate() {
            worst[k] = worst[k].max((jet - fd).abs() / tol);
            assert!((jet - fd).abs() <= tol, "{name} at t={t}: {jet} vs {fd}");
        }
        let l3 = d(&|t| p.state(t).l1[2]);
        assert!((st.l1[3] - l3).abs() <= 1e-5, "l⁽³⁾ at {t}");
        // The forces are the inverse dynamics: the simulator's accelerations under them
        // are the plan's.
        let q = [st.x[0], st.l1[0], st.theta2[0]];
        let qd = [st.x[1], st.l1[1], st.theta2[1]];
        let params = Params::from(&s.crane);
        let a = single::accelerations(&params, &q, &qd, st.fx, st.fl, &Loads::default()).unwrap();
        for (a, want) in a.iter().zip([st.x[2], st.l1[2], st.theta2[2]]) {
            assert!((a - want).abs() < 1e-11, "{a} vs {want}");
        }
    }
    println!("worst error / tolerance: {worst:.3?}");
    assert!(worst_theta.to_degrees() > 4.0, "the test move swings");
    // The exact rope length exceeds the depth where the payload swings.
    let st = p.state(0.3 * tt);
    assert!(st.l1[0] > st.y2[0]);
}

/// The check's usage (normalized time, g → gT²) against a plain dense sampling of the
/// plan's time-domain states.
#[test]
fn check_matches_dense_sampling_of_the_states() {
    let mut s = single();
    s.limits.hoist_velocity = Some(0.5);
    s.limits.hoist_acceleration = Some(0.5);
    s.limits.min_rope_length = Some(0.5);
    let p = plan(&s).unwrap();
    let tt = p.transport_time;
    let mut peak = [0.0f64; 6];
    let mut lmin = f64::INFINITY;
    let n = 100_000;
    for i in 0..=n {
        let st = p.state(tt * i as f64 / n as f64);
        for (k, v) in [
            st.x[1],
            st.x[2],
            st.theta2[0],
            st.theta2[1],
            st.l1[1],
            st.l1[2],
        ]
        .into_iter()
        .enumerate()
        {
            peak[k] = peak[k].max(v.abs());
        }
        lmin = lmin.min(st.l1[0]);
    }
    let rad = std::f64::consts::PI / 180.0;
    let l = &s.limits;
    for (q, sampled) in [
        (Quantity::TrolleyVelocity, peak[0] / l.trolley_velocity),
        (
            Quantity::TrolleyAcceleration,
            peak[1] / l.trolley_acceleration,
        ),
        (
            Quantity::PayloadSwing,
            peak[2] / (l.payload_swing_deg * rad),
        ),
        (
            Quantity::PayloadSwingRate,
            peak[3] / (l.payload_swing_rate_deg * rad),
        ),
        (Quantity::HoistVelocity, peak[4] / 0.5),
        (Quantity::HoistAcceleration, peak[5] / 0.5),
        (Quantity::MinRopeLength, 0.5 / lmin),
    ] {
        let u = p.usage.get(q);
        assert!(u >= sampled * (1.0 - 1e-12), "{q}: {u} vs {sampled}");
        assert!(u <= sampled * (1.0 + 1e-6), "{q}: {u} vs {sampled}");
    }
    // No hook: its quantities are unset.
    assert_eq!(p.usage.try_get(Quantity::HookSwing), None);
    assert_eq!(p.usage.try_get(Quantity::HookSwingRate), None);
    assert!(p.usage.max() <= 1.0);
}

/// With every optional limit set, the single crane's check reports every quantity of the
/// table except the hook's ([`single::ABSENT`]), each with a positive peak inside the
/// motion: its values are read by quantity, so no limit is left unchecked.
#[test]
fn every_limit_but_the_hooks_is_checked() {
    let mut s = single();
    s.planner.hoist_order = 15;
    s.limits.hoist_velocity = Some(0.5);
    s.limits.hoist_acceleration = Some(0.5);
    s.limits.min_rope_length = Some(0.5);
    s.limits.trolley_jerk = Some(50.0);
    s.limits.hoist_jerk = Some(50.0);
    let spec = dpcrane_core::constraints::GridSpec::from_scenario(&s);
    let grid = single::SingleGrid::new(dpcrane_core::plan::flat_profile_polynomial(&s), &spec);
    let c = grid.check(10.0);
    assert_eq!(c.singular_at, None);
    for q in Quantity::ALL {
        let u = c.usage.try_get(q);
        if single::ABSENT.contains(&q) {
            assert_eq!(u, None, "{q}");
        } else {
            let u = u.unwrap_or_else(|| panic!("{q} is limited but not checked"));
            assert!(u.is_finite() && u > 0.0, "{q}: {u}");
            let tau = c.peak_fraction[q];
            assert!((0.0..=1.0).contains(&tau), "{q}: τ = {tau}");
        }
    }
}

/// The energy of a single-pendulum simulation with the trolley free (fx = 0) and a
/// constant rope tension (fl = −m2 g): `pd` with zero gains. Then E − fl·l is conserved
/// (the work of the constant fl is fl Δl), and so is the horizontal momentum.
#[test]
fn simulator_conserves_energy() {
    let mut s = single();
    for k in ["kp1", "kd1", "kp2", "kd2"] {
        s.set(&format!("control.{k}"), "0").unwrap();
    }
    s.plant.initial_payload_swing_deg = 10.0;
    let p = plan(&s).unwrap();
    let opts = SimOptions {
        controller: Controller::Pd,
        dt: 1e-3,
        settle: 10.0,
        ..Default::default()
    };
    let sim = simulate(&s, &p, &opts).unwrap();
    let params = Params::from(&s.crane);
    let col = |n: &str| sim.column(n).unwrap();
    let (x, xd, l, ld, th, w) = (
        col("x"),
        col("xdot"),
        col("l1"),
        col("l1dot"),
        col("theta2_deg"),
        col("theta2dot_deg"),
    );
    let fl = col("fl");
    let m2g = s.crane.payload_mass * s.crane.gravity;
    assert!(fl.iter().all(|f| *f == -m2g));
    let e = |i: usize| {
        let q = [x[i], l[i], th[i].to_radians()];
        let qd = [xd[i], ld[i], w[i].to_radians()];
        single::energy(&params, &q, &qd) + m2g * l[i]
    };
    let e0 = e(0);
    let drift = (0..x.len()).map(|i| (e(i) - e0).abs()).fold(0.0, f64::max);
    // The swing energy scale: m2 g l (1 − cos 10°) ≈ 0.39 J.
    let scale = m2g * l[0] * (1.0 - 10f64.to_radians().cos());
    println!(
        "energy drift over {} s: {drift:.3e} J ({:.3e} of the swing energy)",
        sim.metrics.duration,
        drift / scale
    );
    assert!(drift < 1e-9 * scale.max(1.0), "drift {drift:e}");
    assert_doc_says(
        "single.md",
        &format!(
            "initial swing 10°, {:.1} s): drift {drift:.1e} J, which is {:.1e} of the swing energy",
            sim.metrics.duration,
            drift / scale
        ),
    );
    // The swing is there and the rope length moves (the pendulum is not degenerate).
    assert!(th.iter().any(|v| *v < -9.0));
    assert!(l.iter().any(|v| (v - l[0]).abs() > 1e-3));
    let momentum = |i: usize| {
        let (sn, cs) = th[i].to_radians().sin_cos();
        let x2d = xd[i] + ld[i] * sn + l[i] * cs * w[i].to_radians();
        s.crane.trolley_mass * xd[i] + s.crane.payload_mass * x2d
    };
    let p0 = momentum(0);
    for i in 0..x.len() {
        assert!((momentum(i) - p0).abs() < 1e-10, "momentum at row {i}");
    }
}

/// The paper's task on a single pendulum, prescribed to its nonlinear model: the limits
/// hold (usage ≤ 1 + 2 %) and the residual swing is below 0.02°.
#[test]
fn paper_task_prescribed_keeps_the_limits_and_leaves_no_swing() {
    let s = single();
    let p = plan(&s).unwrap();
    let sim = simulate(
        &s,
        &p,
        &SimOptions {
            controller: Controller::Prescribed,
            dt: 1e-3,
            settle: 10.0,
            ..Default::default()
        },
    )
    .unwrap();
    let m = &sim.metrics;
    let l = &s.limits;
    println!(
        "single T* = {:.4} s; prescribed: max swing {:.4}°, rate {:.4}°/s, residual {:.2e}°",
        p.transport_time,
        m.max_payload_swing_deg,
        m.max_payload_swing_rate_deg,
        m.residual_payload_swing_deg
    );
    assert!(m.max_payload_swing_deg <= 1.02 * l.payload_swing_deg);
    assert!(m.max_payload_swing_rate_deg <= 1.02 * l.payload_swing_rate_deg);
    assert!(m.max_trolley_velocity <= 1.02 * l.trolley_velocity);
    assert!(m.max_trolley_acceleration <= 1.02 * l.trolley_acceleration);
    assert!(m.residual_payload_swing_deg < 0.02);
    // θ1 ≡ θ2: the hook columns repeat the payload's.
    assert_eq!(m.max_hook_swing_deg, m.max_payload_swing_deg);
    // The plan's own peak swing is what the simulation shows (the maps are exact).
    let planned = p.usage.get(Quantity::PayloadSwing) * l.payload_swing_deg;
    assert!(
        (m.max_payload_swing_deg - planned).abs() < 1e-3,
        "{} vs {planned}",
        m.max_payload_swing_deg
    );
}

/// `pd` and `flatness_pd` track the single-pendulum plan; the feedforward (the single
/// maps' forces) leaves far less swing than the static compensation.
#[test]
fn force_controllers_track_the_plan() {
    let s = single();
    let p = plan(&s).unwrap();
    let (pd, ff) = (
        metrics(&s, &p, Controller::Pd),
        metrics(&s, &p, Controller::FlatnessPd),
    );
    println!(
        "residual swing: pd {:.4}°, flatness_pd {:.4}°",
        pd.residual_payload_swing_deg, ff.residual_payload_swing_deg
    );
    assert!(ff.final_trolley_error.abs() < 1e-3);
    assert!(ff.residual_payload_swing_deg < 0.05);
    assert!(ff.residual_payload_swing_deg < pd.residual_payload_swing_deg);
    // With wind the loaded plant runs and the payload leans downwind.
    let mut w = s.clone();
    w.plant.wind_force = 1.0;
    let sim = simulate(
        &w,
        &p,
        &SimOptions {
            controller: Controller::FlatnessPd,
            settle: 40.0,
            ..Default::default()
        },
    )
    .unwrap();
    // The swing about the static lean tan θ = F/(m2 g): its mean over the settle window.
    let (t, th) = (sim.column("t").unwrap(), sim.column("theta2_deg").unwrap());
    let after: Vec<f64> = t
        .iter()
        .zip(&th)
        .filter(|(t, _)| **t >= p.transport_time)
        .map(|(_, v)| *v)
        .collect();
    let mean = after.iter().sum::<f64>() / after.len() as f64;
    let lean = (1.0f64 / (s.crane.payload_mass * s.crane.gravity))
        .atan()
        .to_degrees();
    println!("wind 1 N: mean swing after T* {mean:.4}°, static lean {lean:.4}°");
    assert!((mean - lean).abs() < 0.05 * lean, "{mean} vs {lean}");
}

/// `lqr` on the single pendulum: its gains (the single pendulum linearized about
/// hanging, θ1 columns 0) stabilize the linearization, the controller tracks the plan,
/// and under wind and gusts it cuts the residual swing amplitude against `flatness_pd`.
#[test]
fn lqr_gains_stabilize_and_damp_the_wind_swing() {
    use dpcrane_core::simulate::lqr::{gain, linearize_single};
    let s = single();
    let params = Params::from(&s.crane);
    for l in [0.8, 1.7, 2.6] {
        let k = gain(&params, l, &s.control).unwrap();
        assert_eq!([k[0][4], k[0][5], k[1][4], k[1][5]], [0.0; 4]);
        let (a, b) = linearize_single(&params, l);
        let cols = [0, 1, 2, 3, 6, 7];
        let mut closed = a;
        for i in 0..6 {
            for j in 0..6 {
                closed[(i, j)] -= b[(i, 0)] * k[0][cols[j]] + b[(i, 1)] * k[1][cols[j]];
            }
        }
        let eig = closed.complex_eigenvalues();
        assert!(eig.iter().all(|e| e.re < 0.0), "l = {l}: {eig:?}");
        // The open loop is the pendulum: ±i √(g/l · (m + m2)/m).
        let open = a.complex_eigenvalues();
        let w = (s.crane.gravity / l * (s.crane.trolley_mass + s.crane.payload_mass)
            / s.crane.trolley_mass)
            .sqrt();
        assert!(
            open.iter().any(|e| (e.im.abs() - w).abs() < 1e-9 * w),
            "{open:?}"
        );
    }
    let p = plan(&s).unwrap();
    let mut w = s.clone();
    w.plant.wind_force = 1.0;
    w.plant.gust_intensity = 0.5;
    w.plant.seed = 3;
    let (ff, lqr) = (
        metrics(&w, &p, Controller::FlatnessPd),
        metrics(&w, &p, Controller::Lqr),
    );
    println!(
        "wind 1 N + gusts 0.5 N: residual amplitude flatness_pd {:.4}°, lqr {:.4}°",
        ff.residual_payload_swing_amplitude_deg, lqr.residual_payload_swing_amplitude_deg
    );
    assert!(
        lqr.residual_payload_swing_amplitude_deg < ff.residual_payload_swing_amplitude_deg / 3.0
    );
    assert!(lqr.final_trolley_error.abs() < 0.05);
}

/// The double pendulum with a vanishing hook (m1 → 0) and sling (l2 → 0) approaches the
/// single pendulum's T* (its active limit, the trolley velocity, depends on x = x2 −
/// l1 θ1 − l2 θ2 → x2 − y2 tan θ's linearization, which the exact map shares to first
/// order in the hook).
#[test]
fn double_pendulum_with_vanishing_hook_approaches_the_single_t_star() {
    let mut base = Scenario::paper();
    base.search.tolerance = 1e-9;
    let mut s = base.clone();
    s.crane.model = CraneModel::Single;
    let t_single = plan(&s).unwrap().transport_time;
    let mut diffs = Vec::new();
    for eps in [1e-1, 1e-2, 1e-3, 1e-4] {
        let mut d = base.clone();
        d.crane.hook_mass = eps;
        d.crane.sling_length = eps;
        let t = plan(&d).unwrap().transport_time;
        diffs.push((t - t_single).abs());
    }
    println!("single T* = {t_single:.9} s; |T*_double − T*_single| = {diffs:?}");
    for w in diffs.windows(2) {
        assert!(w[1] < 0.3 * w[0] || w[1] < 1e-8, "{diffs:?}");
    }
    assert!(*diffs.last().unwrap() < 1e-4 * t_single);
}

/// The rules: an unknown model is named, a single pendulum's hook and sling are neither
/// required nor validated, `optimal` is refused naming both fields.
#[test]
fn bad_values_are_refused_with_the_field_named() {
    let mut s = Scenario::paper();
    let e = s.set("crane.model", "triple").unwrap_err().to_string();
    assert!(e.contains("crane.model") && e.contains("single"), "{e}");
    s.set("crane.model", "single").unwrap();
    assert_eq!(s.crane.model, CraneModel::Single);
    // Unused fields are not validated.
    s.crane.hook_mass = -1.0;
    s.crane.sling_length = f64::NAN;
    s.plant.sling_length = Some(-2.0);
    assert!(s.validate().is_ok(), "{:?}", s.validate());
    let p = plan(&s).unwrap();
    assert_eq!(p.transport_time, plan(&single()).unwrap().transport_time);
    // The same values on a double pendulum are refused.
    let mut d = s.clone();
    d.crane.model = CraneModel::Double;
    let e = d.validate().unwrap_err().to_string();
    assert!(
        e.contains("crane.hook_mass") && e.contains("crane.sling_length"),
        "{e}"
    );
    // A file may leave out any field: the paper's values (hook and sling too, used by a
    // double pendulum, unused by a single one).
    let toml = Scenario::paper()
        .to_toml_string()
        .replace("hook_mass = 5.0\n", "")
        .replace("sling_length = 0.4\n", "");
    assert_eq!(Scenario::from_toml_str(&toml).unwrap(), Scenario::paper());
    let no_model = toml.replace("model = \"double\"\n", "");
    assert_eq!(
        Scenario::from_toml_str(&no_model).unwrap(),
        Scenario::paper()
    );
    let one =
        Scenario::from_toml_str(&toml.replace("model = \"double\"", "model = \"single\"")).unwrap();
    assert_eq!(one.crane.model, CraneModel::Single);
    assert_eq!(one.crane.hook_mass, 5.0);
    // The written scenario names the model.
    assert!(Scenario::paper()
        .to_toml_string()
        .contains("model = \"double\""));
    assert!(one.to_toml_string().contains("model = \"single\""));
    assert_eq!(Scenario::from_toml_str(&one.to_toml_string()).unwrap(), one);
    // The optimal planner is refused in one line naming both fields.
    let mut o = single();
    o.set("planner.method", "optimal").unwrap();
    let e = plan(&o).unwrap_err().to_string();
    assert!(
        e.contains("planner.method") && e.contains("crane.model"),
        "{e}"
    );
    // A hoist jerk limit needs a C5 hoist (l⁽³⁾ involves y2⁽⁵⁾); order 11 plans.
    let mut j = single();
    j.limits.hoist_jerk = Some(5.0);
    let e = j.validate().unwrap_err().to_string();
    assert!(
        e.contains("planner.hoist_order") && e.contains("crane.model"),
        "{e}"
    );
    j.planner.hoist_order = 11;
    let p = plan(&j).unwrap();
    assert!(p.usage.get(Quantity::HoistJerk) > 0.0);
    // A depth at or above the rail is refused (the rope length is the depth).
    let mut z = single();
    z.task.depth = 0.0;
    z.task.obstacle_position = None;
    z.task.obstacle_top = None;
    let e = z.validate().unwrap_err().to_string();
    assert!(e.contains("task.depth"), "{e}");
}

/// A fixed duration: the profile scaled to it, refused with its usage when too short.
#[test]
fn fixed_duration_follows_the_polynomial_semantics() {
    let mut s = single();
    s.planner.duration = Some(12.0);
    let p = plan(&s).unwrap();
    assert_eq!(p.transport_time, 12.0);
    assert!(!p.bracket_contains_optimum);
    assert!(p.usage.max() < 1.0);
    s.planner.duration = Some(5.0);
    match plan(&s) {
        Err(Error::Infeasible { usage, .. }) => assert!(usage.max() > 1.0),
        other => panic!("{other:?}"),
    }
}

/// The largest jump across the hoist breakpoints of θ, θ̇, ẋ and l̇ (time domain, at T)
/// of the single-pendulum maps on the polynomial flat profile of `s`.
fn breakpoint_jumps(s: &Scenario, t: f64) -> [f64; 4] {
    let profile = dpcrane_core::plan::flat_profile_polynomial(s);
    let big_g = s.crane.gravity * t * t;
    let mut worst = [0.0f64; 4];
    let breaks = profile.y2.breakpoints();
    assert!(!breaks.is_empty());
    for b in breaks {
        let side = |right| {
            let (x2, y2) = profile.jets::<6>(b, right);
            let (th, x, l) = single::maps(&x2, &y2, big_g);
            [th.0[0], th.0[1] / t, x.0[1] / t, l.0[1] / t]
        };
        let (a, c) = (side(false), side(true));
        for k in 0..4 {
            worst[k] = worst[k].max((a[k] - c[k]).abs());
        }
    }
    worst
}

/// ẋ, θ̇ and l̇ of a single pendulum involve y2‴ (through tan θ′ = (ẍ2 / (ÿ2 − g))′): a
/// hoist below order 7 is not C3 at its breakpoints, where the swing rate and the trolley
/// and hoist velocities then jump (an unbounded acceleration that no two-sided sample
/// sees), so it is refused; from order 7 they are continuous to rounding.
#[test]
fn hoist_below_order_seven_is_refused_for_a_single_pendulum() {
    let t = 9.0;
    let mut s = single();
    for order in [3, 5] {
        s.planner.hoist_order = order;
        let j = breakpoint_jumps(&s, t);
        eprintln!(
            "hoist order {order} at T = {t} s: jumps θ {:.2e} rad, θ̇ {:.2e} rad/s, ẋ {:.2e} m/s, l̇ {:.2e} m/s",
            j[0], j[1], j[2], j[3]
        );
        // The jumps are real: θ jumps at order 3, θ̇ and ẋ at 3 and 5.
        assert!(j[1] > 1e-6 && j[2] > 1e-6, "order {order}: {j:?}");
        if order == 5 {
            assert_doc_says(
                "single.md",
                &format!(
                    "at T = {t} s, order 5: ẋ by {:.1e} m/s and θ̇ by {:.1e} rad/s",
                    j[2], j[1]
                ),
            );
        }
        let e = s.validate().unwrap_err().to_string();
        assert!(
            e.contains("planner.hoist_order") && e.contains("crane.model"),
            "{e}"
        );
        // The double pendulum keeps its (paper's) rules.
        let mut d = s.clone();
        d.crane.model = CraneModel::Double;
        assert!(d.validate().is_ok(), "{:?}", d.validate());
    }
    for order in [7, 9, 15] {
        s.planner.hoist_order = order;
        let j = breakpoint_jumps(&s, t);
        assert!(j.iter().all(|v| *v < 1e-12), "order {order}: {j:?}");
        assert!(plan(&s).is_ok());
    }
}

/// The rope rules of a single pendulum speak of its rope (the depth), not of the unused
/// sling: the message names the field, its value and the rope length that breaks the rule.
#[test]
fn rope_length_rules_of_a_single_pendulum_do_not_name_the_sling() {
    let mut s = single();
    s.limits.min_rope_length = Some(2.7);
    let e = s.validate().unwrap_err().to_string();
    assert!(
        e.contains("task.depth = 2.6: rope length at rest depth = 2.6 is below limits.min_rope_length = 2.7")
            && e.contains("task.obstacle_top = 0.8: obstacle_top = 0.8 must be > limits.min_rope_length")
            && !e.contains("sling"),
        "{e}"
    );
    let mut b = single();
    b.task.obstacle_position = None;
    b.task.obstacle_top = None;
    b.task.clearance = 0.1;
    b.obstacles = vec![dpcrane_core::obstacle::Obstacle {
        left: 0.4,
        right: 0.6,
        top: 0.05,
    }];
    let e = b.validate().unwrap_err().to_string();
    assert!(
        e.contains("obstacles.0.top = 0.05") && e.contains("= -0.05") && !e.contains("sling"),
        "{e}"
    );
    // The double pendulum's messages keep naming its sling.
    b.crane.model = CraneModel::Double;
    let e = b.validate().unwrap_err().to_string();
    assert!(e.contains("crane.sling_length = 0.4"), "{e}");
}

/// The simulator refuses a step at which RK4 is unstable on the closed loop: the rope of a
/// single pendulum carries the payload only, so the paper's kd2 = 100 N·s/m on 30 g (a
/// pole near −kd2 / m2) or `lqr`'s hoist gain on 300 g blow up at dt = 1 ms. The bound
/// it quotes is RK4's real-axis limit |λ dt| = 2.7853 on the analytic hoist pole
/// (m2 s² + kd2 s + kp2 = 0), a run below it stays finite, and a payload that was
/// simulated before is still simulated.
#[test]
fn unstable_rk4_steps_are_refused_naming_dt() {
    let bound_of = |e: &str| -> f64 {
        let rest = e
            .split("must be below ")
            .nth(1)
            .unwrap_or_else(|| panic!("{e}"));
        rest.split(' ').next().unwrap().parse().unwrap()
    };
    let run = |s: &Scenario, c: Controller, dt: f64| {
        let p = plan(s).unwrap();
        let opts = SimOptions {
            controller: c,
            dt,
            record_every: 0,
            ..Default::default()
        };
        simulate(s, &p, &opts)
    };
    let mut s = single();
    s.crane.payload_mass = 0.03;
    let e = run(&s, Controller::Pd, 1e-3).unwrap_err().to_string();
    assert!(
        e.starts_with("invalid options: dt = 0.001: must be below"),
        "{e}"
    );
    let (m2, kp, kd) = (0.03, s.control.kp2, s.control.kd2);
    let fast = (kd + (kd * kd - 4.0 * m2 * kp).sqrt()) / (2.0 * m2);
    let analytic = 2.785_293_563 / fast;
    let quoted = bound_of(&e);
    assert!(
        (quoted / analytic - 1.0).abs() < 2e-3,
        "{quoted} vs {analytic}"
    );
    let m = run(&s, Controller::Pd, 0.95 * quoted).unwrap().metrics;
    assert!(m.max_payload_swing_deg.is_finite() && m.max_payload_swing_deg < 2.5);
    // lqr on 300 g, on the planning crane and as plant mismatch.
    let mut l = single();
    l.crane.payload_mass = 0.3;
    let e = run(&l, Controller::Lqr, 1e-3).unwrap_err().to_string();
    assert!(e.contains("dt = 0.001") && e.contains("lqr"), "{e}");
    // The poles of docs/single.md: the pd hoist pole, and the lqr pole that the quoted
    // bound stands for (RK4's real-axis limit over the largest stable step).
    assert_doc_says(
        "single.md",
        &format!(
            "kd2 = 100 N·s/m on 30 g is a pole at −{fast:.1e} 1/s; the default `lqr` weights \
             on 300 g one at −{:.1e} 1/s, against RK4's real-axis bound |λ dt| = 2.785",
            2.785_293_563 / bound_of(&e)
        ),
    );
    let m = run(&l, Controller::Lqr, 0.95 * bound_of(&e))
        .unwrap()
        .metrics;
    assert!(m.residual_payload_swing_deg < 1e-3, "{m:?}");
    let mut mis = single();
    mis.plant.payload_mass = Some(0.2);
    let e = run(&mis, Controller::Lqr, 1e-3).unwrap_err().to_string();
    assert!(e.contains("plant mass 0.2 kg"), "{e}");
    // No refusal where the run was stable, nor for the double pendulum or `prescribed`.
    let mut ok = single();
    ok.crane.payload_mass = 0.04;
    assert!(run(&ok, Controller::Pd, 1e-3).is_ok());
    ok.crane.payload_mass = 0.4;
    assert!(run(&ok, Controller::Lqr, 1e-3).is_ok());
    assert!(run(&s, Controller::Prescribed, 1e-3).is_ok());
    let mut d = Scenario::paper();
    d.crane.payload_mass = 0.03;
    assert!(run(&d, Controller::Pd, 1e-3).is_ok());
}

/// A run that grows without bound is diverged, not a result: the single pendulum's
/// equations stay finite far beyond any physical motion, so an unstable loop the step
/// check cannot judge (a force saturation makes it nonlinear) used to end "ok" with a
/// trolley error of 4e199 m. The same gains on a trolley of 0.04 kg are stable and run.
#[test]
fn an_unbounded_run_is_diverged() {
    let mut s = single();
    s.crane.trolley_mass = 0.035;
    // A saturation far above any force of the run: the loop is linear, but not judged.
    s.control.max_trolley_force = Some(1e300);
    let p = plan(&s).unwrap();
    let opts = SimOptions {
        controller: Controller::Pd,
        record_every: 0,
        ..Default::default()
    };
    match simulate(&s, &p, &opts) {
        // Within the first second (a stage beyond the bound ends the run).
        Err(Error::Diverged { time, .. }) => assert!(time < 1.0, "{time}"),
        other => panic!("{:?}", other.map(|sim| sim.metrics)),
    }
    s.crane.trolley_mass = 0.04;
    let m = simulate(&s, &plan(&s).unwrap(), &opts).unwrap().metrics;
    assert!(m.final_trolley_error < 1e-3, "{m:?}");
}
