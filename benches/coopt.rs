//! The co-optimizing planner (`planner.optimal.hoist = "optimized"`) on the paper scenario
//! with hoist limits 1 m/s, 1 m/s² (one `plan` call: the fixed-hoist and polynomial plans
//! it starts from, the sequential LPs and the certification).
//!
//! `cargo bench --bench coopt`; `DPCRANE_BENCH_QUICK=1` selects the short CI profile. A
//! plan takes seconds (docs/coopt.md), so the full profile takes 10 samples.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use dpcrane_core::scenario::{HoistMode, Method};
use dpcrane_core::Scenario;

/// `DPCRANE_BENCH_QUICK=1`: the short CI profile.
fn quick() -> bool {
    std::env::var("DPCRANE_BENCH_QUICK").is_ok_and(|v| v == "1")
}

fn config() -> Criterion {
    let c = Criterion::default().sample_size(10);
    if quick() {
        c.measurement_time(Duration::from_millis(200))
            .warm_up_time(Duration::from_millis(100))
    } else {
        c.measurement_time(Duration::from_secs(60))
    }
}

fn coopt(c: &mut Criterion) {
    let mut s = Scenario::paper();
    s.planner.method = Method::Optimal;
    s.planner.optimal.hoist = HoistMode::Optimized;
    s.limits.hoist_velocity = Some(1.0);
    s.limits.hoist_acceleration = Some(1.0);
    let mut g = c.benchmark_group("coopt");
    g.bench_function("paper_hoist_1", |b| {
        b.iter(|| dpcrane_core::plan(black_box(&s)).expect("feasible"))
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = config();
    targets = coopt
}
criterion_main!(benches);
