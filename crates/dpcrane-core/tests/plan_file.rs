//! Plan files: a plan written and read back is the same plan bit for
//! bit — the same profiles, the same file when written again, the same simulation — for
//! every kind of profile (polynomial X with a piecewise hoist, spline X with a piecewise
//! hoist, spline X with a spline hoist, the single pendulum); files of another version,
//! unknown keys and plans that do not fit their scenario are refused naming the key.

use dpcrane_core::plan_file::{from_json, to_json, FORMAT, VERSION};
use dpcrane_core::scenario::{CraneModel, HoistMode, Method};
use dpcrane_core::{plan, simulate, Controller, Error, Plan, Quantity, Scenario, SimOptions};

use common::two_boxes;

mod common;

fn optimal(mut s: Scenario, hoist: HoistMode) -> Scenario {
    s.planner.method = Method::Optimal;
    s.planner.optimal.hoist = hoist;
    s
}

/// The metrics of `plan` prescribed and under flatness_pd, as bits.
fn metric_bits(s: &Scenario, p: &Plan) -> Vec<u64> {
    let mut out = Vec::new();
    for controller in [Controller::Prescribed, Controller::FlatnessPd] {
        let opts = SimOptions {
            controller,
            ..Default::default()
        };
        let sim = simulate(s, p, &opts).unwrap();
        let json = serde_json::to_value(&sim.metrics).unwrap();
        for (_, v) in json.as_object().unwrap() {
            out.push(v.as_f64().map_or(u64::MAX, f64::to_bits));
        }
    }
    out
}

fn round_trip(name: &str, s: Scenario) {
    let p = plan(&s).unwrap();
    let text = to_json(&p, &s);
    let (q, s2) = from_json(&text).unwrap_or_else(|e| panic!("{name}: {e}"));
    assert_eq!(s2, s, "{name}: scenario");
    assert_eq!(q.profile, p.profile, "{name}: profiles");
    assert_eq!(
        q.transport_time.to_bits(),
        p.transport_time.to_bits(),
        "{name}"
    );
    assert_eq!(q.usage, p.usage, "{name}: usage");
    assert_eq!(to_json(&q, &s2), text, "{name}: the file written again");
    for t in [0.0, 0.37, 0.5 * p.transport_time, p.transport_time] {
        assert_eq!(q.reference(t), p.reference(t), "{name}: reference at {t}");
    }
    assert_eq!(
        metric_bits(&s2, &q),
        metric_bits(&s, &p),
        "{name}: simulation"
    );
}

#[test]
fn paper_polynomial_round_trips_bit_for_bit() {
    round_trip("paper polynomial", Scenario::paper());
}

#[test]
fn optimal_plans_round_trip_bit_for_bit() {
    // Spline X, spline hoist (the default co-optimizer) and spline X, piecewise hoist.
    round_trip(
        "paper optimal",
        optimal(Scenario::paper(), HoistMode::Optimized),
    );
    round_trip(
        "paper fixed hoist",
        optimal(Scenario::paper(), HoistMode::Fixed),
    );
}

#[test]
fn two_boxes_and_single_pendulum_round_trip() {
    round_trip("two boxes", two_boxes());
    let mut single = Scenario::paper();
    single.crane.model = CraneModel::Single;
    round_trip("single", single);
}

fn message(text: &str) -> String {
    match from_json(text) {
        Err(e @ Error::PlanFile(_)) => e.to_string(),
        Err(e) => panic!("expected a plan-file error, got {e}"),
        Ok(_) => panic!("accepted"),
    }
}

#[test]
fn foreign_files_are_refused_naming_the_key() {
    let s = Scenario::paper();
    let text = to_json(&plan(&s).unwrap(), &s);
    assert!(text.contains(&format!("\"format\": \"{FORMAT}\"")));
    let m = message(&text.replace("\"version\": 1", "\"version\": 2"));
    assert!(m.contains("version = 2: must be 1"), "{m}");
    assert_eq!(VERSION, 1);
    let m = message(&text.replace(FORMAT, "something-else"));
    assert!(m.contains("format = something-else"), "{m}");
    let m = message("{}");
    assert!(m.contains("format: missing"), "{m}");
    let m = message("not json");
    assert!(m.contains("not JSON"), "{m}");
    let m = message(&text.replace("\"transport_time\"", "\"transport_tim\""));
    assert!(m.contains("transport_tim"), "{m}");
    assert!(
        text.contains("\"k\": 7"),
        "the paper's order-15 smoothstep has k = 7"
    );
    let m = message(&text.replacen("\"k\": 7", "\"k\": 0", 1));
    assert!(m.contains("plan.x2.k = 0: must be in 1..=15"), "{m}");
    let plan_part = text.find("\"plan\": {").unwrap();
    let (head, tail) = text.split_at(plan_part);
    let m = message(&format!(
        "{head}{}",
        tail.replacen("\"polynomial\"", "\"fast\"", 1)
    ));
    assert!(m.contains("plan.method"), "{m}");
}

/// A key given twice is refused naming the key and where it is (serde_json's `Value`
/// would keep the last one silently), also when both give the same value.
#[test]
fn repeated_keys_are_refused_naming_the_key() {
    let s = Scenario::paper();
    let text = to_json(&plan(&s).unwrap(), &s);
    from_json(&text).unwrap();
    let root = text.replacen(
        &format!("\"format\": \"{FORMAT}\","),
        &format!("\"format\": \"{FORMAT}\", \"format\": \"{FORMAT}\","),
        1,
    );
    let m = message(&root);
    assert!(
        m.contains("duplicate field `format`") && !m.contains("not JSON"),
        "{m}"
    );
    assert_eq!(m.lines().count(), 1, "{m}");
    let at = text
        .find("\"hook_mass\": 5.0")
        .expect("the scenario's hook mass");
    let nested = format!("{}\"hook_mass\": 5.0, {}", &text[..at], &text[at..]);
    let m = message(&nested);
    assert!(
        m.contains("`scenario.crane`: duplicate field `hook_mass`"),
        "{m}"
    );
    let m = message(&format!("{text} {{}}"));
    assert!(m.contains("not JSON"), "{m}");
}

#[test]
fn a_plan_for_another_task_is_refused() {
    let s = Scenario::paper();
    let p = plan(&s).unwrap();
    let mut other = s.clone();
    other.task.target = 1.6;
    let m = message(&to_json(&p, &other));
    assert!(
        m.contains("x2 at τ = 1 is 1.5, but the scenario's task needs 1.6"),
        "{m}"
    );
    let mut deeper = s.clone();
    deeper.task.depth = 2.7;
    deeper.task.obstacle_top = Some(1.0);
    let m = message(&to_json(&p, &deeper));
    assert!(m.contains("y2 at τ = 0"), "{m}");
    // An invalid scenario is refused as any scenario is.
    let mut bad = s.clone();
    bad.crane.payload_mass = -1.0;
    match from_json(&to_json(&p, &bad)) {
        Err(Error::Invalid(v)) => assert!(v.iter().any(|x| x.field == "crane.payload_mass")),
        other => panic!("{other:?}"),
    }
}

/// Claims of a plan file that contradict its scenario or each other are refused (the
/// method, the duration, the crossing order).
#[test]
fn contradicting_claims_are_refused() {
    let s = Scenario::paper();
    let p = plan(&s).unwrap();
    let mut other = s.clone();
    other.planner.method = Method::Optimal;
    let m = message(&to_json(&p, &other));
    assert!(m.contains("plan.method = polynomial"), "{m}");
    let mut fixed = s.clone();
    fixed.planner.duration = Some(5.0);
    let m = message(&to_json(&p, &fixed));
    assert!(m.contains("planner.duration is 5"), "{m}");
    let mut q = p.clone();
    q.crossings[0].entry_time = q.crossings[0].exit_time + 1.0;
    let m = message(&to_json(&q, &s));
    assert!(m.contains("plan.crossings[0]"), "{m}");
}

/// Hostile pass 4, W5: the file's usage, limits, obstacle clearance and rope length are
/// checked again on load by the dense check the planner certifies with; an edited usage
/// (beyond 1e-9 relative), a plan that breaks a limit or passes through an obstacle of
/// its scenario, or a usage of a limit the scenario sets differently is refused, naming it.
#[test]
fn usage_limits_clearance_and_rope_length_are_checked_again_on_load() {
    let s = Scenario::paper();
    let p = plan(&s).unwrap();
    let u = p.usage.get(Quantity::TrolleyVelocity);
    // A usage edited by 1e-8 relative is refused; by 1e-10, within the tolerance, read.
    let mut q = p.clone();
    q.usage
        .set(Quantity::TrolleyVelocity, Some(u * (1.0 - 1e-8)));
    let m = message(&to_json(&q, &s));
    assert!(
        m.contains("plan.usage.trolley_velocity = ") && m.contains("the dense check finds"),
        "{m}"
    );
    q.usage
        .set(Quantity::TrolleyVelocity, Some(u * (1.0 - 1e-10)));
    assert!(from_json(&to_json(&q, &s)).is_ok());
    // The same profile run faster than T*: the usage is wrong and a limit is broken.
    let mut fast = p.clone();
    fast.transport_time *= 0.9;
    let m = message(&to_json(&fast, &s));
    assert!(
        m.contains("above the limit") && m.contains("plan breaks limits."),
        "{m}"
    );
    // A taller obstacle than the plan was made for: the payload passes through it.
    let mut taller = s.clone();
    taller.task.obstacle_top = Some(0.6);
    let m = message(&to_json(&p, &taller));
    assert!(m.contains("breaks the obstacle clearance"), "{m}");
    // A wall 2e-7 m taller: the payload is below the level it must keep by about that,
    // which the depths (9 digits) do not show; the message names the excess.
    let mut barely = s.clone();
    barely.task.obstacle_top = Some(s.task.obstacle_top.unwrap() - 2e-7);
    let m = message(&to_json(&p, &barely));
    let excess: f64 = m
        .split(" m below the ")
        .next()
        .and_then(|head| head.rsplit(", ").next())
        .and_then(|v| v.parse().ok())
        .unwrap_or_else(|| panic!("no excess in: {m}"));
    assert!(excess > 1e-7 && excess < 3e-7, "{excess}: {m}");
    let mut boxes = two_boxes();
    let b = plan(&boxes).unwrap();
    boxes.obstacles[1].top = 1.1;
    let m = message(&to_json(&b, &boxes));
    assert!(
        m.contains("over obstacle 2") && m.contains("obstacle clearance"),
        "{m}"
    );
    // A rope-length limit the plan was not checked for.
    let mut rope = s.clone();
    rope.limits.min_rope_length = Some(0.3);
    let m = message(&to_json(&p, &rope));
    assert!(m.contains("plan.usage.min_rope_length = null"), "{m}");
    // A co-optimized plan's edited usage is refused as well.
    let so = optimal(Scenario::paper(), HoistMode::Optimized);
    let mut o = plan(&so).unwrap();
    let ua = o.usage.get(Quantity::TrolleyAcceleration);
    o.usage.set(Quantity::TrolleyAcceleration, Some(ua * 0.99));
    let m = message(&to_json(&o, &so));
    assert!(m.contains("plan.usage.trolley_acceleration"), "{m}");
}

/// The summary fields of a plan file are its plan's: an edited active constraint,
/// obstacle time, crossing list or infeasible end is refused naming it.
#[test]
fn edited_summary_fields_are_refused() {
    let s = Scenario::paper();
    let p = plan(&s).unwrap();
    let mut q = p.clone();
    q.active_constraint = Quantity::HookSwing;
    assert!(message(&to_json(&q, &s)).contains("plan.active_constraint = hook_swing"));
    let mut q = p.clone();
    q.obstacle_time = Some(1.0);
    assert!(message(&to_json(&q, &s)).contains("plan.obstacle_time = 1 s"));
    let mut q = p.clone();
    q.crossings.clear();
    assert!(message(&to_json(&q, &s)).contains("plan.crossings: 0 crossings"));
    let mut q = p.clone();
    q.infeasible_below = q.transport_time + 1.0;
    assert!(message(&to_json(&q, &s)).contains("plan.infeasible_below = "));
    let mut q = p.clone();
    q.crossings[0].entry_time *= 0.5;
    assert!(message(&to_json(&q, &s)).contains("plan.crossings[0]"));
    // Untouched, it is read.
    assert!(from_json(&to_json(&p, &s)).is_ok());
}

/// A robust report (issue 29), on a scenario with `[planner.robust]`: the plan without
/// one and the same plan with a made-up one. The polynomial method's plan there is the
/// paper's, with the report of its verification (no design set).
fn robust_plans() -> (Scenario, Plan, Plan) {
    use dpcrane_core::plan::{RobustModel, RobustReport};
    let mut s = Scenario::paper();
    s.set("planner.robust.sling_length", "0.3,0.5").unwrap();
    s.set("planner.robust.payload_mass", "[0.5, 5]").unwrap();
    let verified = plan(&s).unwrap();
    assert_eq!(verified.robust.as_ref().map(|r| r.design_models), Some(0));
    let paper = plan(&Scenario::paper()).unwrap();
    assert_eq!(
        verified.transport_time.to_bits(),
        paper.transport_time.to_bits()
    );
    let nominal = Plan {
        robust: None,
        ..verified
    };
    let mut p = nominal.clone();
    p.robust = Some(RobustReport {
        residual_deg: 0.0481,
        worst: RobustModel {
            sling_length: 0.5,
            hook_mass: 5.0,
            payload_mass: 5.0,
        },
        design_models: 27,
        verification_models: 81,
        bound_deg: 0.0462,
    });
    (s, nominal, p)
}

/// Issue 29 item 4: the robust report's keys in the plan summary (`plan --format json`,
/// Python's `to_dict`) only with a report, its text line, and the plan file's `robust`
/// (only with a report) read back as written; a bad report is refused naming the key.
#[test]
fn a_robust_report_is_in_the_summary_the_text_and_the_plan_file() {
    let (s, nominal, p) = robust_plans();
    let keys = |p: &Plan| {
        let v = serde_json::to_value(p.summary()).unwrap();
        v.as_object().unwrap().keys().cloned().collect::<Vec<_>>()
    };
    let robust_keys = [
        "robust_bound_deg",
        "robust_design_models",
        "robust_residual_deg",
        "robust_verification_models",
        "robust_worst",
    ];
    assert!(keys(&nominal).iter().all(|k| !k.starts_with("robust")));
    let mut with: Vec<String> = keys(&p);
    with.retain(|k| !keys(&nominal).contains(k));
    assert_eq!(with, robust_keys);
    let v = serde_json::to_value(p.summary()).unwrap();
    assert_eq!(v["robust_residual_deg"], 0.0481);
    assert_eq!(v["robust_design_models"], 27);
    assert_eq!(v["robust_verification_models"], 81);
    assert_eq!(v["robust_bound_deg"], 0.0462);
    assert_eq!(
        v["robust_worst"],
        serde_json::json!({"sling_length": 0.5, "hook_mass": 5.0, "payload_mass": 5.0})
    );
    assert_eq!(
        p.robust.as_ref().unwrap().summary(),
        "worst residual 0.0481 deg over 81 models (sling 0.5 m, hook 5 kg, payload 5 kg); design set 27 models; bound 0.0462 deg"
    );
    let mut one = p.robust.clone().unwrap();
    (one.verification_models, one.design_models) = (1, 0);
    assert!(
        one.summary().contains("over 1 model (") && one.summary().contains("design set 0 models;"),
        "{}",
        one.summary()
    );

    let text = to_json(&p, &s);
    let file: serde_json::Value = serde_json::from_str(&text).unwrap();
    assert_eq!(file["plan"]["robust"]["design_models"], 27);
    let (q, s2) = from_json(&text).unwrap();
    assert_eq!((&q.robust, &s2), (&p.robust, &s));
    assert_eq!(to_json(&q, &s2), text);
    let plain = to_json(&nominal, &s);
    let file: serde_json::Value = serde_json::from_str(&plain).unwrap();
    assert!(file["plan"].get("robust").is_none(), "{plain}");
    assert_eq!(from_json(&plain).unwrap().0.robust, None);

    let edit = |from: &str, to: &str| {
        assert!(text.contains(from), "{from}");
        message(&text.replacen(from, to, 1))
    };
    let m = edit("\"residual_deg\": 0.0481", "\"residual_deg\": -1.0");
    assert!(
        m.contains("plan.robust.residual_deg = -1: must be finite and >= 0"),
        "{m}"
    );
    let m = edit("\"bound_deg\": 0.0462", "\"bound_deg\": -0.5");
    assert!(m.contains("plan.robust.bound_deg = -0.5"), "{m}");
    let m = edit("\"design_models\": 27", "\"design_model\": 27");
    assert!(m.contains("design_model"), "{m}");
    let m = edit(
        "\"verification_models\": 81",
        "\"verification_models\": -81",
    );
    assert!(m.contains("verification_models"), "{m}");
}
