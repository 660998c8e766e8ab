//! Golden file: the planner's and the simulator's results on a fixed set of scenarios, bit
//! for bit.
//!
//! `tests/golden/results.txt` holds, for the paper scenario and 24 varied ones (both
//! methods; masses, lengths, gravity, limits, obstacles, hoist limits, hoist order 15, box
//! obstacles, search settings), T*, ts, the crossings, every usage value, the active
//! constraint, the feasibility-check count and the infeasible end of the bracket, and for
//! a few of them the `simulate` metrics of all three controllers and a digest of one
//! recorded series. Every f64 is stored as its bit pattern in hex (authoritative) and as
//! its shortest round-trip decimal (for reading). The test recomputes every line and
//! compares the text exactly.
//!
//! Regenerate with `DPCRANE_GOLDEN_WRITE=1 cargo test --release --test golden` — only
//! when a change is meant to change results (a new model term, a different grid, a fixed
//! bug), never to make a refactoring or an optimization pass: those must leave the file
//! as it is.
//!
//! `tests/golden/series.txt` adds, for every simulated case, a digest of the recorded
//! series of each of the three controllers (every step at dt = 4 ms, and for the paper
//! scenario also at the default dt = 1 ms). Its lines were first written from commit
//! 607c308 (main before a restructuring), with the same mechanism and the same
//! `DPCRANE_GOLDEN_WRITE=1` switch. The README's 10,000-point sweep CSV and the sweep CSVs
//! with `--simulate` are pinned by their SHA-256 in `tests/golden/sweeps.txt`, checked
//! through the built CLI by `tests/python/test_examples.py`.
//!
//! Every SIMD path the CPU has (`DPCRANE_SIMD=generic|avx2|avx512`, see
//! `dpcrane_core::simd`) must give these bits: [`every_simd_path_gives_the_golden_bits`]
//! runs both comparisons again in a child process per path.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use std::process::Command;

use dpcrane_core::simd::{self, SimdPath};
use dpcrane_core::{simulate, Controller, Scenario, SimOptions};

/// Set in a child run of the comparison to the path it must run in.
const CHILD_PATH: &str = "DPCRANE_GOLDEN_CHILD_PATH";

/// Where the golden results live.
fn golden_path() -> PathBuf {
    golden_file("results.txt")
}

/// A file of `tests/golden/`.
fn golden_file(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("tests/golden")
        .join(name)
}

/// `hex shortest-decimal` of an f64 (the hex bits decide; the decimal is for people).
fn bits(v: f64) -> String {
    format!("{:016x} {v:?}", v.to_bits())
}

fn opt_bits(v: Option<f64>) -> String {
    v.map_or_else(|| "none".to_string(), bits)
}

/// The paper scenario with dotted-path overrides ([`Scenario::set`]).
fn paper_with(overrides: &[(&str, &str)]) -> Scenario {
    let mut s = Scenario::paper();
    for (path, value) in overrides {
        s.set(path, value)
            .unwrap_or_else(|e| panic!("override {path} = {value}: {e}"));
    }
    s
}

/// The paper scenario with its paper-form obstacle replaced by boxes (left, right, top),
/// then the overrides; built through the TOML file format.
fn boxes_with(boxes: &[(f64, f64, f64)], overrides: &[(&str, &str)]) -> Scenario {
    let base = paper_with(&[
        ("task.obstacle_position", "none"),
        ("task.obstacle_top", "none"),
    ]);
    let mut text = base.to_toml_string();
    for (left, right, top) in boxes {
        write!(
            text,
            "\n[[obstacles]]\nleft = {left:?}\nright = {right:?}\ntop = {top:?}\n"
        )
        .expect("writing to a String");
    }
    let mut s = Scenario::from_toml_str(&text).expect("the box scenario parses");
    for (path, value) in overrides {
        s.set(path, value)
            .unwrap_or_else(|e| panic!("override {path} = {value}: {e}"));
    }
    s
}

/// The two boxes of `examples/two_obstacles.py` and tests/obstacles.rs.
const TWO_BOXES: [(f64, f64, f64); 2] = [(0.4, 0.6, 1.5), (1.3, 1.6, 1.3)];
const TWO_BOX_TASK: [(&str, &str); 3] = [
    ("task.target", "2.0"),
    ("task.payload_half_height", "0.1"),
    ("task.clearance", "0.05"),
];

/// A golden case: a name, a scenario, and whether its plan is simulated.
struct Case {
    name: &'static str,
    scenario: Scenario,
    simulate: bool,
}

fn case(name: &'static str, scenario: Scenario, simulate: bool) -> Case {
    Case {
        name,
        scenario,
        simulate,
    }
}

fn cases() -> Vec<Case> {
    let optimal = ("planner.method", "optimal");
    // The fixed-hoist planner, pinned in the cases that test it (the default co-optimizer
    // costs seconds a plan, and every case runs once per SIMD path).
    let fixed = ("planner.optimal.hoist", "fixed");
    let two_box = |extra: &[(&str, &str)]| {
        let mut o: Vec<(&str, &str)> = TWO_BOX_TASK.to_vec();
        o.extend_from_slice(extra);
        boxes_with(&TWO_BOXES, &o)
    };
    vec![
        case("paper", Scenario::paper(), true),
        case(
            "paper_itp",
            paper_with(&[("search.algorithm", "itp")]),
            false,
        ),
        case(
            "paper_hoist15",
            paper_with(&[("planner.hoist_order", "15")]),
            true,
        ),
        case(
            "no_obstacle",
            paper_with(&[
                ("task.obstacle_position", "none"),
                ("task.obstacle_top", "none"),
            ]),
            false,
        ),
        case(
            "heavy_payload",
            paper_with(&[("crane.payload_mass", "6.5")]),
            false,
        ),
        case(
            "light_hook_heavy_trolley",
            paper_with(&[("crane.hook_mass", "1.2"), ("crane.trolley_mass", "55")]),
            false,
        ),
        case(
            "long_sling",
            paper_with(&[("crane.sling_length", "0.75")]),
            false,
        ),
        case(
            "low_gravity",
            paper_with(&[("crane.gravity", "3.71")]),
            false,
        ),
        case(
            "velocity_limited",
            paper_with(&[("limits.trolley_velocity", "0.25")]),
            false,
        ),
        case(
            "acceleration_limited",
            paper_with(&[("limits.trolley_acceleration", "0.12")]),
            false,
        ),
        case(
            "tight_swing",
            paper_with(&[
                ("limits.hook_swing_deg", "0.7"),
                ("limits.payload_swing_deg", "0.9"),
            ]),
            false,
        ),
        case(
            "tight_swing_rate",
            paper_with(&[
                ("limits.hook_swing_rate_deg", "1.5"),
                ("limits.payload_swing_rate_deg", "2.5"),
            ]),
            false,
        ),
        case(
            "hoist_limits",
            paper_with(&[
                ("limits.hoist_velocity", "0.9"),
                ("limits.hoist_acceleration", "0.8"),
                ("limits.min_rope_length", "0.3"),
            ]),
            true,
        ),
        case(
            "obstacle_near_start",
            paper_with(&[
                ("task.obstacle_position", "0.15"),
                ("task.obstacle_top", "1.1"),
            ]),
            false,
        ),
        case(
            "long_move_reversed",
            paper_with(&[
                ("task.start", "3.5"),
                ("task.target", "0.25"),
                ("task.depth", "3.4"),
                ("task.obstacle_position", "2.0"),
                ("task.obstacle_top", "1.6"),
            ]),
            false,
        ),
        case(
            "coarse_grid_fine_tolerance",
            paper_with(&[("search.grid_points", "101"), ("search.tolerance", "1e-6")]),
            false,
        ),
        case("two_boxes", two_box(&[]), true),
        case(
            "two_boxes_hoist15_itp",
            two_box(&[("planner.hoist_order", "15"), ("search.algorithm", "itp")]),
            false,
        ),
        case(
            "three_boxes_hoist_limits",
            boxes_with(
                &[(0.3, 0.35, 1.4), (0.8, 1.0, 1.0), (1.7, 2.1, 1.8)],
                &[
                    ("task.target", "2.6"),
                    ("task.payload_half_height", "0.05"),
                    ("limits.hoist_velocity", "1.5"),
                    ("limits.hoist_acceleration", "3.0"),
                ],
            ),
            false,
        ),
        case(
            "saturated_gains",
            paper_with(&[
                ("control.kp1", "350"),
                ("control.kd1", "60"),
                ("control.max_trolley_force", "9"),
                ("control.max_hoist_force", "90"),
            ]),
            true,
        ),
        case("optimal_paper", paper_with(&[optimal]), true),
        case(
            "optimal_no_obstacle",
            paper_with(&[
                optimal,
                fixed,
                ("task.obstacle_position", "none"),
                ("task.obstacle_top", "none"),
            ]),
            false,
        ),
        case(
            "optimal_heavy_long_sling",
            paper_with(&[
                optimal,
                fixed,
                ("crane.payload_mass", "3"),
                ("crane.sling_length", "0.6"),
            ]),
            false,
        ),
        case("optimal_two_boxes", two_box(&[optimal]), true),
        case(
            "optimal_hoist_limits",
            paper_with(&[
                optimal,
                fixed,
                ("limits.hoist_velocity", "1.0"),
                ("limits.hoist_acceleration", "0.9"),
            ]),
            false,
        ),
    ]
}

/// 64-bit FNV-1a over the bits of every recorded value: one line stands for a whole series.
fn series_digest(rows: &[[f64; 24]]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for v in rows.iter().flatten() {
        for b in v.to_bits().to_le_bytes() {
            h ^= u64::from(b);
            h = h.wrapping_mul(0x0000_0100_0000_01b3);
        }
    }
    format!("{h:016x} rows={}", rows.len())
}

/// Every golden line, computed by the code under test.
fn golden_lines() -> Vec<String> {
    let mut out = Vec::new();
    for c in cases() {
        let name = c.name;
        let plan = dpcrane_core::plan(&c.scenario)
            .unwrap_or_else(|e| panic!("case {name} does not plan: {e}"));
        let mut line = |key: &str, value: String| out.push(format!("{name} {key} {value}"));
        line("method", plan.method.name().to_string());
        line("transport_time", bits(plan.transport_time));
        line("obstacle_time", opt_bits(plan.obstacle_time));
        for (i, cr) in plan.crossings.iter().enumerate() {
            line(&format!("crossing.{i}.entry_time"), bits(cr.entry_time));
            line(&format!("crossing.{i}.exit_time"), bits(cr.exit_time));
        }
        for k in dpcrane_core::ConstraintKind::ALL {
            line(
                &format!("usage.{}", k.name()),
                opt_bits(plan.usage.try_get(k)),
            );
        }
        line(
            "active_constraint",
            plan.active_constraint.name().to_string(),
        );
        line("feasibility_checks", plan.feasibility_checks.to_string());
        line("infeasible_below", bits(plan.infeasible_below));
        if !c.simulate {
            continue;
        }
        for controller in Controller::ALL {
            let opts = SimOptions {
                controller,
                record_every: 0,
                ..SimOptions::default()
            };
            let sim = simulate(&c.scenario, &plan, &opts)
                .unwrap_or_else(|e| panic!("case {name} {controller:?} diverges: {e}"));
            let m = &sim.metrics;
            let ctl = controller.name();
            for (col, v) in dpcrane_core::simulate::METRIC_COLUMNS
                .iter()
                .zip(m.values())
            {
                line(&format!("sim.{ctl}.{col}"), opt_bits(v));
            }
            for (i, v) in m.obstacle_clearance.iter().enumerate() {
                line(&format!("sim.{ctl}.obstacle_clearance.{i}"), opt_bits(*v));
            }
        }
        // One recorded series (every step, coarser dt) per simulated case: the reference
        // stream and the recording path, as one digest.
        let opts = SimOptions {
            controller: Controller::FlatnessPd,
            dt: 4e-3,
            record_every: 1,
            ..SimOptions::default()
        };
        let sim = simulate(&c.scenario, &plan, &opts)
            .unwrap_or_else(|e| panic!("case {name} recorded run diverges: {e}"));
        line("sim.flatness_pd.recorded_series", series_digest(&sim.rows));
    }
    out
}

/// The recorded series of every controller on every simulated case, one digest each.
fn series_lines() -> Vec<String> {
    let mut out = Vec::new();
    for c in cases().into_iter().filter(|c| c.simulate) {
        let name = c.name;
        let plan = dpcrane_core::plan(&c.scenario)
            .unwrap_or_else(|e| panic!("case {name} does not plan: {e}"));
        // The paper case also at the default step, where the reference is sampled 4x as
        // often; the others at 4 ms to keep the test short.
        let steps: &[f64] = if name == "paper" {
            &[4e-3, 1e-3]
        } else {
            &[4e-3]
        };
        for &dt in steps {
            for controller in Controller::ALL {
                let opts = SimOptions {
                    controller,
                    dt,
                    record_every: 1,
                    ..SimOptions::default()
                };
                let sim = simulate(&c.scenario, &plan, &opts)
                    .unwrap_or_else(|e| panic!("case {name} {controller:?} diverges: {e}"));
                out.push(format!(
                    "{name} sim.{}.dt={dt:?}.recorded_series {}",
                    controller.name(),
                    series_digest(&sim.rows)
                ));
            }
        }
    }
    out
}

/// Whether this run writes the golden files instead of comparing with them.
fn writing() -> bool {
    std::env::var("DPCRANE_GOLDEN_WRITE").is_ok_and(|v| v == "1")
}

/// Writes `lines` to the golden file `path` under a two-line header naming `what`.
fn write_golden(path: &Path, what: &str, lines: &[String]) {
    std::fs::create_dir_all(path.parent().expect("has a parent")).expect("mkdir");
    let mut text = format!(
        "# {what}\n\
         # Regenerate: DPCRANE_GOLDEN_WRITE=1 cargo test --release --test golden\n"
    );
    for l in lines {
        text.push_str(l);
        text.push('\n');
    }
    std::fs::write(path, text).expect("write the golden file");
    eprintln!("wrote {} lines to {}", lines.len(), path.display());
}

/// The lines of the golden file `path` (comments dropped) that differ from `lines`, as
/// readable diffs, and the file's line count.
fn golden_diffs(path: &Path, lines: &[String]) -> (Vec<String>, usize) {
    let text = std::fs::read_to_string(path).unwrap_or_else(|e| {
        panic!(
            "{}: {e} (generate it with DPCRANE_GOLDEN_WRITE=1)",
            path.display()
        )
    });
    let want: Vec<&str> = text.lines().filter(|l| !l.starts_with('#')).collect();
    let mut diffs = Vec::new();
    for i in 0..want.len().max(lines.len()) {
        let (w, g) = (want.get(i).copied(), lines.get(i).map(String::as_str));
        if w != g {
            diffs.push(format!(
                "  line {}:\n    golden: {}\n    got:    {}",
                i + 1,
                w.unwrap_or("<missing>"),
                g.unwrap_or("<missing>")
            ));
        }
    }
    (diffs, want.len())
}

/// The golden lines of the code under test against the committed file (or, with
/// `DPCRANE_GOLDEN_WRITE=1`, written to it).
#[test]
fn results_match_the_golden_file() {
    let lines = golden_lines();
    let path = golden_path();
    if writing() {
        write_golden(
            &path,
            "Golden results (tests/golden.rs): case key hex-bits shortest-decimal.",
            &lines,
        );
        return;
    }
    let (diffs, count) = golden_diffs(&path, &lines);
    let path = simd::active();
    assert!(
        diffs.is_empty(),
        "{} of {} golden lines differ on the {path} SIMD path (first 20):\n{}",
        diffs.len(),
        count,
        diffs[..diffs.len().min(20)].join("\n")
    );
    if let Ok(asked) = std::env::var(CHILD_PATH) {
        assert_eq!(
            path.name(),
            asked,
            "the child runs in the path it was given"
        );
    }
    eprintln!("golden: {count} lines match on the {path} path");
}

/// The recorded series of all three controllers against `tests/golden/series.txt` (or,
/// with `DPCRANE_GOLDEN_WRITE=1`, written to it).
#[test]
fn simulated_series_match_the_golden_file() {
    let lines = series_lines();
    let path = golden_file("series.txt");
    if writing() {
        write_golden(
            &path,
            "Golden recorded series (tests/golden.rs): case key FNV-1a-digest rows.",
            &lines,
        );
        return;
    }
    let (diffs, count) = golden_diffs(&path, &lines);
    assert!(
        diffs.is_empty(),
        "{} of {count} series digests differ on the {} SIMD path:\n{}",
        diffs.len(),
        simd::active(),
        diffs.join("\n")
    );
}

/// Both comparisons again under every SIMD path this CPU has, each forced with
/// `DPCRANE_SIMD` in a child run of this test binary (the path is chosen once per
/// process); `generic` is always among them, so the portable build plans and simulates.
#[test]
fn every_simd_path_gives_the_golden_bits() {
    if std::env::var_os(CHILD_PATH).is_some() {
        return;
    }
    let exe = std::env::current_exe().expect("the test binary's path");
    let paths = SimdPath::available();
    assert!(paths.contains(&SimdPath::Generic));
    for path in paths {
        let out = Command::new(&exe)
            .args([
                "--exact",
                "results_match_the_golden_file",
                "simulated_series_match_the_golden_file",
                "--nocapture",
                "--test-threads=1",
            ])
            .env("DPCRANE_SIMD", path.name())
            .env(CHILD_PATH, path.name())
            .env_remove("DPCRANE_GOLDEN_WRITE")
            .output()
            .expect("run the test binary");
        let stderr = String::from_utf8_lossy(&out.stderr);
        let stdout = String::from_utf8_lossy(&out.stdout);
        assert!(
            out.status.success(),
            "the {path} path differs from the golden file:\n{stdout}\n{stderr}"
        );
        assert!(
            stderr.contains(&format!("match on the {path} path")),
            "the child did not run the comparison on {path}:\n{stdout}\n{stderr}"
        );
    }
}

/// The repository builds for the target's baseline: no global `target-cpu` (or
/// `target-feature`) lets the compiler assume AVX2 outside the dispatched kernels.
#[test]
fn the_build_does_not_assume_avx2() {
    if cfg!(target_arch = "x86_64") {
        assert!(
            !simd::baseline_has_avx2(),
            "the core was built with AVX2 as baseline (a global target-cpu in .cargo/config.toml \
             or RUSTFLAGS?): its generic path would fault on pre-AVX2 CPUs"
        );
    }
}
