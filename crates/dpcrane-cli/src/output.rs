//! Output helpers: numbers that round-trip, CSV lines, and files that appear only complete.

use std::fs::{self, File, OpenOptions};
use std::io::{self, BufWriter, Write};
use std::path::{Path, PathBuf};

use crate::error::{CliError, CliResult};

/// A number as text that parses back to the same f64: the shortest round-trip digits,
/// in plain notation for ordinary magnitudes and in exponent notation for very small or
/// very large ones (so a 1e-300 does not print 300 zeros).
pub fn fmt_f64(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 || !v.is_finite() || (1e-5..1e16).contains(&a) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// Appends one CSV field, quoted when it must be (RFC 4180).
fn push_field(line: &mut String, field: &str) {
    if field.contains([',', '"', '\n', '\r']) {
        line.push('"');
        line.push_str(&field.replace('"', "\"\""));
        line.push('"');
    } else {
        line.push_str(field);
    }
}

/// One complete CSV line (terminated by `\n`) of text fields.
pub fn csv_line<S: AsRef<str>>(fields: impl IntoIterator<Item = S>) -> String {
    let mut line = String::new();
    for (i, f) in fields.into_iter().enumerate() {
        if i > 0 {
            line.push(',');
        }
        push_field(&mut line, f.as_ref());
    }
    line.push('\n');
    line
}

/// One complete CSV line of numbers.
pub fn csv_numbers(values: &[f64]) -> String {
    csv_line(values.iter().map(|v| fmt_f64(*v)))
}

/// A file written to a temporary name in the destination's directory and renamed onto the
/// destination by [`AtomicFile::commit`]: readers never see a half-written output. The
/// temporary file is removed if the writer is dropped without commit.
pub struct AtomicFile {
    dest: PathBuf,
    tmp: PathBuf,
    out: Option<BufWriter<File>>,
    /// Set once the rename succeeded: the temporary name no longer exists.
    done: bool,
}

impl AtomicFile {
    /// Creates the temporary file next to `dest`.
    pub fn create(dest: &Path) -> CliResult<Self> {
        let name = dest
            .file_name()
            .ok_or_else(|| CliError::Usage(format!("{} is not a file name", dest.display())))?;
        let dir = match dest.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let pid = std::process::id();
        let mut last = None;
        for k in 0..100u32 {
            let tmp = dir.join(format!(".{}.{pid}.{k}.tmp", name.to_string_lossy()));
            match OpenOptions::new().write(true).create_new(true).open(&tmp) {
                Ok(f) => {
                    return Ok(Self {
                        dest: dest.to_path_buf(),
                        tmp,
                        out: Some(BufWriter::with_capacity(1 << 16, f)),
                        done: false,
                    })
                }
                Err(e) if e.kind() == io::ErrorKind::AlreadyExists => last = Some(e),
                Err(e) => return Err(CliError::write(dest, e)),
            }
        }
        Err(CliError::write(
            dest,
            last.unwrap_or_else(|| io::Error::other("no temporary name")),
        ))
    }

    /// Writes text.
    pub fn write_str(&mut self, s: &str) -> CliResult<()> {
        let out = self.out.as_mut().expect("not committed");
        out.write_all(s.as_bytes())
            .map_err(|e| CliError::write(&self.dest, e))
    }

    /// Flushes, syncs and renames the file onto its destination.
    pub fn commit(mut self) -> CliResult<()> {
        let out = self.out.take().expect("not committed");
        let file = out
            .into_inner()
            .map_err(|e| CliError::write(&self.dest, e.into_error()))?;
        file.sync_all()
            .map_err(|e| CliError::write(&self.dest, e))?;
        drop(file);
        fs::rename(&self.tmp, &self.dest).map_err(|e| CliError::write(&self.dest, e))?;
        self.done = true;
        Ok(())
    }
}

impl Drop for AtomicFile {
    fn drop(&mut self) {
        if !self.done {
            drop(self.out.take());
            let _ = fs::remove_file(&self.tmp);
        }
    }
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
        let mut f = AtomicFile::create(&dest).unwrap();
        f.write_str("a,b\n").unwrap();
        assert!(!dest.exists());
        f.commit().unwrap();
        assert_eq!(fs::read_to_string(&dest).unwrap(), "a,b\n");
        // Dropped without commit: nothing appears, nothing is left.
        let other = dir.join("other.csv");
        let mut g = AtomicFile::create(&other).unwrap();
        g.write_str("x").unwrap();
        drop(g);
        assert!(!other.exists());
        // A failed rename (onto a directory) leaves no temporary file either.
        let sub = dir.join("sub");
        fs::create_dir_all(sub.join("inner")).unwrap();
        let h = AtomicFile::create(&sub).unwrap();
        assert!(h.commit().is_err());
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
