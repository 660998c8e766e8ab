//! `dpcrane export` and the plan files it reads: `plan --save` → `simulate --plan` gives
//! the metrics of planning afresh bit for bit; `export --rate` writes rows at exactly
//! k / rate s that are the plan's reference; a plan file with a scenario flag, or with a
//! `--set` of a field that changes the plan, is refused.

use std::fs;

use dpcrane_core::plan_file;

mod common;
use common::*;

#[test]
fn a_saved_plan_simulates_as_planning_afresh() {
    let dir = tempfile::tempdir().unwrap();
    let plan = dir.path().join("plan.json");
    for method in ["polynomial", "optimal"] {
        let o = succeeds(&[
            "plan",
            "--method",
            method,
            "--format",
            "json",
            "--save",
            p(&plan),
        ]);
        let fresh_plan: serde_json::Value = serde_json::from_str(&o.stdout).unwrap();
        let (saved, _) = plan_file::from_json(&fs::read_to_string(&plan).unwrap()).unwrap();
        assert_eq!(
            fresh_plan["transport_time"].as_f64(),
            Some(saved.transport_time),
            "{method}"
        );
        for controller in ["pd", "flatness_pd", "prescribed"] {
            let fresh = succeeds(&[
                "simulate",
                "--method",
                method,
                "--controller",
                controller,
                "--format",
                "json",
            ]);
            let again = succeeds(&[
                "simulate",
                "--plan",
                p(&plan),
                "--controller",
                controller,
                "--format",
                "json",
            ]);
            assert_eq!(fresh.stdout, again.stdout, "{method} {controller}");
        }
        // The same plan on another plant: --set of plant.* and control.* applies.
        let fresh = succeeds(&[
            "simulate",
            "--method",
            method,
            "--set",
            "plant.sling_length=0.44",
            "--set",
            "control.kp1=150",
            "--format",
            "json",
        ]);
        let again = succeeds(&[
            "simulate",
            "--plan",
            p(&plan),
            "--set",
            "plant.sling_length=0.44",
            "--set",
            "control.kp1=150",
            "--format",
            "json",
        ]);
        assert_eq!(fresh.stdout, again.stdout, "{method} on another plant");
    }
}

#[test]
fn a_plan_file_with_scenario_flags_or_plan_fields_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let plan = dir.path().join("plan.json");
    ok(&["plan", "--save", p(&plan)]);
    let m = usage(&["simulate", "--plan", p(&plan), "--method", "optimal"]);
    assert!(m.contains("--method"), "{m}");
    let m = usage(&["simulate", "--plan", p(&plan), "--duration", "10"]);
    assert!(m.contains("--duration"), "{m}");
    let m = usage(&[
        "simulate",
        "--plan",
        p(&plan),
        "--set",
        "crane.payload_mass=2",
    ]);
    assert!(
        m.contains("crane.payload_mass") && m.contains("plant.*"),
        "{m}"
    );
    let bad = dir.path().join("bad.json");
    fs::write(
        &bad,
        fs::read_to_string(&plan)
            .unwrap()
            .replace("\"version\": 1", "\"version\": 7"),
    )
    .unwrap();
    let m = usage(&["simulate", "--plan", p(&bad)]);
    assert!(
        m.contains("invalid plan file: version = 7: must be 1"),
        "{m}"
    );
    let m = usage(&[
        "export",
        "--plan",
        p(&dir.path().join("missing.json")),
        "--rate",
        "10",
        "--out",
        "-",
    ]);
    assert!(m.contains("cannot read"), "{m}");
    // The plan file is an input: writing over it is refused before anything is written.
    let before = fs::read(&plan).unwrap();
    let m = usage(&[
        "export",
        "--plan",
        p(&plan),
        "--rate",
        "10",
        "--out",
        p(&plan),
    ]);
    assert!(m.contains("--plan"), "{m}");
    assert_eq!(fs::read(&plan).unwrap(), before);
}

#[test]
fn export_rows_are_the_plan_at_exact_steps() {
    let dir = tempfile::tempdir().unwrap();
    let plan = dir.path().join("plan.json");
    let csv = dir.path().join("plan.csv");
    ok(&["plan", "--save", p(&plan)]);
    ok(&[
        "export",
        "--plan",
        p(&plan),
        "--rate",
        "100",
        "--out",
        p(&csv),
    ]);
    let (saved, _) = plan_file::from_json(&fs::read_to_string(&plan).unwrap()).unwrap();
    let text = fs::read_to_string(&csv).unwrap();
    let mut lines = text.lines();
    assert_eq!(
        lines.next(),
        Some("t,trolley_position,trolley_velocity,trolley_acceleration,hoist_position,hoist_velocity,hoist_acceleration,trolley_force,hoist_force")
    );
    let rows: Vec<Vec<f64>> = lines
        .map(|l| l.split(',').map(|v| v.parse().unwrap()).collect())
        .collect();
    assert_eq!(
        rows.len(),
        (saved.transport_time * 100.0).ceil() as usize + 1
    );
    for (k, row) in rows.iter().enumerate() {
        assert_eq!(row[0], k as f64 / 100.0, "row {k}: t = k / 100 exactly");
        let r = saved.reference(row[0]);
        assert_eq!(
            row[1..],
            [r.x[0], r.x[1], r.x[2], r.l1[0], r.l1[1], r.l1[2], r.force[0], r.force[1]]
        );
    }
    // Planning afresh exports the same file; JSON and MAT are written too.
    let fresh = succeeds(&["export", "--rate", "100", "--out", "-"]);
    assert_eq!(fresh.stdout, text);
    let json = succeeds(&[
        "export",
        "--plan",
        p(&plan),
        "--rate",
        "100",
        "--format",
        "json",
        "--out",
        "-",
    ]);
    let v: serde_json::Value = serde_json::from_str(&json.stdout).unwrap();
    assert_eq!(v["points"].as_array().unwrap().len(), rows.len());
    assert_eq!(v["points"][7]["positions"][0].as_f64(), Some(rows[7][1]));
    let mat = dir.path().join("plan.mat");
    ok(&[
        "export",
        "--plan",
        p(&plan),
        "--rate",
        "100",
        "--format",
        "mat",
        "--out",
        p(&mat),
    ]);
    assert_eq!(&fs::read(&mat).unwrap()[126..128], b"IM");
    let m = usage(&["export", "--rate", "0", "--out", "-"]);
    assert!(m.contains("--rate"), "{m}");
}
