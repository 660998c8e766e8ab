//! Unit tests of the scenario: round trips, overrides, the field table and the rules.

use super::setters::{bool_value, leaf_value, range_value};
use super::*;
use crate::error::{Error, Result};
use crate::quantity::SPECS;

#[test]
fn paper_is_valid_and_round_trips() {
    let s = Scenario::paper();
    s.validate().unwrap();
    let t = s.to_toml_string();
    assert_eq!(Scenario::from_toml_str(&t).unwrap(), s);
    let j = s.to_json_string();
    assert_eq!(Scenario::from_json_str(&j).unwrap(), s);
}

#[test]
fn unknown_keys_are_rejected_by_name() {
    let t = Scenario::paper()
        .to_toml_string()
        .replace("payload_mass", "payload_mas");
    let e = Scenario::from_toml_str(&t).unwrap_err().to_string();
    assert!(e.contains("payload_mas"), "{e}");
}

#[test]
fn set_overrides_and_rejects_unknown_paths() {
    let mut s = Scenario::paper();
    s.set("crane.payload_mass", "5").unwrap();
    assert_eq!(s.crane.payload_mass, 5.0);
    s.set("limits.hoist_velocity", "1.5").unwrap();
    assert_eq!(s.limits.hoist_velocity, Some(1.5));
    s.set("limits.hoist_velocity", "none").unwrap();
    assert_eq!(s.limits.hoist_velocity, None);
    s.set("search.algorithm", "itp").unwrap();
    assert_eq!(s.search.algorithm, SearchAlgorithm::Itp);
    let e = s.set("crane.payload_mas", "5").unwrap_err().to_string();
    assert!(
        e.contains("crane.payload_mas") && e.contains("unknown"),
        "{e}"
    );
    let e = s
        .set("crane.payload_mass", "heavy")
        .unwrap_err()
        .to_string();
    assert!(e.contains("heavy"), "{e}");
    let e = s.set("search.grid_points", "2.5").unwrap_err().to_string();
    assert!(e.contains("search.grid_points"), "{e}");
    let e = s.set("crane.payload_mass", "nan").unwrap_err().to_string();
    assert!(e.contains("finite"), "{e}");
    // Issue 16 item 10: an integer above i64::MAX stays an integer, so the field's
    // range rule answers, not a float-vs-usize type error.
    let mut big = Scenario::paper();
    big.set("search.grid_points", &u64::MAX.to_string())
        .unwrap();
    assert_eq!(big.search.grid_points as u64, u64::MAX);
    let e = messages(&big);
    assert!(
        e.contains(&format!("must be in 101..={MAX_GRID_POINTS}")) && e.contains("MB"),
        "{e}"
    );
    // An out-of-range coefficients count is reported once, and lp_grid_points does
    // not get an empty range built from it.
    let mut c = Scenario::paper();
    c.set("planner.optimal.coefficients", "100000000").unwrap();
    let e = messages(&c);
    assert!(e.contains("coefficients = 100000000"), "{e}");
    assert!(!e.contains("lp_grid_points"), "{e}");
    c.planner.optimal.lp_grid_points = 30_000;
    assert!(messages(&c).contains("lp_grid_points = 30000: must be at most 20000"));
}

/// The leaves of the scenario's JSON tree (unset optional fields are `null` leaves):
/// an independent route to the field paths.
fn json_leaves(s: &Scenario) -> Vec<String> {
    fn walk(prefix: &str, v: &serde_json::Value, out: &mut Vec<String>) {
        let join = |k: &str| {
            if prefix.is_empty() {
                k.to_string()
            } else {
                format!("{prefix}.{k}")
            }
        };
        match v {
            serde_json::Value::Object(m) => m.iter().for_each(|(k, x)| walk(&join(k), x, out)),
            // A range `[lo, hi]` is one field.
            serde_json::Value::Array(a) if a.iter().all(|x| x.is_number()) => {
                out.push(prefix.to_string())
            }
            serde_json::Value::Array(a) => a
                .iter()
                .enumerate()
                .for_each(|(i, x)| walk(&join(&i.to_string()), x, out)),
            _ => out.push(prefix.to_string()),
        }
    }
    let mut out = Vec::new();
    walk("", &serde_json::to_value(s).unwrap(), &mut out);
    out
}

/// `set` through the whole scenario's JSON tree, re-parsed (valid for scenarios whose
/// numbers are all finite): the independent route `set` is checked against.
fn set_by_reparse(s: &Scenario, path: &str, value: &str) -> Result<Scenario> {
    let err = |message: String| Error::Override {
        path: echo(path),
        message,
    };
    let mut root = serde_json::to_value(s).unwrap();
    // A path into the unset `[planner.robust]` finds the section with its defaults.
    if path == "planner.robust" || path.starts_with("planner.robust.") {
        let planner = root["planner"].as_object_mut().unwrap();
        if !planner.contains_key("robust") {
            let defaults = serde_json::to_value(RobustOptions::default()).unwrap();
            planner.insert("robust".into(), defaults);
        }
    }
    let mut node = &mut root;
    for part in path.split('.') {
        node = match node {
            serde_json::Value::Object(m) => m.get_mut(part),
            serde_json::Value::Array(a) => part.parse::<usize>().ok().and_then(|i| a.get_mut(i)),
            _ => None,
        }
        .ok_or_else(|| err(s.unknown_field(path)))?;
    }
    let range = FIELDS
        .iter()
        .any(|f| f.path == path && f.kind() == FieldKind::Range);
    if node.is_object() || (node.is_array() && !range) {
        return Err(err("names a section, not a field".into()));
    }
    *node = if range {
        range_value(value.trim())
    } else if node.is_boolean() {
        bool_value(value.trim())
    } else {
        leaf_value(value.trim(), node.is_string())
    }
    .map_err(err)?;
    serde_json::from_value(root).map_err(|e| {
        err(format!(
            "value `{}` is not accepted: {}",
            echo(value.trim()),
            echo(&e.to_string())
        ))
    })
}

/// Scenarios with every optional field unset and set, and with 0, 1 and 12 obstacles.
fn shapes() -> Vec<Scenario> {
    let mut full = Scenario::paper();
    full.limits.hoist_velocity = Some(1.0);
    full.limits.hoist_acceleration = Some(2.0);
    full.limits.min_rope_length = Some(0.3);
    full.control.max_trolley_force = Some(100.0);
    full.control.max_hoist_force = Some(200.0);
    full.planner.robust = Some(RobustOptions {
        sling_length: Some([0.3, 0.5]),
        payload_mass: Some([0.5, 5.0]),
        hook_mass: Some([4.0, 6.0]),
        residual_swing_deg: 0.02,
        models: 3,
        verification_models: 7,
    });
    let mut boxes = Scenario::paper();
    boxes.task.obstacle_position = None;
    boxes.task.obstacle_top = None;
    boxes.obstacles = (0..12)
        .map(|i| Obstacle {
            left: 0.1 * i as f64,
            right: 0.1 * i as f64 + 0.05,
            top: 1.0 + 0.01 * i as f64,
        })
        .collect();
    let mut one = boxes.clone();
    one.obstacles.truncate(1);
    vec![Scenario::paper(), full, boxes, one]
}

#[test]
fn field_paths_are_the_serialized_leaves() {
    for s in shapes() {
        // An unset `[planner.robust]` is not in the text, but its fields are paths.
        let paths: Vec<String> = s
            .field_paths()
            .into_iter()
            .filter(|p| s.planner.robust.is_some() || !p.starts_with("planner.robust."))
            .collect();
        assert_eq!(paths, json_leaves(&s));
    }
    // Every field of the table is a distinct leaf, and its kind is its JSON form.
    let s = &shapes()[1];
    let tree = serde_json::to_value(s).unwrap();
    for f in FIELDS {
        assert_eq!(FIELDS.iter().filter(|g| g.path == f.path).count(), 1);
        let leaf = f.path.split('.').fold(&tree, |n, k| &n[k]);
        let ok = match f.kind() {
            FieldKind::Number | FieldKind::OptionalNumber => {
                leaf.as_f64() == f.number(s) && !leaf.is_u64()
            }
            FieldKind::Integer => leaf.is_u64() && leaf.as_f64() == f.number(s),
            FieldKind::Choice(names) => names.contains(&leaf.as_str().unwrap()),
            FieldKind::Bool => leaf.as_bool() == f.boolean(s),
            FieldKind::Range => {
                let [lo, hi] = f.range(s).unwrap();
                leaf.as_array()
                    .unwrap()
                    .iter()
                    .map(|x| x.as_f64())
                    .eq([Some(lo), Some(hi)])
            }
        };
        assert!(ok, "{}: {leaf}", f.path);
    }
}

/// `set` gives what the whole-tree route gives (same scenario or same message), for
/// every path (and paths that name none) and values of every kind.
#[test]
fn set_agrees_with_setting_the_json_tree() {
    let values = [
        "5",
        " 2.5 ",
        "-1",
        "-0",
        "0",
        "1e400",
        "1e-400",
        "nan",
        "-inf",
        "none",
        "NULL",
        "true",
        "heavy",
        "itp",
        "optimal",
        "bisection",
        "18446744073709551616",
        "9223372036854775808",
        "1e7",
        "0x10",
        "",
        "4001",
        "15",
        "1_000",
        "0.3,0.5",
        " [0.3, 0.5] ",
        "[2, 1e400]",
        "1,2,3",
        "[0.3,0.5",
        "0.3,",
        "a,b",
    ];
    let mut checked = 0;
    for base in shapes() {
        let mut paths = json_leaves(&base);
        paths.extend(
            [
                "",
                ".",
                "crane",
                "crane.",
                "planner",
                "planner.optimal",
                "planner.optimal.",
                "planner.robust",
                "planner.robust.nope",
                "obstacles",
                "obstacles.0",
                "obstacles.+0.left",
                "obstacles.00.top",
                "obstacles.12.left",
                "obstacles.0.left.x",
                "obstacles.0.width",
                "crane.payload_mass.x",
                "crane..payload_mass",
                "nope",
                "search.algorithm.x",
            ]
            .map(String::from),
        );
        for path in &paths {
            for value in values {
                let mut s = base.clone();
                let got = s.set(path, value).map(|()| s);
                assert_eq!(got, set_by_reparse(&base, path, value), "{path} = {value}");
                checked += 1;
            }
        }
    }
    assert!(checked > 4000, "{checked}");
}

/// Each field's own rule gives the message the validation gave field by field.
#[test]
fn integer_rules_state_their_range() {
    let cases = [
        ("planner.hoist_order", "33", "planner.hoist_order = 33: must be odd and in 3..=31"),
        ("planner.optimal.degree", "8", "planner.optimal.degree = 8: must be in 9..=15 (the trolley acceleration needs a continuous x2⁽⁶⁾)"),
        ("planner.optimal.hoist_order", "16", "planner.optimal.hoist_order = 16: must be odd and in 15..=31 (y2 must be C7 for the optimal planner)"),
        ("planner.optimal.certification_factor", "1", "planner.optimal.certification_factor = 1: must be in 2..=1000"),
        ("planner.optimal.max_refinements", "101", "planner.optimal.max_refinements = 101: must be <= 100"),
        ("control.kd2", "-1", "control.kd2 = -1: must be finite and >= 0"),
        ("task.clearance", "-0.5", "task.clearance = -0.5: must be finite and >= 0"),
        ("task.start", "1e400", ""),
        ("limits.min_rope_length", "0", "limits.min_rope_length = 0: must be finite and > 0"),
    ];
    for (path, value, want) in cases {
        let mut s = Scenario::paper();
        match s.set(path, value) {
            Ok(()) => assert_eq!(messages(&s), want, "{path}"),
            Err(e) => assert!(e.to_string().contains("finite number"), "{e}"),
        }
    }
    let mut s = Scenario::paper();
    s.task.start = f64::NAN;
    assert!(messages(&s).starts_with("task.start = NaN: must be finite\n"));
    for value in ["31", "3", "9", "15"] {
        let mut s = Scenario::paper();
        s.set("planner.hoist_order", value).unwrap();
        assert_eq!(messages(&s), "", "{value}");
    }
}

/// `Limits::get` (a match) reads the field each quantity's table row names.
#[test]
fn limits_get_reads_the_named_field() {
    for s in shapes() {
        for spec in SPECS.iter() {
            let f = FIELDS.iter().find(|f| f.path == spec.limit_field).unwrap();
            assert_eq!(s.limits.get(spec.quantity), f.number(&s), "{}", f.path);
        }
    }
}

fn messages(s: &Scenario) -> String {
    s.violations()
        .iter()
        .map(|v| v.to_string())
        .collect::<Vec<_>>()
        .join("\n")
}

#[test]
fn every_rule_names_field_value_and_rule() {
    let cases: Vec<(&str, &str, &str)> = vec![
        (
            "crane.payload_mass",
            "-1",
            "crane.payload_mass = -1: must be finite and > 0",
        ),
        (
            "crane.hook_mass",
            "0",
            "crane.hook_mass = 0: must be finite and > 0",
        ),
        (
            "limits.trolley_velocity",
            "0",
            "limits.trolley_velocity = 0: must be finite and > 0",
        ),
        (
            "task.obstacle_position",
            "1.5",
            "task.obstacle_position = 1.5: must lie strictly between",
        ),
        (
            "task.obstacle_position",
            "-0.1",
            "task.obstacle_position = -0.1: must lie strictly between",
        ),
        (
            "task.obstacle_top",
            "2.6",
            "task.obstacle_top = 2.6: must be above",
        ),
        (
            "task.obstacle_top",
            "0.4",
            "task.obstacle_top = 0.4: must be > crane.sling_length",
        ),
        (
            "search.lower",
            "20",
            "search.lower = 20: must be < search.upper",
        ),
        (
            "search.tolerance",
            "0",
            "search.tolerance = 0: must be finite and > 0",
        ),
        (
            "search.tolerance",
            "-1",
            "search.tolerance = -1: must be finite and > 0",
        ),
        (
            "planner.hoist_order",
            "8",
            "planner.hoist_order = 8: must be odd",
        ),
    ];
    for (path, value, expect) in cases {
        let mut s = Scenario::paper();
        s.set(path, value).unwrap();
        let m = messages(&s);
        assert!(m.contains(expect), "{path}={value}: {m}");
        assert!(s
            .validate()
            .unwrap_err()
            .to_string()
            .starts_with("invalid scenario: "));
    }
}

#[test]
fn set_number_agrees_with_set_for_every_numeric_path() {
    let base = Scenario::paper();
    for path in base.field_paths() {
        let mut a = base.clone();
        let mut b = base.clone();
        let ra = a.set_number(&path, 3.0);
        let rb = b.set(&path, "3");
        assert_eq!(ra.is_ok(), rb.is_ok(), "{path}");
        assert_eq!(a, b, "{path}");
    }
    let mut s = base.clone();
    assert!(s.set_number("crane.nope", 1.0).is_err());
    s.set_number("crane.payload_mass", f64::NAN).unwrap();
    assert!(s
        .validate()
        .unwrap_err()
        .to_string()
        .contains("crane.payload_mass = NaN"));
}

#[test]
fn non_finite_values_are_rejected() {
    let mut s = Scenario::paper();
    s.crane.payload_mass = f64::NAN;
    s.limits.payload_swing_deg = f64::INFINITY;
    s.search.upper = f64::NEG_INFINITY;
    let m = messages(&s);
    assert!(m.contains("crane.payload_mass = NaN"), "{m}");
    assert!(m.contains("limits.payload_swing_deg = inf"), "{m}");
    assert!(m.contains("search.upper = -inf"), "{m}");
}

#[test]
fn all_violations_are_collected() {
    let mut s = Scenario::paper();
    s.crane.payload_mass = -1.0;
    s.crane.trolley_mass = 0.0;
    s.search.tolerance = 0.0;
    assert_eq!(s.violations().len(), 3);
}

/// One broken rule in every section: the violations come in the order the rules run
/// (each field's own rule in table order, a section's rules that relate fields after the
/// last row they read), the same for every entry point.
#[test]
fn violations_come_section_by_section_in_rule_order() {
    let mut s = Scenario::paper();
    s.crane.payload_mass = -1.0;
    s.limits.hook_swing_deg = 5e-324;
    s.limits.trolley_jerk = Some(1.0);
    s.task.target = s.task.start;
    s.task.clearance = -1.0;
    s.search.tolerance = 0.0;
    s.planner.optimal.coefficients = 10;
    s.planner.optimal.tau_min = 0.9;
    s.planner.duration = Some(1e-12);
    s.plant.initial_hook_swing_deg = 95.0;
    s.plant.seed = 1 << 54;
    let fields: Vec<String> = s.violations().into_iter().map(|v| v.field).collect();
    assert_eq!(
        fields,
        [
            "crane.payload_mass",
            "limits.hook_swing_deg",
            "task.target",
            "task.clearance",
            "task.obstacle_position",
            "search.tolerance",
            "planner.hoist_order",
            "planner.optimal.coefficients",
            "planner.optimal.tau_min",
            "planner.duration",
            "plant.initial_hook_swing_deg",
            "plant.seed",
        ]
    );
}

/// Issue 16.18: user text is escaped and cut in one place.
#[test]
fn echo_escapes_control_characters_and_cuts() {
    assert_eq!(
        echo("a\u{1b}[31mb\nc\u{202e}"),
        "a\\u{1b}[31mb\\nc\\u{202e}"
    );
    let long = "é".repeat(1000);
    let e = echo(&long);
    assert!(e.starts_with(&"é".repeat(MAX_ECHO_CHARS)));
    assert!(e.ends_with("… (1840 more bytes)"), "{e}");
    // Escaped first, then cut: 1000 ESC sequences give at most MAX_ECHO_CHARS
    // characters of escapes (never a cut inside one), not six times as many.
    let esc = "\u{1b}[2J".repeat(1000);
    let e = echo(&esc);
    let (head, tail) = e.split_once('…').unwrap();
    assert!(head.chars().count() <= MAX_ECHO_CHARS, "{e}");
    assert_eq!(
        head.matches('\\').count(),
        head.matches("\\u{1b}").count(),
        "{e}"
    );
    assert!(
        !e.contains('\u{1b}') && e.len() < MAX_ECHO_CHARS + 30,
        "{e}"
    );
    assert!(tail.ends_with("more bytes)"), "{e}");
    let key = "x\u{1b}[31m".repeat(1000);
    let err = Scenario::from_toml_str(&format!("[crane]\n\"{key}\" = 1\n"))
        .unwrap_err()
        .to_string();
    assert!(
        err.len() < 300 && !err.contains('\u{1b}'),
        "{} {err}",
        err.len()
    );
    let err = Scenario::paper()
        .set("x\u{1b}\ny", "1")
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("`x\\u{1b}\\ny`") && !err.contains('\u{1b}'),
        "{err}"
    );
}

/// Issue 16.8 and 16.20: a size cap before parsing; type errors name the dotted
/// field path (TOML with line and column); a TOML datetime is named as one.
#[test]
fn parse_errors_name_the_field_path_and_texts_are_capped() {
    let big = " ".repeat(MAX_SCENARIO_BYTES + 1);
    for e in [Scenario::from_toml_str(&big), Scenario::from_json_str(&big)] {
        assert!(e.unwrap_err().to_string().contains("more than the 1048576"));
    }
    let toml = Scenario::paper().to_toml_string();
    let bad = toml.replace("payload_mass = 1.0", "payload_mass = \"heavy\"");
    let e = Scenario::from_toml_str(&bad).unwrap_err().to_string();
    assert!(
        e.contains("`crane.payload_mass`: invalid type: string") && e.contains("(line "),
        "{e}"
    );
    let bad = toml.replace("payload_mass = 1.0", "payload_mass = 1979-05-27");
    let e = Scenario::from_toml_str(&bad).unwrap_err().to_string();
    assert!(
        e.contains("`crane.payload_mass`: a TOML datetime (1979-05-27)"),
        "{e}"
    );
    let bad = format!("{toml}\n[[obstacles]]\nleft = 1\nright = 2\ntop = true\n");
    let e = Scenario::from_toml_str(&bad).unwrap_err().to_string();
    assert!(
        e.contains("`obstacles.0.top`: invalid type: boolean"),
        "{e}"
    );
    let json =
        Scenario::paper()
            .to_json_string()
            .replacen("\"gravity\": 9.8", "\"gravity\": \"g\"", 1);
    let e = Scenario::from_json_str(&json).unwrap_err().to_string();
    assert!(e.contains("`crane.gravity`: invalid type: string"), "{e}");
    // Trailing text after the JSON document is still an error.
    let e = Scenario::from_json_str(&format!("{} x", Scenario::paper().to_json_string()));
    assert!(e.is_err());
}

/// The robust section of [`shapes`]' full scenario, on the paper's scenario.
fn robust_paper() -> Scenario {
    let mut s = Scenario::paper();
    s.planner.robust = shapes()[1].planner.robust.clone();
    s
}

/// Issue 29: `[planner.robust]` is optional; unset, the texts are those of before (no
/// key at all); set, it round trips through TOML and JSON, and a text that writes only
/// its header or one range gets the defaults for the rest.
#[test]
fn robust_section_round_trips_and_is_absent_when_unset() {
    let paper = Scenario::paper();
    assert!(!paper.to_toml_string().contains("robust"));
    assert!(!paper.to_json_string().contains("robust"));
    assert!(!paper.to_toml_template().contains("robust"));
    let s = robust_paper();
    s.validate().unwrap();
    let t = s.to_toml_string();
    assert!(
        t.contains("[planner.robust]\nsling_length = [0.3, 0.5]\n"),
        "{t}"
    );
    assert_eq!(Scenario::from_toml_str(&t).unwrap(), s);
    assert_eq!(Scenario::from_toml_str(&s.to_toml_template()).unwrap(), s);
    assert_eq!(Scenario::from_json_str(&s.to_json_string()).unwrap(), s);
    // A range unset is left out of TOML and `null` in JSON.
    let mut one = s.clone();
    one.planner.robust.as_mut().unwrap().hook_mass = None;
    assert!(!one.to_toml_string().contains("hook_mass = ["));
    assert!(one.to_json_string().contains("\"hook_mass\": null"));
    assert_eq!(Scenario::from_toml_str(&one.to_toml_string()).unwrap(), one);
    assert_eq!(Scenario::from_json_str(&one.to_json_string()).unwrap(), one);

    let empty = Scenario::from_toml_str("[planner.robust]\n").unwrap();
    assert_eq!(empty.planner.robust, Some(RobustOptions::default()));
    assert_eq!(
        RobustOptions::default(),
        RobustOptions {
            sling_length: None,
            payload_mass: None,
            hook_mass: None,
            residual_swing_deg: 0.05,
            models: 5,
            verification_models: 9,
        }
    );
    let r = Scenario::from_toml_str("[planner.robust]\npayload_mass = [0.5, 5]\nmodels = 3\n")
        .unwrap()
        .planner
        .robust
        .unwrap();
    assert_eq!((r.payload_mass, r.models), (Some([0.5, 5.0]), 3));
    assert_eq!(r.residual_swing_deg, 0.05);
    for (bad, want) in [
        (
            "sling_length = [0.3]",
            "`planner.robust.sling_length`: invalid length 1",
        ),
        (
            "sling_length = [0.3, 0.4, 0.5]",
            "`planner.robust.sling_length`: invalid length 3",
        ),
        (
            "sling_length = []",
            "`planner.robust.sling_length`: invalid length 0",
        ),
        ("sling_length = 0.3", "`planner.robust.sling_length`"),
        ("models = 2.5", "`planner.robust.models`"),
        ("model = 5", "`planner.robust.model`"),
    ] {
        let e = Scenario::from_toml_str(&format!("[planner.robust]\n{bad}\n"))
            .unwrap_err()
            .to_string();
        assert!(e.contains(want), "{bad}: {e}");
    }
    let e = Scenario::from_json_str(r#"{"planner": {"robust": {"hook_mass": [1, 2, 3]}}}"#)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("`planner.robust.hook_mass`: invalid length 3"),
        "{e}"
    );
}

/// Over a base file, a text that writes `[planner.robust]` (even empty) has the section;
/// JSON `null` unsets the base's; a text that does not write it keeps the base's.
#[test]
fn robust_section_merges_over_a_base_file() {
    use std::path::{Path, PathBuf};
    let over = |base: &Scenario, text: &str, format: TextFormat| {
        let base_text = base.to_toml_string();
        let mut reader = |_: &Path| Ok((PathBuf::from("base.toml"), base_text.clone()));
        Scenario::from_text_over_files(text, format, Path::new(""), None, &mut reader).unwrap()
    };
    let toml = TextFormat::Toml;
    let paper = Scenario::paper();
    let s = over(&paper, "base = \"b.toml\"\n[planner.robust]\n", toml);
    assert_eq!(s.planner.robust, Some(RobustOptions::default()));
    let s = over(
        &paper,
        "base = \"b.toml\"\n[planner.robust]\nsling_length = [0.35, 0.45]\n",
        toml,
    );
    let r = s.planner.robust.unwrap();
    assert_eq!((r.sling_length, r.models), (Some([0.35, 0.45]), 5));
    let base = robust_paper();
    let s = over(
        &base,
        "base = \"b.toml\"\n[planner.robust]\nmodels = 4\n",
        toml,
    );
    let r = s.planner.robust.unwrap();
    assert_eq!(r.models, 4);
    assert_eq!(
        r.sling_length,
        Some([0.3, 0.5]),
        "the base's other fields stay"
    );
    assert_eq!(over(&base, "base = \"b.toml\"\n", toml), base);
    let json = TextFormat::Json;
    let s = over(
        &base,
        r#"{"base": "b.toml", "planner": {"robust": null}}"#,
        json,
    );
    assert_eq!(s.planner.robust, None);
    let s = over(
        &base,
        r#"{"base": "b.toml", "planner": {"robust": {"hook_mass": null}}}"#,
        json,
    );
    assert_eq!(s.planner.robust.unwrap().hook_mass, None);
}

/// Every field of `[planner.robust]` is a row of the field table: `set` creates the
/// section with its defaults, a range reads `lo,hi` or `[lo, hi]` and `none` unsets it.
#[test]
fn robust_fields_are_set_by_their_paths() {
    let paths = [
        "planner.robust.sling_length",
        "planner.robust.payload_mass",
        "planner.robust.hook_mass",
        "planner.robust.residual_swing_deg",
        "planner.robust.models",
        "planner.robust.verification_models",
    ];
    let listed = Scenario::paper().field_paths();
    for p in paths {
        assert!(listed.iter().any(|l| l == p), "{p}");
    }
    let get = |s: &Scenario| s.planner.robust.clone().unwrap();
    for (path, text, want) in [
        ("planner.robust.sling_length", "0.3,0.5", Some([0.3, 0.5])),
        (
            "planner.robust.payload_mass",
            " [0.5, 5] ",
            Some([0.5, 5.0]),
        ),
        ("planner.robust.hook_mass", "[1,1.5]", Some([1.0, 1.5])),
        ("planner.robust.sling_length", "none", None),
    ] {
        let mut s = Scenario::paper();
        s.set(path, text).unwrap();
        let r = get(&s);
        let f = FIELDS.iter().find(|f| f.path == path).unwrap();
        assert_eq!(
            (f.kind(), f.range(&s), f.number(&s)),
            (FieldKind::Range, want, None)
        );
        let mut d = RobustOptions::default();
        match path.rsplit('.').next().unwrap() {
            "sling_length" => d.sling_length = want,
            "payload_mass" => d.payload_mass = want,
            _ => d.hook_mass = want,
        }
        assert_eq!(r, d, "{path} = {text}");
    }
    let mut s = Scenario::paper();
    s.set("planner.robust.residual_swing_deg", "0.02").unwrap();
    assert_eq!(get(&s).residual_swing_deg, 0.02);
    s.set("planner.robust.models", "7").unwrap();
    s.set("planner.robust.verification_models", "11").unwrap();
    let r = get(&s);
    assert_eq!(
        (r.residual_swing_deg, r.models, r.verification_models),
        (0.02, 7, 11)
    );
    // The numeric fast path (sweeps, Python) creates the section too.
    let mut n = Scenario::paper();
    n.set_number("planner.robust.residual_swing_deg", 0.03)
        .unwrap();
    assert_eq!(get(&n).residual_swing_deg, 0.03);
    n.set_number("planner.robust.models", 4.0).unwrap();
    assert_eq!(get(&n).models, 4);
    // Unset, the section reads its defaults and `set` of a refused value leaves it unset.
    let paper = Scenario::paper();
    let f = FIELDS
        .iter()
        .find(|f| f.path == "planner.robust.models")
        .unwrap();
    assert_eq!(f.number(&paper), Some(5.0));
    for (path, text, want) in [
        ("planner.robust.sling_length", "0.3", "is not a range"),
        (
            "planner.robust.sling_length",
            "0.3,0.4,0.5",
            "is not a range",
        ),
        ("planner.robust.sling_length", "[0.3,0.5", "is not a range"),
        ("planner.robust.sling_length", "a,b", "is not a number"),
        ("planner.robust.sling_length", "nan,0.5", "finite number"),
        ("planner.robust.sling_length", "none,0.5", "is not a range"),
        ("planner.robust.models", "2.5", "not accepted"),
        (
            "planner.robust.residual_swing_deg",
            "small",
            "is not a number",
        ),
        (
            "planner.robust.sling_length.0",
            "0.2",
            "unknown scenario field",
        ),
        ("planner.robust", "none", "names a section"),
    ] {
        let mut s = Scenario::paper();
        let e = s.set(path, text).unwrap_err().to_string();
        assert!(e.contains(path) && e.contains(want), "{path} = {text}: {e}");
        assert_eq!(s, paper, "{path} = {text}");
    }
    let mut s = Scenario::paper();
    assert!(s.set_number("planner.robust.sling_length", 0.4).is_err());
    assert_eq!(s, paper);
}

/// Each rule of `[planner.robust]` names the field, its value and the rule.
#[test]
fn robust_rules_name_field_value_and_rule() {
    let cases = [
        ("planner.robust.sling_length", "0.5,0.3", "planner.robust.sling_length = [0.5, 0.3]: lo must be <= hi"),
        ("planner.robust.payload_mass", "0,5", "planner.robust.payload_mass = [0, 5]: lo and hi must be finite and > 0"),
        ("planner.robust.hook_mass", "-1,6", "planner.robust.hook_mass = [-1, 6]: lo and hi must be finite and > 0"),
        ("planner.robust.sling_length", "0.3,0.35", "crane.sling_length = 0.4: is outside planner.robust.sling_length = [0.3, 0.35] (the range must contain the crane's own value)"),
        ("planner.robust.payload_mass", "2,5", "crane.payload_mass = 1: is outside planner.robust.payload_mass = [2, 5]"),
        ("planner.robust.hook_mass", "1,1.5", "crane.hook_mass = 5: is outside planner.robust.hook_mass = [1, 1.5]"),
        ("planner.robust.residual_swing_deg", "0", "planner.robust.residual_swing_deg = 0: must be finite and > 0"),
        ("planner.robust.residual_swing_deg", "-0.1", "planner.robust.residual_swing_deg = -0.1: must be finite and > 0"),
        ("planner.robust.residual_swing_deg", "5e-324", "planner.robust.residual_swing_deg = 5e-324: underflows to 0 in radians"),
        ("planner.robust.models", "1", "planner.robust.models = 1: must be in 2..=33 (per range; the corners are 2)"),
        ("planner.robust.verification_models", "34", "planner.robust.verification_models = 34: must be in 2..=33"),
    ];
    for (path, value, want) in cases {
        let mut s = Scenario::paper();
        s.set(path, value).unwrap();
        let m = messages(&s);
        assert!(
            m.starts_with(want) && !m.contains('\n'),
            "{path} = {value}: {m}"
        );
        assert!(s.validate().is_err());
    }
    // Non-finite ends come from a file (an override refuses them).
    let mut s = robust_paper();
    s.planner.robust.as_mut().unwrap().sling_length = Some([0.3, f64::INFINITY]);
    s.planner.robust.as_mut().unwrap().residual_swing_deg = f64::NAN;
    assert_eq!(
        messages(&s),
        "planner.robust.residual_swing_deg = NaN: must be finite and > 0\n\
         planner.robust.sling_length = [0.3, inf]: lo and hi must be finite and > 0"
    );
    let s = Scenario::from_toml_str("[planner.robust]\npayload_mass = [nan, 5]\n").unwrap();
    assert!(messages(&s).contains("planner.robust.payload_mass = [NaN, 5]: lo and hi"));
    // The ends of a range may be equal, and on the crane's value; no range is valid.
    for ok in [
        "[planner.robust]\n",
        "[planner.robust]\nsling_length = [0.4, 0.4]\npayload_mass = [1, 1]\n",
    ] {
        Scenario::from_toml_str(ok).unwrap().validate().unwrap();
    }
    // A single pendulum has no sling or hook: their ranges are refused, the mass range
    // is not (nor its hook and sling values, which it does not use).
    let mut s = robust_paper();
    s.crane.model = CraneModel::Single;
    s.crane.sling_length = 0.9;
    assert_eq!(
        messages(&s),
        "planner.robust.sling_length = [0.3, 0.5]: must be unset with crane.model = single (a single pendulum has no sling)\n\
         planner.robust.hook_mass = [4, 6]: must be unset with crane.model = single (a single pendulum has no hook)"
    );
    s.planner.robust.as_mut().unwrap().sling_length = None;
    s.planner.robust.as_mut().unwrap().hook_mass = None;
    s.validate().unwrap();
}

/// `with_plant` changes the plant and nothing else; `with_ideal_plant` is it with the
/// default plant.
#[test]
fn with_plant_replaces_only_the_plant() {
    let mut s = robust_paper();
    s.plant.wind_force = 3.0;
    let plant = Plant {
        sling_length: Some(0.5),
        payload_mass: Some(5.0),
        ..Plant::default()
    };
    let w = s.with_plant(plant.clone());
    assert_eq!(w.plant, plant);
    assert_eq!(
        Scenario {
            plant: s.plant.clone(),
            ..w.clone()
        },
        s
    );
    assert_eq!(w.plant.crane(&w.crane).sling_length, 0.5);
    assert_eq!(s.with_ideal_plant(), s.with_plant(Plant::default()));
}
