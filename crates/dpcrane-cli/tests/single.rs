//! `crane.model = single` through the `dpcrane` binary: plan, simulate and the refusals.

use dpcrane_core::scenario::CraneModel;
use dpcrane_core::{Controller, Scenario, SimOptions};
use serde_json::Value;

mod common;
use common::run;

fn single() -> Scenario {
    let mut s = Scenario::paper();
    s.crane.model = CraneModel::Single;
    s
}

#[test]
fn plan_and_simulate_a_single_pendulum() {
    let (code, out, err) =
        run(&["plan", "--set", "crane.model=single", "--format", "json"]).parts();
    assert_eq!(code, 0, "{err}");
    let v: Value = serde_json::from_str(&out).unwrap();
    let core = dpcrane_core::plan(&single()).unwrap();
    assert_eq!(v["transport_time"].as_f64().unwrap(), core.transport_time);
    let usage = v["usage"].as_object().unwrap();
    assert!(usage.contains_key("payload_swing") && usage.contains_key("trolley_velocity"));
    assert!(!usage.contains_key("hook_swing") && !usage.contains_key("hook_swing_rate"));

    let (code, out, err) = run(&[
        "simulate",
        "--set",
        "crane.model=single",
        "--controller",
        "prescribed",
        "--format",
        "json",
    ])
    .parts();
    assert_eq!(code, 0, "{err}");
    let m: Value = serde_json::from_str(&out).unwrap();
    let sim = dpcrane_core::simulate(
        &single(),
        &core,
        &SimOptions {
            controller: Controller::Prescribed,
            record_every: 0,
            ..Default::default()
        },
    )
    .unwrap();
    let r = m["residual_payload_swing_deg"].as_f64().unwrap();
    assert_eq!(r, sim.metrics.residual_payload_swing_deg);
    assert!(r < 0.02, "{r}");
    // The model is one of the fields the binary lists.
    let (code, out, err) = run(&["scenario", "--fields"]).parts();
    assert_eq!(code, 0, "{err}");
    assert!(out.lines().any(|l| l.trim() == "crane.model"), "{out}");
}

#[test]
fn refusals_are_one_line_naming_the_fields() {
    for (args, want) in [
        (
            vec!["plan", "--set", "crane.model=triple"],
            vec!["crane.model"],
        ),
        (
            vec!["plan", "--set", "crane.model=single", "--method", "optimal"],
            vec!["planner.method", "crane.model"],
        ),
    ] {
        let (code, out, err) = run(&args).parts();
        assert_eq!(code, 2, "{args:?}: {err}");
        assert!(out.is_empty());
        assert!(err.starts_with("dpcrane: "), "{err}");
        assert_eq!(err.trim_end().lines().count(), 1, "{err}");
        for w in want {
            assert!(err.contains(w), "{args:?}: {err}");
        }
    }
}
