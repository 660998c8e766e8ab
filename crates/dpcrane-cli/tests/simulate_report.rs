//! `dpcrane simulate`'s table: every metric with its unit, and a mark on each metric that
//! breaks its limit (driven by the core's metric table, `dpcrane_core::simulate::METRICS`).

use assert_cmd::Command;
use dpcrane_core::simulate::{MetricKind, METRICS};
use dpcrane_core::{Controller, Scenario, SimOptions};
use serde_json::Value;

/// Runs `dpcrane` with `args` and returns its stdout (exit code 0, no panic).
fn ok(args: &[&str]) -> String {
    let o = Command::cargo_bin("dpcrane")
        .expect("the dpcrane binary is built")
        .args(args)
        .output()
        .expect("dpcrane runs");
    let err = String::from_utf8(o.stderr).unwrap();
    assert!(
        o.status.success() && !err.contains("panicked"),
        "{args:?}: {err}"
    );
    String::from_utf8(o.stdout).unwrap()
}

/// The table's line of metric `name`.
fn line<'a>(table: &'a str, name: &str) -> &'a str {
    table
        .lines()
        .find(|l| l.split_whitespace().next() == Some(name))
        .unwrap_or_else(|| panic!("no line {name} in\n{table}"))
}

/// The names of the marked lines, in table order.
fn marked(table: &str) -> Vec<String> {
    table
        .lines()
        .filter(|l| l.contains(" limit "))
        .map(|l| l.split_whitespace().next().unwrap().to_string())
        .collect()
}

/// The metrics of `controller` on the paper's scenario with `limits` (dotted `--set`
/// assignments) as the core computes them, and their broken limits' names.
fn core_broken(controller: Controller, limits: &[(&str, f64)]) -> Vec<String> {
    let mut s = Scenario::paper();
    for (field, v) in limits {
        s.set_number(field, *v).unwrap();
    }
    let p = dpcrane_core::plan(&s).unwrap();
    let opts = SimOptions {
        controller,
        record_every: 0,
        ..Default::default()
    };
    let m = dpcrane_core::simulate(&s, &p, &opts).unwrap().metrics;
    m.broken_limits(&s)
        .iter()
        .map(|b| b.metric.name.to_string())
        .collect()
}

#[test]
fn the_pd_run_marks_its_payload_swing_over_the_2_degree_limit() {
    let table = ok(&["simulate"]);
    // The paper's pd run: 2.078° payload swing against the 2° limit.
    let swing = line(&table, "max_payload_swing_deg");
    assert!(
        swing.contains("2.077920 deg")
            && swing.contains("> limit 2 deg (limits.payload_swing_deg)"),
        "{swing}"
    );
    // Exactly the metrics the core finds over their limits are marked, and the marks
    // print each limit from the scenario.
    let want = core_broken(Controller::Pd, &[]);
    assert!(
        want.contains(&"max_payload_swing_deg".to_string()),
        "{want:?}"
    );
    assert_eq!(marked(&table), want, "{table}");
    assert!(
        line(&table, "max_trolley_velocity").ends_with("> limit 0.5 m/s (limits.trolley_velocity)")
    );
    // A limit the scenario does not set marks nothing; set below the run's peak, it does.
    assert!(!line(&table, "max_hoist_velocity").contains("limit"));
    let table = ok(&["simulate", "--set", "limits.hoist_velocity=0.5"]);
    let hoist = line(&table, "max_hoist_velocity");
    assert!(
        hoist.ends_with("m/s       > limit 0.5 m/s (limits.hoist_velocity)"),
        "{hoist}"
    );
    assert_eq!(
        marked(&table),
        core_broken(Controller::Pd, &[("limits.hoist_velocity", 0.5)])
    );
}

#[test]
fn every_metric_prints_its_unit_and_a_run_within_limits_marks_none() {
    let table = ok(&["simulate", "--controller", "prescribed"]);
    assert!(core_broken(Controller::Prescribed, &[]).is_empty());
    assert_eq!(marked(&table), Vec::<String>::new(), "{table}");
    for row in METRICS.iter().filter(|r| r.kind == MetricKind::Scalar) {
        if row.name == "duration" {
            // In the heading.
            assert!(table.lines().next().unwrap().contains(" s)"));
            continue;
        }
        let l = line(&table, row.name);
        assert!(l.ends_with(&format!(" {}", row.unit)), "{l}");
    }
    assert!(line(&table, "max_payload_swing_rate_deg").ends_with(" deg/s"));
    assert!(line(&table, "max_trolley_jerk").ends_with(" m/s³"));
}

#[test]
fn a_single_pendulum_has_no_hook_limit_to_break() {
    // Its hook columns repeat the payload's; the hook limits do not apply.
    let table = ok(&[
        "simulate",
        "--set",
        "crane.model=single",
        "--set",
        "limits.hook_swing_deg=0.1",
        "--set",
        "limits.hook_swing_rate_deg=0.1",
    ]);
    assert!(
        !line(&table, "max_hook_swing_deg").contains("limit"),
        "{table}"
    );
    assert!(
        !line(&table, "max_hook_swing_rate_deg").contains("limit"),
        "{table}"
    );
    assert!(
        line(&table, "max_payload_swing_deg").contains("> limit 2 deg"),
        "{table}"
    );
}

#[test]
fn the_json_keys_are_the_metric_table_in_order_and_gain_no_marks() {
    let text = ok(&["simulate", "--format", "json"]);
    let v: Value = serde_json::from_str(&text).unwrap();
    assert_eq!(v.as_object().unwrap().len(), METRICS.len());
    let at: Vec<usize> = METRICS
        .iter()
        .map(|r| text.find(&format!("\n  \"{}\": ", r.name)).unwrap())
        .collect();
    assert!(at.windows(2).all(|w| w[0] < w[1]), "{text}");
    assert!(v["max_payload_swing_deg"].as_f64().unwrap() > 2.0);
    assert!(!text.contains("limit"));
}
