//! Timings of the planner's pieces on the paper scenario as best-of and median, for a
//! noisy (shared) host where criterion's medians wander; the criterion benches remain the
//! reference.
//!
//! `cargo run --release -p dpcrane-core --example timing` prints, for one dense check at
//! T*, one grid build, one plan and one 15 s `pd` simulation (dt = 1 ms, metrics only):
//! the best and the median per call over batches (check, grid, plan: 300 batches of 20
//! calls; simulation: 200 single runs).
//!
//! The first line names the SIMD path the kernels run (`DPCRANE_SIMD=generic|avx2|avx512`
//! forces one).
//!
//! One optimal plan with the hoist fixed (`fixed`) is timed as well: it is the optimal
//! planner's start plan and the piece whose instruction count restructures must keep.
//!
//! `... --example timing -- <check|grid|plan|sim|fixed> N` runs N calls of one piece and prints
//! nothing: for `valgrind --tool=callgrind` instruction counts (subtract N = 1 from N = 101
//! and divide by 100).

use dpcrane_core::constraints::{Grid, GridSpec};
use dpcrane_core::plan::flat_profile_polynomial;
use dpcrane_core::scenario::{HoistMode, Method};
use dpcrane_core::{Controller, Scenario, SimOptions};
use std::hint::black_box;
use std::time::Instant;

/// A named piece to time.
type Piece<'a> = (&'static str, Box<dyn FnMut() + 'a>);

/// Best and median seconds per call over `batches` batches of `per_batch` calls.
fn best_and_median(batches: usize, per_batch: usize, mut f: impl FnMut()) -> (f64, f64) {
    let mut t: Vec<f64> = (0..batches)
        .map(|_| {
            let t0 = Instant::now();
            for _ in 0..per_batch {
                f();
            }
            t0.elapsed().as_secs_f64() / per_batch as f64
        })
        .collect();
    t.sort_by(f64::total_cmp);
    (t[0], t[t.len() / 2])
}

fn main() {
    let s = Scenario::paper();
    let t_star = dpcrane_core::plan(&s)
        .expect("the paper scenario is feasible")
        .transport_time;
    let grid = Grid::new(flat_profile_polynomial(&s), &GridSpec::from_scenario(&s));
    let plan = dpcrane_core::plan(&s).expect("the paper scenario is feasible");
    let sim = SimOptions {
        controller: Controller::Pd,
        dt: 1e-3,
        duration: Some(15.0),
        record_every: 0,
        ..SimOptions::default()
    };
    let mut fixed = Scenario::paper();
    fixed.planner.method = Method::Optimal;
    fixed.planner.optimal.hoist = HoistMode::Fixed;
    let mut pieces: Vec<Piece> = vec![
        (
            "check",
            Box::new(|| {
                black_box(grid.check(black_box(t_star)));
            }),
        ),
        (
            "grid",
            Box::new(|| {
                black_box(Grid::new(
                    flat_profile_polynomial(black_box(&s)),
                    &GridSpec::from_scenario(&s),
                ));
            }),
        ),
        (
            "plan",
            Box::new(|| {
                black_box(dpcrane_core::plan(black_box(&s)).expect("feasible"));
            }),
        ),
        (
            "sim",
            Box::new(|| {
                black_box(dpcrane_core::simulate(black_box(&s), &plan, &sim).expect("stable"));
            }),
        ),
        (
            "fixed",
            Box::new(|| {
                black_box(dpcrane_core::plan(black_box(&fixed)).expect("feasible"));
            }),
        ),
    ];
    let args: Vec<String> = std::env::args().skip(1).collect();
    if let [name, n] = args.as_slice() {
        let n: usize = n.parse().expect("N is a count");
        let (_, f) = pieces
            .iter_mut()
            .find(|(p, _)| p == name)
            .expect("piece is one of check, grid, plan, sim, fixed");
        for _ in 0..n {
            f();
        }
        return;
    }
    // The kernels' SIMD path (`DPCRANE_SIMD` forces one; see `dpcrane_core::simd`).
    let choice = dpcrane_core::simd::choice();
    println!("simd path: {}", choice.path);
    if let Some(note) = choice.note() {
        println!("({note})");
    }
    for (name, f) in pieces.iter_mut() {
        let (batches, per_batch) = match *name {
            "sim" => (200, 1),
            "fixed" => (20, 1),
            _ => (300, 20),
        };
        let (best, median) = best_and_median(batches, per_batch, f);
        println!(
            "{name:>5}: best {:9.2} us   median {:9.2} us",
            best * 1e6,
            median * 1e6
        );
    }
}
