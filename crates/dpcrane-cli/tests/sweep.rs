//! `dpcrane sweep` over grids (`--vary`): rows, statuses and order for any job count,
//! `--simulate`, `--resume` (after a cut, a SIGKILL, or with another sweep) and its
//! fingerprint file, and the bounds of counts, `--chunk` and `--jobs`. Monte Carlo
//! (`--sample`) is in montecarlo.rs.

use std::fs;
use std::os::unix::process::ExitStatusExt;
use std::path::Path;
use std::process::Stdio;

use dpcrane_core::Scenario;
use serde_json::Value;

mod common;
use common::*;

/// A 3 × 2 grid: a mass that is invalid (-1) or not, by a search bound that is too short
/// to plan (1) or not.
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

/// Absurd counts (2⁶⁴−1, a product of 2⁶⁴, 10¹² + 1) and ranges whose points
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

/// `--chunk` and `--jobs` have upper bounds (stated in the message), a negative value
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

/// Resuming with another base scenario (--set, another --scenario, --method) or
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

/// A fingerprint file that is not a regular file (symlink, FIFO,
/// directory) is refused before the CSV is written and never followed or opened.
/// A tampered fingerprint's mismatch message is escaped and short.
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
