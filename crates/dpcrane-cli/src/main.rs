//! `dpcrane`: plan, simulate and sweep double-pendulum crane motions.
//!
//! The CLI holds no physics: it parses arguments, builds the scenario (file, `--set`
//! overrides), calls `dpcrane-core` and prints. Exit codes: 0 success (also when stdout
//! is closed by the reader), 1 infeasible plan or other runtime failure, 2 usage or
//! invalid input.

mod commands;
mod error;
mod output;
mod sweep;

use std::path::PathBuf;
use std::process::ExitCode;

use clap::{Args, Parser, Subcommand, ValueEnum};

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
    /// Planner; shorthand for `--set planner.method=...` (applied after --set).
    #[arg(long, value_enum)]
    method: Option<MethodArg>,
}

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
enum MethodArg {
    Polynomial,
    Optimal,
}

impl MethodArg {
    fn name(self) -> &'static str {
        match self {
            MethodArg::Polynomial => "polynomial",
            MethodArg::Optimal => "optimal",
        }
    }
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

#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Default)]
enum ControllerArg {
    /// The paper's PD laws with static gravity compensation.
    #[default]
    #[value(name = "pd")]
    Pd,
    /// PD plus the flatness feedforward forces.
    #[value(name = "flatness_pd")]
    FlatnessPd,
    /// Kinematic trolley and hoist; only the swing is integrated.
    #[value(name = "prescribed")]
    Prescribed,
}

impl ControllerArg {
    fn name(self) -> &'static str {
        match self {
            ControllerArg::Pd => "pd",
            ControllerArg::FlatnessPd => "flatness_pd",
            ControllerArg::Prescribed => "prescribed",
        }
    }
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
}

#[derive(Debug, Args)]
struct PlanCmd {
    #[command(flatten)]
    scenario: ScenarioArgs,
    /// Output format.
    #[arg(long, value_enum, default_value_t)]
    format: Format,
    /// Write the sampled reference trajectory to this CSV file.
    #[arg(long, value_name = "FILE.csv")]
    trajectory: Option<PathBuf>,
    /// Sample step of --trajectory, s.
    #[arg(long, value_name = "S", default_value_t = 0.01, value_parser = positive)]
    sample_dt: f64,
}

/// Simulation options shared by `simulate` and `sweep --simulate`.
#[derive(Debug, Clone, Args)]
struct SimArgs {
    /// Tracking controller.
    #[arg(long, value_enum, default_value_t)]
    controller: ControllerArg,
    /// RK4 step, s.
    #[arg(long, value_name = "S", default_value_t = dpcrane_core::SimOptions::default().dt, value_parser = positive)]
    dt: f64,
    /// Window after T* over which residual swing is measured, s.
    #[arg(long, value_name = "S", default_value_t = dpcrane_core::SimOptions::default().settle, value_parser = non_negative)]
    settle: f64,
}

#[derive(Debug, Args)]
struct SimulateCmd {
    #[command(flatten)]
    scenario: ScenarioArgs,
    #[command(flatten)]
    sim: SimArgs,
    /// Output format of the metrics.
    #[arg(long, value_enum, default_value_t)]
    format: Format,
    /// Write the simulated time series to this CSV file.
    #[arg(long, value_name = "FILE.csv")]
    output: Option<PathBuf>,
    /// With --output, keep every N-th step of the series.
    #[arg(long, value_name = "N", default_value_t = 1,
          value_parser = clap::value_parser!(u64).range(1..))]
    record_every: u64,
}

#[derive(Debug, Args)]
struct SweepCmd {
    #[command(flatten)]
    scenario: ScenarioArgs,
    /// A varied field: `KEY=START:STOP:COUNT` (COUNT evenly spaced values, both ends
    /// included) or `KEY=V1,V2,...`. Repeatable; the cartesian product is swept, the
    /// last axis varying fastest.
    #[arg(long, value_name = "SPEC", required = true)]
    vary: Vec<String>,
    /// The CSV file the rows are streamed to.
    #[arg(long, value_name = "FILE.csv")]
    out: PathBuf,
    /// Also simulate every planned point and add the metric columns.
    #[arg(long)]
    simulate: bool,
    /// Tracking controller (with --simulate).
    #[arg(long, value_enum, requires = "simulate")]
    controller: Option<ControllerArg>,
    /// RK4 step, s (with --simulate; default 0.001).
    #[arg(long, value_name = "S", value_parser = positive, requires = "simulate")]
    dt: Option<f64>,
    /// Residual-swing window after T*, s (with --simulate; default 5).
    #[arg(long, value_name = "S", value_parser = non_negative, requires = "simulate")]
    settle: Option<f64>,
    /// Worker threads (default: all cores).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    jobs: Option<u64>,
    /// Continue an interrupted sweep in FILE: keep its complete rows, drop a trailing
    /// partial line, and compute only the remaining points.
    #[arg(long)]
    resume: bool,
    /// Points computed in parallel before their rows are written (default 256 × jobs).
    #[arg(long, value_name = "N", value_parser = clap::value_parser!(u64).range(1..))]
    chunk: Option<u64>,
}

fn number(s: &str) -> Result<f64, String> {
    let v: f64 = s
        .trim()
        .parse()
        .map_err(|_| format!("`{s}` is not a number"))?;
    if v.is_finite() {
        Ok(v)
    } else {
        Err(format!("`{s}` is not finite"))
    }
}

fn positive(s: &str) -> Result<f64, String> {
    let v = number(s)?;
    if v > 0.0 {
        Ok(v)
    } else {
        Err(format!("{s} must be > 0"))
    }
}

fn non_negative(s: &str) -> Result<f64, String> {
    let v = number(s)?;
    if v >= 0.0 {
        Ok(v)
    } else {
        Err(format!("{s} must be >= 0"))
    }
}

fn main() -> ExitCode {
    let cli = Cli::parse();
    let result = match cli.command {
        Command::Scenario(c) => commands::scenario(&c),
        Command::Plan(c) => commands::plan(&c),
        Command::Simulate(c) => commands::simulate(&c),
        Command::Sweep(c) => sweep::run(&c),
    };
    match result {
        Ok(()) | Err(CliError::BrokenPipe) => ExitCode::SUCCESS,
        Err(e) => {
            output::note(&format!("dpcrane: {e}"));
            ExitCode::from(e.exit_code())
        }
    }
}
