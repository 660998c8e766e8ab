//! `dpcrane`: plan, simulate and sweep double-pendulum crane motions.
//!
//! The CLI holds no physics: it parses arguments, builds the scenario (file, `--set`
//! overrides), calls `dpcrane-core` and prints. Exit codes: 0 success (also when stdout
//! is closed by the reader), 1 infeasible plan or other runtime failure, 2 usage or
//! invalid input.

mod commands;
mod error;
mod output;
mod progress;
mod signals;
mod sweep;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::builder::{PossibleValue, PossibleValuesParser, TypedValueParser};
use clap::error::ErrorKind;
use clap::{Args, CommandFactory, Parser, Subcommand, ValueEnum};
use dpcrane_core::names::Named;
use dpcrane_core::scenario::{echo, echo_within};
use dpcrane_core::sweep::{MAX_CHUNK, MAX_JOBS};
use dpcrane_core::{Controller, Method};

use crate::error::CliError;

/// Time-optimal, swing-free, obstacle-avoiding motions for double-pendulum overhead cranes
/// (after Zhang et al., IEEE Access 2021). Every command runs on the paper's scenario when
/// given no arguments.
#[derive(Debug, Parser)]
#[command(name = "dpcrane", version, propagate_version = true)]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Debug, Subcommand)]
enum Command {
    /// Print the (default: the paper's) scenario as TOML, a template to edit.
    Scenario(ScenarioCmd),
    /// Plan the time-optimal motion and print T*, the obstacle time and the usage of
    /// every limit.
    Plan(PlanCmd),
    /// Plan, then simulate the nonlinear crane under a tracking controller and print the
    /// metrics.
    Simulate(SimulateCmd),
    /// Plan (and optionally simulate) every point of a cartesian parameter grid in
    /// parallel; one CSV row per point.
    Sweep(SweepCmd),
    /// Write a plan on a fixed time grid (a PLC table, a trajectory message): trolley and
    /// hoist position, velocity, acceleration and the feedforward forces at t = k / rate.
    Export(ExportCmd),
}

/// Where the scenario comes from: the paper's, or a file, then overrides.
#[derive(Debug, Clone, Args)]
struct ScenarioArgs {
    /// Scenario file (.toml, or .json); default: the paper's scenario.
    #[arg(long, value_name = "FILE")]
    scenario: Option<PathBuf>,
    /// Override one scenario field by its dotted path, e.g.
    /// `--set crane.payload_mass=5` (repeatable; `dpcrane scenario --fields` lists them).
    #[arg(long = "set", value_name = "KEY=VALUE")]
    set: Vec<String>,
    /// Planner; shorthand for `--set planner.method=...` (giving both is refused).
    #[arg(long, value_parser = named::<Method>())]
    method: Option<Method>,
}

/// The fixed transport time of `plan`, `simulate` and `sweep`.
#[derive(Debug, Clone, Args)]
struct DurationArg {
    /// Plan exactly this transport time T, s (sets `planner.duration`; a --set, --vary or
    /// --sample of it too is refused): the optimal method minimizes the peak usage at T,
    /// the polynomial method scales its plan to T; a T that breaks a limit is refused
    /// with its usage. It is T, not the simulated time (that is T + --settle).
    #[arg(long, value_name = "S", value_parser = positive, allow_hyphen_values = true)]
    duration: Option<f64>,
}

/// A clap parser for a core enum chosen by name: the core's names (with their help
/// texts) are clap's possible values, and the core's `FromStr` reads the one given.
fn named<T: Named + Send + Sync>() -> impl TypedValueParser<Value = T> {
    let values = T::ALL.iter().map(|v| {
        let p = PossibleValue::new(v.name());
        match v.help() {
            Some(h) => p.help(h),
            None => p,
        }
    });
    PossibleValuesParser::new(values)
        .map(|name| T::from_name(&name).expect("clap admits only the core's names"))
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Default)]
enum Format {
    /// A readable summary.
    #[default]
    Table,
    /// One JSON object.
    Json,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Default)]
enum ScenarioFormat {
    #[default]
    Toml,
    Json,
}

#[derive(Debug, Args)]
struct ScenarioCmd {
    #[command(flatten)]
    scenario: ScenarioArgs,
    /// Output format.
    #[arg(long, value_enum, default_value_t)]
    format: ScenarioFormat,
    /// List the dotted field paths that --set and --vary accept instead.
    #[arg(long)]
    fields: bool,
    /// Print the resolved scenario only (every field, after the file's base and --set),
    /// without the template's comments on unset optional fields.
    #[arg(long)]
    resolved: bool,
}

#[derive(Debug, Args)]
struct PlanCmd {
    #[command(flatten)]
    scenario: ScenarioArgs,
    #[command(flatten)]
    duration: DurationArg,
    /// Output format.
    #[arg(long, value_enum, default_value_t)]
    format: Format,
    /// Write the sampled reference trajectory to this CSV file.
    #[arg(long, value_name = "FILE.csv")]
    trajectory: Option<PathBuf>,
    /// Sample step of --trajectory, s.
    #[arg(long, value_name = "S", default_value_t = 0.01, value_parser = positive, allow_hyphen_values = true)]
    sample_dt: f64,
    /// Write the plan file (JSON: the scenario and the plan, exact) to this file, for
    /// `simulate --plan` and `export --plan` (and Python's `dpcrane.load_plan`).
    #[arg(long, value_name = "FILE.json")]
    save: Option<PathBuf>,
}

/// A saved plan instead of planning (`plan --save`): its scenario comes with it.
#[derive(Debug, Clone, Args)]
struct PlanFileArg {
    /// Use the plan in this plan file (`dpcrane plan --save`) instead of planning; the
    /// scenario is the file's. Refused with --scenario, --method or --duration; --set
    /// may change `plant.*` and `control.*` fields only (the crane the plan runs on).
    #[arg(long, value_name = "FILE.json")]
    plan: Option<PathBuf>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Default)]
enum ExportFormat {
    /// CSV: a header of the column names, one row per time.
    #[default]
    Csv,
    /// JSON shaped like a ROS JointTrajectory (joints trolley, hoist).
    Json,
    /// A MATLAB level-5 MAT-file, one column vector per quantity.
    Mat,
}

#[derive(Debug, Args)]
struct ExportCmd {
    #[command(flatten)]
    scenario: ScenarioArgs,
    #[command(flatten)]
    duration: DurationArg,
    #[command(flatten)]
    plan: PlanFileArg,
    /// Samples per second, Hz: rows at t = k / rate, k = 0 … ceil(T* · rate).
    #[arg(long, value_name = "HZ", value_parser = positive, allow_hyphen_values = true)]
    rate: f64,
    /// Output format.
    #[arg(long, value_enum, default_value_t)]
    format: ExportFormat,
    /// The file written (`-`: stdout).
    #[arg(long, value_name = "FILE")]
    out: PathBuf,
}

/// Simulation options shared by `simulate` and `sweep --simulate`.
#[derive(Debug, Clone, Args)]
struct SimArgs {
    /// Tracking controller.
    #[arg(long, value_parser = named::<Controller>(), default_value_t)]
    controller: Controller,
    /// RK4 step, s.
    #[arg(long, value_name = "S", default_value_t = dpcrane_core::SimOptions::default().dt, value_parser = positive, allow_hyphen_values = true)]
    dt: f64,
    /// Window after T* over which residual swing is measured, s.
    #[arg(long, value_name = "S", default_value_t = dpcrane_core::SimOptions::default().settle, value_parser = non_negative, allow_hyphen_values = true)]
    settle: f64,
}

#[derive(Debug, Args)]
#[command(
    after_help = "Animations (GIF or MP4) are drawn from Python: python -c \"import dpcrane, dpcrane.plot; dpcrane.plot.animate(dpcrane.simulate(), 'crane.gif')\" (needs the [plot] extra; see examples/animations.py)."
)]
struct SimulateCmd {
    #[command(flatten)]
    scenario: ScenarioArgs,
    #[command(flatten)]
    duration: DurationArg,
    #[command(flatten)]
    sim: SimArgs,
    #[command(flatten)]
    plan: PlanFileArg,
    /// Output format of the metrics.
    #[arg(long, value_enum, default_value_t)]
    format: Format,
    /// Write the simulated time series to this CSV file.
    #[arg(long, value_name = "FILE.csv")]
    output: Option<PathBuf>,
    /// With --output, keep every N-th step of the series.
    #[arg(long, value_name = "N", default_value_t = 1, value_parser = record_every, allow_hyphen_values = true)]
    record_every: u64,
}

#[derive(Debug, Args)]
struct SweepCmd {
    #[command(flatten)]
    scenario: ScenarioArgs,
    #[command(flatten)]
    duration: DurationArg,
    /// A varied field: `KEY=START:STOP:COUNT` (COUNT evenly spaced values, both ends
    /// included) or `KEY=V1,V2,...`. Repeatable; the cartesian product is swept, the
    /// last axis varying fastest.
    #[arg(long, value_name = "SPEC", required_unless_present = "sample")]
    vary: Vec<String>,
    /// A sampled field: `KEY=uniform(A,B)`, `KEY=normal(MU,SIGMA)` or
    /// `KEY=choice(V1,V2,...)`. Repeatable; every grid point of the --vary axes runs
    /// --samples random points (the samples varying fastest), each with a `sample`
    /// column and one column per sampled KEY.
    #[arg(long, value_name = "SPEC", requires = "samples")]
    sample: Vec<String>,
    /// Number of Monte Carlo samples per grid point (with --sample).
    #[arg(long, value_name = "N", value_parser = samples, requires = "sample", allow_hyphen_values = true)]
    samples: Option<usize>,
    /// Seed of the Monte Carlo samples (with --sample; default 0). Sample i draws from
    /// stream i of this seed, whatever --jobs and --chunk are.
    #[arg(long, value_name = "S", value_parser = seed, requires = "sample", allow_hyphen_values = true)]
    seed: Option<u64>,
    /// After the sweep, print per metric column the mean, p50, p95, p99 and max, and the
    /// share of points within every limit (with --simulate and --sample; on stderr when
    /// the rows go to stdout).
    #[arg(long, requires_all = ["simulate", "sample"])]
    summary: bool,
    /// The CSV file the rows are streamed to (`-`: stdout). Beside a regular file,
    /// FILE.csv.sweep.json holds the fingerprint of the sweep (base scenario, simulation
    /// options, axes) that --resume checks.
    #[arg(long, value_name = "FILE.csv")]
    out: PathBuf,
    /// Also simulate every planned point and add the metric columns.
    #[arg(long)]
    simulate: bool,
    /// Tracking controller (with --simulate).
    #[arg(long, value_parser = named::<Controller>(), requires = "simulate")]
    controller: Option<Controller>,
    /// RK4 step, s (with --simulate; default 0.001).
    #[arg(long, value_name = "S", value_parser = positive, requires = "simulate", allow_hyphen_values = true)]
    dt: Option<f64>,
    /// Residual-swing window after T*, s (with --simulate; default 5).
    #[arg(long, value_name = "S", value_parser = non_negative, requires = "simulate", allow_hyphen_values = true)]
    settle: Option<f64>,
    /// Worker threads, 1 to 1024 (default: all cores; never more than the sweep has
    /// points).
    #[arg(long, value_name = "N", value_parser = jobs, allow_hyphen_values = true)]
    jobs: Option<usize>,
    /// Continue an interrupted sweep in FILE: keep its complete rows, drop a trailing
    /// partial line, and compute only the remaining points. Refused when FILE comes from
    /// another sweep (its fingerprint file names what differs) or is not a regular file.
    #[arg(long)]
    resume: bool,
    /// Points computed in parallel before their rows are written, 1 to 1048576
    /// (default 256 × jobs).
    #[arg(long, value_name = "N", value_parser = chunk, allow_hyphen_values = true)]
    chunk: Option<usize>,
}

fn number(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("`{}` is not a number", echo(s)))?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("`{}` is not finite", echo(s)))
    }
}

fn positive(s: &str) -> Result<f64, String> {
    let v = number(s)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(format!("{} must be > 0", echo(s)))
    }
}

fn non_negative(s: &str) -> Result<f64, String> {
    let v = number(s)?;
    if v >= 0.0 {
        Ok(v)
    } else {
        Err(format!("{} must be >= 0", echo(s)))
    }
}

/// An integer in `lo..=hi`, the rule stated when it is not.
fn integer_in(s: &str, lo: u64, hi: u64) -> Result<u64, String> {
    let rule = || format!("`{}` must be an integer from {lo} to {hi}", echo(s));
    let v: i128 = s.trim().parse().map_err(|_| rule())?;
    u64::try_from(v)
        .ok()
        .filter(|v| (lo..=hi).contains(v))
        .ok_or_else(rule)
}

fn jobs(s: &str) -> Result<usize, String> {
    integer_in(s, 1, MAX_JOBS as u64).map(|v| v as usize)
}

fn chunk(s: &str) -> Result<usize, String> {
    integer_in(s, 1, MAX_CHUNK as u64).map(|v| v as usize)
}

fn samples(s: &str) -> Result<usize, String> {
    integer_in(s, 1, dpcrane_core::sweep::MAX_POINTS as u64).map(|v| v as usize)
}

fn seed(s: &str) -> Result<u64, String> {
    integer_in(s, 0, u64::MAX)
}

fn record_every(s: &str) -> Result<u64, String> {
    integer_in(s, 1, u64::MAX)
}

/// Most characters of a clap error line (after escaping).
const MAX_CLAP_LINE_CHARS: usize = 300;

/// A clap error in the CLI's format: one `dpcrane: ` line (clap's message, then its tips
/// and usage in parentheses), exit 2. Help and version go to stdout, exit 0 — or 1 when
/// stdout cannot take them (`--help > /dev/full`).
fn clap_exit(e: clap::Error) -> ExitCode {
    let text = e.render().to_string();
    match e.kind() {
        ErrorKind::DisplayHelp | ErrorKind::DisplayVersion => {
            return match output::print(&text) {
                Ok(()) | Err(CliError::BrokenPipe) => ExitCode::SUCCESS,
                Err(err) => {
                    output::note(&format!("dpcrane: {err}"));
                    ExitCode::from(err.exit_code())
                }
            };
        }
        ErrorKind::DisplayHelpOnMissingArgumentOrSubcommand => {
            let cmd = Cli::command();
            let names: Vec<&str> = cmd.get_subcommands().map(|c| c.get_name()).collect();
            output::note(&format!(
                "dpcrane: a command is required: {} (see `dpcrane --help`)",
                names.join(", ")
            ));
            return ExitCode::from(2);
        }
        _ => {}
    }
    let mut lines = text
        .lines()
        .map(str::trim)
        .filter(|l| !l.is_empty())
        .peekable();
    let first = lines.next().unwrap_or("invalid arguments");
    let mut first = first.strip_prefix("error: ").unwrap_or(first).to_string();
    // A list after a colon (the missing arguments) continues the message.
    if first.ends_with(':') {
        let mut items = Vec::new();
        while let Some(l) = lines.next_if(|l| {
            !["Usage:", "tip:", "For more"]
                .iter()
                .any(|p| l.starts_with(p))
        }) {
            items.push(l);
        }
        first = format!("{} {}", first, items.join(", "));
    }
    let rest: Vec<String> = lines
        .map(|l| {
            let l = l
                .strip_prefix("Usage: ")
                .map_or(l.to_string(), |u| format!("usage: {u}"));
            let l = l.replace("For more information, try", "for more, try");
            l.trim_end_matches('.').to_string()
        })
        .collect();
    let line = if rest.is_empty() {
        first
    } else {
        format!("{first} ({})", rest.join("; "))
    };
    // clap quotes the raw value (`invalid value '<100 KB>'`): the whole line is escaped
    // and cut so that it stays one short line.
    output::note(&format!(
        "dpcrane: {}",
        echo_within(&line, MAX_CLAP_LINE_CHARS)
    ));
    ExitCode::from(2)
}

fn main() -> ExitCode {
    signals::install();
    let cli = match Cli::try_parse() {
        Ok(c) => c,
        Err(e) => return clap_exit(e),
    };
    // A DPCRANE_SIMD the process does not honour (unknown name, or a path the CPU lacks):
    // one line on stderr (the core prints nothing), and the run goes on on the path named.
    if let Some(n) = dpcrane_core::simd::choice().note() {
        output::note(&format!("dpcrane: warning: {n}"));
    }
    // The Rust runtime puts /dev/null on a closed stdout, so writes would vanish; a closed stdout
    // is refused here so that no command reports output it never wrote. A reader that
    // closes a pipe (EPIPE) is still a quiet exit 0.
    let to_stdout = match &cli.command {
        Command::Sweep(c) => c.out.as_os_str() == "-",
        Command::Export(c) => c.out.as_os_str() == "-",
        _ => true,
    };
    if to_stdout && output::stdout_closed() {
        output::note("dpcrane: cannot write to stdout: it is closed (bad file descriptor)");
        return ExitCode::from(1);
    }
    let result = match cli.command {
        Command::Scenario(c) => commands::scenario(&c),
        Command::Plan(c) => commands::plan(&c),
        Command::Simulate(c) => commands::simulate(&c),
        Command::Sweep(c) => sweep::run(&c),
        Command::Export(c) => commands::export(&c),
    };
    match result {
        Ok(()) | Err(CliError::BrokenPipe) => ExitCode::SUCCESS,
        Err(e) => {
            output::note(&format!("dpcrane: {e}"));
            ExitCode::from(e.exit_code())
        }
    }
}
