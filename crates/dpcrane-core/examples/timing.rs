//! Rough timings of the planner's pieces (the criterion benches are the reference).
use dpcrane_core::constraints::Grid;
use dpcrane_core::plan::flat_profile_polynomial;
use dpcrane_core::Scenario;
use std::hint::black_box;
use std::time::Instant;

fn time<F: FnMut()>(name: &str, n: usize, mut f: F) {
    let t0 = Instant::now();
    for _ in 0..n {
        f();
    }
    println!(
        "{name}: {:.2} us",
        t0.elapsed().as_secs_f64() / n as f64 * 1e6
    );
}

fn main() {
    let s = Scenario::paper();
    if std::env::args().any(|a| a == "grid") {
        let prof = flat_profile_polynomial(&s);
        let n: usize = std::env::args()
            .nth(2)
            .and_then(|a| a.parse().ok())
            .unwrap_or(3000);
        for _ in 0..n {
            black_box(Grid::new(black_box(prof.clone()), &s));
        }
        return;
    }
    if std::env::args().any(|a| a == "sim") {
        let n: usize = std::env::args()
            .nth(2)
            .and_then(|a| a.parse().ok())
            .unwrap_or(100);
        let p = dpcrane_core::plan(&s).unwrap();
        let o = dpcrane_core::SimOptions {
            duration: Some(15.0),
            record_every: 0,
            ..Default::default()
        };
        for _ in 0..n {
            black_box(dpcrane_core::simulate(black_box(&s), &p, &o).unwrap());
        }
        return;
    }
    if std::env::args().any(|a| a == "plan") {
        let n: usize = std::env::args()
            .nth(2)
            .and_then(|a| a.parse().ok())
            .unwrap_or(2000);
        for _ in 0..n {
            black_box(dpcrane_core::plan(black_box(&s)).unwrap());
        }
        return;
    }
    if std::env::args().any(|a| a == "check") {
        let g = Grid::new(flat_profile_polynomial(&s), &s);
        let n: usize = std::env::args()
            .nth(2)
            .and_then(|a| a.parse().ok())
            .unwrap_or(20000);
        for _ in 0..n {
            black_box(g.check(black_box(8.9)));
        }
        return;
    }
    time("flat_profile", 1000, || {
        black_box(flat_profile_polynomial(black_box(&s)));
    });
    let prof = flat_profile_polynomial(&s);
    time("grid new", 200, || {
        black_box(Grid::new(black_box(prof.clone()), &s));
    });
    let mut s3 = s.clone();
    s3.search.grid_points = 3;
    time("grid new 3 points", 200, || {
        black_box(Grid::new(black_box(prof.clone()), &s3));
    });
    let mut s40 = s.clone();
    s40.search.grid_points = 40001;
    time("grid new 40001 points", 20, || {
        black_box(Grid::new(black_box(prof.clone()), &s40));
    });
    let g = Grid::new(prof.clone(), &s);
    time("check", 2000, || {
        black_box(g.check(black_box(8.9)));
    });
    println!("refinements {}", g.check(8.9).refinements);
    time("plan", 200, || {
        black_box(dpcrane_core::plan(black_box(&s)).unwrap());
    });
}

#[allow(dead_code)]
fn extra() {}
