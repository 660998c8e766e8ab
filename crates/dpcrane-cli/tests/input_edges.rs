//! Input edges of the CLI: edited plan files, integers past 2^53 in samples, empty and
//! special scenario files, the sweep's fingerprint file named as itself, a field set
//! twice, values shown as written, and the prescribed duration labelled as such.

use std::fs;

use serde_json::Value;

mod common;
use common::*;

/// A plan file that gives a key twice is refused with one line naming the key (exit 2),
/// not read with the last value.
#[test]
fn a_plan_file_with_a_repeated_key_is_refused() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("p.json");
    ok(&["plan", "--save", p(&file)]);
    let text = fs::read_to_string(&file).unwrap();
    let twice = text.replacen("\"version\": 1,", "\"version\": 1, \"version\": 1,", 1);
    assert_ne!(twice, text);
    let edited = dir.path().join("twice.json");
    fs::write(&edited, twice).unwrap();
    let e = usage(&["simulate", "--plan", p(&edited)]);
    assert!(e.contains("duplicate field `version`"), "{e}");
}

/// A plan file whose usage or obstacle was edited is refused by every reader
/// (exit 2, naming what differs); the untouched file is read.
#[test]
fn an_edited_plan_file_is_refused_by_simulate_and_export() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("p.json");
    ok(&["plan", "--save", p(&file)]);
    let out = dir.path().join("e.csv");
    ok(&["simulate", "--plan", p(&file)]);
    ok(&[
        "export",
        "--plan",
        p(&file),
        "--rate",
        "10",
        "--out",
        p(&out),
    ]);
    let mut v: Value = serde_json::from_str(&fs::read_to_string(&file).unwrap()).unwrap();
    let u = v["plan"]["usage"]["payload_swing"].as_f64().unwrap();
    v["plan"]["usage"]["payload_swing"] = Value::from(u * 0.5);
    let edited = dir.path().join("edited.json");
    fs::write(&edited, serde_json::to_string(&v).unwrap()).unwrap();
    for args in [
        vec!["simulate", "--plan", p(&edited)],
        vec![
            "export",
            "--plan",
            p(&edited),
            "--rate",
            "10",
            "--out",
            p(&out),
        ],
    ] {
        let e = usage(&args);
        assert!(
            e.contains("plan.usage.payload_swing = ") && e.contains("the dense check finds"),
            "{e}"
        );
    }
    // The obstacle made taller than the plan was made for: the payload passes through.
    let mut v: Value = serde_json::from_str(&fs::read_to_string(&file).unwrap()).unwrap();
    v["scenario"]["task"]["obstacle_top"] = Value::from(0.6);
    fs::write(&edited, serde_json::to_string(&v).unwrap()).unwrap();
    let e = usage(&["simulate", "--plan", p(&edited)]);
    assert!(e.contains("breaks the obstacle clearance"), "{e}");
}

/// A choice() value past 2^53 is refused as written, as --vary refuses it, instead of
/// being rounded to 2^53.
#[test]
fn a_sampled_integer_past_2_pow_53_is_refused_as_written() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("rows.csv");
    let e = usage(&[
        "sweep",
        "--samples",
        "2",
        "--sample",
        "plant.seed=choice(9007199254740993)",
        "--out",
        p(&out),
    ]);
    assert!(
        e.contains("`9007199254740993` is an integer past 2^53"),
        "{e}"
    );
    assert!(!out.exists());
    // 2^53 itself is exact, and is sampled.
    ok(&[
        "sweep",
        "--samples",
        "1",
        "--sample",
        "plant.seed=choice(9007199254740992)",
        "--out",
        p(&out),
    ]);
    let rows = fs::read_to_string(&out).unwrap();
    assert!(rows.contains("9007199254740992"), "{rows}");
}

/// /dev/null is named as what it is; an empty regular file is the paper's scenario.
#[test]
fn an_empty_or_special_scenario_file_is_named() {
    let e = usage(&["plan", "--scenario", "/dev/null"]);
    assert!(
        e.contains("/dev/null: empty, and a device, FIFO or socket, not a regular file"),
        "{e}"
    );
    let dir = tempfile::tempdir().unwrap();
    let empty = dir.path().join("s.toml");
    fs::write(&empty, "  \n").unwrap();
    let t = ok(&["scenario", "--resolved", "--scenario", p(&empty)]);
    assert_eq!(
        dpcrane_core::Scenario::from_toml_str(&t).unwrap(),
        dpcrane_core::Scenario::paper()
    );
}

/// A fingerprint file that is an input is named as the fingerprint file beside
/// --out, not as an --out the user never wrote.
#[test]
fn a_fingerprint_file_clash_names_the_fingerprint_file() {
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("q.csv");
    let sidecar = dir.path().join("q.csv.sweep.json");
    fs::write(&sidecar, ok(&["scenario", "--format", "json"])).unwrap();
    let e = usage(&[
        "sweep",
        "--vary",
        "crane.payload_mass=1,2",
        "--scenario",
        p(&sidecar),
        "--out",
        p(&csv),
    ]);
    assert!(
        e.contains(&format!(
            "the fingerprint file {} (written beside --out {}) is the --scenario file",
            p(&sidecar),
            p(&csv)
        )),
        "{e}"
    );
    assert!(!e.contains("--out q.csv.sweep.json"), "{e}");
    assert!(!csv.exists());
}

/// A field set twice by --set is refused naming the field and both values (also
/// through another spelling of the same path).
#[test]
fn a_field_set_twice_is_refused_naming_both_values() {
    let e = usage(&[
        "scenario",
        "--set",
        "crane.payload_mass=2",
        "--set",
        "crane.payload_mass=3",
    ]);
    assert!(
        e.contains(
            "--set crane.payload_mass=2 and --set crane.payload_mass=3 both set crane.payload_mass"
        ),
        "{e}"
    );
    let e = usage(&[
        "plan",
        "--set",
        "crane.payload_mass=2",
        "--set",
        " crane.payload_mass =2",
    ]);
    assert!(e.contains("both set crane.payload_mass"), "{e}");
    // Distinct fields are fine.
    ok(&[
        "scenario",
        "--set",
        "crane.payload_mass=2",
        "--set",
        "crane.hook_mass=3",
    ]);
}

/// A float past 2^53 for an integer field is shown as written (`1e16`), not as the
/// integer it rounds to, from --set and from a scenario file.
#[test]
fn an_integer_written_as_a_large_float_is_shown_as_written() {
    let e = usage(&["plan", "--set", "plant.seed=1e16"]);
    assert!(e.contains("`1e16`") && e.contains("2^53"), "{e}");
    assert!(!e.contains("10000000000000000"), "{e}");
    let dir = tempfile::tempdir().unwrap();
    let s = dir.path().join("s.toml");
    let text = ok(&["scenario"]);
    fs::write(&s, text.replace("seed = 0", "seed = 1e16")).unwrap();
    let e = usage(&["plan", "--scenario", p(&s)]);
    assert!(
        e.contains("1e16") && !e.contains("10000000000000000"),
        "{e}"
    );
}

/// A prescribed duration is labelled as such in the plan table, not as a searched T*;
/// the JSON keys stay.
#[test]
fn the_plan_table_labels_a_prescribed_duration() {
    let table = ok(&["plan", "--duration", "10"]);
    assert!(
        table.contains("transport time T     10.000000 s (the prescribed duration)"),
        "{table}"
    );
    assert!(!table.contains("T*"), "{table}");
    let searched = ok(&["plan"]);
    assert!(searched.contains("transport time T*    "), "{searched}");
    let j: Value =
        serde_json::from_str(&ok(&["plan", "--duration", "10", "--format", "json"])).unwrap();
    assert_eq!(j["transport_time"], 10.0);
}
