//! Micro-benchmarks of the planner's kernels on the paper scenario: basis jets, the
//! time-domain flatness map, one dense feasibility check, and the grid precompute.
//!
//! `cargo bench --bench kernels`; `DPCRANE_BENCH_QUICK=1` selects the short CI profile
//! (10 samples, 0.2 s measurement, 0.1 s warm-up).

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use dpcrane_core::basis::Smoothstep;
use dpcrane_core::constraints::{Grid, GridSpec, ProbeSet};
use dpcrane_core::dynamics::Params;
use dpcrane_core::flatness::{crane_state, ORDER};
use dpcrane_core::plan::flat_profile_polynomial;
use dpcrane_core::{Quantity, Scenario};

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

/// T* of the paper scenario (the check and flatness benches run at it).
fn paper_optimum() -> f64 {
    dpcrane_core::plan(&Scenario::paper())
        .expect("the paper scenario is feasible")
        .transport_time
}

fn basis(c: &mut Criterion) {
    let s = Scenario::paper();
    let x2 = Smoothstep::new(7);
    let profile = flat_profile_polynomial(&s);
    let mut g = c.benchmark_group("basis");
    // One τ inside the move, passed through black_box so nothing is constant-folded.
    g.bench_function("smoothstep15_jet8", |b| {
        b.iter(|| x2.jet::<8>(black_box(0.37)))
    });
    // The paper's hoist profile (order-7 moves li → lb → li): one lookup of the move and
    // a rescaled smoothstep jet.
    g.bench_function("hoist_jet8", |b| {
        b.iter(|| profile.y2.jet::<8>(black_box(0.37)))
    });
    g.finish();
}

fn flatness(c: &mut Criterion) {
    let s = Scenario::paper();
    let t = paper_optimum();
    let params = Params::from(&s.crane);
    let profile = flat_profile_polynomial(&s);
    // Time-domain jets (derivatives 0…7) of x2 and y2 at one sample.
    let (x, y) = profile.jets::<ORDER>(0.37, true);
    let (x, y) = (x.rescale_time(t), y.rescale_time(t));
    let mut g = c.benchmark_group("flatness");
    g.bench_function("crane_state", |b| {
        b.iter(|| crane_state(&params, black_box(&x), black_box(&y)))
    });
    g.finish();
}

fn check(c: &mut Criterion) {
    let s = Scenario::paper();
    let t = paper_optimum();
    let params = Params::from(&s.crane);
    let grid = Grid::new(flat_profile_polynomial(&s), &GridSpec::from_scenario(&s));
    let fractions = grid.check(t).peak_fraction;
    let peaks = Quantity::PAPER.map(|q| fractions[q]);
    let mut g = c.benchmark_group("check");
    // One dense feasibility check on the default 4001-point grid at T ≈ T*.
    g.bench_function("dense_4001_at_tstar", |b| {
        b.iter(|| grid.check(black_box(t)))
    });
    // The cheap infeasibility probe at the six previous peak locations: `probe` builds
    // the probe set (basis jets) each call, `probe_set` reuses it (what the search does).
    g.bench_function("probe_6_at_tstar", |b| {
        b.iter(|| grid.probe(black_box(t), &peaks))
    });
    let mut probes = ProbeSet::new();
    for &tau in &peaks {
        grid.add_probe(&mut probes, tau);
    }
    g.bench_function("probe_set_6_at_tstar", |b| {
        b.iter(|| grid.probe_set(black_box(t), &probes))
    });
    // The slow reference check (time-domain maps at every point + golden section).
    g.bench_function("reference_4001_at_tstar", |b| {
        b.iter(|| grid.check_reference(black_box(t), &params))
    });
    g.finish();
}

fn grid(c: &mut Criterion) {
    let s = Scenario::paper();
    let mut g = c.benchmark_group("grid");
    // Profile construction (crossing by Newton) plus the 4001-point precompute. The x2
    // smoothstep columns on the uniform grid are cached per (points, order) inside the
    // core, so this measures what every sweep point after the first pays.
    g.bench_function("new_4001", |b| {
        b.iter(|| {
            Grid::new(
                flat_profile_polynomial(black_box(&s)),
                &GridSpec::from_scenario(&s),
            )
        })
    });
    g.finish();
}

criterion_group! {
    name = benches;
    config = config();
    targets = basis, flatness, check, grid
}
criterion_main!(benches);
