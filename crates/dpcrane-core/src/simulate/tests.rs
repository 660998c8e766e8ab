//! Unit tests of the simulator: option messages, streamed rows and references, and the
//! fast step loop against a plainly checked one (metrics and errors, ideal and loaded).

use super::rk4::{axpy, diverged, divergence_reason};
use super::*;
use crate::dynamics;
use crate::error::Error;
use crate::model::double::Solver as Double;

#[test]
fn option_messages_are_short_for_extreme_numbers() {
    let plan = crate::plan(&Scenario::paper()).unwrap();
    let msg = |o: SimOptions| o.validate(&plan).unwrap_err().to_string();
    for (o, want) in [
        (
            SimOptions {
                dt: 1e-300,
                ..Default::default()
            },
            "gives about 1.39e301 steps",
        ),
        (
            SimOptions {
                dt: 5e-324,
                ..Default::default()
            },
            "gives more than 1e308 steps",
        ),
        (
            SimOptions {
                settle: 1e300,
                ..Default::default()
            },
            "gives about 1e303 steps",
        ),
        (
            SimOptions {
                duration: Some(1e300),
                ..Default::default()
            },
            "duration = 1e300: must be <= 1e5 s",
        ),
    ] {
        let e = msg(o);
        assert!(e.contains(want), "{e}");
        assert!(e.len() < 200, "{} chars: {e}", e.len());
    }
}

#[test]
fn a_controller_name_is_echoed_escaped_and_cut() {
    let name = "\x1b[2J".repeat(1000);
    let e = Controller::parse(&name).unwrap_err().to_string();
    assert!(!e.contains('\x1b'), "{e}");
    // The one echo of user text, which bounds the length.
    assert!(e.contains(&crate::scenario::echo(&name)), "{e}");
    assert!(e.contains("must be one of pd"), "{e}");
}

#[test]
fn streamed_rows_are_the_kept_rows_bit_for_bit() {
    let s = Scenario::paper();
    let plan = crate::plan(&s).unwrap();
    for (controller, record_every) in [
        (Controller::Pd, 1),
        (Controller::FlatnessPd, 2),
        (Controller::Prescribed, 3),
    ] {
        let opts = SimOptions {
            controller,
            record_every,
            ..SimOptions::default()
        };
        let kept = simulate(&s, &plan, &opts).unwrap();
        let mut got: Vec<[f64; 24]> = Vec::new();
        let mut batches = Vec::new();
        let mut sink = |rows: &[[f64; 24]]| {
            batches.push(rows.len());
            got.extend_from_slice(rows);
        };
        let streamed = simulate_streaming(&s, &plan, &opts, &mut sink).unwrap();
        assert!(streamed.rows.is_empty());
        assert!(kept.rows.len() > STREAM_ROWS, "the run must span batches");
        assert!(batches.iter().all(|&n| n > 0 && n <= STREAM_ROWS));
        let bits = |rows: &[[f64; 24]]| -> Vec<u64> {
            rows.iter().flatten().map(|v| v.to_bits()).collect()
        };
        assert_eq!(bits(&got), bits(&kept.rows), "{controller:?}");
        assert_eq!(
            serde_json::to_string(&streamed.metrics).unwrap(),
            serde_json::to_string(&kept.metrics).unwrap()
        );
    }
}

#[test]
fn streamed_references_are_the_reference_table() {
    for order in [7, 15] {
        let mut s = Scenario::paper();
        s.planner.hoist_order = order;
        let plan = crate::plan(&s).unwrap();
        for dt in [1e-3, 3.7e-3] {
            let steps = ((plan.transport_time + 1.0) / dt).ceil() as usize;
            let count = 2 * steps + 1;
            let table = plan.reference_table(0.5 * dt, count);
            for forces in [true, false] {
                let mut st = RefStream::new(&plan, 0.5 * dt, count, forces);
                let planned = st.hold_from.div_ceil(2).min(steps + 1);
                for n in 0..planned {
                    let i = st.at(2 * n);
                    for j in 0..3.min(count - 2 * n) {
                        let (mut got, mut want) = (st.buf.get(i + j), table[2 * n + j]);
                        if !forces {
                            // Not computed (batches) or computed (pointwise): unused.
                            (got.force, want.force) = ([0.0; 2], [0.0; 2]);
                        }
                        assert_eq!(got, want, "order {order} dt {dt} k {}", 2 * n + j);
                    }
                }
                assert!(table[st.hold_from..].iter().all(|r| r == st.lanes.hold()));
                assert!(table[..st.hold_from]
                    .iter()
                    .enumerate()
                    .all(|(k, _)| (k as f64 * 0.5 * dt) < plan.transport_time));
            }
        }
    }
}

/// The step loop read plainly: the whole reference table up front, every stage
/// checked as soon as it is made, in order (the simulator before the fast path).
fn simulate_checked<D: Drive<S>, const S: usize>(
    s: &Scenario,
    plan: &Plan,
    opts: &SimOptions,
) -> Result<Metrics> {
    let (p, loads, swing) = plant_of(s);
    let dt = opts.dt;
    let tt = plan.transport_time;
    let steps = (opts.duration.unwrap_or(tt + opts.settle) / dt).ceil() as usize;
    let refs = plan.reference_table(0.5 * dt, 2 * steps + 1);
    let mut z = D::M::initial(&refs[0], swing);
    let mut env = Env::<D::M, S>::new(&p, &Params::from(&s.crane), &s.control, loads);
    D::prepare(&mut env, plan, &s.control)?;
    let mut gusts = Gusts::new(
        s.plant.gust_intensity,
        s.plant.gust_time_constant,
        dt,
        s.plant.seed,
    );
    let mut acc = metrics::Accumulator::new(s, tt);
    for n in 0..=steps {
        let t = n as f64 * dt;
        let r = &refs[2 * n];
        if D::LOADED {
            env.loads.payload_force = s.plant.wind_force + gusts.value();
            gusts.advance();
        }
        let s1 = D::stage(&env, &z, r);
        if !D::admissible(&s1) {
            return Err(diverged(t, divergence_reason(&z)));
        }
        let (q, qd) = D::observed(&z, r);
        if !(q.iter().chain(&qd).chain(&s1.k).all(|v| v.is_finite())
            && s1.fx.is_finite()
            && s1.fl.is_finite())
        {
            return Err(diverged(t, "non-finite state"));
        }
        if q[1] <= 0.0 {
            return Err(diverged(t, "rope length l1 <= 0"));
        }
        let pos = dynamics::positions(&p, &q);
        let (xdd, l1dd) = (s1.k[S / 2], s1.k[S / 2 + 1]);
        acc.observe(
            t,
            &q,
            &qd,
            xdd,
            l1dd,
            s1.fx,
            s1.fl,
            [pos[0], pos[1]],
            pos[2],
            pos[3],
            r,
        );
        if n == steps {
            break;
        }
        let (rm, re) = (&refs[2 * n + 1], &refs[2 * n + 2]);
        let fail = || diverged(t, divergence_reason(&z));
        let s2 = D::stage(&env, &axpy(&z, 0.5 * dt, &s1.k), rm);
        if !D::admissible(&s2) {
            return Err(fail());
        }
        let s3 = D::stage(&env, &axpy(&z, 0.5 * dt, &s2.k), rm);
        if !D::admissible(&s3) {
            return Err(fail());
        }
        let s4 = D::stage(&env, &axpy(&z, dt, &s3.k), re);
        if !D::admissible(&s4) {
            return Err(fail());
        }
        for i in 0..S {
            let sum = 2.0f64.mul_add(s3.k[i], 2.0f64.mul_add(s2.k[i], s1.k[i]));
            z[i] = (dt / 6.0).mul_add(sum + s4.k[i], z[i]);
        }
        D::pin(&mut z, re);
    }
    Ok(acc.finish(plan))
}

#[test]
fn fast_path_gives_the_checked_loops_metrics_and_errors() {
    type Tweak = fn(&mut Scenario);
    let tweaks: [(&str, Tweak); 8] = [
        ("paper", |_| {}),
        ("kp2 = 1e9", |s| (s.control.kp2, s.control.kd2) = (1e9, 0.0)),
        ("kd2 = 1e6", |s| s.control.kd2 = 1e6),
        ("kp1 = 1e9", |s| s.control.kp1 = 1e9),
        ("kd1 = 1e5", |s| s.control.kd1 = 1e5),
        ("kp2 = 1e5", |s| (s.control.kp2, s.control.kd2) = (1e5, 0.0)),
        ("no hoist loop", |s| {
            (s.control.kp2, s.control.kd2) = (0.0, 0.0)
        }),
        ("saturated", |s| {
            s.control.max_trolley_force = Some(5.0);
            s.control.max_hoist_force = Some(70.0);
        }),
    ];
    let base = Scenario::paper();
    let plan = crate::plan(&base).unwrap();
    let mut diverged_runs = 0;
    for (name, tweak) in tweaks {
        let mut s = base.clone();
        tweak(&mut s);
        for ctl in Controller::ALL {
            for dt in [1e-3, 2.9e-3] {
                let opts = SimOptions {
                    controller: ctl,
                    dt,
                    record_every: 0,
                    ..SimOptions::default()
                };
                let what = format!("{name}, {ctl:?}, dt {dt}");
                diverged_runs += usize::from(fast_is_checked::<Double, 8>(&what, &s, &plan, &opts));
            }
        }
    }
    assert!(diverged_runs >= 8, "only {diverged_runs} runs diverged");
}

/// `s`, or, when its step is refused by the stability check (`dt` named), `s` with
/// force caps of 1e300 N that never bind and switch the check off: the run the
/// checked loop (which has no pre-check) makes.
fn unchecked_if_refused(s: &Scenario, plan: &Plan, opts: &SimOptions) -> Scenario {
    let mut s = s.clone();
    if let Err(Error::Invalid(v)) = simulate(&s, plan, opts) {
        if v.iter().any(|x| x.field == "dt") {
            s.control.max_trolley_force.get_or_insert(1e300);
            s.control.max_hoist_force.get_or_insert(1e300);
        }
    }
    s
}

#[test]
fn loaded_fast_path_gives_the_checked_loops_metrics_and_errors() {
    type Tweak = fn(&mut Scenario);
    let tweaks: [(&str, Tweak); 4] = [
        ("wind and gusts", |s| {
            s.plant.wind_force = 1.5;
            s.plant.gust_intensity = 0.5;
            s.plant.gust_time_constant = 0.7;
            s.plant.seed = 11;
        }),
        ("damping", |s| {
            s.plant.trolley_damping = 10.0;
            s.plant.hoist_damping = 30.0;
            s.plant.swing_damping = 0.2;
        }),
        ("other crane, tilted start", |s| {
            s.plant.sling_length = Some(0.55);
            s.plant.payload_mass = Some(3.0);
            s.plant.initial_payload_swing_deg = 2.0;
            s.plant.wind_force = -0.3;
        }),
        ("diverging", |s| {
            s.plant.wind_force = 1.0;
            s.control.kp1 = 1e9;
        }),
    ];
    let base = Scenario::paper();
    let plan = crate::plan(&base).unwrap();
    let mut diverged_runs = 0;
    for (name, tweak) in tweaks {
        let mut s = base.clone();
        tweak(&mut s);
        assert!(s.plant.loaded());
        for ctl in Controller::ALL {
            let opts = SimOptions {
                controller: ctl,
                record_every: 0,
                ..SimOptions::default()
            };
            let what = format!("{name}, {ctl:?}");
            diverged_runs += usize::from(fast_is_checked::<Double, 8>(&what, &s, &plan, &opts));
        }
    }
    assert!(diverged_runs >= 2, "only {diverged_runs} runs diverged");
}

/// The checked loop of `controller` on model `M`, on the loaded plant if `s` has loads.
fn checked_on<M: state::SimModel<S>, const S: usize>(
    s: &Scenario,
    plan: &Plan,
    opts: &SimOptions,
) -> Result<Metrics> {
    let loaded = s.plant.loaded();
    macro_rules! pick {
        ($d:ty) => {
            if loaded {
                simulate_checked::<Loaded<$d>, S>(s, plan, opts)
            } else {
                simulate_checked::<$d, S>(s, plan, opts)
            }
        };
    }
    match opts.controller {
        Controller::Pd => pick!(Forced<M, PdLaw>),
        Controller::FlatnessPd => pick!(Forced<M, FlatnessPdLaw>),
        Controller::Prescribed => pick!(Prescribed<M>),
        Controller::Lqr => pick!(lqr::Lqr<M>),
    }
}

/// Asserts that the fast loop on model `M` gives the checked loop's metrics or error
/// (`what` names the run in the message); whether the run diverged. A step the stability
/// check refuses runs behind force caps that never bind (they switch the check off), to
/// compare divergence.
fn fast_is_checked<M: state::SimModel<S>, const S: usize>(
    what: &str,
    s: &Scenario,
    plan: &Plan,
    opts: &SimOptions,
) -> bool {
    let s = &unchecked_if_refused(s, plan, opts);
    let fast = simulate(s, plan, opts).map(|sim| sim.metrics);
    let checked = checked_on::<M, S>(s, plan, opts);
    assert_eq!(fast, checked, "{what}");
    checked.is_err()
}

#[test]
fn single_pendulum_runs_its_own_six_states_as_the_checked_loop_does() {
    use crate::model::single::Solver as Single;
    type Tweak = fn(&mut Scenario);
    let tweaks: [(&str, Tweak); 5] = [
        ("single", |_| {}),
        ("wind and gusts", |s| {
            s.plant.wind_force = 0.8;
            s.plant.gust_intensity = 0.4;
            s.plant.seed = 5;
        }),
        ("damping, tilted start", |s| {
            s.plant.trolley_damping = 5.0;
            s.plant.swing_damping = 0.1;
            s.plant.initial_payload_swing_deg = 3.0;
        }),
        ("saturated", |s| {
            s.control.max_trolley_force = Some(4.0);
            s.control.max_hoist_force = Some(40.0);
        }),
        ("diverging", |s| s.control.kp1 = 1e9),
    ];
    let mut base = Scenario::paper();
    base.crane.model = crate::scenario::CraneModel::Single;
    let plan = crate::plan(&base).unwrap();
    let mut diverged_runs = 0;
    for (name, tweak) in tweaks {
        let mut s = base.clone();
        tweak(&mut s);
        for ctl in Controller::ALL {
            let opts = SimOptions {
                controller: ctl,
                record_every: 0,
                ..SimOptions::default()
            };
            let what = format!("{name}, {ctl:?}");
            diverged_runs += usize::from(fast_is_checked::<Single, 6>(&what, &s, &plan, &opts));
        }
    }
    assert!(diverged_runs >= 1, "only {diverged_runs} runs diverged");
    // The observation map: the hook columns of the series are the payload's, bit for bit.
    let sim = simulate(&base, &plan, &SimOptions::default()).unwrap();
    let col = |n: &str| sim.column(n).unwrap();
    assert!(col("theta2_deg").iter().any(|v| v.abs() > 0.1));
    assert_eq!(col("theta1_deg"), col("theta2_deg"));
    assert_eq!(col("theta1dot_deg"), col("theta2dot_deg"));
}
