//! The outputs of every command: closed and unwritable stdout and files, devices, FIFOs,
//! symbolic and hard links, permission bits, signals during a write, size caps, and
//! outputs that would replace an input or each other.

use std::fs;
use std::os::unix::process::ExitStatusExt;
use std::process::Stdio;

use dpcrane_core::plan::SAMPLE_COLUMNS;

mod common;
use common::*;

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

/// A closed stdout (EBADF) is an error, exit 1; sweep to a file does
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

/// A device node stays a device (written in place), a symlink stays a link and its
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

/// SIGINT, SIGTERM or SIGHUP while a trajectory is written: the process ends by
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

/// A replaced output keeps its permission bits; a file with several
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

/// An output-size refusal shows short numbers, never `inf rows`.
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

/// The scenario file is read up to 1 MiB (so /dev/zero is refused at once), outputs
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

/// An output that is one of the inputs (the same path, a symbolic link to it, a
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

/// Two outputs of one command to the same file (also through a link), or a plan file to
/// stdout beside the summary, are refused before anything is written; `export --plan` with a `--set` that it would
/// ignore is refused.
#[test]
fn outputs_that_would_replace_each_other_are_refused() {
    let dir = tempfile::tempdir().unwrap();
    let a = dir.path().join("p.json");
    let m = usage(&["plan", "--save", p(&a), "--trajectory", p(&a)]);
    assert!(m.contains("same output"), "{m}");
    assert!(!a.exists());
    std::os::unix::fs::symlink(dir.path().join("target.json"), dir.path().join("link.json"))
        .unwrap();
    let m = usage(&[
        "plan",
        "--save",
        p(&dir.path().join("target.json")),
        "--trajectory",
        p(&dir.path().join("link.json")),
    ]);
    assert!(m.contains("same output"), "{m}");
    let m = usage(&["plan", "--save", "-"]);
    assert!(m.contains("stdout"), "{m}");
    ok(&["plan", "--save", p(&a)]);
    let m = usage(&[
        "export",
        "--plan",
        p(&a),
        "--rate",
        "10",
        "--set",
        "plant.payload_mass=9",
        "--out",
        "-",
    ]);
    assert!(m.contains("--set with export --plan"), "{m}");
}
