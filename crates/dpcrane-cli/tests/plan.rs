//! `dpcrane plan`: the report (JSON and table), the trajectory CSV, an infeasible plan,
//! the optimal method's hoist modes and `--duration` (also on `simulate` and `sweep`).

use std::fs;

use dpcrane_core::plan::SAMPLE_COLUMNS;
use dpcrane_core::Scenario;

mod common;
use common::*;

#[test]
fn plan_json_is_the_plan_report_and_the_hoist_physics() {
    let v = json(&ok(&["plan", "--format", "json"]));
    assert_eq!(
        keys(&v),
        set(&[
            "transport_time",
            "obstacle_time",
            "active_constraint",
            "usage",
            "feasibility_checks",
            "solves",
            "start_method",
            "method",
            "crossings",
            "infeasible_below",
            "hoist",
        ])
    );
    let core = dpcrane_core::plan(&Scenario::paper()).unwrap();
    assert_eq!(
        v["hoist"],
        serde_json::to_value(core.hoist_physics()).unwrap(),
        "the hoist physics of the core's plan"
    );
    let t = v["transport_time"].as_f64().unwrap();
    assert!((t - core.transport_time).abs() <= 1e-12 * t, "{t}");
    assert!(t > 8.0 && t < 11.0, "{t}");
    assert_eq!(v["method"], "polynomial");
    assert_eq!(v["solves"], 0);
    assert!(v["start_method"].is_null());
    assert_eq!(v["active_constraint"], core.active_constraint.name());
    let usage = v["usage"].as_object().unwrap();
    assert!(usage.contains_key("payload_swing") && usage.contains_key("trolley_velocity"));
    assert!(usage.values().all(|u| u.as_f64().unwrap() <= 1.0));
    assert_eq!(v["crossings"].as_array().unwrap().len(), 1);
    assert!(v["obstacle_time"].as_f64().unwrap() > 0.0);

    // --method and --set reach the core.
    let w = json(&ok(&[
        "plan",
        "--method",
        "polynomial",
        "--set",
        "crane.payload_mass=5",
        "--set",
        "limits.payload_swing_deg=1.5",
        "--format",
        "json",
    ]));
    let mut s = Scenario::paper();
    s.set("crane.payload_mass", "5").unwrap();
    s.set("limits.payload_swing_deg", "1.5").unwrap();
    let core = dpcrane_core::plan(&s).unwrap();
    let t = w["transport_time"].as_f64().unwrap();
    assert!((t - core.transport_time).abs() <= 1e-12 * t);
}

#[test]
fn plan_table_lists_every_usage_and_marks_the_active_constraint() {
    let text = ok(&["plan"]);
    let core = dpcrane_core::plan(&Scenario::paper()).unwrap();
    assert!(text.contains("transport time T*"), "{text}");
    assert!(
        text.contains(&format!("{:.6}", core.transport_time)),
        "{text}"
    );
    assert!(text.contains("obstacle time ts"), "{text}");
    for (k, _) in core.usage.iter() {
        let line = text
            .lines()
            .find(|l| l.trim_start().starts_with(&format!("{} ", k.name())))
            .unwrap_or_else(|| panic!("no usage line for {}: {text}", k.name()));
        assert_eq!(
            line.contains("<- active"),
            k == core.active_constraint,
            "{line}"
        );
    }
    assert_eq!(text.matches("<- active").count(), 1);
}

#[test]
fn plan_trajectory_csv_has_the_sample_columns_and_one_row_per_sample_time() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("traj.csv");
    ok(&["plan", "--trajectory", p(&f), "--sample-dt", "0.05"]);
    let text = fs::read_to_string(&f).unwrap();
    assert_eq!(text.lines().next().unwrap(), SAMPLE_COLUMNS.join(","));
    let (_, rows) = csv_rows(&f);
    let core = dpcrane_core::plan(&Scenario::paper()).unwrap();
    let times = core.sample_times(0.05).unwrap();
    assert_eq!(rows.len(), times.len());
    for (row, t) in rows.iter().zip(&times) {
        assert_eq!(row.len(), SAMPLE_COLUMNS.len());
        let vals: Vec<f64> = row.iter().map(|x| x.parse().unwrap()).collect();
        // Full round-trip precision.
        assert_eq!(vals, core.sample_row(*t).to_vec());
    }
    no_temp_files(dir.path());

    // The default step is 0.01 s.
    ok(&["plan", "--trajectory", p(&f), "--format", "json"]);
    let (_, rows) = csv_rows(&f);
    assert_eq!(rows.len(), core.sample_times(0.01).unwrap().len());
}

#[test]
fn infeasible_plan_exits_1() {
    let e = fails(&["plan", "--set", "search.upper=1"], 1);
    assert!(e.contains("infeasible"), "{e}");
    fails(&["plan", "--set", "search.upper=1", "--format", "json"], 1);
    fails(&["simulate", "--set", "search.upper=1"], 1);
}

#[test]
fn the_plan_table_prints_an_infeasible_bound_only_when_one_was_proven() {
    let searched = ok(&["plan"]);
    assert!(
        searched.contains("infeasible below     8.888"),
        "{searched}"
    );
    // A feasible search.lower is the plan, and nothing below it was checked.
    let lower = ok(&["plan", "--set", "search.lower=9"]);
    assert!(lower.contains("transport time T*    9.000000 s"), "{lower}");
    assert!(
        lower.contains("infeasible below     - (no shorter T was proven infeasible)"),
        "{lower}"
    );
}

/// `optimized` is the default hoist mode (the default's JSON is the explicit mode's), and
/// with hoist limits 1 m/s, 1 m/s² it plans shorter than `fixed`.
#[test]
fn optimal_hoist_optimized_is_the_default_and_plans_shorter_than_fixed() {
    let out = |mode: Option<&str>| -> String {
        let set = mode.map(|m| format!("planner.optimal.hoist={m}"));
        let mut args = vec![
            "plan",
            "--method",
            "optimal",
            "--set",
            "limits.hoist_velocity=1",
            "--set",
            "limits.hoist_acceleration=1",
            "--format",
            "json",
        ];
        if let Some(set) = &set {
            args.extend(["--set", set.as_str()]);
        }
        ok(&args)
    };
    let t = |json: &str| -> f64 {
        let v: serde_json::Value = serde_json::from_str(json).unwrap();
        v["transport_time"].as_f64().unwrap()
    };
    let optimized = out(Some("optimized"));
    assert_eq!(optimized, out(None));
    let (optimized, fixed) = (t(&optimized), t(&out(Some("fixed"))));
    assert!(optimized < fixed, "optimized {optimized} vs fixed {fixed}");
}

/// `--duration S` plans exactly that T on `plan`, `simulate` and `sweep`, as
/// `--set planner.duration=S` does (the flag wins over --set); the sweep's
/// `transport_time` column is the duration, and a duration that breaks a limit gives
/// the `infeasible` status with its usage in the message.
#[test]
fn duration_flag_plans_that_transport_time_on_plan_simulate_and_sweep() {
    let flag = ok(&["plan", "--duration", "10", "--format", "json"]);
    assert_eq!(
        flag,
        ok(&["plan", "--set", "planner.duration=10", "--format", "json"])
    );
    // The flag and a `--set` of the same field: refused naming both.
    let e = fails(
        &[
            "plan",
            "--set",
            "planner.duration=12",
            "--duration",
            "10",
            "--format",
            "json",
        ],
        2,
    );
    assert!(e.contains("--duration and --set planner.duration"), "{e}");
    let r = json(&flag);
    assert_eq!(r["transport_time"], 10.0);
    assert_eq!(r["bracket_contains_optimum"], false);
    let usage = r["usage"].as_object().unwrap();
    assert!(
        usage.values().all(|u| u.as_f64().unwrap() <= 1.0),
        "{usage:?}"
    );
    let searched = json(&ok(&["plan", "--format", "json"]));
    assert_ne!(searched["transport_time"], 10.0);
    assert!(keys(&searched).is_subset(&keys(&r)));

    // The flag's plumbing: the fixed hoist plans in milliseconds (the co-optimizer at a
    // duration is tested in the core, crates/dpcrane-core/tests/coopt.rs).
    let opt = json(&ok(&[
        "plan",
        "--method",
        "optimal",
        "--set",
        "planner.optimal.hoist=fixed",
        "--duration",
        "7.5",
        "--format",
        "json",
    ]));
    assert_eq!(opt["transport_time"], 7.5);
    assert_eq!(opt["method"], "optimal");

    // simulate: T is the duration; the simulated time is T + settle.
    let m = json(&ok(&[
        "simulate",
        "--duration",
        "10",
        "--settle",
        "2",
        "--format",
        "json",
    ]));
    assert_eq!(m["duration"], 12.0);
    let table = ok(&["simulate", "--duration", "10"]);
    assert!(table.contains("T* = 10.000000 s"), "{table}");

    // sweep: every ok row has T = the duration; too short a duration is infeasible.
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("d.csv");
    ok(&[
        "sweep",
        "--duration",
        "9.5",
        "--vary",
        "crane.payload_mass=0.5,1,2",
        "--out",
        p(&out),
    ]);
    let (header, rows) = csv_rows(&out);
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    assert_eq!(rows.len(), 3);
    for r in &rows {
        assert_eq!(r[col("status")], "ok", "{r:?}");
        assert_eq!(r[col("transport_time")].parse::<f64>().unwrap(), 9.5);
    }
    let out = dir.path().join("short.csv");
    ok(&[
        "sweep",
        "--duration",
        "5",
        "--vary",
        "crane.payload_mass=1",
        "--out",
        p(&out),
    ]);
    let (_, rows) = csv_rows(&out);
    assert_eq!(rows[0][col("status")], "infeasible");
    assert!(
        rows[0][col("error")].contains("planner.duration = 5 s breaks a limit"),
        "{:?}",
        rows[0]
    );
    // The duration itself can be swept.
    let out = dir.path().join("vary.csv");
    ok(&["sweep", "--vary", "planner.duration=8,10", "--out", p(&out)]);
    let (_, rows) = csv_rows(&out);
    let st: Vec<&str> = rows.iter().map(|r| r[col("status")].as_str()).collect();
    assert_eq!(st, ["infeasible", "ok"]);
    assert_eq!(rows[1][col("transport_time")], rows[1][0]);
}

#[test]
fn bad_or_infeasible_durations_are_refused_in_one_line() {
    for cmd in ["plan", "simulate"] {
        for v in ["0", "-1", "nan", "inf", "ten"] {
            let e = clap_error(&[cmd, "--duration", v]);
            assert!(e.contains("--duration"), "{e}");
        }
        let e = fails(&[cmd, "--set", "planner.duration=-2"], 2);
        assert!(
            e.contains("planner.duration = -2: must be finite and > 0"),
            "{e}"
        );
        // The one-line refusal (the optimal method with the fixed hoist: the
        // co-optimizer's refusal of a short duration is tested in the core).
        for method in ["polynomial", "optimal"] {
            let e = fails(
                &[
                    cmd,
                    "--method",
                    method,
                    "--set",
                    "planner.optimal.hoist=fixed",
                    "--duration",
                    "5",
                ],
                1,
            );
            assert!(
                e.starts_with("dpcrane: infeasible: planner.duration = 5 s breaks a limit: the largest usage is "),
                "{e}"
            );
        }
    }
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.csv");
    let e = clap_error(&[
        "sweep",
        "--duration",
        "0",
        "--vary",
        "crane.payload_mass=1",
        "--out",
        p(&out),
    ]);
    assert!(e.contains("--duration"), "{e}");
    // `scenario` has no --duration (it is a planning option).
    clap_error(&["scenario", "--duration", "5"]);
}

/// An optimal plan without hoist limits gets one stderr note naming the unset limits and
/// the rope's peak speed and acceleration (its `hoist` JSON figures), in both hoist modes
/// (the fixed hoist reaches 2.29 m/s on the paper scenario); the polynomial plan and an
/// optimal plan with both limits get none.
#[test]
fn an_optimal_plan_without_hoist_limits_notes_what_the_rope_does() {
    let fixed = [
        "--method",
        "optimal",
        "--set",
        "planner.optimal.hoist=fixed",
    ];
    let o = succeeds(&[&["plan", "--format", "json"], &fixed[..]].concat());
    let h = &json(&o.stdout)["hoist"];
    let (v, a) = (
        h["peak_hoist_velocity"].as_f64().unwrap(),
        h["peak_hoist_acceleration"].as_f64().unwrap(),
    );
    assert!(v > 2.0, "{v}");
    let note: Vec<&str> = o.stderr.lines().filter(|l| l.contains("note:")).collect();
    assert_eq!(note.len(), 1, "{}", o.stderr);
    assert!(
        note[0].contains(
            "planned without limits.hoist_velocity and limits.hoist_acceleration (unset)"
        ) && note[0].contains(&format!("up to {:.6} m/s", v))
            && note[0].contains(&format!("and {:.6} m/s^2", a)),
        "{}",
        note[0]
    );
    let one = succeeds(&[&["plan", "--set", "limits.hoist_velocity=1"], &fixed[..]].concat());
    assert!(
        one.stderr
            .contains("planned without limits.hoist_acceleration (unset)"),
        "{}",
        one.stderr
    );
    let both = succeeds(
        &[
            &[
                "plan",
                "--set",
                "limits.hoist_velocity=1",
                "--set",
                "limits.hoist_acceleration=1",
            ],
            &fixed[..],
        ]
        .concat(),
    );
    assert!(!both.stderr.contains("note:"), "{}", both.stderr);
    assert!(!succeeds(&["plan"]).stderr.contains("note:"));
}

/// Issue 29: with `[planner.robust]` the plan report has the `robust_` keys (the
/// polynomial method: its own plan verified over the ranges, design set 0) and the table
/// a `robust` line.
#[test]
fn a_robust_report_is_in_the_json_and_the_table() {
    let ranges = [
        "--set",
        "planner.robust.sling_length=0.3,0.5",
        "--set",
        "planner.robust.payload_mass=0.5,5",
        "--set",
        "planner.robust.verification_models=3",
    ];
    let v = json(&ok(&[&["plan", "--format", "json"][..], &ranges].concat()));
    let plain = json(&ok(&["plan", "--format", "json"]));
    assert_eq!(v["transport_time"], plain["transport_time"]);
    assert_eq!(v["robust_design_models"], 0);
    assert_eq!(v["robust_verification_models"], 9);
    assert_eq!(v["robust_bound_deg"], 0.05);
    let worst = &v["robust_worst"];
    assert_eq!(
        keys(worst),
        set(&["sling_length", "hook_mass", "payload_mass"])
    );
    // The residual is the simulator's at the worst model (an independent front end).
    let sim = json(&ok(&[
        "simulate",
        "--controller",
        "prescribed",
        "--settle",
        "10",
        "--format",
        "json",
        "--set",
        &format!("plant.sling_length={}", worst["sling_length"]),
        "--set",
        &format!("plant.payload_mass={}", worst["payload_mass"]),
    ]));
    let m = &sim;
    let direct = m["residual_hook_swing_amplitude_deg"]
        .as_f64()
        .unwrap()
        .max(m["residual_payload_swing_amplitude_deg"].as_f64().unwrap());
    let r = v["robust_residual_deg"].as_f64().unwrap();
    assert!((r - direct).abs() <= 1e-12 * r, "{r} vs {direct}");
    let table = ok(&[&["plan"][..], &ranges].concat());
    let line = table
        .lines()
        .find(|l| l.trim_start().starts_with("robust "))
        .unwrap_or_else(|| panic!("{table}"));
    assert!(
        line.contains("over 9 models") && line.contains("design set 0 models"),
        "{line}"
    );
}

/// Issue 29, hostile findings: a robust grid too large, a longest sling that does not fit
/// the obstacle (usage errors naming the field), and a robust duration below T* refused
/// with its usage as a nominal one is.
#[test]
fn robust_edges_are_refused_naming_the_field() {
    let e = usage(&[
        "plan",
        "--set",
        "planner.robust.sling_length=0.3,0.5",
        "--set",
        "planner.robust.payload_mass=0.5,5",
        "--set",
        "planner.robust.hook_mass=4,6",
        "--set",
        "planner.robust.models=33",
    ]);
    assert!(
        e.contains("planner.robust.models = 33: gives 35937 models over 3 ranges; at most 1089"),
        "{e}"
    );
    let e = usage(&["plan", "--set", "planner.robust.sling_length=0.2,1"]);
    assert!(
        e.contains("planner.robust.sling_length = [0.2, 1]: the longest sling must fit the task: with crane.sling_length = 1, task.obstacle_top = 0.8"),
        "{e}"
    );
    let e = fails(
        &[
            "plan",
            "--method",
            "optimal",
            "--set",
            "planner.optimal.hoist=fixed",
            "--set",
            "planner.robust.sling_length=0.3,0.5",
            "--set",
            "planner.robust.payload_mass=0.5,5",
            "--duration",
            "6.5",
        ],
        1,
    );
    assert!(
        e.contains("infeasible: planner.duration = 6.5 s breaks a limit"),
        "{e}"
    );
}

/// A box closer than `task.clearance` to the rope at rest (hanging straight down at the
/// start or the target) is refused with the scenario, naming the box's edge: no motion
/// keeps the rope clearance there (the fuzz test's box 1 nm from the start was planned,
/// then refused as a solver failure by the rope check).
#[test]
fn a_box_at_the_resting_rope_is_refused_naming_its_edge() {
    let dir = tempfile::tempdir().unwrap();
    for (left, right, field) in [
        ("1e-9", "0.7", "obstacles.0.left = 1e-9"),
        ("0.8", "1.49", "obstacles.0.right = 1.49"),
    ] {
        let f = dir.path().join("adjacent.toml");
        fs::write(
            &f,
            format!("[task]\nclearance = 0.02\npayload_half_height = 0.05\n[[obstacles]]\nleft = {left}\nright = {right}\ntop = 1.2\n"),
        )
        .unwrap();
        let e = fails(&["plan", "--scenario", p(&f)], 2);
        assert!(
            e.contains(field) && e.contains("must be at least task.clearance = 0.02"),
            "{e}"
        );
    }
    // 2 cm from the start is allowed (the rope at rest keeps exactly the clearance).
    let f = dir.path().join("near.toml");
    fs::write(
        &f,
        "[task]\nclearance = 0.02\npayload_half_height = 0.05\n[[obstacles]]\nleft = 0.03\nright = 0.7\ntop = 1.2\n",
    )
    .unwrap();
    ok(&["plan", "--scenario", p(&f)]);
}
