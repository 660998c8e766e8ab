//! What every end-to-end test of the `dpcrane` binary shares: running it, the exit-code
//! and one-line-message checks, and readers of its outputs.
//!
//! Each test file is its own crate and uses only some of these.
#![allow(dead_code)]

use std::collections::BTreeSet;
use std::fs;
use std::io::Read;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

use assert_cmd::Command;
use serde_json::Value;

/// The binary under test, as a command to add arguments to.
pub fn dpcrane() -> Command {
    Command::cargo_bin("dpcrane").expect("the dpcrane binary is built")
}

/// What a run printed and how it ended.
pub struct Out {
    pub code: i32,
    pub stdout: String,
    pub stderr: String,
}

impl Out {
    /// (exit code, stdout, stderr).
    pub fn parts(self) -> (i32, String, String) {
        (self.code, self.stdout, self.stderr)
    }
}

/// Runs `dpcrane` with `args`; fails the test on a panic (any exit code is returned).
pub fn run(args: &[&str]) -> Out {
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

/// Runs and expects exit 0; returns what it printed.
pub fn succeeds(args: &[&str]) -> Out {
    let o = run(args);
    assert_eq!(o.code, 0, "{args:?} failed: {}", o.stderr);
    o
}

/// Runs and expects exit 0; returns stdout.
pub fn ok(args: &[&str]) -> String {
    succeeds(args).stdout
}

/// Runs and expects `code` with one `dpcrane: ` line on stderr; returns that line.
pub fn fails(args: &[&str], code: i32) -> String {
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

/// A usage error: exit 2 with one `dpcrane: ` line (and nothing after it); returns it.
pub fn usage(args: &[&str]) -> String {
    let e = fails(args, 2);
    assert_eq!(e.lines().count(), 1, "{e}");
    e
}

/// A usage error that clap finds: exit 2 and one `dpcrane: ` line like every other
/// usage error (clap's message, tips and usage in it); returns the line.
pub fn clap_error(args: &[&str]) -> String {
    let e = fails(args, 2);
    assert!(!e.contains("error:"), "{args:?}: {e}");
    e
}

/// A bounded wait that fails only on a real hang (minutes), never on a slow machine.
pub const HANG: Duration = Duration::from_secs(300);

/// Waits for `cond`, polling; panics only after [`HANG`].
pub fn wait_for(what: &str, mut cond: impl FnMut() -> bool) {
    let t0 = Instant::now();
    while !cond() {
        assert!(t0.elapsed() < HANG, "hung waiting for {what}");
        std::thread::sleep(Duration::from_millis(5));
    }
}

/// Runs with a hang guard: a command that must end at once but loops fails the test
/// after minutes instead of blocking the suite.
pub fn run_bounded(args: &[&str]) -> Out {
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

pub fn json(text: &str) -> Value {
    serde_json::from_str(text).unwrap_or_else(|e| panic!("not JSON ({e}): {text}"))
}

pub fn keys(v: &Value) -> BTreeSet<String> {
    v.as_object()
        .expect("a JSON object")
        .keys()
        .cloned()
        .collect()
}

pub fn set(names: &[&str]) -> BTreeSet<String> {
    names.iter().map(|s| s.to_string()).collect()
}

pub fn p(path: &Path) -> &str {
    path.to_str().expect("utf-8 path")
}

/// The header and the rows of a CSV file.
pub fn csv_rows(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    let mut r = csv::Reader::from_path(path).expect("csv file");
    let header = r.headers().unwrap().iter().map(String::from).collect();
    let rows = r
        .records()
        .map(|x| x.unwrap().iter().map(String::from).collect())
        .collect();
    (header, rows)
}

pub fn no_temp_files(dir: &Path) {
    for e in fs::read_dir(dir).unwrap() {
        let name = e.unwrap().file_name().to_string_lossy().to_string();
        assert!(!name.ends_with(".tmp"), "temporary file left: {name}");
    }
}

/// The fingerprint file beside a sweep file.
pub fn fingerprint_of(csv: &Path) -> PathBuf {
    let mut s = csv.as_os_str().to_owned();
    s.push(".sweep.json");
    s.into()
}

/// The rows of a sweep file that end in a newline (the header not counted).
pub fn complete_rows(path: &Path) -> usize {
    let mut s = String::new();
    if let Ok(mut f) = fs::File::open(path) {
        let _ = f.read_to_string(&mut s);
    }
    s.matches('\n').count().saturating_sub(1)
}
