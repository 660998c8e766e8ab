//! Usage errors whatever the command: exit 2 and one short, escaped `dpcrane: ` line that
//! names the field, the value and the rule (clap's errors too), a field set twice, and
//! the messages a new user meets.

use std::fs;
use std::process::Stdio;

mod common;
use common::*;

#[test]
fn invalid_input_exits_2_naming_the_field() {
    let e = fails(&["plan", "--set", "crane.payload_mas=5"], 2);
    assert!(e.contains("crane.payload_mas"), "{e}");
    let e = fails(&["plan", "--set", "crane.payload_mass=heavy"], 2);
    assert!(
        e.contains("crane.payload_mass") && e.contains("heavy"),
        "{e}"
    );
    let e = fails(&["plan", "--set", "crane.payload_mass"], 2);
    assert!(e.contains("KEY=VALUE"), "{e}");
    let e = fails(&["plan", "--set", "crane.payload_mass=-1"], 2);
    assert!(e.contains("crane.payload_mass = -1"), "{e}");
    let e = fails(&["simulate", "--set", "limits.payload_swing_deg=0"], 2);
    assert!(e.contains("limits.payload_swing_deg"), "{e}");
    let e = fails(&["scenario", "--set", "crane.payload_mass=-1"], 2);
    assert!(e.contains("crane.payload_mass"), "{e}");

    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("typo.toml");
    fs::write(
        &f,
        ok(&["scenario"]).replace("payload_mass =", "payload_mas ="),
    )
    .unwrap();
    let e = fails(&["plan", "--scenario", p(&f)], 2);
    assert!(e.contains("payload_mas") && e.contains("typo.toml"), "{e}");

    let missing = dir.path().join("missing.toml");
    let e = fails(&["plan", "--scenario", p(&missing)], 2);
    assert!(e.contains("missing.toml"), "{e}");

    // clap's own usage errors are 2 as well.
    clap_error(&["plan", "--format", "yaml"]);
    clap_error(&["nonsense"]);
}

/// User text in messages is escaped (ESC, newlines) and cut: one short line.
#[test]
fn messages_escape_and_cut_user_text() {
    let dir = tempfile::tempdir().unwrap();
    let long = "k".repeat(100_000);
    for arg in [
        "crane.pay\u{1b}[31mload\nmass=5".to_string(),
        format!("{long}=1"),
        "crane.payload_mass=\u{1b}]0;pwned\u{7}".to_string(),
    ] {
        let e = fails(&["plan", "--set", &arg], 2);
        assert!(!e.contains('\u{1b}') && !e.contains('\u{7}'), "{e:?}");
        assert!(e.len() < 600, "{} bytes", e.len());
    }
    let e = fails(&["plan", "--set", "crane.pay\u{1b}load\nx=5"], 2);
    assert!(e.contains("crane.pay\\u{1b}load\\nx"), "{e}");
    let e = fails(
        &[
            "sweep",
            "--vary",
            &format!("crane.payload_mass=1,{long}"),
            "--out",
            "x.csv",
        ],
        2,
    );
    assert!(e.len() < 1000, "{} bytes", e.len());
    let f = dir.path().join("s.toml");
    fs::write(
        &f,
        format!("[crane]\n\"\u{1b}[2J{}\" = 1\n", "y".repeat(900_000)),
    )
    .unwrap();
    let e = fails(&["plan", "--scenario", p(&f)], 2);
    assert!(
        !e.contains('\u{1b}') && e.len() < 1200,
        "{} bytes: {e:.200}",
        e.len()
    );
    let e = clap_error(&["plan", "--format", "x\u{1b}[31m"]);
    assert!(!e.contains('\u{1b}'), "{e:?}");
}

/// Clap's errors are one `dpcrane: ` line with exit 2 that keep the tip; a
/// negative number states the rule; help to a full device exits non-zero.
#[test]
fn argument_errors_are_one_line_and_help_checks_its_write() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("x.csv");
    let sweep = |extra: &[&str]| {
        let mut a = vec![
            "sweep",
            "--vary",
            "crane.payload_mass=1,2",
            "--out",
            p(&out),
        ];
        a.extend(extra);
        a.iter().map(|s| s.to_string()).collect::<Vec<_>>()
    };
    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            vec!["simulate".into(), "--dt".into(), "0".into()],
            "0 must be > 0",
        ),
        (
            vec!["simulate".into(), "--dt".into(), "-1".into()],
            "-1 must be > 0",
        ),
        (
            vec!["simulate".into(), "--settle".into(), "-1".into()],
            "-1 must be >= 0",
        ),
        (
            vec!["plan".into(), "--sample-dt".into(), "-0.5".into()],
            "-0.5 must be > 0",
        ),
        (
            vec!["simulate".into(), "--controller".into(), "mpc".into()],
            "possible values",
        ),
        (
            vec!["simulate".into(), "--record-every".into(), "0".into()],
            "from 1 to",
        ),
        (sweep(&["--jobs", "0"]), "from 1 to 1024"),
        (sweep(&["--chunk", "0"]), "from 1 to 1048576"),
        (sweep(&["--dt", "0.1"]), "--simulate"),
        (
            vec![
                "sweep".into(),
                "--vary".into(),
                "a=1".into(),
                "--out".into(),
                "".into(),
            ],
            "--out",
        ),
        (
            vec!["plna".into()],
            "tip: a similar subcommand exists: 'plan'",
        ),
        (
            vec!["plan".into(), "--sett".into(), "x=1".into()],
            "tip: a similar argument exists: '--set'",
        ),
        (vec![], "a command is required"),
    ];
    for (args, word) in cases {
        let a: Vec<&str> = args.iter().map(String::as_str).collect();
        let e = clap_error(&a);
        assert!(e.contains(word), "{a:?}: {e}");
    }
    assert!(ok(&["--help"]).contains("Usage: dpcrane"));
    let full = fs::OpenOptions::new()
        .write(true)
        .open("/dev/full")
        .unwrap();
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_dpcrane"))
        .arg("--help")
        .stdout(full)
        .stderr(Stdio::null())
        .status()
        .unwrap();
    assert_eq!(status.code(), Some(1), "{status:?}");
}

/// Negative numbers without a leading digit (`-.5`, `-inf`) reach the
/// value parser and get its rule, not clap's "unexpected argument".
#[test]
fn negative_option_values_get_the_rule() {
    for (args, rule) in [
        (vec!["simulate", "--dt", "-.5"], "must be > 0"),
        (vec!["simulate", "--dt", "-1e-300"], "must be > 0"),
        (vec!["simulate", "--settle", "-inf"], "is not finite"),
        (vec!["plan", "--sample-dt", "-inf"], "is not finite"),
        (vec!["plan", "--sample-dt", "-.5"], "must be > 0"),
    ] {
        let e = fails(&args, 2);
        assert!(
            e.contains(rule) && !e.contains("unexpected argument"),
            "{args:?}: {e}"
        );
    }
}

/// A huge or escape-laden option value gives one short, inert line.
#[test]
fn huge_option_values_give_short_escaped_lines() {
    let long = "x".repeat(3000);
    let esc = "\u{1b}[2J".repeat(300);
    let vary = format!("crane.payload_mass=1,{}", "y".repeat(100_000));
    for args in [
        vec!["simulate", "--dt", long.as_str()],
        vec!["simulate", "--dt", esc.as_str()],
        vec!["sweep", "--vary", vary.as_str(), "--out", "-"],
    ] {
        let e = fails(&args, 2);
        assert!(
            e.chars().count() < 340 && !e.contains('\u{1b}') && e.lines().count() == 1,
            "{} {e}",
            e.len()
        );
    }
}

/// A field set by a flag and by an axis, a sample or a `--set` is refused,
/// naming both.
#[test]
fn a_field_set_twice_is_refused_naming_both() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("rows.csv");
    for (args, a, b) in [
        (
            vec!["--duration", "10", "--vary", "planner.duration=9,11"],
            "--duration",
            "--vary planner.duration",
        ),
        (
            vec![
                "--duration",
                "10",
                "--set",
                "planner.duration=9",
                "--vary",
                "crane.payload_mass=1",
            ],
            "--duration",
            "--set planner.duration",
        ),
        (
            vec![
                "--set",
                "crane.payload_mass=2",
                "--vary",
                "crane.payload_mass=1,3",
            ],
            "--set crane.payload_mass",
            "--vary crane.payload_mass",
        ),
        (
            vec![
                "--duration",
                "10",
                "--sample",
                "planner.duration=uniform(9,11)",
                "--samples",
                "2",
            ],
            "--duration",
            "--sample planner.duration",
        ),
        (
            vec![
                "--method",
                "optimal",
                "--set",
                "planner.method=polynomial",
                "--vary",
                "crane.payload_mass=1",
            ],
            "--method",
            "--set planner.method",
        ),
    ] {
        let mut all = vec!["sweep", "--out", p(&out)];
        all.extend(args.iter().copied());
        let e = fails(&all, 2);
        assert!(
            e.contains(a) && e.contains(b) && e.contains("both set"),
            "{all:?}: {e}"
        );
        assert!(!out.exists());
    }
    for cmd in ["plan", "simulate"] {
        let e = fails(&[cmd, "--duration", "10", "--set", "planner.duration=9"], 2);
        assert!(
            e.contains("--duration") && e.contains("--set planner.duration"),
            "{e}"
        );
    }
    // A repeated `--set` of one field is refused too (tests/input_edges.rs).
}

/// The messages a new user meets.
#[test]
fn messages_name_the_distribution_the_field_list_and_the_nearest_field() {
    let dir = tempfile::tempdir().unwrap();
    let out = dir.path().join("rows.csv");
    let e = fails(
        &[
            "sweep",
            "--sample",
            "crane.payload_mass=uniform(1;2)",
            "--samples",
            "2",
            "--out",
            p(&out),
        ],
        2,
    );
    assert!(e.contains("invalid distribution"), "{e}");
    assert!(!e.contains("invalid scenario"), "{e}");
    let e = fails(&["plan", "--set", "crane.payload_mas=2"], 2);
    assert!(
        e.contains("`dpcrane scenario --fields`")
            && e.contains("did you mean `crane.payload_mass`?"),
        "{e}"
    );
    let e = fails(&["plan", "--set", "zzzz=2"], 2);
    assert!(
        e.contains("`dpcrane scenario --fields`") && !e.contains("did you mean"),
        "{e}"
    );
    let e = fails(
        &[
            "sweep",
            "--vary",
            "limits.payload_swing_dg=1,2",
            "--out",
            p(&out),
        ],
        2,
    );
    assert!(
        e.contains("did you mean `limits.payload_swing_deg`?"),
        "{e}"
    );
    // DPCRANE_SIMD: an unknown name is one warning line on stderr naming the accepted
    // values; the command still runs.
    let o = dpcrane()
        .env("DPCRANE_SIMD", "bogus")
        .args(["scenario", "--fields"])
        .output()
        .unwrap();
    assert!(o.status.success());
    let err = String::from_utf8(o.stderr).unwrap();
    assert_eq!(err.lines().count(), 1, "{err}");
    assert!(
        err.starts_with("dpcrane: warning: DPCRANE_SIMD=bogus")
            && err.contains("generic, avx2, avx512"),
        "{err}"
    );
    let o = dpcrane()
        .env("DPCRANE_SIMD", "generic")
        .args(["scenario", "--fields"])
        .output()
        .unwrap();
    assert!(o.stderr.is_empty());
}
