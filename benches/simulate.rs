//! A 15 s closed-loop RK4 simulation of the paper plan at dt = 1 ms (15,000 steps of four
//! stages; the references at every half step come from the flatness maps while the plan
//! runs, 8.9 s, and are the rest state after it), metrics only and with every step
//! recorded; and the `lqr` controller's run and gain schedule.
//!
//! `cargo bench --bench simulate`; `DPCRANE_BENCH_QUICK=1` selects the short CI profile.

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion, SamplingMode};
use dpcrane_core::{simulate, Controller, Scenario, SimOptions};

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

fn sim(c: &mut Criterion) {
    let s = Scenario::paper();
    let p = dpcrane_core::plan(&s).expect("the paper scenario is feasible");
    let mut g = c.benchmark_group("simulate");
    // Milliseconds per run: equal-size samples (linear sampling would need 55 runs per
    // 10 samples, which the quick profile cannot fit in its time budget).
    g.sampling_mode(SamplingMode::Flat);
    for (name, controller, record_every) in [
        ("pd_15s_metrics_only", Controller::Pd, 0),
        ("pd_15s_recorded", Controller::Pd, 1),
        ("flatness_pd_15s_metrics_only", Controller::FlatnessPd, 0),
        ("lqr_15s_metrics_only", Controller::Lqr, 0),
    ] {
        let o = SimOptions {
            controller,
            dt: 1e-3,
            duration: Some(15.0),
            record_every,
            ..SimOptions::default()
        };
        g.bench_function(name, |b| {
            b.iter(|| simulate(black_box(&s), &p, &o).expect("does not diverge"))
        });
    }
    // The part of an `lqr` run that the others do not have: its gain schedule (17
    // Riccati solves, docs/lqr.md).
    g.bench_function("lqr_gain_schedule", |b| {
        b.iter(|| {
            dpcrane_core::simulate::lqr::Schedule::for_plan(black_box(&p), &s.control)
                .expect("the default weights solve")
        })
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = config();
    targets = sim
}
criterion_main!(benches);
