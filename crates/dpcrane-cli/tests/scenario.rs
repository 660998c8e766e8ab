//! `dpcrane scenario` and the scenarios every command reads: the printed template, edited
//! TOML and JSON files, `--set`, `--fields`, and the messages of a bad file.

use std::fs;

use dpcrane_core::Scenario;

mod common;
use common::*;

#[test]
fn scenario_prints_the_paper_scenario_as_toml_that_parses_back() {
    let text = ok(&["scenario"]);
    assert!(text.starts_with('#'), "comment header: {text}");
    assert_eq!(Scenario::from_toml_str(&text).unwrap(), Scenario::paper());

    let text = ok(&["scenario", "--format", "json"]);
    assert_eq!(Scenario::from_json_str(&text).unwrap(), Scenario::paper());

    let text = ok(&["scenario", "--set", "crane.payload_mass=5"]);
    assert_eq!(
        Scenario::from_toml_str(&text).unwrap().crane.payload_mass,
        5.0
    );

    let fields = ok(&["scenario", "--fields"]);
    assert!(
        fields.lines().any(|l| l == "crane.payload_mass"),
        "{fields}"
    );
    assert!(fields.lines().any(|l| l == "limits.payload_swing_deg"));
}

#[test]
fn edited_scenario_files_are_read_in_toml_and_json() {
    let dir = tempfile::tempdir().unwrap();
    let toml = dir.path().join("s.toml");
    fs::write(
        &toml,
        ok(&["scenario"]).replace("payload_mass = 1.0", "payload_mass = 5.0"),
    )
    .unwrap();
    let a = json(&ok(&["plan", "--scenario", p(&toml), "--format", "json"]));
    let b = json(&ok(&[
        "plan",
        "--set",
        "crane.payload_mass=5",
        "--format",
        "json",
    ]));
    assert_eq!(a["transport_time"], b["transport_time"]);

    let js = dir.path().join("s.json");
    fs::write(&js, ok(&["scenario", "--format", "json"])).unwrap();
    let c = json(&ok(&["plan", "--scenario", p(&js), "--format", "json"]));
    let d = json(&ok(&["plan", "--format", "json"]));
    assert_eq!(c["transport_time"], d["transport_time"]);
}

/// `--fields` is the core's field table (with the obstacles of a file), and the
/// `--method`/`--controller` choices are the core's names, parsed by the core.
#[test]
fn fields_and_choices_come_from_the_core() {
    use dpcrane_core::{Controller, Method};
    let dir = tempfile::tempdir().unwrap();
    let mut s = Scenario::paper();
    s.task.obstacle_position = None;
    s.task.obstacle_top = None;
    s.set("planner.method", "optimal").unwrap();
    s.obstacles = (0..11)
        .map(|i| dpcrane_core::scenario::Obstacle {
            left: 0.1 + 0.1 * i as f64,
            right: 0.15 + 0.1 * i as f64,
            top: 1.5,
        })
        .collect();
    let path = dir.path().join("boxes.toml");
    fs::write(&path, s.to_toml_string()).unwrap();
    let fields = ok(&["scenario", "--scenario", path.to_str().unwrap(), "--fields"]);
    let want: Vec<String> = s.field_paths();
    assert_eq!(fields.lines().collect::<Vec<_>>(), want);
    // Sorted by name at each level, obstacles by index (10 after 9); 16 plant fields,
    // crane.model, control.friction_compensation and the 6 of [planner.robust].
    let nine = want.iter().position(|p| p == "obstacles.9.top").unwrap();
    assert_eq!(want[nine + 1], "obstacles.10.left");
    assert!(want.iter().all(|p| !p.is_empty()) && want.len() == 60 + 16 + 1 + 1 + 33 + 6);

    for m in Method::ALL {
        let text = ok(&["scenario", "--method", m.name(), "--format", "json"]);
        let back = Scenario::from_json_str(&text).unwrap();
        assert_eq!(back.planner.method, m);
    }
    let e = fails(&["plan", "--method", "spline"], 2);
    assert!(
        e.contains("'spline'") && e.contains("polynomial") && e.contains("optimal"),
        "{e}"
    );
    let help = ok(&["simulate", "--help"]);
    for c in Controller::ALL {
        assert!(help.contains(&format!("- {}:", c.name())), "{help}");
    }
    assert!(help.contains("[default: pd]"), "{help}");
}

/// TOML and JSON type errors name the dotted field path (and the line); a TOML
/// datetime is reported as a datetime.
#[test]
fn scenario_file_type_errors_name_the_field_path() {
    let dir = tempfile::tempdir().unwrap();
    let toml = ok(&["scenario"]);
    let cases = [
        (
            "a.toml",
            toml.replace("payload_mass = 1.0", "payload_mass = \"heavy\""),
            "`crane.payload_mass`: invalid type: string \"heavy\", expected f64 (line",
        ),
        (
            "b.toml",
            toml.replace("payload_mass = 1.0", "payload_mass = 1979-05-27T07:32:00Z"),
            "`crane.payload_mass`: a TOML datetime (1979-05-27T07:32:00Z)",
        ),
        (
            "c.toml",
            format!("{toml}\n[[obstacles]]\nleft = 1\nright = 2\ntop = \"x\"\n"),
            "`obstacles.0.top`: invalid type: string",
        ),
    ];
    for (name, text, word) in cases {
        let f = dir.path().join(name);
        fs::write(&f, text).unwrap();
        let e = fails(&["plan", "--scenario", p(&f)], 2);
        assert!(e.contains(word), "{name}: {e}");
    }
    let json = ok(&["scenario", "--format", "json"]);
    let f = dir.path().join("a.json");
    fs::write(
        &f,
        json.replacen("\"payload_mass\": 1.0", "\"payload_mass\": [1]", 1),
    )
    .unwrap();
    let e = fails(&["plan", "--scenario", p(&f)], 2);
    assert!(
        e.contains("`crane.payload_mass`: invalid type: sequence"),
        "{e}"
    );
}

/// Integer fields are read as integers (TOML, `--set`, `--vary`), and the
/// message shows the value written.
#[test]
fn integer_fields_are_read_exactly_and_shown_as_written() {
    let dir = tempfile::tempdir().unwrap();
    let e = fails(&["plan", "--set", "plant.seed=9007199254740993"], 2);
    assert!(
        e.contains("plant.seed = 9007199254740993: must be <= 9007199254740992"),
        "{e}"
    );
    let s = dir.path().join("s.toml");
    let text = ok(&["scenario"]);
    assert!(text.contains("seed = 0"), "{text}");
    // (A float past 2^53, `1e16`, is refused as written: tests/input_edges.rs.)
    fs::write(&s, text.replace("seed = 0", "seed = 9007199254740993")).unwrap();
    let e = fails(&["plan", "--scenario", p(&s)], 2);
    assert!(
        e.contains("plant.seed = 9007199254740993: must be <= 9007199254740992"),
        "{e}"
    );
    // An integral float is an integer; a fraction is refused naming it.
    fs::write(&s, text.replace("seed = 0", "seed = 7.0")).unwrap();
    let t = ok(&["scenario", "--scenario", p(&s)]);
    assert_eq!(Scenario::from_toml_str(&t).unwrap().plant.seed, 7);
    let e = fails(&["plan", "--set", "plant.seed=2.5"], 2);
    assert!(e.contains("plant.seed") && e.contains("2.5"), "{e}");
    let e = fails(&["plan", "--set", "plant.seed=10000000000000000"], 2);
    assert!(
        e.contains("plant.seed = 10000000000000000: must be <="),
        "{e}"
    );
    // A sweep value past 2^53 is refused as written, not rounded to a valid neighbour.
    let out = dir.path().join("rows.csv");
    let e = fails(
        &[
            "sweep",
            "--vary",
            "plant.seed=9007199254740993",
            "--out",
            p(&out),
        ],
        2,
    );
    assert!(e.contains("9007199254740993"), "{e}");
    assert!(!out.exists());
}

// Partial files, base files, the template and what a plan reports of the hoist.

#[test]
fn a_three_line_file_plans_and_resolves_to_the_full_scenario() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("far.toml");
    fs::write(&f, "# a longer move\n[task]\ntarget = 3.0\n").unwrap();
    let f = f.to_str().unwrap();
    let p = succeeds(&["plan", "--scenario", f, "--format", "json"]);
    let j: serde_json::Value = serde_json::from_str(&p.stdout).unwrap();
    assert!(j["transport_time"].as_f64().unwrap() > 0.0, "{j}");
    assert!(j["obstacle_time"].is_null(), "no paper wall: {j}");
    let r = succeeds(&["scenario", "--resolved", "--scenario", f]);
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
fn a_base_that_is_no_regular_file_is_refused_and_an_empty_json_file_is_the_paper() {
    let dir = tempfile::tempdir().unwrap();
    let dev = dir.path().join("dev.toml");
    fs::write(&dev, "base = \"/dev/null\"\n").unwrap();
    let e = usage(&["plan", "--scenario", p(&dev)]);
    assert!(e.contains("/dev/null: not a regular file"), "{e}");
    let empty = dir.path().join("empty.json");
    fs::write(&empty, "").unwrap();
    let t = ok(&["scenario", "--resolved", "--scenario", p(&empty)]);
    assert_eq!(Scenario::from_toml_str(&t).unwrap(), Scenario::paper());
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
    let r = succeeds(&[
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

/// A key given twice in a TOML file is refused with one line naming the file, the key
/// and the rule (exit 2), also when it is in a base file; a misspelled table gets the
/// nearest table's name.
#[test]
fn a_repeated_key_names_the_file_and_the_key_and_a_misspelled_table_the_table() {
    let dir = tempfile::tempdir().unwrap();
    let twice = dir.path().join("twice.toml");
    fs::write(&twice, "[crane]\npayload_mass = 1\npayload_mass = 2\n").unwrap();
    let over = dir.path().join("over.toml");
    fs::write(&over, "base = \"twice.toml\"\n[task]\ntarget = 2\n").unwrap();
    let e = usage(&["plan", "--scenario", twice.to_str().unwrap()]);
    assert!(
        e.contains("twice.toml: ")
            && e.contains(
                "duplicate key `payload_mass`: a key may be given once (line 3, column 1)"
            ),
        "{e}"
    );
    let e = usage(&["plan", "--scenario", over.to_str().unwrap()]);
    assert!(
        e.contains("over.toml: ")
            && e.contains("in base file ")
            && e.contains("twice.toml: duplicate key `payload_mass`"),
        "{e}"
    );
    let typo = dir.path().join("typo.toml");
    fs::write(&typo, "[limts]\ntrolley_velocity = 1\n").unwrap();
    let e = usage(&["plan", "--scenario", typo.to_str().unwrap()]);
    assert!(
        e.contains("unknown field `limts`; did you mean `limits`?"),
        "{e}"
    );
}

#[test]
fn the_template_comments_each_unset_optional_field_and_reads_back() {
    let t = succeeds(&["scenario"]).stdout;
    assert!(t.contains("\n# hoist_velocity = 1.0  # m/s: "), "{t}");
    assert!(t.contains("\n# max_trolley_force = 100.0  # N: "), "{t}");
    assert_eq!(Scenario::from_toml_str(&t).unwrap(), Scenario::paper());
    let r = succeeds(&["scenario", "--resolved"]).stdout;
    assert_eq!(Scenario::from_toml_str(&r).unwrap(), Scenario::paper());
    assert!(!r.contains("# hoist_velocity"), "{r}");
}

#[test]
fn plan_reports_the_hoist_and_notes_an_unlimited_optimal_hoist() {
    let p = succeeds(&["plan", "--format", "json"]);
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
    let t = succeeds(&["plan"]).stdout;
    assert!(
        t.contains("peak rope speed") && t.contains("least rope tension"),
        "{t}"
    );
    // The optimal method's fixed hoist moves the rope unlimited too (2.29 m/s): a note.
    let fixed = succeeds(&[
        "plan",
        "--method",
        "optimal",
        "--set",
        "planner.optimal.hoist=fixed",
    ]);
    assert!(
        fixed.stderr.contains("dpcrane: note: planned without"),
        "{}",
        fixed.stderr
    );
    let limited = succeeds(&[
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
    let o = succeeds(&[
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

/// Issue 29: `[planner.robust]` by `--set` (a range as `lo,hi` or `[lo, hi]`), listed by
/// `--fields`, written by `scenario --resolved`; a bad range is a usage error (exit 2)
/// naming the field, its value and the rule.
#[test]
fn robust_section_is_set_listed_and_checked() {
    let fields = ok(&["scenario", "--fields"]);
    for f in [
        "planner.robust.sling_length",
        "planner.robust.payload_mass",
        "planner.robust.hook_mass",
        "planner.robust.residual_swing_deg",
        "planner.robust.models",
        "planner.robust.verification_models",
    ] {
        assert!(fields.lines().any(|l| l == f), "{f}: {fields}");
    }
    let text = ok(&[
        "scenario",
        "--resolved",
        "--set",
        "planner.robust.sling_length=0.3,0.5",
        "--set",
        "planner.robust.payload_mass=[0.5, 5]",
        "--set",
        "planner.robust.models=3",
    ]);
    assert!(text.contains("[planner.robust]\n"), "{text}");
    let r = Scenario::from_toml_str(&text)
        .unwrap()
        .planner
        .robust
        .unwrap();
    assert_eq!(
        (r.sling_length, r.payload_mass, r.models),
        (Some([0.3, 0.5]), Some([0.5, 5.0]), 3)
    );
    assert!(!ok(&["scenario", "--resolved"]).contains("robust"));
    let e = usage(&["plan", "--set", "planner.robust.sling_length=0.5,0.3"]);
    assert!(
        e.contains("planner.robust.sling_length = [0.5, 0.3]: lo must be <= hi"),
        "{e}"
    );
    let e = usage(&["plan", "--set", "planner.robust.payload_mass=2,5"]);
    assert!(
        e.contains("crane.payload_mass = 1: is outside planner.robust.payload_mass = [2, 5]"),
        "{e}"
    );
    let e = usage(&["plan", "--set", "planner.robust.hook_mass=1"]);
    assert!(
        e.contains("planner.robust.hook_mass") && e.contains("is not a range"),
        "{e}"
    );
}
