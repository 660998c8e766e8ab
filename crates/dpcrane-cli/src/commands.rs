//! `scenario`, `plan` and `simulate`.

use std::fmt::Write as _;
use std::fs::File;
use std::io::Read;
use std::path::Path;

use dpcrane_core::plan::SAMPLE_COLUMNS;
use dpcrane_core::scenario::{echo, MAX_SCENARIO_BYTES};
use dpcrane_core::simulate::{Metrics, METRIC_COLUMNS, SERIES_COLUMNS};
use dpcrane_core::{Plan, Scenario, SimOptions};

use crate::error::{CliError, CliResult};
use crate::output::{check_output_rows, csv_line, csv_numbers, print, shown, OutputFile};
use crate::{
    DurationArg, Format, PlanCmd, ScenarioArgs, ScenarioCmd, ScenarioFormat, SimArgs, SimulateCmd,
};

/// The header of `dpcrane scenario` (TOML comments, so the output parses back).
const TOML_HEADER: &str = "\
# dpcrane scenario. SI units (m, kg, s, N); angles and swing rates in degrees.
# y points down: task.depth, task.obstacle_top and obstacles.*.top are depths below the rail.
";

/// Reads a scenario file of at most [`MAX_SCENARIO_BYTES`] (never more is read, so
/// `/dev/zero` is refused at once).
fn read_scenario_file(path: &Path) -> CliResult<String> {
    let f = File::open(path).map_err(|e| CliError::read(path, e))?;
    let mut bytes = Vec::new();
    f.take(MAX_SCENARIO_BYTES as u64 + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| CliError::read(path, e))?;
    if bytes.len() > MAX_SCENARIO_BYTES {
        return Err(CliError::Usage(format!(
            "{}: a scenario file may have at most {MAX_SCENARIO_BYTES} bytes (1 MiB); this one has more",
            shown(path)
        )));
    }
    String::from_utf8(bytes)
        .map_err(|e| CliError::Usage(format!("{}: not UTF-8 text ({e})", shown(path))))
}

impl ScenarioArgs {
    /// The paper's scenario or the file's, with `--set` and `--method` applied. Not
    /// validated (the core validates when it plans; sweeps validate per point).
    pub fn load(&self) -> CliResult<Scenario> {
        let mut s = match &self.scenario {
            None => Scenario::paper(),
            Some(path) => {
                let text = read_scenario_file(path)?;
                let json = path
                    .extension()
                    .is_some_and(|e| e.eq_ignore_ascii_case("json"));
                let parsed = if json {
                    Scenario::from_json_str(&text)
                } else {
                    Scenario::from_toml_str(&text)
                };
                parsed.map_err(|e| CliError::Usage(format!("{}: {e}", shown(path))))?
            }
        };
        for kv in &self.set {
            let (key, value) = kv.split_once('=').ok_or_else(|| {
                CliError::Usage(format!("--set `{}`: expected KEY=VALUE", echo(kv)))
            })?;
            s.set(key.trim(), value)?;
        }
        if let Some(m) = self.method {
            s.planner.method = m;
        }
        Ok(s)
    }

    /// [`ScenarioArgs::load`], then the core's validation.
    pub fn load_valid(&self) -> CliResult<Scenario> {
        let s = self.load()?;
        s.validate()?;
        Ok(s)
    }

    /// [`ScenarioArgs::load`] with `--duration` applied, then the core's validation.
    pub fn load_valid_with(&self, duration: &DurationArg) -> CliResult<Scenario> {
        let mut s = self.load()?;
        duration.apply(&mut s);
        s.validate()?;
        Ok(s)
    }
}

impl DurationArg {
    /// `--duration` applied to a loaded scenario (`planner.duration`).
    pub fn apply(&self, s: &mut Scenario) {
        if let Some(t) = self.duration {
            s.planner.duration = Some(t);
        }
    }
}

impl SimArgs {
    /// The core's simulation options.
    pub fn options(&self, record_every: usize) -> CliResult<SimOptions> {
        Ok(SimOptions {
            controller: self.controller,
            dt: self.dt,
            settle: self.settle,
            duration: None,
            record_every,
        })
    }
}

/// A number with about six significant digits for tables.
fn sig(v: f64) -> String {
    let a = v.abs();
    if v == 0.0 || (1e-3..1e6).contains(&a) {
        format!("{v:.6}")
    } else {
        format!("{v:.5e}")
    }
}

/// `dpcrane scenario`.
pub fn scenario(cmd: &ScenarioCmd) -> CliResult<()> {
    let s = cmd.scenario.load_valid()?;
    if cmd.fields {
        let mut text = String::new();
        for p in s.field_paths() {
            text.push_str(&p);
            text.push('\n');
        }
        return print(&text);
    }
    match cmd.format {
        ScenarioFormat::Toml => print(&format!("{TOML_HEADER}{}", s.to_toml_string())),
        ScenarioFormat::Json => print(&format!("{}\n", s.to_json_string())),
    }
}

/// The `plan --format table` summary.
fn plan_table(p: &Plan) -> String {
    let r = p.report();
    let mut t = String::new();
    let _ = writeln!(t, "dpcrane plan ({} planner)", r.method);
    let _ = writeln!(t, "  transport time T*    {} s", sig(r.transport_time));
    match r.obstacle_time {
        Some(ts) => {
            let _ = writeln!(t, "  obstacle time ts     {} s", sig(ts));
        }
        None => {
            let _ = writeln!(t, "  obstacle time ts     - (no obstacle)");
        }
    }
    for (i, c) in r.crossings.iter().enumerate() {
        let _ = writeln!(
            t,
            "  crossing {:<11} entry {} s, exit {} s",
            i + 1,
            sig(c.entry_time),
            sig(c.exit_time)
        );
    }
    if r.bracket_contains_optimum {
        let _ = writeln!(t, "  infeasible below     {} s", sig(r.infeasible_below));
    } else {
        // A feasible `search.lower`, or the co-optimizer (a local method): no shorter T
        // was proven infeasible, so there is no bound to print.
        let _ = writeln!(
            t,
            "  infeasible below     - (no shorter T was proven infeasible)"
        );
    }
    let _ = writeln!(t, "  feasibility checks   {}", r.feasibility_checks);
    let _ = writeln!(t, "  usage (peak / limit):");
    for (k, u) in r.usage.iter() {
        let mark = if k == p.active_constraint {
            "  <- active"
        } else {
            ""
        };
        let _ = writeln!(t, "    {:<22} {:.6}{mark}", k.name(), u);
    }
    t
}

/// `dpcrane plan`.
pub fn plan(cmd: &PlanCmd) -> CliResult<()> {
    let s = cmd.scenario.load_valid_with(&cmd.duration)?;
    let p = dpcrane_core::plan(&s)?;
    if let Some(path) = &cmd.trajectory {
        check_output_rows(
            "--sample-dt",
            cmd.sample_dt,
            p.transport_time / cmd.sample_dt + 2.0,
            SAMPLE_COLUMNS.len(),
        )?;
        let times = p.sample_times(cmd.sample_dt)?;
        let mut f = OutputFile::create(path)?;
        f.write_str(&csv_line(SAMPLE_COLUMNS))?;
        for t in times {
            f.write_str(&csv_numbers(&p.sample_row(t)))?;
        }
        f.commit()?;
    }
    match cmd.format {
        Format::Json => {
            let j = serde_json::to_string_pretty(&p.report())
                .map_err(|e| CliError::Io(format!("cannot serialize the plan: {e}")))?;
            print(&format!("{j}\n"))
        }
        Format::Table => print(&plan_table(&p)),
    }
}

/// The `simulate --format table` summary.
fn metrics_table(p: &Plan, o: &SimOptions, m: &Metrics) -> String {
    let mut t = String::new();
    let _ = writeln!(
        t,
        "dpcrane simulate (controller {}, dt {} s, T* = {} s, duration {} s)",
        o.controller.name(),
        o.dt,
        sig(p.transport_time),
        sig(m.duration)
    );
    for (name, v) in METRIC_COLUMNS.iter().zip(m.values()) {
        if *name == "duration" {
            continue;
        }
        let v = v.map_or_else(|| "- (no obstacle)".to_string(), sig);
        let _ = writeln!(t, "  {name:<28} {v}");
    }
    if m.obstacle_clearance.len() > 1 {
        for (i, c) in m.obstacle_clearance.iter().enumerate() {
            let v = c.map_or_else(|| "- (not reached)".to_string(), sig);
            let _ = writeln!(t, "  {:<28} {v}", format!("obstacle_clearance[{i}]"));
        }
    }
    t
}

/// `dpcrane simulate`.
pub fn simulate(cmd: &SimulateCmd) -> CliResult<()> {
    let s = cmd.scenario.load_valid_with(&cmd.duration)?;
    let p = dpcrane_core::plan(&s)?;
    let record = if cmd.output.is_some() {
        usize::try_from(cmd.record_every).unwrap_or(usize::MAX)
    } else {
        0
    };
    let o = cmd.sim.options(record)?;
    if cmd.output.is_some() {
        // The series of (T* + settle) / dt steps, every record_every-th kept.
        let steps = (p.transport_time + o.settle) / o.dt;
        check_output_rows(
            "--dt",
            o.dt,
            steps / cmd.record_every as f64 + 2.0,
            SERIES_COLUMNS.len(),
        )?;
    }
    // The output is opened before the simulation so that an unwritable path fails first.
    let out = cmd.output.as_deref().map(OutputFile::create).transpose()?;
    let sim = match out {
        None => dpcrane_core::simulate(&s, &p, &o)?,
        Some(mut f) => {
            // The rows stream to the file as the run records them; the first write error
            // is kept (the rest of the rows are dropped) and reported after the run.
            f.write_str(&csv_line(SERIES_COLUMNS))?;
            let mut failed: Option<CliError> = None;
            let mut sink = |rows: &[[f64; 24]]| {
                for row in rows {
                    if failed.is_some() {
                        return;
                    }
                    if let Err(e) = f.write_str(&csv_numbers(row)) {
                        failed = Some(e);
                    }
                }
            };
            let sim = dpcrane_core::simulate_streaming(&s, &p, &o, &mut sink)?;
            if let Some(e) = failed {
                return Err(e);
            }
            f.commit()?;
            sim
        }
    };
    match cmd.format {
        Format::Json => {
            let j = serde_json::to_string_pretty(&sim.metrics)
                .map_err(|e| CliError::Io(format!("cannot serialize the metrics: {e}")))?;
            print(&format!("{j}\n"))
        }
        Format::Table => print(&metrics_table(&p, &o, &sim.metrics)),
    }
}
