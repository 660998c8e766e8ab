//! The co-optimizer's table (docs/coopt.md): the six hoist cases and the jerk case
//! on the paper scenario, planned with `planner.optimal.hoist = "optimized"` and with
//! `"fixed"`: T, the ratio to the IPOPT anchor, the active constraint, the LP solves and
//! the wall-clock and thread-CPU solve time of one `plan` call (which includes the
//! fixed-hoist and polynomial plans the co-optimizer starts from).
//!
//! `cargo run --release -p dpcrane-core --example coopt_table`
use std::time::Instant;

use dpcrane_core::scenario::{HoistMode, Method};
use dpcrane_core::{plan, Scenario};

mod common;
use common::thread_cpu_time;

fn main() {
    // (label, hoist velocity = acceleration limit, jerk limits, IPOPT anchor T)
    let cases: [(&str, Option<f64>, bool, f64); 7] = [
        ("0.5", Some(0.5), false, 9.1985),
        ("0.75", Some(0.75), false, 6.7988),
        ("1.0", Some(1.0), false, 5.6191),
        ("1.5", Some(1.5), false, 5.3817),
        ("2.0", Some(2.0), false, 5.3473),
        ("none (rope >= 0.2 m)", None, false, 5.1151),
        ("1.0, jerk <= 5 m/s^3", Some(1.0), true, 5.7927),
    ];
    println!("| vh | optimized T | anchor | ratio | active | LPs | wall | CPU | fixed hoist T |");
    println!("|---|---|---|---|---|---|---|---|---|");
    for (label, vh, jerk, anchor) in cases {
        let mut s = Scenario::paper();
        s.planner.method = Method::Optimal;
        match vh {
            Some(v) => {
                s.limits.hoist_velocity = Some(v);
                s.limits.hoist_acceleration = Some(v);
            }
            None => s.limits.min_rope_length = Some(0.2),
        }
        if jerk {
            s.limits.trolley_jerk = Some(5.0);
            s.limits.hoist_jerk = Some(5.0);
            s.planner.hoist_order = 15;
        }
        let mut fixed = s.clone();
        fixed.planner.optimal.hoist = HoistMode::Fixed;
        let fixed_t = plan(&fixed).map_or("no plan".to_string(), |p| {
            format!("{:.4} s", p.transport_time)
        });
        s.planner.optimal.hoist = HoistMode::Optimized;
        let (wall, cpu) = (Instant::now(), thread_cpu_time());
        let p = plan(&s);
        let wall = wall.elapsed().as_secs_f64();
        let cpu = match (cpu, thread_cpu_time()) {
            (Some(a), Some(b)) => format!("{:.2} s", b - a),
            _ => "?".into(),
        };
        match p {
            Ok(p) => println!(
                "| {label} | {:.4} s | {anchor} s | {:.4} | {} | {} | {wall:.2} s | {cpu} | {fixed_t} |",
                p.transport_time,
                p.transport_time / anchor,
                p.active_constraint,
                p.feasibility_checks
            ),
            Err(e) => println!("| {label} | {e} |"),
        }
    }
}
