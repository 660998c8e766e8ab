//! The `[plant]` section: the true crane of `simulate`, checked
//! against independent routes: a plant equal to the crane gives the same bits, a sling
//! mismatch gives the residual swing that a separate integration of eqs (3)–(4) gives,
//! joint damping decays the free swing as the damped linear model's matrix exponential
//! says, a constant wind tilts the payload by atan(F / (m2 g)) without reading as
//! residual oscillation, gusts are reproducible by seed, bad values are refused by name.

use dpcrane_core::dynamics::{self, Params};
use dpcrane_core::simulate::Simulation;
use dpcrane_core::{plan, simulate, Controller, Error, Plan, Scenario, SimOptions};
use nalgebra::{Matrix2, Matrix4, Vector2, Vector4};

mod common;
use common::assert_doc_says;

const DEG: f64 = 180.0 / std::f64::consts::PI;

fn with(overrides: &[(&str, &str)]) -> Scenario {
    let mut s = Scenario::paper();
    for (k, v) in overrides {
        s.set(k, v).unwrap_or_else(|e| panic!("{k} = {v}: {e}"));
    }
    s.validate().unwrap();
    s
}

fn run(s: &Scenario, p: &Plan, controller: Controller, settle: f64, record: usize) -> Simulation {
    let opts = SimOptions {
        controller,
        settle,
        record_every: record,
        ..SimOptions::default()
    };
    simulate(s, p, &opts).unwrap()
}

fn bits(sim: &Simulation) -> (String, Vec<u64>) {
    (
        serde_json::to_string(&sim.metrics).unwrap(),
        sim.rows.iter().flatten().map(|v| v.to_bits()).collect(),
    )
}

#[test]
fn a_plant_equal_to_the_crane_reproduces_the_metrics_bit_for_bit() {
    let base = Scenario::paper();
    let same = with(&[
        ("plant.trolley_mass", "20"),
        ("plant.hook_mass", "5"),
        ("plant.payload_mass", "1"),
        ("plant.sling_length", "0.4"),
        ("plant.gravity", "9.8"),
        ("plant.gust_time_constant", "3"),
        ("plant.seed", "12345"),
    ]);
    assert_eq!(same.plant.crane(&same.crane), base.crane);
    for method in ["polynomial", "optimal"] {
        let mut b = base.clone();
        b.set("planner.method", method).unwrap();
        // Any optimal plan serves (the test is about the plant): the fixed hoist's is
        // planned in milliseconds.
        b.set("planner.optimal.hoist", "fixed").unwrap();
        let mut s = same.clone();
        s.set("planner.method", method).unwrap();
        let p = plan(&b).unwrap();
        for c in Controller::ALL {
            let want = bits(&run(&b, &p, c, 5.0, 7));
            assert_eq!(bits(&run(&s, &p, c, 5.0, 7)), want, "{method} {c:?}");
        }
    }
}

/// max |θ2| over t ≥ T* (on the 1 ms grid) of the plan driven kinematically into the
/// crane `p`, integrated independently of the simulator: the assembled mass matrix of
/// eqs (1)–(4) (rows 3–4 solved by LU), the plan's pointwise reference, RK4 at 0.25 ms.
fn residual_by_lu(plan: &Plan, p: &Params, settle: f64) -> f64 {
    let tt = plan.transport_time;
    let reference = |t: f64| {
        let r = plan.reference(t.min(tt));
        if t >= tt {
            ([r.x[0], 0.0, 0.0], [r.l1[0], 0.0, 0.0])
        } else {
            (r.x, r.l1)
        }
    };
    let f = |t: f64, th: [f64; 4]| -> [f64; 4] {
        let (x, l1) = reference(t);
        let q = [x[0], l1[0], th[0], th[1]];
        let qd = [x[1], l1[1], th[2], th[3]];
        let (m, b) = dynamics::mass_matrix_and_bias(p, &q, &qd);
        let blk = Matrix2::new(m[(2, 2)], m[(2, 3)], m[(3, 2)], m[(3, 3)]);
        let rhs = Vector2::new(
            b[2] - m[(2, 0)] * x[2] - m[(2, 1)] * l1[2],
            b[3] - m[(3, 0)] * x[2] - m[(3, 1)] * l1[2],
        );
        let a = blk.lu().solve(&rhs).unwrap();
        [th[2], th[3], a[0], a[1]]
    };
    let sub = 4;
    let h = 1e-3 / sub as f64;
    let steps = ((tt + settle) / 1e-3).ceil() as usize * sub;
    let mut z = [0.0f64; 4];
    let mut peak: f64 = 0.0;
    for n in 0..=steps {
        let t = n as f64 * h;
        if n % sub == 0 && t >= tt - 1e-12 {
            peak = peak.max(z[1].abs());
        }
        let add = |z: &[f64; 4], k: &[f64; 4], c: f64| std::array::from_fn(|i| z[i] + c * k[i]);
        let k1 = f(t, z);
        let k2 = f(t + h / 2.0, add(&z, &k1, h / 2.0));
        let k3 = f(t + h / 2.0, add(&z, &k2, h / 2.0));
        let k4 = f(t + h, add(&z, &k3, h));
        for i in 0..4 {
            z[i] += h / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i]);
        }
    }
    peak * DEG
}

#[test]
fn a_longer_sling_changes_the_residual_swing_by_the_independently_computed_amount() {
    // Hoist order 15: y2 is C7, so the prescribed l̈1 is continuous at the crossing and
    // both integrations converge at RK4's order (with the paper's order 7, l̈1 jumps
    // there and the residual is only good to about 5e-4 relative at 1 ms).
    let nominal = with(&[("planner.hoist_order", "15")]);
    let p = plan(&nominal).unwrap();
    let long = with(&[("planner.hoist_order", "15"), ("plant.sling_length", "0.5")]);
    let sim0 = run(&nominal, &p, Controller::Prescribed, 5.0, 0);
    let sim = run(&long, &p, Controller::Prescribed, 5.0, 0);
    let (r0, r) = (
        sim0.metrics.residual_payload_swing_deg,
        sim.metrics.residual_payload_swing_deg,
    );
    let plant = Params::from(&long.plant.crane(&long.crane));
    let check = residual_by_lu(&p, &plant, 5.0);
    let check0 = residual_by_lu(&p, &p.params, 5.0);
    println!(
        "residual θ2: nominal {r0:.9e}° (LU {check0:.9e}°), sling 0.5 m {r:.9e}° (LU {check:.9e}°)"
    );
    assert!(r > 10.0 * r0, "{r} vs nominal {r0}");
    assert!((r - check).abs() < 1e-6 * check, "{r} vs {check}");
    assert!((r0 - check0).abs() < 1e-6 * check0, "{r0} vs {check0}");
    assert_doc_says(
        "plant.md",
        &format!("payload swing from {r0:.2e}° to {r:.6e}°"),
    );
}

/// The state (θ1, θ2, θ̇1, θ̇2) in rad of a recorded row.
fn swing_state(row: &[f64; 24]) -> [f64; 4] {
    [row[6] / DEG, row[8] / DEG, row[7] / DEG, row[9] / DEG]
}

#[test]
fn swing_damping_decays_the_free_swing_energy_at_the_linear_rate() {
    // After T* trolley and rope rest (prescribed), so the swing is the free double
    // pendulum at l1 = depth − l2 with joint damping cs: M0 θ̈ + C θ̇ + K θ = 0 for small
    // angles, M0 = [[m12 l1², m2 l2 l1], [m2 l2 l1, m2 l2²]], K = diag(m12 g l1, m2 g l2),
    // C = cs [[2, −1], [−1, 1]]. Its energy ½ θ̇ᵀ M0 θ̇ + ½ θᵀ K θ along exp(A t) z0 is the
    // analytic decay; the simulator's nonlinear energy must follow it.
    let cs = 0.05;
    let s = with(&[
        ("plant.swing_damping", &cs.to_string()),
        ("plant.initial_payload_swing_deg", "1"),
    ]);
    let p = plan(&s).unwrap();
    let settle = 20.0;
    let sim = run(&s, &p, Controller::Prescribed, settle, 1);
    let tt = p.transport_time;
    let k0 = sim.rows.iter().position(|r| r[0] >= tt).unwrap();
    let pr = p.params;
    let l1 = sim.rows[k0][4];
    let (m12, ml) = (pr.m1 + pr.m2, pr.m2 * pr.l2);
    let m0 = Matrix2::new(m12 * l1 * l1, ml * l1, ml * l1, ml * pr.l2);
    let k = Matrix2::new(m12 * pr.g * l1, 0.0, 0.0, ml * pr.g);
    let c = Matrix2::new(2.0 * cs, -cs, -cs, cs);
    let mi = m0.try_inverse().unwrap();
    let (mk, mc) = (-(mi * k), -(mi * c));
    #[rustfmt::skip]
    let a = Matrix4::new(
        0.0, 0.0, 1.0, 0.0,
        0.0, 0.0, 0.0, 1.0,
        mk[(0, 0)], mk[(0, 1)], mc[(0, 0)], mc[(0, 1)],
        mk[(1, 0)], mk[(1, 1)], mc[(1, 0)], mc[(1, 1)],
    );
    let e_lin = |z: &Vector4<f64>| {
        let th = Vector2::new(z[0], z[1]);
        let w = Vector2::new(z[2], z[3]);
        0.5 * (w.dot(&(m0 * w)) + th.dot(&(k * th)))
    };
    let e_nl = |row: &[f64; 24]| {
        let z = swing_state(row);
        let q = [row[1], row[4], z[0], z[1]];
        let rest = dynamics::energy(&pr, &[row[1], row[4], 0.0, 0.0], &[0.0; 4]);
        dynamics::energy(&pr, &q, &[row[2], row[5], z[2], z[3]]) - rest
    };
    let z0 = Vector4::from(swing_state(&sim.rows[k0]));
    let (en0, el0) = (e_nl(&sim.rows[k0]), e_lin(&z0));
    let t0 = sim.rows[k0][0];
    let mut worst: f64 = 0.0;
    let mut last = 1.0;
    for row in sim.rows[k0..].iter().step_by(500) {
        let zl = (a * (row[0] - t0)).exp() * z0;
        let (rn, rl) = (e_nl(row) / en0, e_lin(&zl) / el0);
        worst = worst.max((rn - rl).abs());
        last = rn;
    }
    let slow = a
        .complex_eigenvalues()
        .iter()
        .map(|l| l.re)
        .fold(f64::NEG_INFINITY, f64::max);
    println!("energy ratio after {settle} s: {last:.4}; worst |nonlinear − linear| {worst:.2e}; slowest Re λ {slow:.3e} 1/s");
    assert!(last < 0.8, "the damping must remove energy: {last}");
    assert!(worst < 1e-5, "{worst}");
    assert_doc_says(
        "plant.md",
        &format!("exp(A t) z0 to {worst:.0e} of the initial energy. With cs = {cs} the energy falls to {last:.2} of"),
    );
    // Without damping the same free swing keeps its energy (the test sees the damping).
    let s0 = with(&[("plant.initial_payload_swing_deg", "1")]);
    let sim0 = run(&s0, &p, Controller::Prescribed, settle, 1);
    let (first, end) = (e_nl(&sim0.rows[k0]), e_nl(sim0.rows.last().unwrap()));
    assert!((end / first - 1.0).abs() < 1e-6, "{first} {end}");
}

#[test]
fn a_constant_wind_tilts_the_payload_without_reading_as_residual_swing() {
    // Static equilibrium under a horizontal force F on the payload: tan θ2 = F / (m2 g),
    // tan θ1 = F / ((m1 + m2) g). Starting there, the residual max |θ2| reads the tilt
    // while the amplitude about the window's mean reads only the oscillation left.
    let f: f64 = 0.2;
    let (th1, th2) = ((f / (6.0 * 9.8)).atan() * DEG, (f / 9.8).atan() * DEG);
    let s = with(&[
        ("plant.wind_force", &f.to_string()),
        ("plant.initial_hook_swing_deg", &th1.to_string()),
        ("plant.initial_payload_swing_deg", &th2.to_string()),
    ]);
    let p = plan(&s).unwrap();
    let sim = run(&s, &p, Controller::Prescribed, 5.0, 1);
    let m = &sim.metrics;
    // The amplitude recomputed from the recorded series.
    let window: Vec<&[f64; 24]> = sim
        .rows
        .iter()
        .filter(|r| r[0] >= p.transport_time - 1e-12)
        .collect();
    for (col, metric, max) in [
        (
            6,
            m.residual_hook_swing_amplitude_deg,
            m.residual_hook_swing_deg,
        ),
        (
            8,
            m.residual_payload_swing_amplitude_deg,
            m.residual_payload_swing_deg,
        ),
    ] {
        let mean = window.iter().map(|r| r[col]).sum::<f64>() / window.len() as f64;
        let amp = window
            .iter()
            .map(|r| (r[col] - mean).abs())
            .fold(0.0, f64::max);
        let peak = window.iter().map(|r| r[col].abs()).fold(0.0, f64::max);
        assert!((metric - amp).abs() < 1e-9, "{metric} vs {amp}");
        assert_eq!(max, peak);
        let tilt = if col == 6 { th1 } else { th2 };
        assert!(
            (mean - tilt).abs() < 0.02 * tilt,
            "mean {mean} vs tilt {tilt}"
        );
        println!(
            "θ{}: tilt {tilt:.4}°, window mean {mean:.4}°, max {max:.4}°, amplitude {metric:.4}°",
            col / 2 - 2
        );
    }
    assert!(m.residual_payload_swing_deg > 0.95 * th2);
    assert_doc_says(
        "plant.md",
        &format!(
            "A constant wind of {f} N, starting from the static tilt: the window's mean θ2 is the tilt atan(F / (m2 g)) = {th2:.3}° to within 2 %. The residual max |θ2| is {:.3}°, while the amplitude is {:.3}°.",
            m.residual_payload_swing_deg, m.residual_payload_swing_amplitude_deg
        ),
    );
    assert!(m.residual_payload_swing_amplitude_deg < 0.1 * th2);
    // Without wind the two metrics agree closely (the mean is near 0).
    let calm = run(&Scenario::paper(), &p, Controller::Prescribed, 5.0, 0).metrics;
    assert!(calm.residual_payload_swing_amplitude_deg <= 2.0 * calm.residual_payload_swing_deg);
    assert!(calm.residual_payload_swing_amplitude_deg >= 0.5 * calm.residual_payload_swing_deg);
}

#[test]
fn gusts_are_reproducible_by_seed_and_change_the_motion() {
    let p = plan(&Scenario::paper()).unwrap();
    let gusty = |seed: &str| {
        with(&[
            ("plant.wind_force", "0.5"),
            ("plant.gust_intensity", "0.5"),
            ("plant.gust_time_constant", "2"),
            ("plant.seed", seed),
        ])
    };
    for c in Controller::ALL {
        let a = bits(&run(&gusty("7"), &p, c, 5.0, 3));
        assert_eq!(a, bits(&run(&gusty("7"), &p, c, 5.0, 3)), "{c:?}");
        assert_ne!(a, bits(&run(&gusty("8"), &p, c, 5.0, 3)), "{c:?}");
        let ideal = bits(&run(&Scenario::paper(), &p, c, 5.0, 3));
        assert_ne!(a, ideal, "{c:?}");
    }
    // Without gusts the seed is not read.
    let calm = |seed: &str| with(&[("plant.seed", seed)]);
    let a = bits(&run(&calm("1"), &p, Controller::Pd, 5.0, 3));
    assert_eq!(a, bits(&run(&calm("2"), &p, Controller::Pd, 5.0, 3)));
    assert_eq!(
        a,
        bits(&run(&Scenario::paper(), &p, Controller::Pd, 5.0, 3))
    );
}

#[test]
fn drive_friction_and_wind_are_felt_by_the_force_driven_plant() {
    // Under pd a steady wind F on the payload pushes the whole crane: the trolley settles
    // where the position gain balances it, x − xd = F / kp1, and a damped trolley drive
    // needs more force to follow the plan.
    let p = plan(&Scenario::paper()).unwrap();
    let wind = with(&[("plant.wind_force", "2"), ("plant.swing_damping", "0.5")]);
    let opts = SimOptions {
        controller: Controller::Pd,
        settle: 120.0,
        record_every: 0,
        ..SimOptions::default()
    };
    let m = simulate(&wind, &p, &opts).unwrap().metrics;
    let want = 2.0 / wind.control.kp1;
    assert!(
        (m.final_trolley_error - want).abs() < 0.02 * want,
        "{} vs {want}",
        m.final_trolley_error
    );
    let ideal = run(&Scenario::paper(), &p, Controller::Pd, 5.0, 0).metrics;
    let damped = run(
        &with(&[("plant.trolley_damping", "20")]),
        &p,
        Controller::Pd,
        5.0,
        0,
    )
    .metrics;
    assert!(damped.max_trolley_force > ideal.max_trolley_force + 1.0);
    assert!(damped.max_trolley_tracking_error > ideal.max_trolley_tracking_error);
}

#[test]
fn bad_plant_values_are_refused_with_the_field_named() {
    let cases = [
        (
            "plant.trolley_damping",
            "-1",
            "plant.trolley_damping = -1: must be finite and >= 0",
        ),
        (
            "plant.hoist_damping",
            "-0.5",
            "plant.hoist_damping = -0.5: must be finite and >= 0",
        ),
        ("plant.swing_damping", "inf", ""),
        ("plant.wind_force", "nan", ""),
        (
            "plant.trolley_friction",
            "-5",
            "plant.trolley_friction = -5: must be finite and >= 0",
        ),
        ("plant.hoist_friction", "nan", ""),
        (
            "plant.gust_intensity",
            "-1",
            "plant.gust_intensity = -1: must be finite and >= 0",
        ),
        (
            "plant.gust_time_constant",
            "0",
            "plant.gust_time_constant = 0: must be finite and > 0",
        ),
        (
            "plant.sling_length",
            "0",
            "plant.sling_length = 0: must be finite and > 0",
        ),
        (
            "plant.payload_mass",
            "-2",
            "plant.payload_mass = -2: must be finite and > 0",
        ),
        (
            "plant.gravity",
            "0",
            "plant.gravity = 0: must be finite and > 0",
        ),
        (
            "plant.initial_payload_swing_deg",
            "90",
            "plant.initial_payload_swing_deg = 90: must be in (-90, 90)",
        ),
        (
            "plant.initial_hook_swing_deg",
            "-120",
            "plant.initial_hook_swing_deg = -120: must be in (-90, 90)",
        ),
        (
            "plant.seed",
            "1152921504606846976",
            "must be <= 9007199254740992",
        ),
    ];
    let p = plan(&Scenario::paper()).unwrap();
    for (path, value, want) in cases {
        let mut s = Scenario::paper();
        match s.set(path, value) {
            // Non-finite text is refused by the setter, naming the path.
            Err(e) => {
                let e = e.to_string();
                assert!(
                    want.is_empty() && e.contains(path) && e.contains("finite"),
                    "{e}"
                );
                // The same value stored directly is refused by validation.
                let mut s = Scenario::paper();
                s.set_number(path, value.parse().unwrap()).unwrap();
                let e = simulate(&s, &p, &SimOptions::default()).unwrap_err();
                assert!(matches!(e, Error::Invalid(_)));
                assert!(e.to_string().contains(&format!("{path} = ")), "{e}");
            }
            Ok(()) => {
                let e = simulate(&s, &p, &SimOptions::default()).unwrap_err();
                assert!(matches!(e, Error::Invalid(_)), "{e}");
                assert!(e.to_string().contains(want), "{path}: {e}");
            }
        }
    }
}

/// A viscous damping that puts a closed-loop pole beyond RK4's reach at the step (the
/// trolley's −cx / m = −5000 1/s at 1e5 N·s/m on the paper's crane) is
/// refused before the run, naming dt and the damping field, for every force-driven
/// controller of the double pendulum, as for the single pendulum; the quoted step runs
/// finite, and the paper's plant is not refused. (The run used to diverge at 0.016 s
/// with "gains too large for dt?".)
#[test]
fn a_step_unstable_through_the_damping_is_refused_naming_the_field() {
    let p = plan(&Scenario::paper()).unwrap();
    let bound_of = |e: &str| -> f64 {
        let rest = e
            .split("must be below ")
            .nth(1)
            .unwrap_or_else(|| panic!("{e}"));
        rest.split(' ').next().unwrap().parse().unwrap()
    };
    let opts = |controller, dt| SimOptions {
        controller,
        dt,
        record_every: 0,
        ..SimOptions::default()
    };
    for (field, value) in [
        ("plant.trolley_damping", "1e5"),
        ("plant.hoist_damping", "1e5"),
    ] {
        let s = with(&[(field, value)]);
        for c in [Controller::Pd, Controller::FlatnessPd, Controller::Lqr] {
            let e = simulate(&s, &p, &opts(c, 1e-3)).unwrap_err();
            assert!(matches!(e, Error::Invalid(_)), "{e}");
            let e = e.to_string();
            assert!(
                e.starts_with("invalid options: dt = 0.001: must be below")
                    && e.contains(&format!("set by {field} = 100000")),
                "{e}"
            );
            if field == "plant.trolley_damping" && c != Controller::Lqr {
                assert!(e.contains("pole -5000 1/s"), "{e}");
            }
            let ok = bound_of(&e);
            assert!(ok < 1e-3 && ok > 1e-5, "{e}");
            let m = simulate(&s, &p, &opts(c, 0.95 * ok)).unwrap().metrics;
            assert!(m.max_payload_swing_deg.is_finite(), "{m:?}");
        }
        // `prescribed` has no force loop.
        assert!(simulate(&s, &p, &opts(Controller::Prescribed, 1e-3)).is_ok());
    }
    for c in [Controller::Pd, Controller::FlatnessPd, Controller::Lqr] {
        assert!(simulate(&Scenario::paper(), &p, &opts(c, 1e-3)).is_ok());
    }
}

/// The paper's plan under `controller` on the paper's crane with Coulomb friction
/// `friction` N on the trolley, compensated or not; the default settle.
fn with_friction(friction: &str, compensate: &str, controller: Controller) -> Simulation {
    let s = with(&[
        ("plant.trolley_friction", friction),
        ("control.friction_compensation", compensate),
    ]);
    let p = plan(&Scenario::paper()).unwrap();
    let opts = SimOptions {
        controller,
        record_every: 0,
        ..SimOptions::default()
    };
    simulate(&s, &p, &opts).unwrap()
}

#[test]
fn trolley_friction_is_compensated_by_the_feedforward() {
    // Coulomb friction 5 N on the trolley (the smooth model, v_s = 1 cm/s): with the
    // friction feedforward `flatness_pd` ends within 1 mm of the target and keeps the
    // swing limits; without it the trolley lags the plan and ends short.
    let lim = Scenario::paper().limits;
    let on = with_friction("5", "true", Controller::FlatnessPd).metrics;
    let off = with_friction("5", "false", Controller::FlatnessPd).metrics;
    let ideal = with_friction("0", "false", Controller::FlatnessPd).metrics;
    for (name, m) in [("compensated", &on), ("ideal", &ideal)] {
        assert!(
            m.final_trolley_error < 1e-3,
            "{name}: {}",
            m.final_trolley_error
        );
        assert!(m.max_hook_swing_deg <= lim.hook_swing_deg, "{name}");
        assert!(m.max_payload_swing_deg <= lim.payload_swing_deg, "{name}");
        assert!(
            m.max_hook_swing_rate_deg <= lim.hook_swing_rate_deg,
            "{name}"
        );
        assert!(
            m.max_payload_swing_rate_deg <= lim.payload_swing_rate_deg,
            "{name}"
        );
    }
    println!(
        "final miss: compensated {:.3e} m, uncompensated {:.3e} m, no friction {:.3e} m; \
         tracking error {:.3e} / {:.3e} m; residual payload swing {:.4} / {:.4} deg; \
         max payload swing {:.4} / {:.4} deg",
        on.final_trolley_error,
        off.final_trolley_error,
        ideal.final_trolley_error,
        on.max_trolley_tracking_error,
        off.max_trolley_tracking_error,
        on.residual_payload_swing_deg,
        off.residual_payload_swing_deg,
        on.max_payload_swing_deg,
        off.max_payload_swing_deg,
    );
    assert!(off.final_trolley_error > 1e3 * on.final_trolley_error);
    assert!(off.final_trolley_error > 1e-3);
    assert!(off.max_trolley_tracking_error > 100.0 * on.max_trolley_tracking_error);
    assert!(off.residual_payload_swing_deg > 10.0 * on.residual_payload_swing_deg);
    assert!(off.max_payload_swing_deg > lim.payload_swing_deg);
    assert_doc_says(
        "plant.md",
        &format!(
            "The payload swings up to {:.2}° with it and {:.2}° without it, past the {}° limit.",
            on.max_payload_swing_deg, off.max_payload_swing_deg, lim.payload_swing_deg
        ),
    );
    assert_doc_says(
        "plant.md",
        &format!(
            "`flatness_pd` ends {:.1e} m from the target with the compensation and {:.1e} m \
             without it. The largest trolley tracking error is {:.1e} m with it and {:.1e} m \
             without it, and the residual payload swing is {:.4}° with it and {:.4}° without it.",
            on.final_trolley_error,
            off.final_trolley_error,
            on.max_trolley_tracking_error,
            off.max_trolley_tracking_error,
            on.residual_payload_swing_deg,
            off.residual_payload_swing_deg,
        ),
    );
    // lqr's feedforward is compensated the same way.
    let lqr_on = with_friction("5", "true", Controller::Lqr).metrics;
    let lqr_off = with_friction("5", "false", Controller::Lqr).metrics;
    assert!(lqr_on.max_trolley_tracking_error < lqr_off.max_trolley_tracking_error);
    assert!(
        lqr_on.final_trolley_error < 1e-3,
        "{}",
        lqr_on.final_trolley_error
    );
}

#[test]
fn friction_compensation_without_friction_or_feedforward_changes_nothing() {
    // Nothing to compensate: the bits of the ideal plant; `pd` and `prescribed` have no
    // feedforward and ignore the switch.
    let p = plan(&Scenario::paper()).unwrap();
    for c in Controller::ALL {
        let want = bits(&run(&Scenario::paper(), &p, c, 5.0, 7));
        let s = with(&[("control.friction_compensation", "true")]);
        assert_eq!(bits(&run(&s, &p, c, 5.0, 7)), want, "{c:?}");
    }
    for c in [Controller::Pd, Controller::Prescribed] {
        let on = with(&[
            ("plant.trolley_friction", "5"),
            ("control.friction_compensation", "true"),
        ]);
        let off = with(&[("plant.trolley_friction", "5")]);
        assert_eq!(
            bits(&run(&on, &p, c, 5.0, 7)),
            bits(&run(&off, &p, c, 5.0, 7)),
            "{c:?}"
        );
    }
}

#[test]
fn coulomb_friction_is_the_smooth_model_and_opposes_the_motion() {
    // Q0 and Q1 of the loads: −Fc tanh(v / v_s) on each drive, with v_s = 0.01 m/s.
    use dpcrane_core::model::{coulomb, FRICTION_VELOCITY};
    assert_eq!(FRICTION_VELOCITY, 0.01);
    let p = Params::from(&Scenario::paper().crane);
    let loads = dynamics::Loads {
        trolley_friction: 5.0,
        hoist_friction: 3.0,
        ..Default::default()
    };
    let q = [0.3, 2.1, 0.07, -0.12];
    for (xd, l1d) in [(0.2, -0.3), (-0.004, 0.01), (0.0, 0.0)] {
        let gq = loads.generalized_force(&p, &q, &[xd, l1d, 0.1, 0.4]);
        assert!(
            (gq[0] + 5.0 * (xd / 0.01f64).tanh()).abs() < 1e-14,
            "{gq:?}"
        );
        assert!(
            (gq[1] + 3.0 * (l1d / 0.01f64).tanh()).abs() < 1e-14,
            "{gq:?}"
        );
        assert_eq!([gq[2], gq[3]], [0.0, 0.0]);
        assert!(gq[0] * xd <= 0.0 && gq[1] * l1d <= 0.0);
    }
    // Near full speed the force is the Coulomb force; at 3 v_s within 0.5 %.
    assert!((coulomb(5.0, 0.5) - 5.0).abs() < 1e-12);
    assert!(coulomb(5.0, 0.03) > 0.995 * 5.0);
    assert_eq!(coulomb(0.0, 0.3).to_bits(), 0.0f64.to_bits());
}

#[test]
fn a_step_unstable_through_the_friction_is_refused_naming_it() {
    // Near rest the smooth friction is a viscous damping Fc / v_s: 1000 N is 1e5 N·s/m,
    // beyond RK4's reach at dt = 1 ms on the 20 kg trolley.
    let s = with(&[("plant.trolley_friction", "1000")]);
    let p = plan(&Scenario::paper()).unwrap();
    let opts = SimOptions {
        controller: Controller::FlatnessPd,
        ..SimOptions::default()
    };
    let e = simulate(&s, &p, &opts).unwrap_err().to_string();
    assert!(
        e.contains("set by plant.trolley_friction = 1000; lower dt, or the friction"),
        "{e}"
    );
}

#[test]
fn the_recorded_feedforward_includes_the_friction_compensation() {
    // fx_ff of the compensated run = the plan's fx_ff + Fc tanh(ẋ_r / v_s), row by row;
    // fl_ff is the plan's (no hoist friction).
    let col = |name: &str| {
        dpcrane_core::simulate::SERIES_COLUMNS
            .iter()
            .position(|c| *c == name)
            .unwrap()
    };
    let (fx_ff, fl_ff, xdot_r) = (col("fx_ff"), col("fl_ff"), col("xdot_r"));
    let p = plan(&Scenario::paper()).unwrap();
    let s = |on: &str| {
        with(&[
            ("plant.trolley_friction", "5"),
            ("control.friction_compensation", on),
        ])
    };
    let on = run(&s("true"), &p, Controller::FlatnessPd, 1.0, 50);
    let off = run(&s("false"), &p, Controller::FlatnessPd, 1.0, 50);
    assert_eq!(on.rows.len(), off.rows.len());
    let mut moving = 0;
    for (a, b) in on.rows.iter().zip(&off.rows) {
        let want = 5.0 * (a[xdot_r] / 0.01).tanh();
        assert!((a[fx_ff] - b[fx_ff] - want).abs() < 1e-12, "t = {}", a[0]);
        assert_eq!(a[fl_ff], b[fl_ff]);
        moving += usize::from(want.abs() > 4.9);
    }
    assert!(moving > on.rows.len() / 2, "{moving} of {}", on.rows.len());
}
