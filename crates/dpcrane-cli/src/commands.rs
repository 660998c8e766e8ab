//! `scenario`, `plan` and `simulate`.

use std::fmt::Write as _;
use std::fs::File;
use std::io::Read;
use std::path::{Path, PathBuf};

use dpcrane_core::physics::{HoistPhysics, PlanSummary};
use dpcrane_core::plan::SAMPLE_COLUMNS;
use dpcrane_core::plan_file::MAX_PLAN_FILE_BYTES;
use dpcrane_core::scenario::{echo, TextFormat, MAX_SCENARIO_BYTES};
use dpcrane_core::simulate::{MetricKind, Metrics, METRICS, SERIES_COLUMNS};
use dpcrane_core::{Plan, Scenario, SimOptions};

use crate::error::{shown, CliError, CliResult};
use crate::output::{
    check_output_rows, csv_line, csv_numbers, print, refuse_outputs_over_inputs,
    refuse_shared_outputs, OutputFile,
};
use crate::progress::{planning, with_spinner};
use crate::{
    DurationArg, ExportCmd, ExportFormat, Format, PlanCmd, PlanFileArg, ScenarioArgs, ScenarioCmd,
    ScenarioFormat, SimArgs, SimulateCmd,
};

/// The header of `dpcrane scenario` (TOML comments, so the output parses back).
const TOML_HEADER: &str = "\
# dpcrane scenario. SI units (m, kg, s, N); angles and swing rates in degrees.
# y points down: task.depth, task.obstacle_top and obstacles.*.top are depths below the rail.
";

/// The template's note on partial files and commented fields.
const TEMPLATE_HEADER: &str = "\
# A scenario file gives only what differs from the paper's (this text) or from the file
# its `base = \"FILE\"` names. Unset optional fields are commented: `# name = typical`.
";

/// The size limits of input files: (bytes, the limit as users read it).
type Limit = (usize, &'static str);
const SCENARIO_FILE_LIMIT: Limit = (MAX_SCENARIO_BYTES, "1 MiB");
const PLAN_FILE_LIMIT: Limit = (MAX_PLAN_FILE_BYTES, "64 MiB");

/// Reads a text file of at most `limit` bytes (never more is read, so `/dev/zero` is
/// refused at once); `what` names it in the message.
fn read_text_file(path: &Path, limit: Limit, what: &str) -> CliResult<String> {
    let (max, shown_max) = limit;
    let f = File::open(path).map_err(|e| CliError::read(path, e))?;
    let mut bytes = Vec::new();
    f.take(max as u64 + 1)
        .read_to_end(&mut bytes)
        .map_err(|e| CliError::read(path, e))?;
    if bytes.len() > max {
        return Err(CliError::Usage(format!(
            "{}: {what} may have at most {max} bytes ({shown_max}); this one has more",
            shown(path)
        )));
    }
    String::from_utf8(bytes)
        .map_err(|e| CliError::Usage(format!("{}: not UTF-8 text ({e})", shown(path))))
}

/// Reads a scenario file of at most [`MAX_SCENARIO_BYTES`]. An empty regular file is the
/// paper's scenario (nothing differs); an empty device (`/dev/null`) is refused as what it
/// is, a mistaken path more likely than a choice.
fn read_scenario_file(path: &Path) -> CliResult<String> {
    let text = read_text_file(path, SCENARIO_FILE_LIMIT, "a scenario file")?;
    let special = std::fs::metadata(path).is_ok_and(|m| !m.is_file());
    if text.trim().is_empty() && special {
        return Err(CliError::Usage(format!(
            "{}: empty, and a device, FIFO or socket, not a regular file: give a scenario file (an empty file is the paper's scenario)",
            shown(path)
        )));
    }
    Ok(text)
}

/// A scenario file over the paper's scenario or over the `base` files it names (each
/// resolved against the directory of the file that names it).
fn load_scenario_file(path: &Path) -> CliResult<Scenario> {
    let text = read_scenario_file(path)?;
    let mut reader = |p: &Path| -> Result<(PathBuf, String), String> {
        // A base is a file: a FIFO would block, a device is a mistaken path.
        if std::fs::metadata(p).is_ok_and(|m| !m.is_file()) {
            return Err(format!(
                "{}: not a regular file (a device, FIFO, socket or directory)",
                shown(p)
            ));
        }
        let text = read_scenario_file(p).map_err(|e| e.to_string())?;
        Ok((
            std::fs::canonicalize(p).unwrap_or_else(|_| p.to_path_buf()),
            text,
        ))
    };
    let dir = path.parent().unwrap_or(Path::new(""));
    let origin = std::fs::canonicalize(path).ok();
    Scenario::from_text_over_files(&text, TextFormat::of_path(path), dir, origin, &mut reader)
        .map_err(|e| CliError::Usage(format!("{}: {e}", shown(path))))
}

impl ScenarioArgs {
    /// The input files (for [`refuse_outputs_over_inputs`]).
    pub fn inputs(&self) -> Vec<(&'static str, &Path)> {
        self.scenario
            .iter()
            .map(|p| ("--scenario", p.as_path()))
            .collect()
    }

    /// The flags given that set a scenario field, with the field: `--method`, and
    /// `--duration` when the command has it. Each field is set by one source only: a
    /// `--set`, `--vary` or `--sample` of the same field is refused ([`refuse_twice_set`]).
    pub fn field_flags(&self, duration: Option<&DurationArg>) -> Vec<(&'static str, &'static str)> {
        let mut v = Vec::new();
        if self.method.is_some() {
            v.push(("--method", "planner.method"));
        }
        if duration.is_some_and(|d| d.duration.is_some()) {
            v.push(("--duration", "planner.duration"));
        }
        v
    }

    /// The fields `--set` names, as (`--set KEY`, KEY) pairs for [`refuse_twice_set`].
    pub fn sets(&self) -> Vec<(String, &str)> {
        self.set
            .iter()
            .filter_map(|kv| kv.split_once('='))
            .map(|(k, _)| (format!("--set {}", k.trim()), k.trim()))
            .collect()
    }

    /// The paper's scenario or the file's, with `--set`, `--method` and `--duration`
    /// (when given) applied; a flag and a `--set` of the same field are refused. Not
    /// validated (the core validates when it plans; sweeps validate per point).
    pub fn load(&self, duration: Option<&DurationArg>) -> CliResult<Scenario> {
        refuse_twice_set(&self.field_flags(duration), &self.sets())?;
        let mut s = match &self.scenario {
            None => Scenario::paper(),
            Some(path) => load_scenario_file(path)?,
        };
        let mut given: Vec<(String, &str)> = Vec::new();
        for kv in &self.set {
            let (key, value) = kv.split_once('=').ok_or_else(|| {
                CliError::Usage(format!("--set `{}`: expected KEY=VALUE", echo(kv)))
            })?;
            // A field set twice would keep its last value silently.
            let field = field_key(key);
            if let Some((_, first)) = given.iter().find(|(f, _)| *f == field) {
                return Err(CliError::Usage(format!(
                    "--set {} and --set {} both set {}: give it once",
                    echo(first.trim()),
                    echo(kv.trim()),
                    echo(&field)
                )));
            }
            given.push((field, kv));
            s.set(key.trim(), value)?;
        }
        if let Some(m) = self.method {
            s.planner.method = m;
        }
        if let Some(t) = duration.and_then(|d| d.duration) {
            s.planner.duration = Some(t);
        }
        Ok(s)
    }

    /// [`ScenarioArgs::load`], then the core's validation.
    pub fn load_valid(&self) -> CliResult<Scenario> {
        let s = self.load(None)?;
        s.validate()?;
        Ok(s)
    }

    /// [`ScenarioArgs::load`] with `--duration`, then the core's validation.
    pub fn load_valid_with(&self, duration: &DurationArg) -> CliResult<Scenario> {
        let s = self.load(Some(duration))?;
        s.validate()?;
        Ok(s)
    }
}

/// The field a `--set` key names, as the core locates it: trimmed, and an obstacle's
/// index as the number it reads as (`obstacles.00.top` is `obstacles.0.top`).
fn field_key(key: &str) -> String {
    let key = key.trim();
    if let Some(rest) = key.strip_prefix("obstacles.") {
        if let Some((i, name)) = rest.split_once('.') {
            if let Ok(i) = i.parse::<usize>() {
                return format!("obstacles.{i}.{name}");
            }
        }
    }
    key.to_string()
}

/// Refuses a field set by two sources: a flag of `flags` ((flag, field) pairs) and an
/// entry of `others` ((how it is given, field) pairs: `--set K`, `--vary K`, `--sample
/// K`), or two entries of `others` of different options (a repeated `--set` is refused
/// by [`ScenarioArgs::load`] with both values; repeated axes and samples, and an axis
/// that is sampled too, have the core's rules); the message names both.
pub fn refuse_twice_set(flags: &[(&str, &str)], others: &[(String, &str)]) -> CliResult<()> {
    let option = |given: &str| given.split(' ').next().unwrap_or("").to_string();
    let all: Vec<(String, &str)> = flags
        .iter()
        .map(|&(f, p)| (f.to_string(), p))
        .chain(others.iter().map(|(g, p)| (g.clone(), *p)))
        .collect();
    for (i, (given, path)) in all.iter().enumerate() {
        // An axis and a sample of one field: the core's own rule ("both sampled and
        // varied") reports them.
        let axis = |g: &str| matches!(option(g).as_str(), "--vary" | "--sample");
        let clash = |(g, p): &&(String, &str)| {
            p == path && option(g) != option(given) && !(axis(g) && axis(given))
        };
        if let Some((first, _)) = all[..i].iter().find(clash) {
            return Err(CliError::Usage(format!(
                "{} and {} both set {}: give it once",
                echo(first),
                echo(given),
                echo(path)
            )));
        }
    }
    Ok(())
}

impl PlanFileArg {
    /// The input files: the scenario file and the plan file.
    pub fn inputs<'a>(&'a self, args: &'a ScenarioArgs) -> Vec<(&'static str, &'a Path)> {
        let mut v = args.inputs();
        v.extend(self.plan.iter().map(|p| ("--plan", p.as_path())));
        v
    }

    /// The plan to use: the plan file's (with `--set` of `plant.*` / `control.*` fields
    /// applied to its scenario) or a fresh plan of the scenario arguments.
    pub fn plan_and_scenario(
        &self,
        args: &ScenarioArgs,
        duration: &DurationArg,
    ) -> CliResult<(Plan, Scenario)> {
        let Some(path) = &self.plan else {
            let s = args.load_valid_with(duration)?;
            let p = with_spinner(planning(&s), || dpcrane_core::plan(&s))?;
            return Ok((p, s));
        };
        let given = [
            ("--scenario", args.scenario.is_some()),
            ("--method", args.method.is_some()),
            ("--duration", duration.duration.is_some()),
        ];
        if let Some((flag, _)) = given.iter().find(|(_, g)| *g) {
            return Err(CliError::Usage(format!(
                "--plan {} and {flag}: the plan file holds its scenario and plan; give one of them",
                shown(path)
            )));
        }
        let text = read_text_file(path, PLAN_FILE_LIMIT, "a plan file")?;
        let (plan, mut s) = dpcrane_core::plan_file::from_json(&text)
            .map_err(|e| CliError::Usage(format!("{}: {e}", shown(path))))?;
        for kv in &args.set {
            let (key, value) = kv.split_once('=').ok_or_else(|| {
                CliError::Usage(format!("--set `{}`: expected KEY=VALUE", echo(kv)))
            })?;
            let key = key.trim();
            if !(key.starts_with("plant.") || key.starts_with("control.")) {
                return Err(CliError::Usage(format!(
                    "--set {} with --plan: the plan is fixed; only plant.* and control.* fields (the crane it runs on) may change",
                    echo(key)
                )));
            }
            s.set(key, value)?;
        }
        s.validate()?;
        Ok((plan, s))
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
        ScenarioFormat::Toml if cmd.resolved => {
            print(&format!("{TOML_HEADER}{}", s.to_toml_string()))
        }
        ScenarioFormat::Toml => print(&format!(
            "{TOML_HEADER}{TEMPLATE_HEADER}{}",
            s.to_toml_template()
        )),
        ScenarioFormat::Json => print(&format!("{}\n", s.to_json_string())),
    }
}

/// The `plan --format table` summary; `prescribed`: the transport time is the scenario's
/// `planner.duration` (`--duration`), not a searched T*.
fn plan_table(p: &Plan, h: &HoistPhysics, prescribed: bool) -> String {
    let r = p.report();
    let mut t = String::new();
    let _ = writeln!(t, "dpcrane plan ({} planner)", r.method);
    if prescribed {
        let _ = writeln!(
            t,
            "  transport time T     {} s (the prescribed duration)",
            sig(r.transport_time)
        );
    } else {
        let _ = writeln!(t, "  transport time T*    {} s", sig(r.transport_time));
    }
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
    if let Some(start) = r.start_method {
        let _ = writeln!(
            t,
            "  solves               {} (from the {start} start)",
            r.solves
        );
    } else if r.solves > 0 {
        let _ = writeln!(t, "  solves               {}", r.solves);
    }
    if let Some(robust) = &p.robust {
        let _ = writeln!(t, "  robust               {}", robust.summary());
    }
    let _ = writeln!(t, "  usage (peak / limit):");
    for (k, u) in r.usage.iter() {
        let mark = if k == p.active_constraint {
            "  <- active"
        } else {
            ""
        };
        let _ = writeln!(t, "    {:<22} {:.6}{mark}", k.name(), u);
    }
    let _ = writeln!(t, "  hoist (limited or not):");
    let _ = writeln!(
        t,
        "    peak rope speed        {} m/s",
        sig(h.peak_hoist_velocity)
    );
    let _ = writeln!(
        t,
        "    peak rope acceleration {} m/s^2",
        sig(h.peak_hoist_acceleration)
    );
    let _ = writeln!(
        t,
        "    least rope tension     {} N",
        sig(h.min_rope_tension)
    );
    t
}

/// A note (stderr) when an optimal plan moved the rope without a hoist limit: the
/// optimal planner then moves it as fast as the trolley limits allow (both hoist modes).
fn note_unlimited_hoist(s: &Scenario, h: &HoistPhysics) {
    let optimized = s.planner.method == dpcrane_core::Method::Optimal;
    let unset: Vec<&str> = [
        ("limits.hoist_velocity", s.limits.hoist_velocity),
        ("limits.hoist_acceleration", s.limits.hoist_acceleration),
    ]
    .into_iter()
    .filter(|(_, v)| v.is_none())
    .map(|(k, _)| k)
    .collect();
    if optimized && !unset.is_empty() {
        eprintln!(
            "dpcrane: note: planned without {} (unset): the rope moves at up to {} m/s and {} m/s^2; set your hoist's ratings",
            unset.join(" and "),
            sig(h.peak_hoist_velocity),
            sig(h.peak_hoist_acceleration)
        );
    }
}

/// `dpcrane plan`.
pub fn plan(cmd: &PlanCmd) -> CliResult<()> {
    let outputs: Vec<(&str, &Path)> = [("--trajectory", &cmd.trajectory), ("--save", &cmd.save)]
        .into_iter()
        .filter_map(|(flag, p)| p.as_deref().map(|p| (flag, p)))
        .collect();
    refuse_outputs_over_inputs(&outputs, &cmd.scenario.inputs())?;
    // The summary goes to stdout: a plan file there would be mixed with it.
    let mut shared = outputs.clone();
    if cmd.save.as_deref() == Some(Path::new("-")) {
        shared.push(("stdout (the plan summary) and", Path::new("-")));
    }
    refuse_shared_outputs(&shared)?;
    let s = cmd.scenario.load_valid_with(&cmd.duration)?;
    let p = with_spinner(planning(&s), || dpcrane_core::plan(&s))?;
    if let Some(path) = &cmd.save {
        let mut f = OutputFile::create(path)?;
        f.write_str(&dpcrane_core::plan_file::to_json(&p, &s))?;
        f.commit()?;
    }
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
    // Computed once for the note, the table and the JSON.
    let hoist = p.hoist_physics();
    note_unlimited_hoist(&s, &hoist);
    match cmd.format {
        Format::Json => {
            let summary = PlanSummary {
                report: p.report(),
                hoist,
            };
            let j = serde_json::to_string_pretty(&summary)
                .map_err(|e| CliError::Io(format!("cannot serialize the plan: {e}")))?;
            print(&format!("{j}\n"))
        }
        Format::Table => print(&plan_table(&p, &hoist, s.planner.duration.is_some())),
    }
}

/// The `simulate --format table` summary: one line per metric of
/// [`METRICS`] with its unit, and the limit of `s` it breaks, if any.
fn metrics_table(s: &Scenario, p: &Plan, o: &SimOptions, m: &Metrics) -> String {
    let mut t = String::new();
    let _ = writeln!(
        t,
        "dpcrane simulate (controller {}, dt {} s, T* = {} s, duration {} s)",
        o.controller.name(),
        o.dt,
        sig(p.transport_time),
        sig(m.duration)
    );
    let broken = m.broken_limits(s);
    let width = METRICS.iter().map(|r| r.name.len()).max().unwrap_or(0) + 3;
    // A value with its unit, or why there is none.
    let mut line =
        |name: &str, value: Option<f64>, absent: &str, unit: &str, mark: Option<String>| {
            let cell = value.map_or_else(|| absent.to_string(), |v| format!("{} {unit}", sig(v)));
            let _ = match mark {
                Some(mark) => writeln!(t, "  {name:<width$} {cell:<18} {mark}"),
                None => writeln!(t, "  {name:<width$} {cell}"),
            };
        };
    for row in &METRICS {
        if row.name == "duration" {
            continue;
        }
        let mark = broken
            .iter()
            .find(|b| b.metric.name == row.name)
            .map(ToString::to_string);
        match row.kind {
            MetricKind::Scalar => {
                line(row.name, (row.get)(m), "- (no obstacle)", row.unit, mark);
            }
            MetricKind::PerObstacle if m.obstacle_clearance.len() > 1 => {
                for (i, c) in m.obstacle_clearance.iter().enumerate() {
                    let name = format!("{}[{i}]", row.name);
                    line(&name, *c, "- (not reached)", row.unit, None);
                }
            }
            MetricKind::PerObstacle => {}
        }
    }
    t
}

/// `dpcrane simulate`.
pub fn simulate(cmd: &SimulateCmd) -> CliResult<()> {
    let outputs: Vec<(&str, &Path)> = cmd
        .output
        .iter()
        .map(|p| ("--output", p.as_path()))
        .collect();
    refuse_outputs_over_inputs(&outputs, &cmd.plan.inputs(&cmd.scenario))?;
    let (p, s) = cmd.plan.plan_and_scenario(&cmd.scenario, &cmd.duration)?;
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
        Format::Table => print(&metrics_table(&s, &p, &o, &sim.metrics)),
    }
}

/// `dpcrane export`.
pub fn export(cmd: &ExportCmd) -> CliResult<()> {
    refuse_outputs_over_inputs(
        &[("--out", cmd.out.as_path())],
        &cmd.plan.inputs(&cmd.scenario),
    )?;
    if cmd.plan.plan.is_some() && !cmd.scenario.set.is_empty() {
        return Err(CliError::Usage(
            "--set with export --plan: the export is the plan itself, which no field changes"
                .into(),
        ));
    }
    let (p, _) = cmd.plan.plan_and_scenario(&cmd.scenario, &cmd.duration)?;
    let table = dpcrane_core::export::at_rate(&p, cmd.rate)?;
    let mut f = OutputFile::create(&cmd.out)?;
    match cmd.format {
        ExportFormat::Csv => f.write_str(&table.to_csv())?,
        ExportFormat::Json => f.write_str(&table.to_json())?,
        ExportFormat::Mat => f.write_bytes(&table.to_mat())?,
    }
    f.commit()
}
