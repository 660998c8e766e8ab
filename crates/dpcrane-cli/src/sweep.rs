//! `dpcrane sweep`: the cartesian product of `--vary` axes, planned (and simulated) in
//! parallel by the core, streamed to a CSV file row by row in point order.
//!
//! Durability: every row is formatted first and written with one `write_all` straight to
//! the file (no user-space buffer), so a killed sweep leaves only complete rows, except
//! at worst one partial last line, which `--resume` drops before continuing.

use std::fs::{File, OpenOptions};
use std::io::{self, BufRead, BufReader, IsTerminal, Read, Seek, SeekFrom, Write};
use std::path::{Path, PathBuf};
use std::time::Instant;

use dpcrane_core::sample::{self, MonteCarlo, Sampled};
use dpcrane_core::scenario::{echo, echo_within, MAX_MESSAGE_CHARS};
use dpcrane_core::simulate::METRIC_COLUMNS;
use dpcrane_core::sweep::{
    self, Axis, Row, Status, SweepOptions, CHUNK_PER_JOB, MAX_CHUNK, MAX_JOBS, WITHIN_LIMITS,
};
use dpcrane_core::{Controller, SimOptions};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};

use crate::commands::refuse_twice_set;
use crate::error::{shown, CliError, CliResult};
use crate::output::{
    check_replaceable, csv_line, destination, fmt_f64, note, refuse_outputs_over_inputs,
    Destination, OutputFile,
};
use crate::SweepCmd;

#[derive(Debug, Default)]
struct Counts {
    ok: usize,
    infeasible: usize,
    invalid: usize,
    diverged: usize,
}

impl Counts {
    fn add(&mut self, s: Status) {
        match s {
            Status::Ok => self.ok += 1,
            Status::Infeasible => self.infeasible += 1,
            Status::Invalid => self.invalid += 1,
            Status::Diverged => self.diverged += 1,
        }
    }

    fn total(&self) -> usize {
        self.ok + self.infeasible + self.invalid + self.diverged
    }
}

/// What an existing sweep file holds.
struct Existing {
    /// Byte length of the header and the complete rows (where writing continues).
    keep: u64,
    /// Number of complete rows.
    rows: usize,
}

/// Scans `path` for record ends (`\n` outside quotes): the end of the first (the header)
/// and of the last complete record, and the bytes of the file if it has no complete line.
fn record_ends(path: &Path) -> CliResult<(Option<u64>, u64, Vec<u8>)> {
    let f = File::open(path).map_err(|e| CliError::read(path, e))?;
    let mut r = BufReader::with_capacity(1 << 16, f);
    let mut in_quotes = false;
    let mut offset = 0u64;
    let mut first = None;
    let mut last = 0u64;
    let mut head = Vec::new();
    loop {
        let buf = r.fill_buf().map_err(|e| CliError::read(path, e))?;
        if buf.is_empty() {
            break;
        }
        for (i, &b) in buf.iter().enumerate() {
            match b {
                b'"' => in_quotes = !in_quotes,
                b'\n' if !in_quotes => {
                    last = offset + i as u64 + 1;
                    first.get_or_insert(last);
                }
                _ => {}
            }
        }
        if first.is_none() && head.len() < 1 << 20 {
            head.extend_from_slice(buf);
        }
        let n = buf.len();
        offset += n as u64;
        r.consume(n);
    }
    Ok((first, last, head))
}

fn list(names: &[&String]) -> String {
    let mut s: Vec<String> = names
        .iter()
        .take(5)
        .map(|n| format!("`{}`", echo(n)))
        .collect();
    if names.len() > 5 {
        s.push(format!("and {} more", names.len() - 5));
    }
    s.join(", ")
}

/// Describes how the header of a file differs from the expected one.
fn header_difference(found: &[String], want: &[String]) -> String {
    let missing: Vec<&String> = want.iter().filter(|w| !found.contains(w)).collect();
    let extra: Vec<&String> = found.iter().filter(|f| !want.contains(f)).collect();
    let mut parts = Vec::new();
    if !missing.is_empty() {
        parts.push(format!("missing column(s) {}", list(&missing)));
    }
    if !extra.is_empty() {
        parts.push(format!("unexpected column(s) {}", list(&extra)));
    }
    if parts.is_empty() {
        let i = found
            .iter()
            .zip(want)
            .position(|(a, b)| a != b)
            .unwrap_or(found.len().min(want.len()));
        parts.push(format!(
            "column {} is `{}` but this sweep has `{}` there",
            i + 1,
            echo(found.get(i).map_or("", |s| s.as_str())),
            echo(want.get(i).map_or("", |s| s.as_str()))
        ));
    }
    parts.join("; ")
}

/// Checks an existing sweep file against this sweep and counts its complete rows.
/// `None`: the file holds no complete header line but the start of this sweep's header
/// (killed while writing it) or nothing, so the sweep starts over.
fn inspect(
    path: &Path,
    header: &[String],
    axes: &[Axis],
    mc: Option<&MonteCarlo>,
    total: usize,
    mut summary: Option<&mut SummaryRows>,
) -> CliResult<Option<Existing>> {
    let (first, keep, head) = record_ends(path)?;
    let usage = |m: String| {
        CliError::Usage(format!(
            "{}: {m} (remove the file or drop --resume)",
            shown(path)
        ))
    };
    if first.is_none() {
        return if csv_line(header).as_bytes().starts_with(&head) {
            Ok(None)
        } else {
            Err(usage(
                "has no complete header line: not a dpcrane sweep file".into(),
            ))
        };
    }
    let f = File::open(path).map_err(|e| CliError::read(path, e))?;
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(false)
        .flexible(true)
        .from_reader(BufReader::with_capacity(1 << 16, f.take(keep)));
    let mut records = rdr.records();
    let found: Vec<String> = match records.next() {
        Some(Ok(r)) => r.iter().map(|s| s.to_string()).collect(),
        Some(Err(e)) => return Err(usage(format!("cannot parse the header: {e}"))),
        None => Vec::new(),
    };
    if found != header {
        return Err(usage(format!(
            "the header does not match this sweep: {}",
            header_difference(&found, header)
        )));
    }
    let mut rows = 0usize;
    for rec in records {
        let rec = rec.map_err(|e| usage(format!("cannot parse row {}: {e}", rows + 1)))?;
        if rec.len() != header.len() {
            return Err(usage(format!(
                "row {} has {} fields, the header {}",
                rows + 1,
                rec.len(),
                header.len()
            )));
        }
        if rows >= total {
            return Err(usage(format!(
                "has more rows than the {total} points of this sweep"
            )));
        }
        // The point's own columns (axes, sample, sampled keys) come first, in this order.
        let (grid, sample) = sweep::point_of(mc, rows);
        let mut want = sweep::point_values(axes, grid);
        if let (Some(m), Some(i)) = (mc, sample) {
            want.push(i as f64);
            want.extend(m.values(i));
        }
        for ((name, w), got) in header.iter().zip(&want).zip(rec.iter()) {
            if got.parse::<f64>().ok() != Some(*w) {
                return Err(usage(format!(
                    "row {} has {} = {}, but point {} of this sweep has {}: the file comes from another sweep",
                    rows + 1,
                    echo(name),
                    echo(got),
                    rows,
                    fmt_f64(*w)
                )));
            }
        }
        if let Some(acc) = summary.as_deref_mut() {
            acc.add_record(header, &rec);
        }
        rows += 1;
    }
    Ok(Some(Existing { keep, rows }))
}

/// The fingerprint file of a sweep file: `FILE.csv.sweep.json` beside it.
fn fingerprint_path(csv: &Path) -> PathBuf {
    let mut name = csv.as_os_str().to_owned();
    name.push(".sweep.json");
    PathBuf::from(name)
}

/// Largest fingerprint file read back (the base scenario is at most 1 MiB, the axes
/// listed on a command line a few MiB at most).
const MAX_FINGERPRINT_BYTES: u64 = 16 << 20;

/// The fingerprint file is the sweep's own only while it is a regular file (or absent):
/// a symbolic link, FIFO, directory or device there is refused before the CSV is
/// written, and never followed or opened; so is a regular one this sweep could not
/// replace ([`check_replaceable`]).
fn check_sidecar(path: &Path) -> CliResult<()> {
    let meta = match std::fs::symlink_metadata(path) {
        Ok(m) => m,
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(()),
        Err(e) => return Err(CliError::write(path, e)),
    };
    let kind = meta.file_type();
    if !kind.is_file() {
        let what = if kind.is_symlink() {
            "a symbolic link"
        } else if kind.is_dir() {
            "a directory"
        } else {
            "a device, FIFO or socket"
        };
        return Err(CliError::Usage(format!(
            "the fingerprint file {} is {what}, not a regular file: it is not the sweep's to write (remove it)",
            shown(path)
        )));
    }
    check_replaceable(path, path).map(|_| ())
}

/// Refuses to resume `csv` unless its fingerprint file describes this sweep.
fn check_fingerprint(csv: &Path, want: &str) -> CliResult<()> {
    let path = fingerprint_path(csv);
    let usage = |m: String| {
        CliError::Usage(format!(
            "{}: {m} (remove the file or drop --resume)",
            shown(csv)
        ))
    };
    let mut text = String::new();
    // Checked by check_sidecar to be a regular file; O_NOFOLLOW and O_NONBLOCK keep a
    // link or FIFO swapped in meanwhile from being followed or hanging the read.
    let opened = {
        use std::os::unix::fs::OpenOptionsExt;
        OpenOptions::new()
            .read(true)
            .custom_flags(libc::O_NOFOLLOW | libc::O_NONBLOCK)
            .open(&path)
    };
    match opened {
        Ok(f) => {
            f.take(MAX_FINGERPRINT_BYTES)
                .read_to_string(&mut text)
                .map_err(|e| CliError::read(&path, e))?;
        }
        Err(e) if e.kind() == io::ErrorKind::NotFound => {
            return Err(usage(format!(
                "its fingerprint file {} is missing, so it cannot be checked that the rows come from this sweep",
                shown(&path)
            )))
        }
        Err(e) => return Err(CliError::read(&path, e)),
    }
    match sweep::fingerprint_difference(&text, want) {
        None => Ok(()),
        // The difference quotes the file's keys and values, which may be tampered with:
        // escaped and cut as a whole so that the line stays short and inert.
        Some(d) => Err(usage(format!(
            "the file comes from another sweep: {}",
            echo_within(&d, MAX_MESSAGE_CHARS)
        ))),
    }
}

/// Where the rows go.
enum Sink {
    File(File),
    Other(Box<dyn Write + Send>),
}

impl Write for Sink {
    fn write(&mut self, b: &[u8]) -> io::Result<usize> {
        match self {
            Sink::File(f) => f.write(b),
            Sink::Other(w) => w.write(b),
        }
    }
    fn write_all(&mut self, b: &[u8]) -> io::Result<()> {
        match self {
            Sink::File(f) => f.write_all(b),
            Sink::Other(w) => w.write_all(b),
        }
    }
    fn flush(&mut self) -> io::Result<()> {
        match self {
            Sink::File(f) => f.flush(),
            Sink::Other(w) => w.flush(),
        }
    }
}

/// Opens the output: a new file with the header, or (with `--resume`) the existing one
/// cut back to its complete rows after its fingerprint matched. A regular file (symlinks
/// resolved) gets its fingerprint file; a device, FIFO or `-` is written directly and
/// cannot be resumed. Returns the sink and the index of the first point to run.
#[allow(clippy::too_many_arguments)]
fn open_output(
    out: &Path,
    header: &[String],
    axes: &[Axis],
    mc: Option<&MonteCarlo>,
    total: usize,
    resume: bool,
    fingerprint: &str,
    summary: Option<&mut SummaryRows>,
) -> CliResult<(Sink, usize)> {
    let head = csv_line(header);
    let path = match destination(out)? {
        Destination::Regular(p) => p,
        dest => {
            if resume {
                return Err(CliError::Usage(format!(
                    "{}: --resume needs a regular file, and this is a device, FIFO or stream",
                    shown(out)
                )));
            }
            let mut w: Box<dyn Write + Send> = match dest {
                Destination::Direct(p) => Box::new(
                    OpenOptions::new()
                        .write(true)
                        .open(p)
                        .map_err(|e| CliError::write(out, e))?,
                ),
                _ => Box::new(io::stdout()),
            };
            w.write_all(head.as_bytes())
                .map_err(|e| CliError::write(out, e))?;
            return Ok((Sink::Other(w), 0));
        }
    };
    check_sidecar(&fingerprint_path(&path))?;
    if resume && path.exists() {
        if let Some(ex) = inspect(&path, header, axes, mc, total, summary)? {
            check_fingerprint(&path, fingerprint)?;
            let mut f = OpenOptions::new()
                .write(true)
                .open(&path)
                .map_err(|e| CliError::write(out, e))?;
            f.set_len(ex.keep).map_err(|e| CliError::write(out, e))?;
            f.seek(SeekFrom::End(0))
                .map_err(|e| CliError::write(out, e))?;
            return Ok((Sink::File(f), ex.rows));
        }
    }
    // The CSV first (a kill before the fingerprint is written leaves a file that
    // --resume refuses, never rows that it would take for another sweep's).
    let mut f = File::create(&path).map_err(|e| CliError::write(out, e))?;
    f.write_all(head.as_bytes())
        .map_err(|e| CliError::write(out, e))?;
    let mut fp = OutputFile::create(&fingerprint_path(&path))?;
    fp.write_str(fingerprint)?;
    fp.commit()?;
    Ok((Sink::File(f), 0))
}

/// The metric columns and within-limits flags of every row, for `--summary` (one f64
/// per metric and point: 150 bytes a point).
#[derive(Default)]
struct SummaryRows {
    columns: Vec<Vec<f64>>,
    within: Vec<bool>,
}

impl SummaryRows {
    fn new() -> Self {
        Self {
            columns: vec![Vec::new(); METRIC_COLUMNS.len()],
            within: Vec::new(),
        }
    }

    fn add(&mut self, row: &Row) {
        let values = row.metrics.as_ref().map(|m| m.values());
        for (i, col) in self.columns.iter_mut().enumerate() {
            col.push(values.and_then(|v| v[i]).unwrap_or(f64::NAN));
        }
        self.within.push(row.within_limits == Some(true));
    }

    /// A row of an existing file (`--resume`): its metric cells by header name (an empty
    /// cell is NaN) and its `within_limits` cell.
    fn add_record(&mut self, header: &[String], rec: &csv::StringRecord) {
        let cell = |name: &str| {
            header
                .iter()
                .position(|h| h == name)
                .and_then(|i| rec.get(i))
        };
        for (name, col) in METRIC_COLUMNS.iter().zip(self.columns.iter_mut()) {
            col.push(cell(name).and_then(|c| c.parse().ok()).unwrap_or(f64::NAN));
        }
        self.within.push(cell(WITHIN_LIMITS) == Some("1"));
    }

    /// The summary as a text table: one line per metric column.
    fn table(&self) -> String {
        let cols: Vec<(&str, &[f64])> = METRIC_COLUMNS
            .iter()
            .zip(&self.columns)
            .map(|(n, c)| (*n, c.as_slice()))
            .collect();
        let s = sample::summarize(&cols, &self.within);
        // Six significant digits: the spread of a sample says more than the last bits.
        let num = |v: f64| {
            if v.is_nan() {
                "-".to_string()
            } else {
                dpcrane_core::error::format_rounded(v, 6)
            }
        };
        let mut out = format!(
            "summary of {} points: {} within every limit ({})\n",
            s.points,
            s.within_limits,
            if s.points == 0 {
                "-".to_string()
            } else {
                format!("{:.1} %", 100.0 * s.within_share())
            }
        );
        let width = METRIC_COLUMNS.iter().map(|c| c.len()).max().unwrap_or(0);
        out.push_str(&format!(
            "{:<width$}  {:>8}  {:>12}  {:>12}  {:>12}  {:>12}  {:>12}\n",
            "metric", "points", "mean", "p50", "p95", "p99", "max"
        ));
        for c in &s.columns {
            out.push_str(&format!(
                "{:<width$}  {:>8}  {:>12}  {:>12}  {:>12}  {:>12}  {:>12}\n",
                c.name,
                c.count,
                num(c.mean),
                num(c.p50),
                num(c.p95),
                num(c.p99),
                num(c.max)
            ));
        }
        out
    }
}

/// Test hook: with `DPCRANE_TEST_KILL_AFTER_ROWS=N` the process kills itself with SIGKILL
/// right after writing row N (counted from the first row of this run), so that tests of
/// an interrupted sweep stop it at a known row, whatever the scheduling.
fn kill_after_rows() -> Option<usize> {
    std::env::var("DPCRANE_TEST_KILL_AFTER_ROWS")
        .ok()?
        .parse()
        .ok()
}

fn progress(total: usize, start: usize) -> ProgressBar {
    if !io::stderr().is_terminal() {
        return ProgressBar::hidden();
    }
    let bar = ProgressBar::with_draw_target(Some(total as u64), ProgressDrawTarget::stderr());
    if let Ok(style) = ProgressStyle::with_template(
        "[{elapsed_precise}] {wide_bar} {pos}/{len} points ({per_sec}, eta {eta})",
    ) {
        bar.set_style(style);
    }
    bar.set_position(start as u64);
    bar
}

/// `dpcrane sweep`.
pub fn run(cmd: &SweepCmd) -> CliResult<()> {
    // The rows and, beside a regular file, its fingerprint file are outputs.
    let sidecar = match destination(&cmd.out)? {
        Destination::Regular(p) => Some(fingerprint_path(&p)),
        _ => None,
    };
    // The fingerprint file is no flag's: it is named as what it is, beside which --out.
    let sidecar_label = sidecar.as_ref().map(|p| {
        format!(
            "the fingerprint file {} (written beside --out {})",
            shown(p),
            shown(&cmd.out)
        )
    });
    let mut outputs: Vec<(&str, &Path)> = vec![("--out", cmd.out.as_path())];
    if let (Some(p), Some(label)) = (&sidecar, &sidecar_label) {
        outputs.push((label.as_str(), p.as_path()));
    }
    refuse_outputs_over_inputs(&outputs, &cmd.scenario.inputs())?;
    let base = cmd.scenario.load(Some(&cmd.duration))?;
    let axes = cmd
        .vary
        .iter()
        .map(|v| Axis::parse(v))
        .collect::<dpcrane_core::Result<Vec<Axis>>>()?;
    for (i, a) in axes.iter().enumerate() {
        if axes[..i].iter().any(|b| b.path == a.path) {
            return Err(CliError::Usage(format!(
                "--vary {} is given more than once",
                echo(&a.path)
            )));
        }
    }
    let mc = match cmd.samples {
        Some(samples) => Some(MonteCarlo {
            samples,
            seed: cmd.seed.unwrap_or(0),
            keys: cmd
                .sample
                .iter()
                .map(|s| Sampled::parse(s))
                .collect::<dpcrane_core::Result<Vec<Sampled>>>()?,
        }),
        None => None,
    };
    // A field is set by one source: not by a flag (or `--set`) and an axis or sample too.
    let mut given = cmd.scenario.sets();
    given.extend(
        axes.iter()
            .map(|a| (format!("--vary {}", a.path), a.path.as_str())),
    );
    if let Some(m) = &mc {
        given.extend(
            m.keys
                .iter()
                .map(|k| (format!("--sample {}", k.path), k.path.as_str())),
        );
    }
    refuse_twice_set(&cmd.scenario.field_flags(Some(&cmd.duration)), &given)?;
    let total = sweep::validate_sweep(&base, &axes, mc.as_ref())?;
    let simulate = if cmd.simulate {
        let d = SimOptions::default();
        Some(SimOptions {
            controller: match cmd.controller {
                Some(c) => Controller::parse(c.name())?,
                None => d.controller,
            },
            dt: cmd.dt.unwrap_or(d.dt),
            settle: cmd.settle.unwrap_or(d.settle),
            duration: None,
            record_every: 0,
        })
    } else {
        None
    };
    let header = sweep::header_of(&axes, mc.as_ref(), cmd.simulate);
    let fingerprint = sweep::fingerprint_of(&base, &axes, mc.as_ref(), simulate.as_ref());
    // Bounded by clap (1..=MAX_JOBS); no more threads than points.
    let jobs = cmd
        .jobs
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get()))
        .clamp(1, MAX_JOBS)
        .min(total.max(1));
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(jobs)
        .build()
        .map_err(|e| CliError::Io(format!("cannot start {jobs} worker threads: {e}")))?;
    let chunk = cmd
        .chunk
        .unwrap_or(CHUNK_PER_JOB.saturating_mul(jobs))
        .clamp(1, MAX_CHUNK);
    let mut summary = cmd.summary.then(SummaryRows::new);
    let opts = SweepOptions {
        simulate,
        chunk,
        monte_carlo: mc,
    };

    let (mut file, start) = open_output(
        &cmd.out,
        &header,
        &axes,
        opts.monte_carlo.as_ref(),
        total,
        cmd.resume,
        &fingerprint,
        summary.as_mut(),
    )?;
    let bar = progress(total, start);
    let mut counts = Counts::default();
    let kill_after = kill_after_rows();
    let t0 = Instant::now();
    let result = pool.install(|| {
        sweep::sweep(&base, &axes, &opts, start, |row| {
            let line = row.csv(cmd.simulate);
            file.write_all(line.as_bytes())?;
            counts.add(row.status);
            if let Some(acc) = summary.as_mut() {
                acc.add(&row);
            }
            bar.inc(1);
            if kill_after == Some(counts.total()) {
                let _ = signal_hook::low_level::raise(signal_hook::consts::SIGKILL);
            }
            Ok::<(), io::Error>(())
        })
    });
    bar.finish_and_clear();
    let broken = |e: io::Error| {
        if e.kind() == io::ErrorKind::BrokenPipe {
            CliError::BrokenPipe
        } else {
            CliError::write(&cmd.out, e)
        }
    };
    result.map_err(broken)?;
    file.flush().map_err(broken)?;
    drop(file);

    let secs = t0.elapsed().as_secs_f64();
    let n = counts.total();
    let rate = if secs > 0.0 { n as f64 / secs } else { 0.0 };
    let diverged = if cmd.simulate {
        format!(", {} diverged", counts.diverged)
    } else {
        String::new()
    };
    let kept = if start > 0 {
        format!(" ({start} kept from the existing file)")
    } else {
        String::new()
    };
    note(&format!(
        "dpcrane sweep: {n} points: {} ok, {} infeasible, {} invalid{diverged}; {secs:.2} s, {rate:.0} points/s; {} rows in {}{kept}",
        counts.ok,
        counts.infeasible,
        counts.invalid,
        start + n,
        shown(&cmd.out)
    ));
    if let Some(acc) = &summary {
        // The rows may be on stdout: the summary then goes to stderr.
        let table = acc.table();
        if cmd.out.as_os_str() == "-" {
            note(table.trim_end());
        } else {
            crate::output::print(&table)?;
        }
    }
    Ok(())
}
