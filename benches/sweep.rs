//! A parameter sweep over payload × hook mass of the paper scenario (plans only) on the
//! global rayon pool with 2 threads, rows discarded by the sink; reported as throughput
//! in points (elements) per second.
//!
//! `cargo bench --bench sweep` sweeps 100 × 100 = 10,000 points per iteration;
//! `DPCRANE_BENCH_QUICK=1` selects the short CI profile and 20 × 20 = 400 points.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion, SamplingMode, Throughput};
use dpcrane_core::sweep::{point_count, sweep, Axis, Status, SweepOptions};
use dpcrane_core::Scenario;

/// Worker threads of the global pool.
const THREADS: usize = 2;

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
        // Each iteration takes seconds: the minimum sample count, and enough time for it.
        c.sample_size(10)
            .measurement_time(Duration::from_secs(20))
            .warm_up_time(Duration::from_secs(2))
    }
}

fn axis(path: &str, start: f64, stop: f64, count: usize) -> Axis {
    Axis::parse(&format!("{path}={start}:{stop}:{count}")).expect("a valid axis")
}

fn masses(c: &mut Criterion) {
    // The global pool: `sweep` runs on the current pool, which is the global one here.
    rayon::ThreadPoolBuilder::new()
        .num_threads(THREADS)
        .build_global()
        .expect("the global pool is built once, before any parallel work");
    let side = if quick() { 20 } else { 100 };
    let base = Scenario::paper();
    let axes = vec![
        axis("crane.payload_mass", 0.5, 10.0, side),
        axis("crane.hook_mass", 1.0, 20.0, side),
    ];
    let n = point_count(&axes);
    let opts = SweepOptions::default();
    // Every point of this product is feasible: the bench measures planning, not errors.
    let mut ok = 0;
    sweep(&base, &axes, &opts, 0, |r| {
        ok += usize::from(r.status == Status::Ok);
        Ok::<(), ()>(())
    })
    .expect("the sink never fails");
    assert_eq!(ok, n, "every point of the mass sweep plans");

    let mut g = c.benchmark_group("sweep");
    g.sampling_mode(SamplingMode::Flat);
    g.throughput(Throughput::Elements(n as u64));
    g.bench_function(format!("masses_{side}x{side}_plan_{THREADS}threads"), |b| {
        b.iter(|| {
            sweep(black_box(&base), &axes, &opts, 0, |r| {
                black_box(r);
                Ok::<(), ()>(())
            })
            .expect("the sink never fails")
        })
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = config();
    targets = masses
}
criterion_main!(benches);
