//! The co-optimizing planner (`planner.optimal.hoist = "optimized"`) on the paper scenario
//! with hoist limits 1 m/s, 1 m/s² (one `plan` call: the fixed-hoist and polynomial plans
//! it starts from, the sequential LPs and the certification).
//!
//! Also robust planning (`[planner.robust]`, docs/robust.md) of the paper scenario over
//! sling 0.3–0.5 m and payload 0.5–5 kg: the nominal plan, the robust program's LPs over
//! T, the nonlinear verification on the 9 × 9 grid and its corrections (the quick profile
//! runs the fixed-hoist one only).
//!
//! `cargo bench --bench coopt`; `DPCRANE_BENCH_QUICK=1` selects the short CI profile. A
//! plan takes seconds (docs/coopt.md), so the full profile takes 10 samples.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use dpcrane_core::scenario::{HoistMode, Method, RobustOptions};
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

fn robust(c: &mut Criterion) {
    let mut g = c.benchmark_group("robust");
    let hoists: &[(&str, HoistMode)] = if quick() {
        &[("paper_fixed", HoistMode::Fixed)]
    } else {
        &[
            ("paper_fixed", HoistMode::Fixed),
            ("paper_optimized", HoistMode::Optimized),
        ]
    };
    for &(name, hoist) in hoists {
        let mut s = Scenario::paper();
        s.planner.method = Method::Optimal;
        s.planner.optimal.hoist = hoist;
        s.planner.robust = Some(RobustOptions {
            sling_length: Some([0.3, 0.5]),
            payload_mass: Some([0.5, 5.0]),
            ..RobustOptions::default()
        });
        g.bench_function(name, |b| {
            b.iter(|| dpcrane_core::plan(black_box(&s)).expect("feasible"))
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = config();
    targets = coopt, robust
}
criterion_main!(benches);
