//! End-to-end tests of the `dpcrane` binary.

use std::collections::BTreeSet;
use std::fs;
use std::io::Read;
use std::path::Path;
use std::process::Stdio;
use std::time::{Duration, Instant};

use assert_cmd::Command;
use dpcrane_core::plan::SAMPLE_COLUMNS;
use dpcrane_core::simulate::SERIES_COLUMNS;
use dpcrane_core::{Scenario, SimOptions};
use serde_json::Value;

fn dpcrane() -> Command {
    Command::cargo_bin("dpcrane").expect("the dpcrane binary is built")
}

struct Out {
    code: i32,
    stdout: String,
    stderr: String,
}

fn run(args: &[&str]) -> Out {
    let o = dpcrane().args(args).output().expect("dpcrane runs");
    let out = Out {
        code: o.status.code().expect("exited normally"),
        stdout: String::from_utf8(o.stdout).expect("utf-8 stdout"),
        stderr: String::from_utf8(o.stderr).expect("utf-8 stderr"),
    };
    assert!(
        !out.stderr.contains("panicked") && !out.stderr.contains("RUST_BACKTRACE"),
        "panic in {args:?}: {}",
        out.stderr
    );
    out
}

/// Runs and expects exit 0; returns stdout.
fn ok(args: &[&str]) -> String {
    let o = run(args);
    assert_eq!(o.code, 0, "{args:?} failed: {}", o.stderr);
    o.stdout
}

/// Runs and expects `code` with one `dpcrane: ` line on stderr; returns that line.
fn fails(args: &[&str], code: i32) -> String {
    let o = run(args);
    assert_eq!(
        o.code, code,
        "{args:?}: stdout {} stderr {}",
        o.stdout, o.stderr
    );
    assert!(o.stderr.starts_with("dpcrane: "), "{}", o.stderr);
    assert_eq!(o.stderr.trim_end().lines().count(), 1, "{}", o.stderr);
    assert!(o.stdout.is_empty(), "{}", o.stdout);
    o.stderr
}

/// A usage error that clap reports (exit 2, its own message).
fn clap_error(args: &[&str]) {
    let o = run(args);
    assert_eq!(o.code, 2, "{args:?}: {}", o.stderr);
    assert!(o.stderr.contains("error:"), "{args:?}: {}", o.stderr);
}

fn json(text: &str) -> Value {
    serde_json::from_str(text).unwrap_or_else(|e| panic!("not JSON ({e}): {text}"))
}

fn keys(v: &Value) -> BTreeSet<String> {
    v.as_object()
        .expect("a JSON object")
        .keys()
        .cloned()
        .collect()
}

fn set(names: &[&str]) -> BTreeSet<String> {
    names.iter().map(|s| s.to_string()).collect()
}

fn p(path: &Path) -> &str {
    path.to_str().expect("utf-8 path")
}

fn csv_rows(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut r = csv::Reader::from_path(path).expect("csv file");
    let header = r.headers().unwrap().iter().map(String::from).collect();
    let rows = r
        .records()
        .map(|x| x.unwrap().iter().map(String::from).collect())
        .collect();
    (header, rows)
}

fn no_temp_files(dir: &Path) {
    for e in fs::read_dir(dir).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().to_string();
        assert!(!name.ends_with(".tmp"), "temporary file left: {name}");
    }
}

// ---------------------------------------------------------------- scenario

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

// ---------------------------------------------------------------- plan

#[test]
fn plan_json_is_the_plan_report() {
    let v = json(&ok(&["plan", "--format", "json"]));
    assert_eq!(
        keys(&v),
        set(&[
            "transport_time",
            "obstacle_time",
            "active_constraint",
            "usage",
            "feasibility_checks",
            "method",
            "crossings",
            "infeasible_below",
        ])
    );
    let core = dpcrane_core::plan(&Scenario::paper()).unwrap();
    let t = v["transport_time"].as_f64().unwrap();
    assert!((t - core.transport_time).abs() <= 1e-12 * t, "{t}");
    assert!(t > 8.0 && t < 11.0, "{t}");
    assert_eq!(v["method"], "polynomial");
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

// ---------------------------------------------------------------- simulate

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

// ---------------------------------------------------------------- sweep

const AXES: [&str; 4] = [
    "--vary",
    "crane.payload_mass=-1,1,2",
    "--vary",
    "search.upper=1,20",
];

#[test]
fn sweep_rows_statuses_and_order_are_deterministic_across_job_counts() {
    let dir = tempfile::tempdir().unwrap();
    let f1 = dir.path().join("j1.csv");
    let f2 = dir.path().join("j2.csv");
    let mut a1 = AXES.to_vec();
    a1.insert(0, "sweep");
    let mut a2 = a1.clone();
    a1.extend(["--out", p(&f1), "--jobs", "1"]);
    a2.extend(["--out", p(&f2), "--jobs", "2", "--chunk", "2"]);
    let o = run(&a1);
    assert_eq!(o.code, 0, "{}", o.stderr);
    for word in [
        "6 points",
        "2 ok",
        "2 infeasible",
        "2 invalid",
        "points/s",
        " s,",
    ] {
        assert!(
            o.stderr.contains(word),
            "summary lacks {word}: {}",
            o.stderr
        );
    }
    assert!(o.stdout.is_empty());
    ok(&a2);
    assert_eq!(fs::read(&f1).unwrap(), fs::read(&f2).unwrap());

    let (header, rows) = csv_rows(&f1);
    assert_eq!(
        header[..4],
        ["crane.payload_mass", "search.upper", "status", "error"]
    );
    assert!(header.contains(&"transport_time".to_string()));
    assert!(!header.contains(&"max_payload_swing_deg".to_string()));
    assert_eq!(rows.len(), 3 * 2);
    let got: Vec<(&str, &str, &str)> = rows
        .iter()
        .map(|r| (r[0].as_str(), r[1].as_str(), r[2].as_str()))
        .collect();
    assert_eq!(
        got,
        [
            ("-1", "1", "invalid"),
            ("-1", "20", "invalid"),
            ("1", "1", "infeasible"),
            ("1", "20", "ok"),
            ("2", "1", "infeasible"),
            ("2", "20", "ok"),
        ]
    );
    assert!(rows[0][3].contains("crane.payload_mass"), "{:?}", rows[0]);
    assert!(rows[2][3].contains("infeasible"), "{:?}", rows[2]);
    assert!(rows[3][3].is_empty());
    let t_ok: f64 = rows[3][4].parse().unwrap();
    let core = dpcrane_core::plan(&Scenario::paper()).unwrap();
    assert_eq!(t_ok, core.transport_time);
    assert!(rows.iter().all(|r| r.len() == header.len()));

    // Without --resume an existing file is overwritten.
    ok(&a2);
    assert_eq!(fs::read(&f1).unwrap(), fs::read(&f2).unwrap());
}

#[test]
fn sweep_with_simulate_adds_the_metric_columns() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("sim.csv");
    ok(&[
        "sweep",
        "--vary",
        "crane.payload_mass=1,-1",
        "--simulate",
        "--controller",
        "flatness_pd",
        "--dt",
        "0.01",
        "--settle",
        "1",
        "--out",
        p(&f),
    ]);
    let (header, rows) = csv_rows(&f);
    let k = header
        .iter()
        .position(|h| h == "max_payload_swing_deg")
        .unwrap();
    assert!(header.contains(&"residual_payload_swing_deg".to_string()));
    assert_eq!(rows.len(), 2);
    assert_eq!(rows[0][1], "ok");
    assert!(rows[0][k].parse::<f64>().unwrap() > 0.0);
    assert_eq!(rows[1][1], "invalid");
    assert!(rows[1][k].is_empty());
}

#[test]
fn sweep_resume_after_a_cut_row_equals_the_uninterrupted_file() {
    let dir = tempfile::tempdir().unwrap();
    let full = dir.path().join("full.csv");
    let args = |out: &Path, resume: bool| {
        let mut v = vec![
            "sweep".to_string(),
            "--vary".into(),
            "crane.payload_mass=-1:2:4".into(),
            "--vary".into(),
            "limits.payload_swing_deg=1,2,3".into(),
            "--vary".into(),
            "search.upper=1,20".into(),
            "--chunk".into(),
            "5".into(),
            "--out".into(),
            p(out).to_string(),
        ];
        if resume {
            v.push("--resume".into());
        }
        v
    };
    let a = args(&full, false);
    ok(&a.iter().map(String::as_str).collect::<Vec<_>>());
    let bytes = fs::read(&full).unwrap();
    let text = String::from_utf8(bytes.clone()).unwrap();
    assert_eq!(text.lines().count(), 1 + 4 * 3 * 2);

    // Line starts; cut in the header, at a row boundary, and in the middle of rows.
    let starts: Vec<usize> = std::iter::once(0)
        .chain(text.match_indices('\n').map(|(i, _)| i + 1))
        .collect();
    let mut cuts = vec![0, 10, starts[1], starts[1] + 1, starts[7], bytes.len() - 1];
    for r in [2, 5, 13, 20] {
        cuts.push((starts[r] + starts[r + 1]) / 2);
    }
    cuts.push(bytes.len());
    for cut in cuts {
        let part = dir.path().join(format!("cut{cut}.csv"));
        fs::write(&part, &bytes[..cut]).unwrap();
        let a = args(&part, true);
        let o = run(&a.iter().map(String::as_str).collect::<Vec<_>>());
        assert_eq!(o.code, 0, "cut at {cut}: {}", o.stderr);
        assert_eq!(
            fs::read(&part).unwrap(),
            bytes,
            "resumed file differs (cut at {cut})"
        );
    }

    // A missing file with --resume is a fresh start.
    let fresh = dir.path().join("fresh.csv");
    let a = args(&fresh, true);
    ok(&a.iter().map(String::as_str).collect::<Vec<_>>());
    assert_eq!(fs::read(&fresh).unwrap(), bytes);
}

#[test]
fn sweep_resume_rejects_a_file_of_another_sweep() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("s.csv");
    let mut a = vec!["sweep"];
    a.extend(AXES);
    a.extend(["--out", p(&f)]);
    ok(&a);
    let before = fs::read(&f).unwrap();

    let mut b = a.clone();
    b.extend(["--resume", "--simulate"]);
    let e = fails(&b, 2);
    assert!(
        e.contains("header") && e.contains("final_trolley_error"),
        "{e}"
    );

    let e = fails(
        &[
            "sweep",
            "--vary",
            "crane.payload_mass=-1,1,2",
            "--vary",
            "search.lower=0,1",
            "--out",
            p(&f),
            "--resume",
        ],
        2,
    );
    assert!(
        e.contains("search.lower") && e.contains("search.upper"),
        "{e}"
    );

    let e = fails(
        &[
            "sweep",
            "--vary",
            "crane.payload_mass=-2,1,2",
            "--vary",
            "search.upper=1,20",
            "--out",
            p(&f),
            "--resume",
        ],
        2,
    );
    assert!(e.contains("crane.payload_mass = -1"), "{e}");
    assert_eq!(
        fs::read(&f).unwrap(),
        before,
        "a rejected resume changed the file"
    );
}

fn complete_rows(path: &Path) -> usize {
    let mut s = String::new();
    if let Ok(mut f) = fs::File::open(path) {
        let _ = f.read_to_string(&mut s);
    }
    s.matches('\n').count().saturating_sub(1)
}

#[test]
fn sweep_killed_with_sigkill_resumes_to_the_uninterrupted_rows() {
    let dir = tempfile::tempdir().unwrap();
    let full = dir.path().join("full.csv");
    let killed = dir.path().join("killed.csv");
    let total = 60 * 50;
    let args = |out: &Path| {
        vec![
            "sweep".to_string(),
            "--vary".into(),
            "crane.payload_mass=1:2:60".into(),
            "--vary".into(),
            "crane.hook_mass=4:6:50".into(),
            "--out".into(),
            p(out).to_string(),
        ]
    };

    let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_dpcrane"))
        .args(args(&killed))
        .args(["--jobs", "1", "--chunk", "20"])
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .spawn()
        .unwrap();
    let t0 = Instant::now();
    while complete_rows(&killed) < 100 {
        assert!(child.try_wait().unwrap().is_none(), "the sweep ended early");
        assert!(t0.elapsed() < Duration::from_secs(30), "no rows appeared");
        std::thread::sleep(Duration::from_millis(2));
    }
    child.kill().unwrap(); // SIGKILL
    let status = child.wait().unwrap();
    assert!(!status.success(), "the sweep finished before it was killed");
    let at_kill = complete_rows(&killed);
    assert!(at_kill >= 100 && at_kill < total, "{at_kill}");

    let mut a = args(&killed);
    a.extend(["--resume".into(), "--jobs".into(), "2".into()]);
    let o = run(&a.iter().map(String::as_str).collect::<Vec<_>>());
    assert_eq!(o.code, 0, "{}", o.stderr);
    assert!(
        o.stderr.contains("kept from the existing file"),
        "{}",
        o.stderr
    );

    let a = args(&full);
    ok(&a.iter().map(String::as_str).collect::<Vec<_>>());
    let (h1, r1) = csv_rows(&full);
    let (h2, r2) = csv_rows(&killed);
    assert_eq!(h1, h2);
    assert_eq!(r1.len(), total);
    assert_eq!(r1, r2);
    assert_eq!(fs::read(&full).unwrap(), fs::read(&killed).unwrap());
}

#[test]
fn sweep_usage_errors() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("s.csv");
    let out = p(&f);
    let e = fails(
        &["sweep", "--vary", "crane.payload_mas=1,2", "--out", out],
        2,
    );
    assert!(e.contains("crane.payload_mas"), "{e}");
    let e = fails(
        &["sweep", "--vary", "crane.payload_mass=1:2", "--out", out],
        2,
    );
    assert!(e.contains("crane.payload_mass=1:2"), "{e}");
    let e = fails(
        &[
            "sweep",
            "--vary",
            "crane.payload_mass=1,2",
            "--vary",
            "crane.payload_mass=3",
            "--out",
            out,
        ],
        2,
    );
    assert!(e.contains("more than once"), "{e}");
    // clap: --vary and --out are required, --controller needs --simulate.
    clap_error(&["sweep", "--out", out]);
    clap_error(&["sweep", "--vary", "crane.payload_mass=1,2"]);
    clap_error(&[
        "sweep",
        "--vary",
        "crane.payload_mass=1,2",
        "--out",
        out,
        "--controller",
        "pd",
    ]);
    clap_error(&[
        "sweep",
        "--vary",
        "crane.payload_mass=1,2",
        "--out",
        out,
        "--jobs",
        "0",
    ]);
}

// ---------------------------------------------------------------- errors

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

#[test]
fn infeasible_plan_exits_1() {
    let e = fails(&["plan", "--set", "search.upper=1"], 1);
    assert!(e.contains("infeasible"), "{e}");
    fails(&["plan", "--set", "search.upper=1", "--format", "json"], 1);
    fails(&["simulate", "--set", "search.upper=1"], 1);
}

#[test]
fn closed_stdout_is_a_quiet_exit() {
    // A fine grid makes planning slow enough that the pipe is closed before the output.
    for args in [
        vec!["plan", "--set", "search.grid_points=200001"],
        vec![
            "plan",
            "--set",
            "search.grid_points=200001",
            "--format",
            "json",
        ],
        vec!["scenario"],
        vec!["simulate", "--dt", "0.01", "--settle", "1"],
    ] {
        let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_dpcrane"))
            .args(&args)
            .stdout(Stdio::piped())
            .stderr(Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stdout.take());
        let o = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&o.stderr);
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert!(err.is_empty(), "{args:?}: {err}");
        assert_eq!(o.status.code(), Some(0), "{args:?}: {err}");
    }
}

#[test]
fn unwritable_outputs_exit_1_naming_the_path() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("no-such-dir").join("t.csv");
    let e = fails(&["plan", "--trajectory", p(&f)], 1);
    assert!(e.contains("no-such-dir"), "{e}");
    let e = fails(
        &["sweep", "--vary", "crane.payload_mass=1,2", "--out", p(&f)],
        1,
    );
    assert!(e.contains("no-such-dir"), "{e}");
    // A failed plan writes no trajectory.
    let g = dir.path().join("t.csv");
    fails(
        &["plan", "--set", "search.upper=1", "--trajectory", p(&g)],
        1,
    );
    assert!(!g.exists());
    no_temp_files(dir.path());
}
