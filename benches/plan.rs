//! A full `plan` of the paper scenario (validation, flat profile, grid, time search),
//! with the paper's bisection and with ITP.
//!
//! `cargo bench --bench plan`; `DPCRANE_BENCH_QUICK=1` selects the short CI profile.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use dpcrane_core::scenario::SearchAlgorithm;
use dpcrane_core::Scenario;

/// `DPCRANE_BENCH_QUICK=1`: the short CI profile.
fn quick() -> bool {
    std::env::var("DPCRANE_BENCH_QUICK").is_ok_and(|v| v == "1")
}

fn config() -> Criterion {
    let c = Criterion::default();
    if quick() {
        c.sample_size(10)
            .measurement_time(Duration::from_millis(200))
            .warm_up_time(Duration::from_millis(100))
    } else {
        c
    }
}

fn plan(c: &mut Criterion) {
    let mut g = c.benchmark_group("plan");
    for (name, algorithm) in [
        ("paper_bisection", SearchAlgorithm::Bisection),
        ("paper_itp", SearchAlgorithm::Itp),
    ] {
        let mut s = Scenario::paper();
        s.search.algorithm = algorithm;
        g.bench_function(name, |b| {
            b.iter(|| dpcrane_core::plan(black_box(&s)).expect("feasible"))
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = config();
    targets = plan
}
criterion_main!(benches);
