//! `dpcrane simulate`: the metrics (JSON and table), the series CSV, every controller and
//! the `[plant]` section.

use std::fs;

use dpcrane_core::simulate::{MetricKind, METRICS, SERIES_COLUMNS};
use dpcrane_core::{Controller, Scenario, SimOptions};
use serde_json::Value;

mod common;
use common::*;

#[test]
fn simulate_json_keys_are_the_metric_names_and_output_is_the_series() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("series.csv");
    let v = json(&ok(&[
        "simulate",
        "--dt",
        "0.01",
        "--settle",
        "1",
        "--format",
        "json",
        "--output",
        p(&f),
    ]));
    assert_eq!(
        keys(&v),
        set(&[
            "final_trolley_error",
            "max_trolley_tracking_error",
            "max_rope_tracking_error",
            "max_hook_swing_deg",
            "max_payload_swing_deg",
            "max_hook_swing_rate_deg",
            "max_payload_swing_rate_deg",
            "residual_hook_swing_deg",
            "residual_payload_swing_deg",
            "residual_hook_swing_amplitude_deg",
            "residual_payload_swing_amplitude_deg",
            "max_trolley_velocity",
            "max_trolley_acceleration",
            "max_trolley_force",
            "max_hoist_force",
            "max_hoist_velocity",
            "max_hoist_acceleration",
            "min_rope_length",
            "min_obstacle_clearance",
            "obstacle_clearance",
            "duration",
            "max_trolley_jerk",
            "max_hoist_jerk",
            "min_rope_clearance",
            "min_hook_clearance",
        ])
    );
    let s = Scenario::paper();
    let plan = dpcrane_core::plan(&s).unwrap();
    let sim = dpcrane_core::simulate(
        &s,
        &plan,
        &SimOptions {
            dt: 0.01,
            settle: 1.0,
            ..Default::default()
        },
    )
    .unwrap();
    let d = v["duration"].as_f64().unwrap();
    assert!((d - sim.metrics.duration).abs() < 1e-9);

    let text = fs::read_to_string(&f).unwrap();
    assert_eq!(text.lines().next().unwrap(), SERIES_COLUMNS.join(","));
    let (_, rows) = csv_rows(&f);
    assert_eq!(rows.len(), sim.rows.len());
    let last: Vec<f64> = rows
        .last()
        .unwrap()
        .iter()
        .map(|x| x.parse().unwrap())
        .collect();
    assert_eq!(last, sim.rows.last().unwrap().to_vec());
    no_temp_files(dir.path());
}

#[test]
fn simulate_table_runs_every_controller() {
    for c in ["pd", "flatness_pd", "prescribed"] {
        let text = ok(&[
            "simulate",
            "--controller",
            c,
            "--dt",
            "0.01",
            "--settle",
            "1",
        ]);
        assert!(text.contains(&format!("controller {c}")), "{text}");
        assert!(text.contains("max_payload_swing_deg"), "{text}");
        assert!(text.contains("residual_payload_swing_deg"), "{text}");
    }
    clap_error(&["simulate", "--controller", "bang_bang"]);
    clap_error(&["simulate", "--dt", "0"]);
}

#[test]
fn the_plant_is_set_varied_and_refused_by_its_field_paths() {
    let e = fails(&["simulate", "--set", "plant.swing_damping=-0.1"], 2);
    assert!(
        e.contains("plant.swing_damping = -0.1: must be finite and >= 0"),
        "{e}"
    );
    let e = fails(&["simulate", "--set", "plant.wind_force=inf"], 2);
    assert!(
        e.contains("plant.wind_force") && e.contains("finite"),
        "{e}"
    );
    let e = fails(&["simulate", "--set", "plant.gust_time_constant=0"], 2);
    assert!(e.contains("plant.gust_time_constant = 0"), "{e}");
    // A plant value changes the simulation, not the plan.
    let residual = |args: &[&str]| {
        let mut a = vec!["simulate", "--controller", "prescribed", "--format", "json"];
        a.extend_from_slice(args);
        json(&ok(&a))["residual_payload_swing_deg"]
            .as_f64()
            .unwrap()
    };
    let nominal = residual(&[]);
    let long = residual(&["--set", "plant.sling_length=0.5"]);
    assert!(long > nominal, "{long} vs {nominal}");
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("wind.csv");
    ok(&[
        "sweep",
        "--vary",
        "plant.wind_force=0,1",
        "--simulate",
        "--controller",
        "pd",
        "--out",
        p(&f),
    ]);
    let (header, rows) = csv_rows(&f);
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let (t, amp) = (
        col("transport_time"),
        col("residual_payload_swing_amplitude_deg"),
    );
    assert_eq!(col("residual_payload_swing_deg") + 2, amp);
    assert_eq!(rows.len(), 2);
    assert_eq!(rows[0][t], rows[1][t]);
    assert_ne!(rows[0][amp], rows[1][amp]);
}

// The table: every metric with its unit, and a mark on each metric that breaks its limit
// (driven by the core's metric table, `dpcrane_core::simulate::METRICS`).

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

#[test]
fn drive_friction_is_set_compensated_and_refused_by_its_field_paths() {
    // A negative or non-finite friction is one line naming the field, exit 2, from
    // `--set` and from a file.
    let e = fails(&["simulate", "--set", "plant.trolley_friction=-5"], 2);
    assert!(
        e.contains("plant.trolley_friction = -5: must be finite and >= 0"),
        "{e}"
    );
    let e = fails(&["simulate", "--set", "plant.hoist_friction=nan"], 2);
    assert!(
        e.contains("plant.hoist_friction") && e.contains("finite"),
        "{e}"
    );
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("friction.toml");
    fs::write(&f, "[plant]\ntrolley_friction = nan\n").unwrap();
    let e = fails(&["simulate", "--scenario", p(&f)], 2);
    assert!(e.contains("plant.trolley_friction"), "{e}");
    let e = fails(&["simulate", "--set", "control.friction_compensation=2"], 2);
    assert!(e.contains("control.friction_compensation"), "{e}");
    // A boolean's rule is true or false (not "a number").
    for bad in ["yes", "TRUE", "\"true\""] {
        let e = fails(
            &[
                "simulate",
                "--set",
                &format!("control.friction_compensation={bad}"),
            ],
            2,
        );
        assert!(
            e.contains("control.friction_compensation") && e.contains("must be true or false"),
            "{e}"
        );
    }
    // Under a force saturation the friction's stiff slope at rest is still RK4's pole:
    // refused naming the friction, not run to a wrong answer (3000 N under 1e4 N moved
    // the trolley 30 times faster than the friction allows at dt = 1 ms).
    for (controller, sat) in [
        ("pd", "control.max_trolley_force=1e4"),
        ("lqr", "control.max_hoist_force=1e6"),
    ] {
        let e = fails(
            &[
                "simulate",
                "--controller",
                controller,
                "--set",
                "plant.trolley_friction=3000",
                "--set",
                sat,
            ],
            2,
        );
        assert!(e.contains("plant.trolley_friction = 3000"), "{e}");
    }
    // With 5 N on the trolley, the compensation brings flatness_pd to the target.
    let miss = |compensate: &str| {
        json(&ok(&[
            "simulate",
            "--controller",
            "flatness_pd",
            "--set",
            "plant.trolley_friction=5",
            "--set",
            &format!("control.friction_compensation={compensate}"),
            "--format",
            "json",
        ]))["final_trolley_error"]
            .as_f64()
            .unwrap()
    };
    let (on, off) = (miss("true"), miss("false"));
    assert!(on < 1e-3 && off > 1e-3, "{on} vs {off}");
}
