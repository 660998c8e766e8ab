//! Fuzzing of scenario parsing and planning: parse → validate → plan must never
//! panic, whatever the text.
//!
//! Inputs: random bytes and TOML-ish strings; random edits of the paper's TOML and JSON
//! (delete / insert / replace characters, duplicate / delete / swap lines, values replaced
//! by wrong types, huge numbers, `nan` / `inf` literals, renamed and unknown keys); random
//! JSON values; the paper's JSON tree with random leaves replaced (also re-encoded as
//! TOML). Every text that does not parse must give `Error::Parse` of the right format
//! with a message; an unknown key must be named; a parsed scenario must round-trip
//! through TOML and be either valid — then `plan` gives a finite plan or a typed
//! infeasibility — or `Error::Invalid` naming dotted fields.
//!
//! Case counts are bounded so the file runs in a few seconds in release. Run longer with
//! `PROPTEST_CASES=N` (every property then runs N cases), e.g.
//! `PROPTEST_CASES=200000 cargo test --release --test fuzz_scenario -- --nocapture`.
//! Failures are not persisted to files; the shrunk input is printed.
//!
//! Two bounds keep planning fast and are the only inputs not taken as parsed: a parsed
//! `search.grid_points` above 20001 is lowered to 20001 before planning, and scenarios
//! with `planner.method = "optimal"` are validated but not planned (the optimal planner
//! is covered, and its known panics pinned, in tests/reliability.rs).

mod common;

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicU32, Ordering};
use std::sync::Mutex;

use dpcrane_core::{plan, Error, Method, Scenario};
use proptest::prelude::*;
use proptest::test_runner::Config;
use serde_json::Value;

// ---------------------------------------------------------------------------------------
// Configuration and tallies
// ---------------------------------------------------------------------------------------

use common::cases;

fn config(default: u32) -> Config {
    common::config(default, 4096)
}

/// Outcome counters per property, printed after the last case.
struct Tally {
    name: &'static str,
    done: AtomicU32,
    counts: Mutex<BTreeMap<&'static str, u64>>,
}

impl Tally {
    const fn new(name: &'static str) -> Self {
        Self {
            name,
            done: AtomicU32::new(0),
            counts: Mutex::new(BTreeMap::new()),
        }
    }

    fn add(&self, key: &'static str) {
        *self.counts.lock().unwrap().entry(key).or_default() += 1;
    }

    fn case_done(&self, default: u32) {
        let target = cases(default);
        if self.done.fetch_add(1, Ordering::SeqCst) + 1 == target {
            let c = self.counts.lock().unwrap();
            let body = c
                .iter()
                .map(|(k, v)| format!("{k}={v}"))
                .collect::<Vec<_>>()
                .join(", ");
            eprintln!("[tally] {}: {target} cases: {body}", self.name);
        }
    }
}

// ---------------------------------------------------------------------------------------
// The pipeline and its checks
// ---------------------------------------------------------------------------------------

const SECTIONS: [&str; 8] = [
    "crane.",
    "task.",
    "limits.",
    "search.",
    "planner.",
    "control.",
    "plant.",
    "obstacles.",
];

#[derive(Clone, Copy, PartialEq, Debug)]
enum Format {
    Toml,
    Json,
}

fn parse(text: &str, format: Format) -> dpcrane_core::Result<Scenario> {
    match format {
        Format::Toml => Scenario::from_toml_str(text),
        Format::Json => Scenario::from_json_str(text),
    }
}

/// A parse error must be `Error::Parse` of the format, with a message.
fn check_parse_error(e: &Error, format: Format) -> Result<(), TestCaseError> {
    match e {
        Error::Parse { format: f, message } => {
            let want = match format {
                Format::Toml => "toml",
                Format::Json => "json",
            };
            prop_assert_eq!(*f, want);
            prop_assert!(!message.trim().is_empty(), "empty parse message");
            let shown = e.to_string();
            prop_assert!(
                shown.starts_with(&format!("cannot parse scenario ({want}): ")),
                "{shown}"
            );
            Ok(())
        }
        other => Err(TestCaseError::fail(format!(
            "parsing gave a non-parse error: {other:?}"
        ))),
    }
}

/// Debug text compares NaN equal to NaN (PartialEq does not).
fn same(a: &Scenario, b: &Scenario) -> bool {
    format!("{a:?}") == format!("{b:?}")
}

/// Parses, and on success round-trips and validates and plans. Returns the outcome.
fn pipeline(text: &str, format: Format, tally: &Tally) -> Result<(), TestCaseError> {
    match parse(text, format) {
        Err(e) => {
            check_parse_error(&e, format)?;
            tally.add("parse_error");
            Ok(())
        }
        Ok(s) => {
            tally.add("parsed");
            check_parsed(s, tally)
        }
    }
}

/// Everything a parsed scenario must satisfy.
fn check_parsed(mut s: Scenario, tally: &Tally) -> Result<(), TestCaseError> {
    // TOML keeps every value (nan/inf included) and every field.
    let toml = s.to_toml_string();
    match Scenario::from_toml_str(&toml) {
        Ok(back) => prop_assert!(same(&back, &s), "TOML round trip changed the scenario"),
        Err(e) => {
            return Err(TestCaseError::fail(format!(
                "TOML of a parsed scenario does not parse: {e}\n{toml}"
            )))
        }
    }
    let _ = s.field_paths();
    let _ = s.to_json_string();
    let violations = s.violations();
    match s.validate() {
        Err(e) => {
            let Error::Invalid(v) = &e else {
                return Err(TestCaseError::fail(format!("validate: {e:?}")));
            };
            prop_assert_eq!(v, &violations);
            let msg = e.to_string();
            prop_assert!(msg.starts_with("invalid scenario: "), "{msg}");
            for x in v {
                prop_assert!(
                    SECTIONS.iter().any(|p| x.field.starts_with(p)),
                    "violation names no dotted field: {x}"
                );
                prop_assert!(msg.contains(&x.field));
            }
            // plan validates first: the same violations.
            match plan(&s) {
                Err(Error::Invalid(w)) => prop_assert_eq!(&w, v),
                other => {
                    return Err(TestCaseError::fail(format!(
                        "plan of an invalid scenario: {:?}",
                        other.map(|p| p.transport_time)
                    )))
                }
            }
            tally.add("invalid");
        }
        Ok(()) => {
            prop_assert!(violations.is_empty());
            if s.planner.method == Method::Optimal {
                tally.add("valid_optimal_not_planned");
                return Ok(());
            }
            if s.search.grid_points > 20_001 {
                s.search.grid_points = 20_001;
                tally.add("grid_lowered");
            }
            match plan(&s) {
                Ok(p) => {
                    let t = p.transport_time;
                    // T* is in the search interval, or is the fixed `planner.duration`.
                    let in_range = t <= s.search.upper || s.planner.duration == Some(t);
                    prop_assert!(t.is_finite() && t > 0.0 && in_range, "T* = {t}");
                    prop_assert!(p.usage.iter().all(|(_, u)| u.is_finite() && u <= 1.0));
                    for i in 0..=64 {
                        let ti = t * (-0.1 + 1.2 * i as f64 / 64.0);
                        if !ti.is_finite() {
                            // 1.1 T overflows for a `planner.duration` near f64::MAX.
                            continue;
                        }
                        let row = p.sample_row(ti);
                        prop_assert!(row.iter().all(|v| v.is_finite()), "t = {ti}: {row:?}");
                    }
                    tally.add("planned");
                }
                Err(e @ Error::Infeasible { .. }) => {
                    let msg = e.to_string();
                    prop_assert!(msg.starts_with("infeasible: "), "{msg}");
                    let Error::Infeasible { usage, .. } = &e else {
                        unreachable!()
                    };
                    prop_assert!(usage.iter().all(|(_, u)| !u.is_nan()), "{msg}");
                    tally.add("infeasible");
                }
                Err(e) => {
                    return Err(TestCaseError::fail(format!(
                        "plan of a valid scenario: {e:?}"
                    )))
                }
            }
        }
    }
    Ok(())
}

// ---------------------------------------------------------------------------------------
// Texts and edits
// ---------------------------------------------------------------------------------------

/// The base scenarios whose texts are mutated: the paper, and one using every optional
/// field and `[[obstacles]]`.
fn bases() -> Vec<Scenario> {
    let paper = Scenario::paper();
    let mut full = paper.clone();
    full.task.obstacle_position = None;
    full.task.obstacle_top = None;
    full.task.payload_half_height = 0.05;
    full.task.clearance = 0.02;
    full.obstacles = vec![
        dpcrane_core::scenario::Obstacle {
            left: 0.4,
            right: 0.7,
            top: 1.2,
        },
        dpcrane_core::scenario::Obstacle {
            left: 0.9,
            right: 1.0,
            top: 1.6,
        },
    ];
    full.limits.hoist_velocity = Some(2.0);
    full.limits.hoist_acceleration = Some(5.0);
    full.limits.trolley_acceleration = 2.0;
    full.search.upper = 100.0;
    full.limits.min_rope_length = Some(0.2);
    full.control.max_trolley_force = Some(500.0);
    full.control.max_hoist_force = Some(500.0);
    full.search.grid_points = 801;
    let mut fast = paper;
    fast.search.grid_points = 801;
    vec![fast, full]
}

/// Tokens inserted or put in place of a value (TOML and JSON spellings mixed on purpose).
const TOKENS: &[&str] = &[
    "nan",
    "+nan",
    "-nan",
    "inf",
    "+inf",
    "-inf",
    "NaN",
    "Infinity",
    "-Infinity",
    "1e400",
    "-1e400",
    "1e-400",
    "1e308",
    "-1e308",
    "5e-324",
    "0",
    "-0",
    "-1",
    "0.0",
    "1e300",
    "18446744073709551616",
    "9223372036854775807",
    "-9223372036854775808",
    "4294967296",
    "0x1F",
    "0o17",
    "0b101",
    "1_000",
    "1__0",
    "01",
    "1.",
    ".5",
    "1e",
    "true",
    "false",
    "null",
    "\"text\"",
    "\"1.5\"",
    "'lit'",
    "\"\"\"multi\nline\"\"\"",
    "[]",
    "[1, 2]",
    "{}",
    "{ a = 1 }",
    "{\"a\": 1}",
    "1979-05-27T07:32:00Z",
    "07:32:00",
    "\"optimal\"",
    "\"itp\"",
    "\"bisection\"",
    "\"polynomial\"",
    "\"\"",
    "\n",
    "=",
    "[",
    "]",
    "{",
    "}",
    ",",
    ":",
    "\"",
    "#",
    ".",
    "\n[crane]\n",
    "\n[[obstacles]]\nleft = 0.5\nright = 0.7\ntop = 1.0\n",
    "\n[task]\n",
    "\nbogus = 1\n",
    "\u{feff}",
    "\u{0}",
    "é",
    "\r\n",
    "\t",
];

#[derive(Debug, Clone)]
enum Edit {
    Delete(usize, usize),
    Insert(usize, String),
    ReplaceChar(usize, char),
    DuplicateLine(usize),
    DeleteLine(usize),
    SwapLines(usize, usize),
    /// The value of the n-th `key = value` / `"key": value` line := token.
    ReplaceValue(usize, String),
    /// The key of the n-th key line gets a suffix (an unknown key).
    RenameKey(usize, String),
}

/// Numbers in TOML/JSON spelling (most parse into a float field; some not into integers).
fn number() -> impl Strategy<Value = String> {
    prop_oneof![
        3 => any::<f64>().prop_map(|v| format!("{v:?}")),
        2 => prop::sample::select(vec![
            "0.0", "-0.0", "-1.0", "1e300", "-1e300", "1e-300", "5e-324", "1.7976931348623157e308",
            "0.5", "2.6", "20.0", "1e-9", "nan", "inf", "-inf", "3", "0", "-1", "4001", "31", "8",
        ]).prop_map(String::from),
        1 => (-1e4..1e4f64).prop_map(|v| format!("{v:?}")),
        1 => (0u64..100_000).prop_map(|v| v.to_string()),
    ]
}

fn token() -> impl Strategy<Value = String> {
    prop_oneof![
        4 => prop::sample::select(TOKENS).prop_map(String::from),
        1 => any::<f64>().prop_map(|v| format!("{v:?}")),
        1 => any::<i64>().prop_map(|v| v.to_string()),
        1 => "\\PC{0,6}",
    ]
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        2 => (any::<usize>(), 1usize..8).prop_map(|(p, n)| Edit::Delete(p, n)),
        2 => (any::<usize>(), token()).prop_map(|(p, t)| Edit::Insert(p, t)),
        2 => (any::<usize>(), any::<char>()).prop_map(|(p, c)| Edit::ReplaceChar(p, c)),
        1 => any::<usize>().prop_map(Edit::DuplicateLine),
        1 => any::<usize>().prop_map(Edit::DeleteLine),
        1 => (any::<usize>(), any::<usize>()).prop_map(|(a, b)| Edit::SwapLines(a, b)),
        3 => (any::<usize>(), token()).prop_map(|(i, t)| Edit::ReplaceValue(i, t)),
        8 => (any::<usize>(), number()).prop_map(|(i, t)| Edit::ReplaceValue(i, t)),
        1 => (any::<usize>(), "[a-z0-9_]{1,4}").prop_map(|(i, x)| Edit::RenameKey(i, x)),
    ]
}

/// Byte offset of the char boundary at or before `pos % (len + 1)`.
fn boundary(s: &str, pos: usize) -> usize {
    let mut p = pos % (s.len() + 1);
    while !s.is_char_boundary(p) {
        p -= 1;
    }
    p
}

/// The separator between key and value in a line of this format.
fn key_value(line: &str, format: Format) -> Option<(usize, usize)> {
    let sep = match format {
        Format::Toml => " = ",
        Format::Json => "\": ",
    };
    let i = line.find(sep)?;
    let value_start = i + sep.len();
    let rest = &line[value_start..];
    // JSON: keep the trailing comma, so only the value is replaced.
    let value_end = if format == Format::Json && rest.ends_with(',') {
        line.len() - 1
    } else {
        line.len()
    };
    (value_start <= value_end).then_some((value_start, value_end))
}

fn apply(text: &str, e: &Edit, format: Format) -> String {
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let n = lines.len().max(1);
    let kv_lines: Vec<usize> = (0..lines.len())
        .filter(|&i| key_value(&lines[i], format).is_some())
        .collect();
    match e {
        Edit::Delete(p, len) => {
            let a = boundary(text, *p);
            let b = boundary(text, a + len);
            let b = if b < a { text.len() } else { b };
            format!("{}{}", &text[..a], &text[b.max(a)..])
        }
        Edit::Insert(p, t) => {
            let a = boundary(text, *p);
            format!("{}{}{}", &text[..a], t, &text[a..])
        }
        Edit::ReplaceChar(p, c) => {
            let a = boundary(text, *p);
            let mut out = text[..a].to_string();
            let mut rest = text[a..].chars();
            rest.next();
            out.push(*c);
            out.extend(rest);
            out
        }
        Edit::DuplicateLine(i) => {
            if !lines.is_empty() {
                let l = lines[i % n].clone();
                lines.insert(i % n, l);
            }
            lines.join("\n")
        }
        Edit::DeleteLine(i) => {
            if !lines.is_empty() {
                lines.remove(i % n);
            }
            lines.join("\n")
        }
        Edit::SwapLines(a, b) => {
            if !lines.is_empty() {
                lines.swap(a % n, b % n);
            }
            lines.join("\n")
        }
        Edit::ReplaceValue(i, t) => {
            if let Some(&li) = kv_lines.get(i % kv_lines.len().max(1)) {
                let (a, b) = key_value(&lines[li], format).unwrap();
                lines[li].replace_range(a..b, t);
            }
            lines.join("\n")
        }
        Edit::RenameKey(i, x) => {
            if let Some(&li) = kv_lines.get(i % kv_lines.len().max(1)) {
                let l = &lines[li];
                let at = match format {
                    Format::Toml => l.find(" = "),
                    Format::Json => l.find("\": "),
                };
                if let Some(at) = at {
                    lines[li].insert_str(at, &format!("_{x}"));
                }
            }
            lines.join("\n")
        }
    }
}

fn text_of(s: &Scenario, format: Format) -> String {
    match format {
        Format::Toml => s.to_toml_string(),
        Format::Json => s.to_json_string(),
    }
}

/// Every key the scenario format knows (a random key is unknown if it is not one of these).
fn known_keys() -> Vec<String> {
    let mut keys: Vec<String> = Vec::new();
    for b in bases() {
        for p in b.field_paths() {
            for part in p.split('.') {
                keys.push(part.to_string());
            }
        }
    }
    keys.extend(["optimal", "obstacles"].map(String::from));
    keys.sort();
    keys.dedup();
    keys
}

// ---------------------------------------------------------------------------------------
// Properties
// ---------------------------------------------------------------------------------------

static BYTES: Tally = Tally::new("random_bytes");
static TOMLISH: Tally = Tally::new("random_tomlish_text");
static MUT_TOML: Tally = Tally::new("mutated_paper_toml");
static MUT_JSON: Tally = Tally::new("mutated_paper_json");
static UNKNOWN: Tally = Tally::new("unknown_keys_are_named");
static NONFINITE: Tally = Tally::new("toml_nan_inf_literals_are_named");
static JSON_VALUES: Tally = Tally::new("random_json_values");
static TREES: Tally = Tally::new("paper_tree_with_random_leaves");

proptest! {
    #![proptest_config(config(4096))]

    /// Random bytes (lossily decoded) as TOML and as JSON.
    #[test]
    fn random_bytes(bytes in prop::collection::vec(any::<u8>(), 0..600)) {
        let text = String::from_utf8_lossy(&bytes);
        pipeline(&text, Format::Toml, &BYTES)?;
        pipeline(&text, Format::Json, &BYTES)?;
        BYTES.case_done(4096);
    }

    /// Random text over TOML's and JSON's punctuation and the scenario's words, so that the
    /// parsers get past their first byte.
    #[test]
    fn random_tomlish_text(
        parts in prop::collection::vec(prop_oneof![
            3 => prop::sample::select(vec![
                "[crane]\n", "[task]\n", "[limits]\n", "[search]\n", "[planner]\n",
                "[planner.optimal]\n", "[control]\n", "[[obstacles]]\n", "trolley_mass = ",
                "payload_mass", "grid_points = ", "method = ", "\"crane\": {", "}", "{", "]",
                "[", ",", ":", " = ", "\n", "\"", "1.5", "-2", "nan", "inf", "4001", "\"optimal\"",
            ]).prop_map(String::from),
            1 => token(),
        ], 0..40),
    ) {
        let text: String = parts.concat();
        pipeline(&text, Format::Toml, &TOMLISH)?;
        pipeline(&text, Format::Json, &TOMLISH)?;
        TOMLISH.case_done(4096);
    }
}

proptest! {
    #![proptest_config(config(4096))]

    /// 1–4 random edits of the paper's (or the full example's) TOML.
    #[test]
    fn mutated_paper_toml(base in 0usize..2, edits in prop::collection::vec(edit(), 1..=4)) {
        let mut text = text_of(&bases()[base], Format::Toml);
        for e in &edits {
            text = apply(&text, e, Format::Toml);
        }
        pipeline(&text, Format::Toml, &MUT_TOML)?;
        MUT_TOML.case_done(4096);
    }

    /// 1–4 random edits of the paper's (or the full example's) pretty JSON.
    #[test]
    fn mutated_paper_json(base in 0usize..2, edits in prop::collection::vec(edit(), 1..=4)) {
        let mut text = text_of(&bases()[base], Format::Json);
        for e in &edits {
            text = apply(&text, e, Format::Json);
        }
        pipeline(&text, Format::Json, &MUT_JSON)?;
        MUT_JSON.case_done(4096);
    }

    /// An unknown key in any section (or at the top level) is a parse error naming it,
    /// in TOML and in JSON.
    #[test]
    fn unknown_keys_are_named(
        base in 0usize..2,
        line in any::<usize>(),
        key in "[a-z][a-z0-9_]{0,14}".prop_filter("unknown", |k| !known_keys().contains(k)),
        json in any::<bool>(),
    ) {
        let format = if json { Format::Json } else { Format::Toml };
        let text = text_of(&bases()[base], format);
        let mut lines: Vec<String> = text.lines().map(String::from).collect();
        // After a key line (same section), or after a section header / opening brace.
        let anchors: Vec<usize> = (0..lines.len())
            .filter(|&i| match format {
                Format::Toml => lines[i].contains(" = ") || lines[i].starts_with('['),
                // Inside an object: after its opening brace or after a `"key": value,`.
                Format::Json => {
                    let l = lines[i].trim_end();
                    l.ends_with('{') || (l.contains("\": ") && l.ends_with(','))
                }
            })
            .collect();
        let at = anchors[line % anchors.len()];
        let indent = lines[at].len() - lines[at].trim_start().len() + 2;
        let new = match format {
            Format::Toml => format!("{key} = 1"),
            Format::Json => format!("{}\"{key}\": 1,", " ".repeat(indent)),
        };
        lines.insert(at + 1, new);
        let text = lines.join("\n");
        match parse(&text, format) {
            Ok(_) => return Err(TestCaseError::fail(format!("unknown key `{key}` accepted:\n{text}"))),
            Err(e) => {
                check_parse_error(&e, format)?;
                prop_assert!(e.to_string().contains(&format!("`{key}`")), "{e}");
            }
        }
        UNKNOWN.add(if json { "json" } else { "toml" });
        UNKNOWN.case_done(4096);
    }

    /// TOML's `nan` / `inf` literals in place of any number: a float field parses and
    /// validation names it by its dotted path; an integer field is a parse error.
    #[test]
    fn toml_nan_inf_literals_are_named(
        base in 0usize..2,
        index in any::<usize>(),
        literal in prop::sample::select(vec!["nan", "+nan", "-nan", "inf", "+inf", "-inf"]),
    ) {
        let text = text_of(&bases()[base], Format::Toml);
        let mut lines: Vec<String> = text.lines().map(String::from).collect();
        // (line, dotted path) of every numeric `key = value` line.
        let mut section = String::new();
        let mut obstacle: i64 = -1;
        let mut numeric = Vec::new();
        for (i, l) in lines.iter().enumerate() {
            if l == "[[obstacles]]" {
                obstacle += 1;
                section = format!("obstacles.{obstacle}");
            } else if l.starts_with('[') {
                section = l.trim_matches(['[', ']']).to_string();
            } else if let Some((k, v)) = l.split_once(" = ") {
                if v.parse::<f64>().is_ok() {
                    numeric.push((i, format!("{section}.{k}"), v.contains('.')));
                }
            }
        }
        let (li, path, is_float) = numeric[index % numeric.len()].clone();
        let key = path.rsplit('.').next().unwrap().to_string();
        lines[li] = format!("{key} = {literal}");
        let text = lines.join("\n");
        match Scenario::from_toml_str(&text) {
            Ok(s) => {
                prop_assert!(is_float, "{path} = {literal} parsed into an integer field");
                let msg = s.validate().map(|_| String::new()).unwrap_or_else(|e| e.to_string());
                prop_assert!(msg.contains(&format!("{path} = ")), "{path} = {literal} not named: {msg}");
                check_parsed(s, &NONFINITE)?;
                NONFINITE.add("float_named");
            }
            Err(e) => {
                check_parse_error(&e, Format::Toml)?;
                prop_assert!(!is_float, "{path} = {literal}: {e}");
                NONFINITE.add("integer_parse_error");
            }
        }
        NONFINITE.case_done(4096);
    }
}

// --- random JSON values -------------------------------------------------------------------

fn json_scalar() -> impl Strategy<Value = Value> {
    prop_oneof![
        Just(Value::Null),
        any::<bool>().prop_map(Value::Bool),
        any::<i64>().prop_map(Value::from),
        any::<u64>().prop_map(Value::from),
        any::<f64>()
            .prop_map(|v| serde_json::Number::from_f64(v).map_or(Value::Null, Value::Number)),
        prop::sample::select(vec![
            0.0,
            -0.0,
            1e300,
            -1e300,
            1e-300,
            5e-324,
            f64::MAX,
            -1.0,
            0.5,
            2.6,
            4001.0,
            7.0
        ])
        .prop_map(Value::from),
        "\\PC{0,8}".prop_map(Value::String),
        prop::sample::select(vec![
            "optimal",
            "polynomial",
            "itp",
            "bisection",
            "none",
            "nan"
        ])
        .prop_map(|s| Value::String(s.into())),
    ]
}

/// JSON numbers of every size (and the integers of the integer fields).
fn json_number() -> impl Strategy<Value = Value> {
    prop_oneof![
        3 => any::<f64>().prop_map(|v| serde_json::Number::from_f64(v).map_or(Value::Null, Value::Number)),
        2 => prop::sample::select(vec![
            0.0, -0.0, -1.0, 1e300, -1e300, 1e-300, 5e-324, f64::MAX, 0.5, 2.6, 20.0, 1e-9,
        ]).prop_map(Value::from),
        1 => (-1e4..1e4f64).prop_map(Value::from),
        1 => prop_oneof![0u64..100_000, Just(u64::MAX), Just(10_000_001)].prop_map(Value::from),
        1 => any::<i64>().prop_map(Value::from),
    ]
}

fn key_name() -> impl Strategy<Value = String> {
    let known = known_keys();
    prop_oneof![
        3 => prop::sample::select(known),
        1 => "[a-z_]{0,10}",
    ]
}

/// TOML has no null: an absent key is its spelling of `None`.
fn without_nulls(v: &Value) -> Value {
    match v {
        Value::Object(m) => Value::Object(
            m.iter()
                .filter(|(_, x)| !x.is_null())
                .map(|(k, x)| (k.clone(), without_nulls(x)))
                .collect(),
        ),
        Value::Array(a) => Value::Array(a.iter().map(without_nulls).collect()),
        x => x.clone(),
    }
}

fn json_value() -> impl Strategy<Value = Value> {
    json_scalar().prop_recursive(4, 48, 8, |inner| {
        prop_oneof![
            prop::collection::vec(inner.clone(), 0..6).prop_map(Value::Array),
            prop::collection::btree_map(key_name(), inner, 0..8)
                .prop_map(|m| Value::Object(m.into_iter().collect())),
        ]
    })
}

proptest! {
    #![proptest_config(config(4096))]

    /// Arbitrary JSON documents (objects with the scenario's keys, nested up to 4 deep) as
    /// JSON, and — when TOML can express them — as TOML.
    #[test]
    fn random_json_values(v in json_value()) {
        pipeline(&v.to_string(), Format::Json, &JSON_VALUES)?;
        if let Ok(t) = toml::to_string(&without_nulls(&v)) {
            pipeline(&t, Format::Toml, &JSON_VALUES)?;
            JSON_VALUES.add("also_as_toml");
        }
        JSON_VALUES.case_done(4096);
    }

    /// The paper's JSON tree with 1–4 leaves replaced by random values, keys removed or
    /// unknown keys added; as JSON and as TOML.
    #[test]
    fn paper_tree_with_random_leaves(
        base in 0usize..2,
        changes in prop::collection::vec((any::<usize>(), prop_oneof![
            6 => json_number().prop_map(Some),
            3 => json_value().prop_map(Some),
            1 => Just(None),
        ], prop::bool::weighted(0.1)), 1..=4),
    ) {
        let b = &bases()[base];
        let paths = b.field_paths();
        let mut tree = serde_json::to_value(b).unwrap();
        for (i, new, unknown) in &changes {
            let path = &paths[i % paths.len()];
            let (parent, leaf) = path.rsplit_once('.').unwrap();
            let mut node = Some(&mut tree);
            for part in parent.split('.') {
                node = match node {
                    // An unset optional section ([planner.robust]): its fields are paths
                    // without a node in the tree; the change is skipped.
                    Some(Value::Object(m)) => m.get_mut(part),
                    Some(Value::Array(a)) => Some(&mut a[part.parse::<usize>().unwrap()]),
                    _ => None,
                };
            }
            if let Some(Value::Object(m)) = node {
                let key = if *unknown { format!("{leaf}_x") } else { leaf.to_string() };
                match new {
                    Some(v) => { m.insert(key, v.clone()); }
                    None => { m.remove(leaf); }
                }
            }
        }
        pipeline(&tree.to_string(), Format::Json, &TREES)?;
        if let Ok(t) = toml::to_string(&without_nulls(&tree)) {
            pipeline(&t, Format::Toml, &TREES)?;
            TREES.add("also_as_toml");
        }
        TREES.case_done(4096);
    }
}

/// The bases themselves parse, validate and plan in both formats (the fuzzers start from
/// valid texts).
#[test]
fn bases_are_valid_in_both_formats() {
    for b in bases() {
        for format in [Format::Toml, Format::Json] {
            let s = parse(&text_of(&b, format), format).unwrap();
            assert_eq!(s, b);
            plan(&s).unwrap();
        }
    }
}
