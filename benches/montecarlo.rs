//! A Monte Carlo with simulation on the paper scenario (issue 17's speed target: 1,000
//! samples with simulation in under 10 s on 2 cores): sling length uniform on
//! [0.3, 0.5] m (±25 %) and payload mass uniform on [0.5, 5] kg, every sample planned
//! (both are planning-crane fields) and simulated with the default controller (pd,
//! dt = 1 ms, 5 s settle), on the global rayon pool with 2 threads, rows discarded by
//! the sink, reported as throughput in points per second.
//!
//! `cargo bench --bench montecarlo` runs 1,000 samples per iteration;
//! `DPCRANE_BENCH_QUICK=1` (and criterion's test mode, `cargo test --benches`) 50.

use std::hint::black_box;
use std::time::{Duration, Instant};

use criterion::{criterion_group, criterion_main, Criterion, SamplingMode, Throughput};
use dpcrane_core::sample::{MonteCarlo, Sampled};
use dpcrane_core::sweep::{sweep, Status, SweepOptions};
use dpcrane_core::{Scenario, SimOptions};

/// Worker threads of the global pool.
const THREADS: usize = 2;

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
        c.sample_size(10).warm_up_time(Duration::from_secs(1))
    }
}

fn montecarlo(c: &mut Criterion) {
    rayon::ThreadPoolBuilder::new()
        .num_threads(THREADS)
        .build_global()
        .expect("the global pool is built once, before any parallel work");
    let bench_mode = std::env::args().any(|a| a == "--bench");
    let samples = if quick() || !bench_mode { 50 } else { 1000 };
    let keys = [
        "crane.sling_length=uniform(0.3,0.5)",
        "crane.payload_mass=uniform(0.5,5)",
    ]
    .map(|k| Sampled::parse(k).expect("a valid distribution"));
    let opts = SweepOptions {
        simulate: Some(SimOptions::default()),
        monte_carlo: Some(MonteCarlo {
            samples,
            seed: 1,
            keys: keys.to_vec(),
        }),
        ..Default::default()
    };
    let base = Scenario::paper();
    let mut ok = 0;
    let first = Instant::now();
    sweep(&base, &[], &opts, 0, |r| {
        ok += usize::from(r.status == Status::Ok);
        Ok::<(), ()>(())
    })
    .expect("the sink never fails");
    assert_eq!(ok, samples, "every sample plans and simulates");
    let once = first.elapsed();
    let mut g = c.benchmark_group("montecarlo");
    g.sampling_mode(SamplingMode::Flat);
    g.measurement_time(once.mul_f64(10.0 * 1.25).max(Duration::from_millis(200)));
    g.throughput(Throughput::Elements(samples as u64));
    g.bench_function(
        format!("paper_{samples}_samples_simulate_{THREADS}threads"),
        |b| {
            b.iter(|| {
                sweep(black_box(&base), &[], &opts, 0, |r| {
                    black_box(r);
                    Ok::<(), ()>(())
                })
                .expect("the sink never fails")
            })
        },
    );
    g.finish();
}

criterion_group! {
    name = benches;
    config = config();
    targets = montecarlo
}
criterion_main!(benches);
