//! `dpcrane simulate`: the metrics (JSON and table), the series CSV, every controller and
//! the `[plant]` section.

use std::fs;

use dpcrane_core::simulate::SERIES_COLUMNS;
use dpcrane_core::{Scenario, SimOptions};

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
