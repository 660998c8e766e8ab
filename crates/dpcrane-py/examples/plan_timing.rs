//! The Rust side of `benches/python/overhead.py`: times `dpcrane_core::plan` on the
//! paper's scenario call by call, exactly as the Python script times `dpcrane.plan`, and
//! prints one JSON line `{"median_s": …, "mean_s": …, "min_s": …, "runs": …}`.
//!
//! `cargo run --release -p dpcrane-py --example plan_timing -- [REPEAT]`

use std::hint::black_box;
use std::time::Instant;

use dpcrane_core::{plan, Scenario};

fn main() {
    let repeat: usize = std::env::args()
        .nth(1)
        .and_then(|a| a.parse().ok())
        .unwrap_or(400)
        .max(1);
    let s = Scenario::paper();
    for _ in 0..5 {
        black_box(plan(black_box(&s)).ok());
    }
    let mut times = Vec::with_capacity(repeat);
    for _ in 0..repeat {
        let t0 = Instant::now();
        black_box(plan(black_box(&s)).ok());
        times.push(t0.elapsed().as_secs_f64());
    }
    let mean = times.iter().sum::<f64>() / repeat as f64;
    times.sort_by(f64::total_cmp);
    let median = if repeat % 2 == 1 {
        times[repeat / 2]
    } else {
        0.5 * (times[repeat / 2 - 1] + times[repeat / 2])
    };
    println!(
        "{{\"median_s\": {median:e}, \"mean_s\": {mean:e}, \"min_s\": {:e}, \"runs\": {repeat}}}",
        times[0]
    );
}
