//! The CLI's error type and its exit codes.

use std::fmt;
use std::io;
use std::path::Path;

/// Everything a command can fail with.
#[derive(Debug)]
pub enum CliError {
    /// An error of the core (validation, parsing, infeasibility, divergence, ...).
    Core(dpcrane_core::Error),
    /// A usage error the CLI found itself (bad `--set` syntax, unreadable input file,
    /// sweep file of another sweep, ...). Exit code 2.
    Usage(String),
    /// Writing an output failed. Exit code 1.
    Io(String),
    /// stdout was closed by the reader (`dpcrane plan | head -c1`): a quiet exit 0.
    BrokenPipe,
}

impl CliError {
    /// 2 for usage and invalid input, 1 for an infeasible plan and other runtime failures,
    /// 0 for a closed stdout pipe.
    pub fn exit_code(&self) -> u8 {
        use dpcrane_core::Error as E;
        match self {
            CliError::Core(
                E::Invalid(_)
                | E::Distribution(_)
                | E::Parse { .. }
                | E::Override { .. }
                | E::PlanFile(_),
            ) => 2,
            CliError::Core(_) => 1,
            CliError::Usage(_) => 2,
            CliError::Io(_) => 1,
            CliError::BrokenPipe => 0,
        }
    }

    /// An error reading an input file (exit 2), naming the path.
    pub fn read(path: &Path, e: io::Error) -> Self {
        CliError::Usage(format!("cannot read {}: {}", shown(path), e))
    }

    /// An error writing an output file (exit 1), naming the path.
    pub fn write(path: &Path, e: io::Error) -> Self {
        CliError::Io(format!("cannot write {}: {}", shown(path), e))
    }

    /// An error writing to stdout: a closed pipe is a quiet exit.
    pub fn stdout(e: io::Error) -> Self {
        if e.kind() == io::ErrorKind::BrokenPipe {
            CliError::BrokenPipe
        } else {
            CliError::Io(format!("cannot write to stdout: {e}"))
        }
    }
}

impl fmt::Display for CliError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            CliError::Core(e) => write!(f, "{e}"),
            CliError::Usage(m) | CliError::Io(m) => f.write_str(m),
            CliError::BrokenPipe => f.write_str("broken pipe"),
        }
    }
}

impl From<dpcrane_core::Error> for CliError {
    fn from(e: dpcrane_core::Error) -> Self {
        CliError::Core(e)
    }
}

/// A path as messages show it (escaped and cut, see [`dpcrane_core::scenario::echo`]).
pub fn shown(path: &Path) -> String {
    dpcrane_core::scenario::echo(&path.to_string_lossy())
}

/// Result alias of the CLI.
pub type CliResult<T> = std::result::Result<T, CliError>;
