//! Parameter sweeps of the paper scenario (plans only) on the global rayon pool with 2
//! threads, rows discarded by the sink, reported as throughput in points (elements) per
//! second: payload × hook mass (the grid is reused within each worker) and target ×
//! obstacle height (a new flat profile and grid at every point).
//!
//! `cargo bench --bench sweep` sweeps 100 × 100 = 10,000 points per iteration;
//! `DPCRANE_BENCH_QUICK=1` selects the short CI profile and 20 × 20 = 400 points (as does
//! criterion's test mode, `cargo test --benches`).

use std::hint::black_box;
use std::time::{Duration, Instant};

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
        // Each iteration takes seconds: the minimum sample count (the measurement time is
        // set from a timed first sweep below).
        c.sample_size(10).warm_up_time(Duration::from_secs(1))
    }
}

fn axis(path: &str, start: f64, stop: f64, count: usize) -> Axis {
    Axis::parse(&format!("{path}={start}:{stop}:{count}")).expect("a valid axis")
}

fn sweeps(c: &mut Criterion) {
    // The global pool: `sweep` runs on the current pool, which is the global one here.
    rayon::ThreadPoolBuilder::new()
        .num_threads(THREADS)
        .build_global()
        .expect("the global pool is built once, before any parallel work");
    // `cargo test --benches` runs each bench once without `--bench`: use the small sweep.
    let bench_mode = std::env::args().any(|a| a == "--bench");
    let side = if quick() || !bench_mode { 20 } else { 100 };
    let mut g = c.benchmark_group("sweep");
    // Masses only: every point keeps the flat profile, so each worker reuses its grid
    // (only the T-dependent search runs per point).
    let masses = vec![
        axis("crane.payload_mass", 0.5, 10.0, side),
        axis("crane.hook_mass", 1.0, 20.0, side),
    ];
    // Target and obstacle height: every point has its own flat profile and grid.
    let geometry = vec![
        axis("task.target", 2.0, 2.4, side),
        axis("task.obstacle_top", 1.0, 1.4, side),
    ];
    for (name, axes) in [("masses", masses), ("geometry", geometry)] {
        let base = Scenario::paper();
        let n = point_count(&axes);
        let opts = SweepOptions::default();
        // Every point of these products is feasible: the bench measures planning.
        let mut ok = 0;
        let first = Instant::now();
        sweep(&base, &axes, &opts, 0, |r| {
            ok += usize::from(r.status == Status::Ok);
            Ok::<(), ()>(())
        })
        .expect("the sink never fails");
        assert_eq!(ok, n, "every point of the {name} sweep plans");
        let once = first.elapsed();
        // Flat sampling: 10 samples of one sweep each; give them the time they need (the
        // first sweep's time with a margin), so criterion does not warn about the budget.
        g.sampling_mode(SamplingMode::Flat);
        g.measurement_time(once.mul_f64(10.0 * 1.25).max(Duration::from_millis(200)));
        g.throughput(Throughput::Elements(n as u64));
        g.bench_function(format!("{name}_{side}x{side}_plan_{THREADS}threads"), |b| {
            b.iter(|| {
                sweep(black_box(&base), &axes, &opts, 0, |r| {
                    black_box(r);
                    Ok::<(), ()>(())
                })
                .expect("the sink never fails")
            })
        });
    }
    g.finish();
}

criterion_group! {
    name = benches;
    config = config();
    targets = sweeps
}
criterion_main!(benches);
