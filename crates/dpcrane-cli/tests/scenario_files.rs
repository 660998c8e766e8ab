//! Partial scenario files on the command line: a file gives only what differs from the
//! paper's scenario or from its `base`; `dpcrane scenario --resolved` prints the result;
//! the template comments every unset optional field; `plan` reports what the hoist does.

use std::fs;

use assert_cmd::Command;
use dpcrane_core::Scenario;

struct Out {
    code: i32,
    stdout: String,
    stderr: String,
}

fn run(args: &[&str]) -> Out {
    let o = Command::cargo_bin("dpcrane")
        .expect("the dpcrane binary is built")
        .args(args)
        .output()
        .expect("dpcrane runs");
    let out = Out {
        code: o.status.code().expect("exited normally"),
        stdout: String::from_utf8(o.stdout).expect("utf-8 stdout"),
        stderr: String::from_utf8(o.stderr).expect("utf-8 stderr"),
    };
    assert!(!out.stderr.contains("panicked"), "{args:?}: {}", out.stderr);
    out
}

fn ok(args: &[&str]) -> Out {
    let o = run(args);
    assert_eq!(o.code, 0, "{args:?} failed: {}", o.stderr);
    o
}

#[test]
fn a_three_line_file_plans_and_resolves_to_the_full_scenario() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("far.toml");
    fs::write(&f, "# a longer move\n[task]\ntarget = 3.0\n").unwrap();
    let f = f.to_str().unwrap();
    let p = ok(&["plan", "--scenario", f, "--format", "json"]);
    let j: serde_json::Value = serde_json::from_str(&p.stdout).unwrap();
    assert!(j["transport_time"].as_f64().unwrap() > 0.0, "{j}");
    assert!(j["obstacle_time"].is_null(), "no paper wall: {j}");
    let r = ok(&["scenario", "--resolved", "--scenario", f]);
    let s = Scenario::from_toml_str(&r.stdout).unwrap();
    let mut want = Scenario::paper();
    want.task.target = 3.0;
    want.task.obstacle_position = None;
    want.task.obstacle_top = None;
    assert_eq!(s, want);
    assert!(!r.stdout.contains("# hoist_velocity"), "{}", r.stdout);
    // Every field is written: the resolved text reads back without a base.
    assert!(r.stdout.contains("trolley_mass = 20.0"), "{}", r.stdout);
}

#[test]
fn a_base_file_resolves_relative_to_the_file_and_bad_bases_exit_2() {
    let dir = tempfile::tempdir().unwrap();
    fs::create_dir(dir.path().join("moves")).unwrap();
    fs::write(
        dir.path().join("crane.toml"),
        "[crane]\npayload_mass = 2.0\n",
    )
    .unwrap();
    let heavy = dir.path().join("moves").join("heavy.toml");
    fs::write(
        &heavy,
        "base = \"../crane.toml\"\n[limits]\nhoist_velocity = 1.0\n",
    )
    .unwrap();
    let r = ok(&[
        "scenario",
        "--resolved",
        "--format",
        "json",
        "--scenario",
        heavy.to_str().unwrap(),
    ]);
    let s = Scenario::from_json_str(&r.stdout).unwrap();
    assert_eq!(s.crane.payload_mass, 2.0);
    assert_eq!(s.limits.hoist_velocity, Some(1.0));
    assert_eq!(s.task, Scenario::paper().task);
    let lost = dir.path().join("lost.toml");
    fs::write(&lost, "base = \"nowhere.toml\"\n").unwrap();
    let o = run(&["plan", "--scenario", lost.to_str().unwrap()]);
    assert_eq!(o.code, 2, "{}", o.stderr);
    assert!(
        o.stderr.contains("`base = \"nowhere.toml\"`: cannot read")
            && o.stderr.lines().count() == 1,
        "{}",
        o.stderr
    );
}

#[test]
fn the_template_comments_each_unset_optional_field_and_reads_back() {
    let t = ok(&["scenario"]).stdout;
    assert!(t.contains("\n# hoist_velocity = 1.0  # m/s: "), "{t}");
    assert!(t.contains("\n# max_trolley_force = 100.0  # N: "), "{t}");
    assert_eq!(Scenario::from_toml_str(&t).unwrap(), Scenario::paper());
    let r = ok(&["scenario", "--resolved"]).stdout;
    assert_eq!(Scenario::from_toml_str(&r).unwrap(), Scenario::paper());
    assert!(!r.contains("# hoist_velocity"), "{r}");
}

#[test]
fn plan_reports_the_hoist_and_notes_an_unlimited_optimal_hoist() {
    let p = ok(&["plan", "--format", "json"]);
    let j: serde_json::Value = serde_json::from_str(&p.stdout).unwrap();
    for k in [
        "peak_hoist_velocity",
        "peak_hoist_acceleration",
        "min_rope_tension",
    ] {
        assert!(j["hoist"][k].as_f64().unwrap().is_finite(), "{k}: {j}");
    }
    // The paper's polynomial plan hoists, and the rope carries the load throughout.
    assert!(j["hoist"]["peak_hoist_velocity"].as_f64().unwrap() > 0.1);
    assert!(j["hoist"]["min_rope_tension"].as_f64().unwrap() > 0.0);
    assert!(!p.stderr.contains("note"), "{}", p.stderr);
    let t = ok(&["plan"]).stdout;
    assert!(
        t.contains("peak rope speed") && t.contains("least rope tension"),
        "{t}"
    );
    // The fixed hoist is the polynomial's hoist profile: no note either.
    let fixed = ok(&[
        "plan",
        "--method",
        "optimal",
        "--set",
        "planner.optimal.hoist=fixed",
    ]);
    assert!(!fixed.stderr.contains("note"), "{}", fixed.stderr);
    let limited = ok(&[
        "plan",
        "--method",
        "optimal",
        "--set",
        "limits.hoist_velocity=1",
        "--set",
        "limits.hoist_acceleration=1",
        "--format",
        "json",
    ]);
    assert!(!limited.stderr.contains("note"), "{}", limited.stderr);
    let j: serde_json::Value = serde_json::from_str(&limited.stdout).unwrap();
    // The peak of the report is the peak the planner limited: usage × limit.
    let peak = j["hoist"]["peak_hoist_velocity"].as_f64().unwrap();
    let usage = j["usage"]["hoist_velocity"].as_f64().unwrap();
    assert!((peak - usage).abs() <= 1e-6, "peak {peak} vs usage {usage}");
}

#[test]
fn an_unlimited_optimal_hoist_gets_a_note_on_stderr() {
    let o = ok(&[
        "plan",
        "--method",
        "optimal",
        "--set",
        "search.grid_points=1001",
    ]);
    let note = o
        .stderr
        .lines()
        .find(|l| l.starts_with("dpcrane: note: planned without limits.hoist_velocity and limits.hoist_acceleration"))
        .unwrap_or_else(|| panic!("{}", o.stderr));
    assert!(note.contains("m/s and") && note.contains("m/s^2"), "{note}");
}
