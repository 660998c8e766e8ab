//! End-to-end tests of the `dpcrane` binary.

use std::collections::BTreeSet;
use std::fs;
use std::io::Read;
use std::os::unix::process::ExitStatusExt;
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

/// A usage error that clap finds: exit 2 and one `dpcrane: ` line like every other
/// usage error (clap's message, tips and usage in it); returns the line.
fn clap_error(args: &[&str]) -> String {
    let e = fails(args, 2);
    assert!(!e.contains("error:"), "{args:?}: {e}");
    e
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
            "residual_hook_swing_amplitude_deg",
            "residual_payload_swing_amplitude_deg",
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
            "max_trolley_jerk",
            "max_hoist_jerk",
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
        fs::copy(fingerprint_of(&full), fingerprint_of(&part)).unwrap();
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

/// The fingerprint file beside a sweep file.
fn fingerprint_of(csv: &Path) -> std::path::PathBuf {
    let mut s = csv.as_os_str().to_owned();
    s.push(".sweep.json");
    s.into()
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

    // The test hook kills the sweep with SIGKILL right after its 137th row: the same
    // cut whatever the scheduling (a kill from outside would race the sweep's end).
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_dpcrane"))
        .args(args(&killed))
        .args(["--jobs", "1", "--chunk", "20"])
        .env("DPCRANE_TEST_KILL_AFTER_ROWS", "137")
        .stdout(Stdio::null())
        .stderr(Stdio::null())
        .status()
        .unwrap();
    {
        use std::os::unix::process::ExitStatusExt;
        assert_eq!(status.signal(), Some(9), "{status:?}");
    }
    assert_eq!(complete_rows(&killed), 137);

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
    // Every value of every axis is checked before the file is written, not only the
    // first: a fraction for a count field, in a list or inside a range.
    for vary in [
        "search.grid_points=401,4001,100.5",
        "search.grid_points=401:402:3",
    ] {
        let e = fails(
            &[
                "sweep",
                "--vary",
                "crane.payload_mass=1,2",
                "--vary",
                vary,
                "--out",
                out,
            ],
            2,
        );
        assert!(
            e.contains("search.grid_points") && (e.contains("100.5") || e.contains("401.5")),
            "{vary}: {e}"
        );
        assert!(!f.exists(), "{vary}: the file was written");
    }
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
fn the_plant_is_set_varied_and_refused_by_its_field_paths() {
    let e = fails(&["simulate", "--set", "plant.swing_damping=-0.1"], 2);
    assert!(
        e.contains("plant.swing_damping = -0.1: must be finite and >= 0"),
        "{e}"
    );
    let e = fails(&["simulate", "--set", "plant.wind_force=inf"], 2);
    assert!(
        e.contains("plant.wind_force") && e.contains("finite"),
        "{e}"
    );
    let e = fails(&["simulate", "--set", "plant.gust_time_constant=0"], 2);
    assert!(e.contains("plant.gust_time_constant = 0"), "{e}");
    // A plant value changes the simulation, not the plan.
    let residual = |args: &[&str]| {
        let mut a = vec!["simulate", "--controller", "prescribed", "--format", "json"];
        a.extend_from_slice(args);
        json(&ok(&a))["residual_payload_swing_deg"]
            .as_f64()
            .unwrap()
    };
    let nominal = residual(&[]);
    let long = residual(&["--set", "plant.sling_length=0.5"]);
    assert!(long > nominal, "{long} vs {nominal}");
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("wind.csv");
    ok(&[
        "sweep",
        "--vary",
        "plant.wind_force=0,1",
        "--simulate",
        "--controller",
        "pd",
        "--out",
        p(&f),
    ]);
    let (header, rows) = csv_rows(&f);
    let col = |name: &str| header.iter().position(|h| h == name).unwrap();
    let (t, amp) = (
        col("transport_time"),
        col("residual_payload_swing_amplitude_deg"),
    );
    assert_eq!(col("residual_payload_swing_deg") + 2, amp);
    assert_eq!(rows.len(), 2);
    assert_eq!(rows[0][t], rows[1][t]);
    assert_ne!(rows[0][amp], rows[1][amp]);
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

// ---------------------------------------------------------------- issue 16

/// A bounded wait that fails only on a real hang (minutes), never on a slow machine.
const HANG: Duration = Duration::from_secs(300);

/// Waits for `cond`, polling; panics only after [`HANG`].
fn wait_for(what: &str, mut cond: impl FnMut() -> bool) {
    let t0 = Instant::now();
    while !cond() {
        assert!(t0.elapsed() < HANG, "hung waiting for {what}");
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// Runs with a hang guard: a command that must end at once but loops fails the test
/// after minutes instead of blocking the suite.
fn run_bounded(args: &[&str]) -> Out {
    let o = dpcrane()
        .args(args)
        .timeout(HANG)
        .output()
        .expect("dpcrane runs");
    Out {
        code: o
            .status
            .code()
            .expect("exited normally, not by the hang guard"),
        stdout: String::from_utf8(o.stdout).expect("utf-8 stdout"),
        stderr: String::from_utf8(o.stderr).expect("utf-8 stderr"),
    }
}

/// 16.3, 16.12: absurd counts (2⁶⁴−1, a product of 2⁶⁴, 10¹² + 1) and ranges whose points
/// are not finite are refused with exit 2 before any work; a 10¹²-point range is
/// generated lazily: it starts streaming rows at once (killed after 5 by the test hook).
#[test]
fn sweep_absurd_counts_and_non_finite_ranges_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("x.csv");
    for (vary, word) in [
        (
            "crane.payload_mass=1:2:18446744073709551615",
            "COUNT 18446744073709551615",
        ),
        (
            "crane.payload_mass=1:2:1000000000001",
            "1000000000000 points",
        ),
        (
            "crane.payload_mass=1:2:1e12",
            "COUNT `1e12` is not a positive integer",
        ),
        ("crane.payload_mass=1e308:-1e308:3", "not all finite"),
        (
            "crane.payload_mass=-1.7e308:1.7e308:1000000000000",
            "not all finite",
        ),
    ] {
        let e = fails(&["sweep", "--vary", vary, "--out", p(&f)], 2);
        assert!(e.contains(word) && e.contains("vary"), "{vary}: {e}");
    }
    let e = fails(
        &[
            "sweep",
            "--vary",
            "crane.payload_mass=1:2:4294967296",
            "--vary",
            "crane.hook_mass=1:2:4294967296",
            "--out",
            p(&f),
        ],
        2,
    );
    assert!(e.contains("18446744073709551616 points"), "{e}");
    assert!(!f.exists(), "a refused sweep wrote its file");

    let status = std::process::Command::new(env!("CARGO_BIN_EXE_dpcrane"))
        .args(["sweep", "--vary", "crane.payload_mass=1:2:1000000000000"])
        .args(["--out", p(&f), "--jobs", "1", "--chunk", "5"])
        .env("DPCRANE_TEST_KILL_AFTER_ROWS", "5")
        .stderr(Stdio::null())
        .status()
        .unwrap();
    assert_eq!(status.signal(), Some(9), "{status:?}");
    let (h, rows) = csv_rows(&f);
    assert_eq!(h[0], "crane.payload_mass");
    let got: Vec<&str> = rows.iter().map(|r| r[0].as_str()).collect();
    assert_eq!(
        got,
        [
            "1",
            "1.000000000001",
            "1.000000000002",
            "1.000000000003",
            "1.000000000004"
        ]
    );
}

/// 16.5: --chunk and --jobs have upper bounds (stated in the message), a negative value
/// states the rule, and the largest chunk resumes a half-finished file to exactly its
/// rows (no duplicates: the core's `next + chunk` is checked).
#[test]
fn sweep_chunk_and_jobs_are_bounded_and_resume_never_duplicates() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("s.csv");
    let base = [
        "sweep",
        "--vary",
        "crane.payload_mass=-1:-2:100",
        "--out",
        p(&f),
    ];
    for (flag, value, rule) in [
        ("--chunk", "18446744073709551615", "from 1 to 1048576"),
        ("--chunk", "0", "from 1 to 1048576"),
        ("--chunk", "-1", "from 1 to 1048576"),
        ("--jobs", "5000", "from 1 to 1024"),
        ("--jobs", "-3", "from 1 to 1024"),
    ] {
        let mut a = base.to_vec();
        a.extend([flag, value]);
        let e = clap_error(&a);
        assert!(e.contains(flag) && e.contains(rule), "{e}");
    }
    let mut a = base.to_vec();
    a.extend(["--jobs", "1024"]);
    ok(&a);
    let whole = fs::read(&f).unwrap();
    assert_eq!(complete_rows(&f), 100);
    // Half the rows, then resume with the largest chunk.
    let text = String::from_utf8(whole.clone()).unwrap();
    let cut: usize = text.split_inclusive('\n').take(51).map(str::len).sum();
    fs::write(&f, &whole[..cut]).unwrap();
    let mut a = base.to_vec();
    a.extend(["--resume", "--chunk", "1048576"]);
    ok(&a);
    assert_eq!(fs::read(&f).unwrap(), whole);
}

/// 16.6: resuming with another base scenario (--set, another --scenario, --method) or
/// other simulation options is refused naming what differs, and leaves the file as it
/// was; a sweep file without its fingerprint file is refused too.
#[test]
fn sweep_resume_refuses_another_base_scenario_naming_the_difference() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("s.csv");
    let scen = dir.path().join("g.toml");
    fs::write(&scen, ok(&["scenario", "--set", "crane.gravity=9.81"])).unwrap();
    let axes = ["sweep", "--vary", "crane.payload_mass=1,2", "--out", p(&f)];
    let mut a = axes.to_vec();
    a.extend(["--simulate", "--dt", "0.01", "--settle", "1"]);
    ok(&a);
    let full = fs::read(&f).unwrap();
    // Half-finished: the header and one row.
    let text = String::from_utf8(full.clone()).unwrap();
    let cut: usize = text.split_inclusive('\n').take(2).map(str::len).sum();
    fs::write(&f, &full[..cut]).unwrap();
    let before = fs::read(&f).unwrap();
    for (extra, word) in [
        (
            vec!["--set", "crane.gravity=3"],
            "scenario.crane.gravity is 9.8 in the file but 3",
        ),
        (
            vec!["--scenario", p(&scen)],
            "scenario.crane.gravity is 9.8 in the file but 9.81",
        ),
        (vec!["--method", "optimal"], "scenario.planner.method"),
        (vec!["--controller", "flatness_pd"], "simulate.controller"),
        (
            vec!["--set", "search.grid_points=2001"],
            "scenario.search.grid_points",
        ),
    ] {
        let mut a = axes.to_vec();
        a.extend(["--simulate", "--dt", "0.01", "--settle", "1", "--resume"]);
        a.extend(extra.iter().copied());
        let e = fails(&a, 2);
        assert!(
            e.contains("another sweep") && e.contains(word),
            "{extra:?}: {e}"
        );
        assert_eq!(fs::read(&f).unwrap(), before, "{extra:?} changed the file");
    }
    let mut a = axes.to_vec();
    a.extend(["--simulate", "--dt", "0.02", "--settle", "1", "--resume"]);
    let e = fails(&a, 2);
    assert!(
        e.contains("simulate.dt is 0.01 in the file but 0.02"),
        "{e}"
    );
    // The same sweep resumes to the whole file.
    let mut a = axes.to_vec();
    a.extend(["--simulate", "--dt", "0.01", "--settle", "1", "--resume"]);
    ok(&a);
    assert_eq!(fs::read(&f).unwrap(), full);
    // Without its fingerprint file the rows cannot be checked.
    fs::remove_file(fingerprint_of(&f)).unwrap();
    let e = fails(&a, 2);
    assert!(
        e.contains("fingerprint file") && e.contains("missing"),
        "{e}"
    );
}

/// 16.4: a device node stays a device (written in place), a symlink stays a link and its
/// target gets the output, a FIFO is written into, `-` and `/dev/stdout` are stdout; a
/// full device is an exit-1 write error and stays a device.
#[test]
fn outputs_to_devices_fifos_symlinks_and_stdout() {
    use std::os::unix::fs::FileTypeExt;
    let dir = tempfile::tempdir().unwrap();
    let mknod = |name: &str, minor: &str| {
        let node = dir.path().join(name);
        let made = std::process::Command::new("mknod")
            .args([p(&node), "c", "1", minor])
            .status()
            .is_ok_and(|s| s.success());
        made.then_some(node)
    };
    // A FIFO needs no privileges: always tested.
    let fifo = dir.path().join("fifo");
    assert!(std::process::Command::new("mkfifo")
        .arg(p(&fifo))
        .status()
        .unwrap()
        .success());
    let reader = {
        let fifo = fifo.clone();
        std::thread::spawn(move || fs::read_to_string(fifo).unwrap())
    };
    ok(&["plan", "--trajectory", p(&fifo)]);
    let got = reader.join().unwrap();
    assert!(got.starts_with(&SAMPLE_COLUMNS.join(",")), "{}", &got[..80]);
    assert!(fs::metadata(&fifo).unwrap().file_type().is_fifo());

    // Character devices (we may be root in CI: mknod in the temporary directory).
    if let Some(null) = mknod("null", "3") {
        ok(&["plan", "--trajectory", p(&null)]);
        ok(&["simulate", "--output", p(&null)]);
        ok(&[
            "sweep",
            "--vary",
            "crane.payload_mass=1,2",
            "--out",
            p(&null),
        ]);
        assert!(fs::metadata(&null).unwrap().file_type().is_char_device());
    }
    if let Some(full) = mknod("full", "7") {
        let e = fails(&["simulate", "--output", p(&full)], 1);
        assert!(e.contains("cannot write") && e.contains("full"), "{e}");
        fails(&["plan", "--trajectory", p(&full)], 1);
        assert!(fs::metadata(&full).unwrap().file_type().is_char_device());
    }

    // A symlink: the target is replaced, the link stays.
    let target = dir.path().join("target.csv");
    fs::write(&target, "old").unwrap();
    let link = dir.path().join("link.csv");
    std::os::unix::fs::symlink("target.csv", &link).unwrap();
    ok(&["plan", "--trajectory", p(&link)]);
    assert!(fs::symlink_metadata(&link)
        .unwrap()
        .file_type()
        .is_symlink());
    assert!(fs::read_to_string(&target).unwrap().starts_with("t,"));
    // A link to a process's open file (as /dev/stdout is) is written directly.
    let out = ok(&["plan", "--trajectory", "/dev/stdout", "--format", "json"]);
    assert!(out.starts_with(&SAMPLE_COLUMNS.join(",")), "{}", &out[..80]);
    assert!(out.contains("\"transport_time\""));
    let out = ok(&["plan", "--trajectory", "-", "--format", "json"]);
    assert!(out.starts_with(&SAMPLE_COLUMNS.join(",")));
    let out = ok(&["sweep", "--vary", "crane.payload_mass=1,2", "--out", "-"]);
    assert_eq!(out.lines().count(), 3, "{out}");
    no_temp_files(dir.path());
}

/// 16.7: SIGINT, SIGTERM or SIGHUP while a trajectory is written: the process ends by
/// that signal and leaves no temporary file. The signal is sent once the temporary file
/// exists (the wait fails only on a hang); if the write won the race, the output is
/// complete, and the test still checks that no temporary file is left.
#[test]
fn signals_during_a_write_leave_no_temporary_file() {
    let dir = tempfile::tempdir().unwrap();
    let mut by_signal = 0;
    for (sig, name) in [(2, "INT"), (15, "TERM"), (1, "HUP")] {
        let out = dir.path().join(format!("t{sig}.csv"));
        let mut child = std::process::Command::new(env!("CARGO_BIN_EXE_dpcrane"))
            .args(["plan", "--trajectory", p(&out), "--sample-dt", "1e-5"])
            .stdout(Stdio::null())
            .stderr(Stdio::null())
            .spawn()
            .unwrap();
        let has_temp = || {
            fs::read_dir(dir.path())
                .unwrap()
                .any(|e| e.unwrap().file_name().to_string_lossy().ends_with(".tmp"))
        };
        wait_for("the temporary file", || {
            has_temp() || child.try_wait().unwrap().is_some()
        });
        assert!(std::process::Command::new("kill")
            .args([&format!("-{name}"), &child.id().to_string()])
            .status()
            .unwrap()
            .success());
        let status = child.wait().unwrap();
        if status.signal() == Some(sig) {
            by_signal += 1;
            assert!(!out.exists(), "SIG{name}: a partial output appeared");
        } else {
            assert!(status.success(), "SIG{name}: {status:?}");
        }
        no_temp_files(dir.path());
    }
    assert!(by_signal > 0, "every write finished before its signal");
}

/// 16.8: the scenario file is read up to 1 MiB (so /dev/zero is refused at once), outputs
/// over the row cap are refused up front with the estimate and write nothing, and
/// `sweep --out /dev/full --resume` ends at once (the hang guard fails only a loop).
#[test]
fn input_and_output_sizes_are_capped() {
    let dir = tempfile::tempdir().unwrap();
    let o = run_bounded(&["plan", "--scenario", "/dev/zero"]);
    assert_eq!(o.code, 2, "{}", o.stderr);
    assert!(o.stderr.contains("at most 1048576 bytes"), "{}", o.stderr);
    let big = dir.path().join("big.toml");
    let mut text = ok(&["scenario"]);
    text.push_str(&format!("# {}\n", "x".repeat(1 << 20)));
    fs::write(&big, text).unwrap();
    let e = fails(&["plan", "--scenario", p(&big)], 2);
    assert!(e.contains("big.toml") && e.contains("1 MiB"), "{e}");

    let t = dir.path().join("t.csv");
    let e = fails(&["plan", "--trajectory", p(&t), "--sample-dt", "1e-7"], 2);
    assert!(
        e.contains("--sample-dt = 1e-7") && e.contains("rows") && e.contains("GiB"),
        "{e}"
    );
    let e = fails(&["simulate", "--output", p(&t), "--dt", "1e-6"], 2);
    assert!(
        e.contains("--dt = 1e-6") && e.contains("2000000 rows"),
        "{e}"
    );
    assert!(!t.exists());
    no_temp_files(dir.path());

    let o = run_bounded(&[
        "sweep",
        "--vary",
        "crane.payload_mass=1,2",
        "--out",
        "/dev/full",
        "--resume",
    ]);
    assert_eq!(o.code, 2, "{}", o.stderr);
    assert!(
        o.stderr.contains("--resume needs a regular file"),
        "{}",
        o.stderr
    );
}

/// 16.18: user text in messages is escaped (ESC, newlines) and cut: one short line.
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

/// 16.19: clap's errors are one `dpcrane: ` line with exit 2 that keep the tip; a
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

/// 16.20: TOML and JSON type errors name the dotted field path (and the line); a TOML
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

/// Issue 16 item 7: negative numbers without a leading digit (`-.5`, `-inf`) reach the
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

/// Issue 16 item 8: a closed stdout (EBADF) is an error, exit 1; sweep to a file does
/// not need stdout.
#[test]
fn closed_stdout_descriptor_is_an_error() {
    let bin = assert_cmd::cargo::cargo_bin("dpcrane");
    let dir = tempfile::tempdir().unwrap();
    let csv = dir.path().join("s.csv");
    let sh = |cmd: &str| {
        std::process::Command::new("sh")
            .arg("-c")
            .arg(format!("exec \"$0\" {cmd} >&-"))
            .arg(&bin)
            .output()
            .unwrap()
    };
    for cmd in [
        "plan --trajectory -",
        "plan",
        "sweep --vary crane.payload_mass=1:2:3 --out -",
    ] {
        let o = sh(cmd);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(1), "{cmd}: {err}");
        assert!(
            err.contains("stdout") && !err.contains("rows in"),
            "{cmd}: {err}"
        );
    }
    let o = sh(&format!(
        "sweep --vary crane.payload_mass=1:2:3 --out {}",
        p(&csv)
    ));
    assert_eq!(o.status.code(), Some(0));
    assert_eq!(csv_rows(&csv).1.len(), 3);
}

/// Issue 16 item 3: a replaced output keeps its permission bits; a file with several
/// hard links is refused (exit 2) and left as it was; a file this user cannot open for
/// writing is refused (exit 1) and left as it was (checked when not running as root,
/// which may write any file).
#[test]
fn replaced_outputs_keep_their_mode_and_hard_links_are_refused() {
    use std::os::unix::fs::PermissionsExt;
    let dir = tempfile::tempdir().unwrap();
    for mode in [0o600, 0o755] {
        let f = dir.path().join(format!("m{mode:o}.csv"));
        fs::write(&f, "old\n").unwrap();
        fs::set_permissions(&f, fs::Permissions::from_mode(mode)).unwrap();
        ok(&["plan", "--trajectory", p(&f)]);
        assert_eq!(
            fs::metadata(&f).unwrap().permissions().mode() & 0o7777,
            mode
        );
        assert!(fs::read_to_string(&f).unwrap().starts_with("t,"));
    }
    let a = dir.path().join("a.csv");
    let b = dir.path().join("b.csv");
    fs::write(&a, "old\n").unwrap();
    fs::hard_link(&a, &b).unwrap();
    let e = fails(&["plan", "--trajectory", p(&a)], 2);
    assert!(e.contains("2 hard links"), "{e}");
    let e = fails(&["simulate", "--output", p(&b)], 2);
    assert!(e.contains("hard links"), "{e}");
    assert_eq!(fs::read_to_string(&a).unwrap(), "old\n");
    let ro = dir.path().join("ro.csv");
    fs::write(&ro, "old\n").unwrap();
    fs::set_permissions(&ro, fs::Permissions::from_mode(0o444)).unwrap();
    if fs::OpenOptions::new().write(true).open(&ro).is_err() {
        let e = fails(&["plan", "--trajectory", p(&ro)], 1);
        assert!(e.contains("ro.csv"), "{e}");
        assert_eq!(fs::read_to_string(&ro).unwrap(), "old\n");
        assert_eq!(
            fs::metadata(&ro).unwrap().permissions().mode() & 0o777,
            0o444
        );
    }
    no_temp_files(dir.path());
}

/// Issue 16 item 4: a fingerprint file that is not a regular file (symlink, FIFO,
/// directory) is refused before the CSV is written and never followed or opened.
/// Item 5: a tampered fingerprint's mismatch message is escaped and short.
#[test]
fn sweep_sidecar_must_be_a_regular_file_and_mismatches_are_escaped() {
    let dir = tempfile::tempdir().unwrap();
    let precious = dir.path().join("precious.txt");
    fs::write(&precious, "precious\n").unwrap();
    let a = dir.path().join("a.csv");
    std::os::unix::fs::symlink(&precious, fingerprint_of(&a)).unwrap();
    let b = dir.path().join("b.csv");
    let fifo = fingerprint_of(&b);
    assert!(std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    let c = dir.path().join("c.csv");
    fs::create_dir(fingerprint_of(&c)).unwrap();
    for (csv, what) in [(&a, "symbolic link"), (&b, "FIFO"), (&c, "directory")] {
        for resume in [false, true] {
            let mut args = vec!["sweep", "--vary", "crane.payload_mass=1,2", "--out", p(csv)];
            if resume {
                args.push("--resume");
            }
            // run_bounded: a FIFO that were opened would hang the run.
            let o = run_bounded(&args);
            assert_eq!(o.code, 2, "{args:?}: {}", o.stderr);
            assert!(o.stderr.contains(what), "{}", o.stderr);
            assert!(!csv.exists(), "{args:?} wrote the CSV");
        }
    }
    assert_eq!(fs::read_to_string(&precious).unwrap(), "precious\n");

    // A tampered fingerprint: an ESC in a key, a huge value.
    let d = dir.path().join("d.csv");
    let args = ["sweep", "--vary", "crane.payload_mass=1,2", "--out", p(&d)];
    ok(&args);
    let fp = fingerprint_of(&d);
    let mut v: Value = serde_json::from_str(&fs::read_to_string(&fp).unwrap()).unwrap();
    v["scenario"]["crane"]["g\u{1b}[31m".repeat(100)] = Value::from("x".repeat(10_000));
    fs::write(&fp, v.to_string()).unwrap();
    let mut resume = args.to_vec();
    resume.push("--resume");
    let e = fails(&resume, 2);
    assert!(!e.contains('\u{1b}') && e.len() < 400, "{} {e}", e.len());
    assert!(e.contains("another sweep"), "{e}");
}

/// Issue 16 item 6: an output-size refusal shows short numbers, never `inf rows`.
#[test]
fn output_size_refusals_show_short_numbers() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("t.csv");
    for (dt, size) in [
        ("5e-324", "unbounded number of rows"),
        ("1e-300", "e300 rows"),
    ] {
        let e = fails(&["plan", "--trajectory", p(&f), "--sample-dt", dt], 2);
        assert!(
            e.contains(size) && !e.contains("inf") && e.len() < 200,
            "{e}"
        );
        assert!(e.contains("more than the 2000000 rows"), "{e}");
    }
    assert!(!f.exists());
}

/// Issue 16 item 5: a huge or escape-laden option value gives one short, inert line.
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
    // Sorted by name at each level, obstacles by index (10 after 9); 14 plant fields and
    // crane.model.
    let nine = want.iter().position(|p| p == "obstacles.9.top").unwrap();
    assert_eq!(want[nine + 1], "obstacles.10.left");
    assert!(want.iter().all(|p| !p.is_empty()) && want.len() == 60 + 14 + 1 + 33);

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

// ---------------------------------------------------------------- --duration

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
    // The flag and a `--set` of the same field: refused naming both (issue 26 item 10;
    // the flag used to win).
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

// ---------------------------------------------------------------- issue 26

/// Item 9: an output that is one of the inputs (the same path, a symbolic link to it, a
/// hard link to it) is refused with exit 2 before anything is written; the input keeps
/// its bytes.
#[test]
fn an_output_over_an_input_is_refused_before_anything_is_written() {
    let dir = tempfile::tempdir().unwrap();
    let s = dir.path().join("s.toml");
    let text = ok(&["scenario"]);
    fs::write(&s, &text).unwrap();
    let sym = dir.path().join("sym.toml");
    std::os::unix::fs::symlink(&s, &sym).unwrap();
    let hard = dir.path().join("hard.toml");
    fs::hard_link(&s, &hard).unwrap();
    let dotted = dir.path().join(".").join("s.toml");
    for out in [&s, &sym, &hard, &dotted] {
        for (cmd, flag) in [
            ("simulate", "--output"),
            ("plan", "--trajectory"),
            ("sweep", "--out"),
        ] {
            let mut args = vec![cmd, "--scenario", p(&s), flag, p(out)];
            if cmd == "sweep" {
                args.extend(["--vary", "crane.payload_mass=1,2"]);
            }
            let e = fails(&args, 2);
            assert!(
                e.contains(flag) && e.contains("--scenario") && e.contains("replace the input"),
                "{args:?}: {e}"
            );
            assert_eq!(fs::read_to_string(&s).unwrap(), text, "{args:?}");
        }
    }
    // The input given through the link, the output the file itself.
    let e = fails(&["plan", "--scenario", p(&sym), "--trajectory", p(&s)], 2);
    assert!(e.contains("replace the input"), "{e}");
    // The fingerprint file beside a sweep's rows is an output too.
    let rows = dir.path().join("rows.csv");
    let side = dir.path().join("rows.csv.sweep.json");
    fs::copy(&s, &side).unwrap();
    let side_text = fs::read_to_string(&side).unwrap();
    let e = fails(
        &[
            "sweep",
            "--scenario",
            p(&side),
            "--vary",
            "crane.payload_mass=1,2",
            "--out",
            p(&rows),
        ],
        2,
    );
    assert!(e.contains("fingerprint"), "{e}");
    assert!(!rows.exists());
    assert_eq!(fs::read_to_string(&side).unwrap(), side_text);
    // Another output path still works.
    let other = dir.path().join("series.csv");
    ok(&["simulate", "--scenario", p(&s), "--output", p(&other)]);
    assert!(other.exists());
    assert_eq!(fs::read_to_string(&s).unwrap(), text);
}

/// Item 10: a field set by a flag and by an axis, a sample or a `--set` is refused,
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

/// Item 12: integer fields are read as integers (TOML, `--set`, `--vary`), and the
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

/// Item 14: the messages a new user meets.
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
