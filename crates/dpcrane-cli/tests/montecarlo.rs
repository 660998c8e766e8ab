//! `dpcrane sweep --sample` (Monte Carlo): rows, resume, `--summary` and bad values.

use std::fs;
use std::path::Path;

use dpcrane_core::random::Stream;

mod common;
use common::*;

const SAMPLES: [&str; 4] = [
    "--sample",
    "crane.sling_length=uniform(0.3,0.5)",
    "--sample",
    "crane.payload_mass=choice(0.5,2,5)",
];

fn mc_args<'a>(out: &'a Path, extra: &[&'a str]) -> Vec<&'a str> {
    let mut v = vec!["sweep", "--vary", "limits.payload_swing_deg=2,3"];
    v.extend(SAMPLES);
    v.extend([
        "--samples",
        "4",
        "--seed",
        "7",
        "--simulate",
        "--dt",
        "0.002",
    ]);
    v.extend(["--settle", "1", "--out", p(out)]);
    v.extend(extra);
    v
}

/// The columns, the order (grid point i / N, sample i % N) and the sampled values (the
/// uniform is stream (seed, sample)'s first draw, mapped to [A, B)); the file is the
/// same byte for byte for every --jobs and --chunk.
#[test]
fn monte_carlo_rows_are_ordered_and_independent_of_jobs() {
    let dir = tempfile::tempdir().unwrap();
    let a = dir.path().join("a.csv");
    let b = dir.path().join("b.csv");
    ok(&mc_args(&a, &["--jobs", "1"]));
    ok(&mc_args(&b, &["--jobs", "2", "--chunk", "3"]));
    assert_eq!(fs::read(&a).unwrap(), fs::read(&b).unwrap());
    let (header, rows) = csv_rows(&a);
    assert_eq!(
        header[..5],
        [
            "limits.payload_swing_deg",
            "sample",
            "crane.sling_length",
            "crane.payload_mass",
            "status"
        ]
    );
    assert_eq!(header.last().unwrap(), "within_limits");
    assert_eq!(rows.len(), 8);
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r[0], ["2", "3"][i / 4]);
        assert_eq!(r[1], (i % 4).to_string());
        let u = Stream::new(7, (i % 4) as u64).uniform_in(0.3, 0.5);
        assert_eq!(r[2].parse::<f64>().unwrap(), u);
        assert!(["0.5", "2", "5"].contains(&r[3].as_str()), "{r:?}");
        assert_eq!(r[4], "ok");
        assert!(["0", "1"].contains(&r.last().unwrap().as_str()));
    }
    // Another seed draws other values.
    let c = dir.path().join("c.csv");
    let mut args = mc_args(&c, &[]);
    let k = args.iter().position(|a| *a == "7").unwrap();
    args[k] = "8";
    ok(&args);
    assert_ne!(csv_rows(&c).1[0][2], rows[0][2]);
}

/// An interrupted Monte Carlo resumes to the uninterrupted file; a changed seed, sample
/// count or distribution is refused naming what differs (a kept row's value, or the
/// fingerprint's `monte_carlo` entry).
#[test]
fn monte_carlo_resume_keeps_its_guarantees() {
    let dir = tempfile::tempdir().unwrap();
    let full = dir.path().join("full.csv");
    ok(&mc_args(&full, &[]));
    let bytes = fs::read(&full).unwrap();
    let text = String::from_utf8(bytes.clone()).unwrap();
    let starts: Vec<usize> = text.match_indices('\n').map(|(i, _)| i + 1).collect();
    let part = dir.path().join("part.csv");
    let side = |f: &Path| format!("{}.sweep.json", p(f));
    for cut in [starts[2], (starts[4] + starts[5]) / 2] {
        fs::write(&part, &bytes[..cut]).unwrap();
        fs::copy(side(&full), side(&part)).unwrap();
        ok(&mc_args(&part, &["--resume"]));
        assert_eq!(fs::read(&part).unwrap(), bytes, "cut at {cut}");
    }
    // With only the header kept, the fingerprint names the difference; with kept rows,
    // their values are checked first (another seed draws other values).
    for (from, to, rows, names) in [
        ("7", "9", 0, "monte_carlo.seed is 7 in the file but 9"),
        ("4", "5", 0, "monte_carlo.samples is 4 in the file but 5"),
        (
            "crane.payload_mass=choice(0.5,2,5)",
            "crane.payload_mass=choice(0.5,2,6)",
            0,
            "monte_carlo.keys.1 is \"crane.payload_mass=choice(0.5,2,5)\" in the file",
        ),
        ("7", "9", 2, "row 1 has crane.sling_length = "),
    ] {
        fs::write(&part, &bytes[..starts[rows]]).unwrap();
        fs::copy(side(&full), side(&part)).unwrap();
        let mut args = mc_args(&part, &["--resume"]);
        let k = args.iter().position(|a| *a == from).unwrap();
        args[k] = to;
        let e = usage(&args);
        assert!(e.contains(names), "{e}");
    }
}

/// Nearest-rank percentile of the finite cells of a column, computed here from the file.
fn rank(values: &mut [f64], p: usize) -> f64 {
    values.sort_by(f64::total_cmp);
    values[(p * values.len()).div_ceil(100) - 1]
}

/// `--summary` prints one line per metric column whose statistics are those of the
/// file's column, and the share within limits is the file's count of `within_limits`
/// = 1; a resumed sweep summarizes every row of its file.
#[test]
fn summary_matches_the_rows_of_the_file() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("s.csv");
    let out = ok(&mc_args(&f, &["--summary"]));
    let (header, rows) = csv_rows(&f);
    let within = rows.iter().filter(|r| r.last().unwrap() == "1").count();
    let first = out.lines().next().unwrap();
    assert_eq!(
        first,
        format!(
            "summary of 8 points: {within} within every limit ({:.1} %)",
            100.0 * within as f64 / 8.0
        )
    );
    let col = header
        .iter()
        .position(|h| h == "max_payload_swing_deg")
        .unwrap();
    let mut v: Vec<f64> = rows.iter().map(|r| r[col].parse().unwrap()).collect();
    let mean = v.iter().sum::<f64>() / v.len() as f64;
    let (p50, p95, max) = (rank(&mut v, 50), rank(&mut v, 95), rank(&mut v, 100));
    let line: Vec<&str> = out
        .lines()
        .find(|l| l.starts_with("max_payload_swing_deg "))
        .unwrap()
        .split_whitespace()
        .collect();
    let num = |s: &str| s.parse::<f64>().unwrap();
    assert_eq!(line[1], "8");
    for (got, want) in [
        (line[2], mean),
        (line[3], p50),
        (line[4], p95),
        (line[6], max),
    ] {
        assert!(
            (num(got) - want).abs() <= 1e-5 * want.abs(),
            "{got} vs {want}"
        );
    }
    // Resumed from a cut file: the same summary.
    let bytes = fs::read(&f).unwrap();
    let text = String::from_utf8(bytes.clone()).unwrap();
    let cut = text.match_indices('\n').nth(3).unwrap().0 + 1;
    let part = dir.path().join("part.csv");
    fs::write(&part, &bytes[..cut]).unwrap();
    fs::copy(
        format!("{}.sweep.json", p(&f)),
        format!("{}.sweep.json", p(&part)),
    )
    .unwrap();
    let again = ok(&mc_args(&part, &["--summary", "--resume"]));
    assert_eq!(again, out);
    // With the rows on stdout, the summary goes to stderr.
    let o = succeeds(&mc_args(Path::new("-"), &["--summary"]));
    assert!(o.stderr.contains(first), "{}", o.stderr);
    assert!(!o.stdout.contains("summary of"));
}

/// Every bad value is one line, exit 2, naming the field, its value and the rule.
#[test]
fn bad_monte_carlo_values_are_refused_naming_the_field() {
    let dir = tempfile::tempdir().unwrap();
    let f = dir.path().join("bad.csv");
    for (spec, samples, want) in [
        (
            "crane.sling_length=uniform(0.5,0.3)",
            "3",
            "crane.sling_length = uniform(0.5,0.3): B = 0.3 must be >= A = 0.5",
        ),
        (
            "crane.sling_length=normal(0.4,-0.1)",
            "3",
            "crane.sling_length = normal(0.4,-0.1): SIGMA = -0.1 must be >= 0",
        ),
        (
            "crane.sling_length=uniform(0.3,inf)",
            "3",
            "`inf` is not finite",
        ),
        (
            "crane.sling_length=choice()",
            "3",
            "choice() lists no value",
        ),
        (
            "crane.sling_lenght=uniform(0.3,0.5)",
            "3",
            "`crane.sling_lenght` is not a scenario field",
        ),
        (
            "limits.payload_swing_deg=uniform(1,2)",
            "3",
            "`limits.payload_swing_deg` is both sampled and varied",
        ),
        (
            "crane.sling_length=uniform(0.3,0.5)",
            "0",
            "invalid value '0' for '--samples <N>'",
        ),
    ] {
        let e = usage(&[
            "sweep",
            "--vary",
            "limits.payload_swing_deg=2,3",
            "--sample",
            spec,
            "--samples",
            samples,
            "--out",
            p(&f),
        ]);
        assert!(e.contains(want), "{spec}: {e}");
        assert!(!f.exists());
    }
    // --summary needs a simulated Monte Carlo.
    let e = usage(&[
        "sweep",
        "--sample",
        SAMPLES[1],
        "--samples",
        "2",
        "--summary",
        "--out",
        p(&f),
    ]);
    assert!(e.contains("--simulate"), "{e}");
}
