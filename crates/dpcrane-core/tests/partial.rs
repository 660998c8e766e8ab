//! Partial scenario texts: a file gives only what differs from the paper's scenario or
//! from the file its `base` names; the rest is the base's, field by field
//! (`dpcrane_core::scenario::io`).

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

use dpcrane_core::scenario::{TextFormat, MAX_BASE_DEPTH};
use dpcrane_core::{plan, Scenario};

#[test]
fn an_empty_text_is_the_paper_scenario() {
    assert_eq!(Scenario::from_toml_str("").unwrap(), Scenario::paper());
    assert_eq!(Scenario::from_json_str("{}").unwrap(), Scenario::paper());
}

#[test]
fn a_section_gives_only_what_differs() {
    let s = Scenario::from_toml_str("[crane]\npayload_mass = 2.0\n").unwrap();
    let mut want = Scenario::paper();
    want.crane.payload_mass = 2.0;
    assert_eq!(s, want, "the paper's wall stays: the text writes no [task]");
    let j = Scenario::from_json_str(r#"{"limits": {"hoist_velocity": 1.5}}"#).unwrap();
    let mut want = Scenario::paper();
    want.limits.hoist_velocity = Some(1.5);
    assert_eq!(j, want);
    // A single pendulum without hook and sling, as before.
    let single = Scenario::from_toml_str("[crane]\nmodel = \"single\"\n").unwrap();
    assert_eq!(single.crane.hook_mass, 5.0);
    assert_eq!(single.crane.sling_length, 0.4);
}

#[test]
fn a_task_of_its_own_has_no_paper_wall_and_plans() {
    let s = Scenario::from_toml_str("# a longer move\n[task]\ntarget = 3.0\n").unwrap();
    let mut want = Scenario::paper();
    want.task.target = 3.0;
    want.task.obstacle_position = None;
    want.task.obstacle_top = None;
    assert_eq!(s, want);
    let p = plan(&s).unwrap();
    assert!(p.transport_time > 0.0 && p.usage.max() <= 1.0);
    assert!(p.obstacle_time.is_none());
    // Boxes without a [task]: the paper's task, without its wall.
    let b = Scenario::from_toml_str("[[obstacles]]\nleft = 0.4\nright = 0.6\ntop = 1.5\n").unwrap();
    assert_eq!(b.task.obstacle_position, None);
    assert_eq!(b.task.target, 1.5);
    assert_eq!(b.obstacles.len(), 1);
    assert_eq!(b.obstacle_spans().len(), 1);
}

#[test]
fn written_scenarios_read_back_exactly_with_or_without_the_wall() {
    let mut no_wall = Scenario::paper();
    no_wall.task.obstacle_position = None;
    no_wall.task.obstacle_top = None;
    no_wall.crane.payload_mass = 3.5;
    for s in [Scenario::paper(), no_wall] {
        assert_eq!(Scenario::from_toml_str(&s.to_toml_string()).unwrap(), s);
        assert_eq!(Scenario::from_json_str(&s.to_json_string()).unwrap(), s);
        assert_eq!(Scenario::from_toml_str(&s.to_toml_template()).unwrap(), s);
    }
}

#[test]
fn unknown_keys_and_repeated_keys_are_still_refused() {
    let e = Scenario::from_toml_str("[crane]\ntrolly_mass = 3\n")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("`crane.trolly_mass`: unknown field")
            && e.contains("did you mean `crane.trolley_mass`?")
            && e.contains("(line 2, column 1)"),
        "{e}"
    );
    // The hint comes before the list of valid keys, so the message cap keeps it.
    for (text, near) in [
        ("[limits]\nhoist_velocty = 1.0\n", "limits.hoist_velocity"),
        (
            "[planner.optimal]\nhoist_degre = 9\n",
            "planner.optimal.hoist_degree",
        ),
    ] {
        let e = Scenario::from_toml_str(text).unwrap_err().to_string();
        assert!(e.contains(&format!("did you mean `{near}`?")), "{e}");
    }
    let e = Scenario::from_json_str(r#"{"crane": {"payload_mass": 1, "payload_mass": 2}}"#)
        .unwrap_err()
        .to_string();
    assert!(e.contains("duplicate field `payload_mass`"), "{e}");
    // A repeated TOML key is named (the parser's own message says only "duplicate key").
    let e = Scenario::from_toml_str("[crane]\npayload_mass = 1\npayload_mass = 2\n")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("duplicate key `payload_mass`: a key may be given once (line 3, column 1)"),
        "{e}"
    );
    let e = Scenario::from_toml_str("[crane]\n[task]\n[crane]\n")
        .unwrap_err()
        .to_string();
    assert!(e.contains("duplicate key `crane`"), "{e}");
    // A misspelled table is named as the table, not as one of its fields.
    for (text, near) in [
        ("[limts]\ntrolley_velocity = 1\n", "limits"),
        ("[planner.optimle]\ndegree = 9\n", "planner.optimal"),
        ("plnt = 3\n", "plant"),
    ] {
        let e = Scenario::from_toml_str(text).unwrap_err().to_string();
        assert!(e.contains(&format!("did you mean `{near}`?")), "{e}");
    }
}

/// Files in memory for `from_text_over_files`: (identity, text) by path.
struct Files(BTreeMap<PathBuf, String>);

impl Files {
    fn new(files: &[(&str, &str)]) -> Self {
        Files(
            files
                .iter()
                .map(|(p, t)| (PathBuf::from(p), t.to_string()))
                .collect(),
        )
    }

    fn load(&self, path: &str) -> dpcrane_core::Result<Scenario> {
        let p = Path::new(path);
        let text = &self.0[p];
        let mut reader = |q: &Path| -> Result<(PathBuf, String), String> {
            // Lexical normalisation of `a/../b` as a canonical path would be.
            let mut n = PathBuf::new();
            for c in q.components() {
                match c {
                    std::path::Component::ParentDir => {
                        n.pop();
                    }
                    c => n.push(c),
                }
            }
            self.0
                .get(&n)
                .map(|t| (n.clone(), t.clone()))
                .ok_or_else(|| format!("cannot read {}: no such file", q.display()))
        };
        Scenario::from_text_over_files(
            text,
            TextFormat::of_path(p),
            p.parent().unwrap(),
            Some(p.to_path_buf()),
            &mut reader,
        )
    }
}

#[test]
fn a_base_file_is_merged_field_by_field_relative_to_the_file_that_names_it() {
    let files = Files::new(&[
        (
            "lab/crane.toml",
            "[crane]\ntrolley_mass = 30.0\npayload_mass = 2.0\n[task]\ntarget = 2.0\nobstacle_position = 0.9\nobstacle_top = 1.0\n",
        ),
        ("lab/moves/heavy.toml", "base = \"../crane.toml\"\n[crane]\npayload_mass = 4.0\n"),
        ("lab/moves/far.json", r#"{"base": "heavy.toml", "task": {"target": 3.0}}"#),
    ]);
    let heavy = files.load("lab/moves/heavy.toml").unwrap();
    let mut want = Scenario::paper();
    want.crane.trolley_mass = 30.0;
    want.crane.payload_mass = 4.0;
    want.task.target = 2.0;
    want.task.obstacle_position = Some(0.9);
    want.task.obstacle_top = Some(1.0);
    assert_eq!(
        heavy, want,
        "the base's task and wall stay: heavy.toml writes no [task]"
    );
    let far = files.load("lab/moves/far.json").unwrap();
    want.task.target = 3.0;
    assert_eq!(
        far, want,
        "a base file's wall is the user's: a [task] over it keeps it"
    );
    // Without a reader the core refuses a base, naming it.
    let e = Scenario::from_toml_str("base = \"x.toml\"\n")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("`base = \"x.toml\"`: a base file is read by"),
        "{e}"
    );
}

#[test]
fn bad_base_files_are_refused_naming_the_base() {
    let files = Files::new(&[
        ("a.toml", "base = \"b.toml\"\n"),
        ("b.toml", "base = \"a.toml\"\n"),
        ("missing.toml", "base = \"nowhere.toml\"\n"),
        ("number.toml", "base = 3\n"),
        ("typo.toml", "base = \"bad.toml\"\n"),
        ("bad.toml", "[crane]\npayload_mass = \"heavy\"\n"),
        ("self.toml", "base = \"self.toml\"\n"),
    ]);
    let e = files.load("a.toml").unwrap_err().to_string();
    assert!(e.contains("cycle (a.toml -> b.toml -> a.toml)"), "{e}");
    let e = files.load("self.toml").unwrap_err().to_string();
    assert!(e.contains("cycle (self.toml -> self.toml)"), "{e}");
    let e = files.load("missing.toml").unwrap_err().to_string();
    assert!(
        e.contains("`base = \"nowhere.toml\"`: cannot read nowhere.toml: no such file"),
        "{e}"
    );
    let e = files.load("number.toml").unwrap_err().to_string();
    assert!(
        e.contains("`base`: expected the path of a scenario file"),
        "{e}"
    );
    let e = files.load("typo.toml").unwrap_err().to_string();
    assert!(
        e.contains("in base file bad.toml: `crane.payload_mass`: invalid type: string"),
        "{e}"
    );
    // A chain longer than MAX_BASE_DEPTH.
    let chain: Vec<(String, String)> = (0..=MAX_BASE_DEPTH + 1)
        .map(|i| {
            (
                format!("c{i}.toml"),
                format!("base = \"c{}.toml\"\n", i + 1),
            )
        })
        .chain([(format!("c{}.toml", MAX_BASE_DEPTH + 2), String::new())])
        .collect();
    let refs: Vec<(&str, &str)> = chain
        .iter()
        .map(|(a, b)| (a.as_str(), b.as_str()))
        .collect();
    let e = Files::new(&refs).load("c0.toml").unwrap_err().to_string();
    assert!(
        e.contains("in base file c8.toml: `base = \"c9.toml\"`: more than 8 base files"),
        "{e}"
    );
    // A chain of MAX_BASE_DEPTH is read.
    let ok = &refs[refs.len() - MAX_BASE_DEPTH - 1..];
    let first = ok[0].0;
    assert_eq!(Files::new(ok).load(first).unwrap(), Scenario::paper());
}
