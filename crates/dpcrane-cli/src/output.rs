//! Output helpers: numbers that round-trip, CSV lines, and files that appear only complete.

use std::fs::{self, File, OpenOptions};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};
use std::sync::Mutex;

use crate::error::{shown, CliError, CliResult};
use dpcrane_core::error::format_rounded;

/// A number as text that parses back to the same f64 (the one number format of
/// messages and files: plain for ordinary magnitudes, exponents for extremes).
pub use dpcrane_core::error::format_value as fmt_f64;

pub use dpcrane_core::sweep::csv_line;

/// One complete CSV line of numbers.
pub fn csv_numbers(values: &[f64]) -> String {
    csv_line(values.iter().map(|v| fmt_f64(*v)))
}

/// Most rows a `plan --trajectory` or `simulate --output` file may have: larger outputs
/// (`--sample-dt 1e-7`, `--dt 1e-6`) are refused before any work with the estimate.
/// The simulated series is held in memory until it is written (about 200 bytes a row),
/// so this also bounds the memory of `simulate --output`.
pub const MAX_OUTPUT_ROWS: u64 = 2_000_000;

/// Refuses an output of `rows` rows of `columns` numbers over [`MAX_OUTPUT_ROWS`],
/// naming the option that sets its size.
pub fn check_output_rows(option: &str, value: f64, rows: f64, columns: usize) -> CliResult<()> {
    if rows.is_finite() && rows <= MAX_OUTPUT_ROWS as f64 {
        return Ok(());
    }
    // About 18 characters a number in these files.
    let gib = rows * columns as f64 * 18.0 / (1u64 << 30) as f64;
    let size = if gib.is_finite() {
        format!(
            "about {} rows (about {} GiB)",
            format_rounded(rows.ceil(), 3),
            format_rounded(gib, 3)
        )
    } else {
        // A step so small that the count overflows (5e-324): no number to show.
        "an unbounded number of rows".to_string()
    };
    Err(CliError::Usage(format!(
        "{option} = {}: the output would have {size}, more than the {MAX_OUTPUT_ROWS} rows an output may have",
        fmt_f64(value),
    )))
}

/// Where an output path leads.
#[derive(Debug)]
pub enum Destination {
    /// `-`: standard output.
    Stdout,
    /// A device, FIFO, socket or an open file of a process (`/dev/stdout`,
    /// `/proc/self/fd/N`): written in place, never replaced.
    Direct(PathBuf),
    /// A regular file or a name that does not exist yet (symlinks resolved): replaced
    /// by a complete new file.
    Regular(PathBuf),
}

/// Most symbolic links followed when resolving an output path (as the kernel's limit).
const MAX_LINKS: usize = 40;

/// Resolves an output path: symbolic links are followed to their target (the target is
/// written, the link stays); a link inside `/proc` (a process's open file, as
/// `/dev/stdout` leads to) and every non-regular file are written directly.
pub fn destination(path: &Path) -> CliResult<Destination> {
    if path.as_os_str() == "-" {
        return Ok(Destination::Stdout);
    }
    if path.as_os_str().is_empty() {
        return Err(CliError::Usage("an output path is empty".into()));
    }
    let mut p = path.to_path_buf();
    for _ in 0..MAX_LINKS {
        let meta = match fs::symlink_metadata(&p) {
            Ok(m) => m,
            Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(Destination::Regular(p)),
            Err(e) => return Err(CliError::write(path, e)),
        };
        let kind = meta.file_type();
        if kind.is_symlink() {
            if p.starts_with("/proc") {
                return Ok(Destination::Direct(p));
            }
            let target = fs::read_link(&p).map_err(|e| CliError::write(path, e))?;
            p = match p.parent() {
                Some(dir) if target.is_relative() => dir.join(target),
                _ => target,
            };
        } else if kind.is_file() {
            return Ok(Destination::Regular(p));
        } else if kind.is_dir() {
            return Err(CliError::Usage(format!(
                "{} is a directory, not a file",
                shown(path)
            )));
        } else {
            return Ok(Destination::Direct(p));
        }
    }
    Err(CliError::Usage(format!(
        "{}: more than {MAX_LINKS} symbolic links to follow",
        shown(path)
    )))
}

/// A file's canonical path and (device, inode), each when it could be read.
type Identity = (Option<PathBuf>, Option<(u64, u64)>);

/// The identity of an existing file: its canonical path (symlinks resolved) and its
/// device and inode (which also match through a hard link). `None` when it does not
/// exist (or cannot be examined): a file that is not there is no input.
fn identity(path: &Path) -> Option<Identity> {
    use std::os::unix::fs::MetadataExt;
    let canonical = fs::canonicalize(path).ok();
    let inode = fs::metadata(path).ok().map(|m| (m.dev(), m.ino()));
    (canonical.is_some() || inode.is_some()).then_some((canonical, inode))
}

/// Refuses (exit 2, before anything is written) an output that is one of the inputs:
/// the same path, or the same file through a symbolic or hard link (equal canonical
/// paths, or equal device and inode). `outputs` and `inputs` are (option, path) pairs;
/// an output's "option" that is no flag (does not start with `-`) is its whole name,
/// path included (the sweep's fingerprint file). `-` (stdout) is no file. The one check
/// of every command's outputs against its inputs.
pub fn refuse_outputs_over_inputs(
    outputs: &[(&str, &Path)],
    inputs: &[(&str, &Path)],
) -> CliResult<()> {
    let inputs: Vec<(&str, &Path, _)> = inputs
        .iter()
        .filter_map(|&(flag, p)| identity(p).map(|id| (flag, p, id)))
        .collect();
    for &(out_flag, out) in outputs {
        if out.as_os_str() == "-" {
            continue;
        }
        let Some((canonical, inode)) = identity(out) else {
            continue;
        };
        for (in_flag, input, (in_canonical, in_inode)) in &inputs {
            let same_path = canonical.is_some() && canonical == *in_canonical;
            let same_file = inode.is_some() && inode == *in_inode;
            if same_path || same_file {
                let named = if out_flag.starts_with('-') {
                    format!("{out_flag} {}", shown(out))
                } else {
                    out_flag.to_string()
                };
                return Err(CliError::Usage(format!(
                    "{named} is the {in_flag} file {}: writing it would replace the input (choose another output path)",
                    shown(input)
                )));
            }
        }
    }
    Ok(())
}

/// Where an output goes, to compare two outputs: the canonical path of an existing file,
/// or of its directory joined with its name for a file still to be made; `-` is stdout.
fn output_key(path: &Path) -> PathBuf {
    if path.as_os_str() == "-" {
        return PathBuf::from("-");
    }
    if let Ok(c) = fs::canonicalize(path) {
        return c;
    }
    // A link to a file still to be made: the output is the link's target.
    let mut resolved = path.to_path_buf();
    for _ in 0..MAX_LINKS {
        match fs::read_link(&resolved) {
            Ok(target) => {
                let dir = resolved.parent().map(Path::to_path_buf).unwrap_or_default();
                resolved = dir.join(target);
            }
            Err(_) => break,
        }
    }
    let path = resolved.as_path();
    let parent = path
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    match (fs::canonicalize(parent), path.file_name()) {
        (Ok(dir), Some(name)) => dir.join(name),
        _ => path.to_path_buf(),
    }
}

/// Refuses (exit 2, before anything is written) two outputs of one command that are the
/// same file (also through a link) or both stdout: the second would replace the first.
pub fn refuse_shared_outputs(outputs: &[(&str, &Path)]) -> CliResult<()> {
    let keys: Vec<PathBuf> = outputs.iter().map(|(_, p)| output_key(p)).collect();
    for (i, (flag, path)) in outputs.iter().enumerate() {
        if let Some(j) = (0..i).find(|&j| keys[j] == keys[i]) {
            let (first, first_path) = outputs[j];
            return Err(CliError::Usage(format!(
                "{first} {} and {flag} {} are the same output: one would replace the other (give each its own path)",
                shown(first_path),
                shown(path)
            )));
        }
    }
    Ok(())
}

/// The temporary files that exist now: removed by the signal handler ([`cleanup`]).
static TEMPORARY: Mutex<Vec<PathBuf>> = Mutex::new(Vec::new());

fn temporary() -> std::sync::MutexGuard<'static, Vec<PathBuf>> {
    TEMPORARY.lock().unwrap_or_else(|e| e.into_inner())
}

fn forget(tmp: &Path) {
    temporary().retain(|p| p != tmp);
}

/// Removes every temporary file of this process (on SIGINT, SIGTERM, SIGHUP), then runs
/// `end` (which ends the process) with the list still locked, so that no new temporary
/// file can appear in between.
pub fn cleanup_then(end: impl FnOnce()) {
    let mut list = temporary();
    for p in list.drain(..) {
        let _ = fs::remove_file(p);
    }
    end();
}

enum Sink {
    /// A temporary file renamed onto `dest` by commit.
    Replace {
        dest: PathBuf,
        tmp: PathBuf,
        out: BufWriter<File>,
    },
    /// Written in place.
    Direct(BufWriter<Box<dyn Write>>),
}

/// An output file. A regular destination is written to a temporary name in its directory
/// and renamed onto it by [`OutputFile::commit`]: readers never see a half-written
/// output, and the temporary file is removed if the writer is dropped without commit or
/// the process gets SIGINT, SIGTERM or SIGHUP. Other destinations ([`Destination`]) are
/// written directly.
pub struct OutputFile {
    /// The path as given (for messages).
    name: PathBuf,
    sink: Option<Sink>,
}

impl OutputFile {
    /// Opens the output for `path` (see [`destination`]).
    pub fn create(path: &Path) -> CliResult<Self> {
        let sink = match destination(path)? {
            Destination::Stdout => Sink::Direct(BufWriter::with_capacity(
                1 << 16,
                Box::new(io::stdout()) as Box<dyn Write>,
            )),
            Destination::Direct(p) => {
                let f = OpenOptions::new()
                    .write(true)
                    .open(&p)
                    .map_err(|e| CliError::write(path, e))?;
                Sink::Direct(BufWriter::with_capacity(1 << 16, Box::new(f)))
            }
            Destination::Regular(dest) => {
                let mode = check_replaceable(path, &dest)?;
                let (tmp, out) = create_temporary(path, &dest)?;
                if let Some(mode) = mode {
                    use std::os::unix::fs::PermissionsExt;
                    out.get_ref()
                        .set_permissions(fs::Permissions::from_mode(mode))
                        .map_err(|e| CliError::write(path, e))?;
                }
                Sink::Replace { dest, tmp, out }
            }
        };
        Ok(Self {
            name: path.to_path_buf(),
            sink: Some(sink),
        })
    }

    fn err(&self, e: io::Error) -> CliError {
        if e.kind() == io::ErrorKind::BrokenPipe {
            CliError::BrokenPipe
        } else {
            CliError::write(&self.name, e)
        }
    }

    /// Writes text.
    pub fn write_str(&mut self, s: &str) -> CliResult<()> {
        self.write_bytes(s.as_bytes())
    }

    /// Writes bytes (a binary format such as a MAT-file).
    pub fn write_bytes(&mut self, b: &[u8]) -> CliResult<()> {
        let r = match self.sink.as_mut() {
            Some(Sink::Replace { out, .. }) => out.write_all(b),
            Some(Sink::Direct(out)) => out.write_all(b),
            None => Ok(()),
        };
        r.map_err(|e| self.err(e))
    }

    /// Flushes and, for a regular file, syncs and renames it onto its destination.
    pub fn commit(mut self) -> CliResult<()> {
        match self.sink.take() {
            Some(Sink::Replace { dest, tmp, out }) => {
                let done = (|| {
                    let file = out.into_inner().map_err(|e| e.into_error())?;
                    file.sync_all()?;
                    drop(file);
                    fs::rename(&tmp, &dest)
                })();
                if done.is_err() {
                    let _ = fs::remove_file(&tmp);
                }
                forget(&tmp);
                done.map_err(|e| self.err(e))
            }
            Some(Sink::Direct(mut out)) => out.flush().map_err(|e| self.err(e)),
            None => Ok(()),
        }
    }
}

/// Checks that an existing regular file `dest` may be replaced and returns its
/// permission bits (which the replacement keeps); `None` when it does not exist. A file
/// this process cannot open for writing is refused (renaming onto it would replace a
/// read-only file), and so is a file with several hard links (a rename would give only
/// this name the new content: the other links would keep the old one).
pub fn check_replaceable(name: &Path, dest: &Path) -> CliResult<Option<u32>> {
    use std::os::unix::fs::{MetadataExt, OpenOptionsExt};
    let f = match OpenOptions::new()
        .write(true)
        .custom_flags(libc::O_NOFOLLOW | libc::O_NONBLOCK)
        .open(dest)
    {
        Ok(f) => f,
        Err(e) if e.kind() == io::ErrorKind::NotFound => return Ok(None),
        Err(e) => return Err(CliError::write(name, e)),
    };
    let meta = f.metadata().map_err(|e| CliError::write(name, e))?;
    if meta.nlink() > 1 {
        return Err(CliError::Usage(format!(
            "{} has {} hard links: it is not replaced, since the other links would keep the old content (write to another name or remove the links)",
            shown(name),
            meta.nlink()
        )));
    }
    Ok(Some(meta.mode() & 0o7777))
}

/// Creates a new temporary file beside `dest` (registered for [`cleanup`] before it
/// exists, so that a signal never leaves it behind).
fn create_temporary(name: &Path, dest: &Path) -> CliResult<(PathBuf, BufWriter<File>)> {
    let file_name = dest
        .file_name()
        .ok_or_else(|| CliError::Usage(format!("{} is not a file name", shown(name))))?;
    let dir = match dest.parent() {
        Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
        _ => PathBuf::from("."),
    };
    let pid = std::process::id();
    let mut last = None;
    for k in 0..100u32 {
        let tmp = dir.join(format!(".{}.{pid}.{k}.tmp", file_name.to_string_lossy()));
        temporary().push(tmp.clone());
        match OpenOptions::new().write(true).create_new(true).open(&tmp) {
            Ok(f) => return Ok((tmp, BufWriter::with_capacity(1 << 16, f))),
            Err(e) => {
                forget(&tmp);
                if e.kind() != io::ErrorKind::AlreadyExists {
                    return Err(CliError::write(name, e));
                }
                last = Some(e);
            }
        }
    }
    Err(CliError::write(
        name,
        last.unwrap_or_else(|| io::Error::other("no temporary name")),
    ))
}

impl Drop for OutputFile {
    fn drop(&mut self) {
        if let Some(Sink::Replace { tmp, out, .. }) = self.sink.take() {
            drop(out);
            let _ = fs::remove_file(&tmp);
            forget(&tmp);
        }
    }
}

/// Whether stdout was closed when the process started (`dpcrane plan >&-`). The Rust
/// runtime opens `/dev/null` read-write on a closed standard descriptor before `main`,
/// so a closed stdout shows as `/dev/null` open for reading and writing; a shell's
/// `>/dev/null` opens it write-only.
pub fn stdout_closed() -> bool {
    use std::os::unix::fs::MetadataExt;
    // SAFETY: F_GETFL and fstat only read the descriptor's flags and status.
    let flags = unsafe { libc::fcntl(libc::STDOUT_FILENO, libc::F_GETFL) };
    if flags == -1 {
        return true;
    }
    if flags & libc::O_ACCMODE != libc::O_RDWR {
        return false;
    }
    let mut st: libc::stat = unsafe { std::mem::zeroed() };
    if unsafe { libc::fstat(libc::STDOUT_FILENO, &mut st) } != 0 {
        return true;
    }
    let is_char = st.st_mode & libc::S_IFMT == libc::S_IFCHR;
    is_char && fs::metadata("/dev/null").is_ok_and(|m| m.rdev() == st.st_rdev)
}

/// Writes a whole text to stdout; a closed pipe becomes [`CliError::BrokenPipe`].
pub fn print(text: &str) -> CliResult<()> {
    let mut out = io::stdout().lock();
    out.write_all(text.as_bytes()).map_err(CliError::stdout)?;
    out.flush().map_err(CliError::stdout)
}

/// Writes one line to stderr, ignoring failures (stderr may be closed too).
pub fn note(text: &str) {
    let _ = writeln!(io::stderr().lock(), "{text}");
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn numbers_round_trip() {
        for v in [
            0.0,
            -0.0,
            1.0,
            0.1,
            1.0 / 3.0,
            1e-300,
            -2.5e-17,
            1e20,
            9.123456789012345,
            f64::MIN_POSITIVE,
            f64::MAX,
        ] {
            let s = fmt_f64(v);
            assert_eq!(s.parse::<f64>().unwrap().to_bits(), v.to_bits(), "{s}");
        }
        assert_eq!(fmt_f64(1e-300), "1e-300");
        assert_eq!(fmt_f64(2.5), "2.5");
    }

    #[test]
    fn atomic_files_appear_complete_or_not_at_all() {
        let dir = std::env::temp_dir().join(format!("dpcrane-atomic-{}", std::process::id()));
        fs::create_dir_all(&dir).unwrap();
        let dest = dir.join("out.csv");
        let mut f = OutputFile::create(&dest).unwrap();
        f.write_str("a,b\n").unwrap();
        assert!(!dest.exists());
        f.commit().unwrap();
        assert_eq!(fs::read_to_string(&dest).unwrap(), "a,b\n");
        // Dropped without commit: nothing appears, nothing is left.
        let other = dir.join("other.csv");
        let mut g = OutputFile::create(&other).unwrap();
        g.write_str("x").unwrap();
        drop(g);
        assert!(!other.exists());
        // A directory is refused up front; a failed rename (the name became a directory
        // meanwhile) leaves no temporary file either.
        let sub = dir.join("sub");
        fs::create_dir_all(sub.join("inner")).unwrap();
        assert!(OutputFile::create(&sub).is_err());
        let late = dir.join("late");
        let h = OutputFile::create(&late).unwrap();
        fs::create_dir_all(late.join("inner")).unwrap();
        assert!(h.commit().is_err());
        assert!(temporary().is_empty());
        let names: Vec<String> = fs::read_dir(&dir)
            .unwrap()
            .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
            .collect();
        assert!(names.iter().all(|n| !n.ends_with(".tmp")), "{names:?}");
        fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn csv_fields_are_quoted_when_needed() {
        assert_eq!(
            csv_line(["a", "b,c", "d\"e", ""]),
            "a,\"b,c\",\"d\"\"e\",\n"
        );
    }
}
