//! Plans the paper's scenario with the optimal (B-spline + LP) planner and prints T*, ts,
//! the usage of every limit, the number of LP solves and the solve time.
//!
//! `cargo run --release -p dpcrane-core --example optimal_plan [runs]`
//!
//! The wall-clock median is what a caller waits on this machine; on a shared machine it
//! includes time the planner thread spent waiting for a core, so the CPU time per plan
//! (from the thread's own clock in /proc, Linux only) is printed as well.
use dpcrane_core::{plan, scenario::Method, Scenario};

mod common;
use common::thread_cpu_time;

fn main() {
    let runs: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(21)
        .max(1);
    let mut s = Scenario::paper();
    s.planner.method = Method::Optimal;
    let polynomial = plan(&Scenario::paper()).expect("polynomial plan");
    let mut times = Vec::with_capacity(runs);
    let mut last = None;
    let cpu0 = thread_cpu_time();
    for _ in 0..runs {
        let t0 = std::time::Instant::now();
        let p = plan(std::hint::black_box(&s));
        times.push(t0.elapsed().as_secs_f64());
        last = Some(p);
    }
    let cpu = cpu0
        .zip(thread_cpu_time())
        .map(|(a, b)| (b - a) / runs as f64);
    times.sort_by(f64::total_cmp);
    match last.expect("at least one run") {
        Ok(p) => {
            let ts = p.obstacle_time.unwrap_or(f64::NAN);
            println!(
                "optimal:    T* = {:.6} s, ts = {:.6} s, ts/T = {:.6}, active = {}, LP solves = {}, infeasible below {:.6} s",
                p.transport_time,
                ts,
                ts / p.transport_time,
                p.active_constraint,
                p.feasibility_checks,
                p.infeasible_below
            );
            println!("            usage: {}", p.usage.summary());
            let dense = p.certify(&s, 20001);
            println!(
                "            reference check (20001 points): max {:.8} ({})",
                dense.max(),
                dense.active()
            );
        }
        Err(e) => println!("optimal: {e}"),
    }
    println!(
        "polynomial: T* = {:.6} s, ts = {:.6} s",
        polynomial.transport_time,
        polynomial.obstacle_time.unwrap_or(f64::NAN)
    );
    println!(
        "solve time over {} runs: median {:.2} ms, min {:.2} ms, max {:.2} ms (wall clock); CPU time {}",
        times.len(),
        times[times.len() / 2] * 1e3,
        times[0] * 1e3,
        times[times.len() - 1] * 1e3,
        cpu.map_or("n/a".to_string(), |c| format!("{:.1} ms per plan", c * 1e3))
    );
}
