//! Plans the paper's scenario and prints T*, ts and the usage of every limit.
use dpcrane_core::{plan, scenario::SearchAlgorithm, Scenario};

fn main() {
    for alg in [SearchAlgorithm::Bisection, SearchAlgorithm::Itp] {
        let mut s = Scenario::paper();
        s.search.algorithm = alg;
        match plan(&s) {
            Ok(p) => println!(
                "{alg:?}: T* = {:.6} s, ts = {:.6} s, ts/T = {:.6}, active = {}, checks = {}, usage: {}",
                p.transport_time,
                p.obstacle_time.unwrap_or(f64::NAN),
                p.obstacle_time.unwrap_or(f64::NAN) / p.transport_time,
                p.active_constraint,
                p.feasibility_checks,
                p.usage.summary()
            ),
            Err(e) => println!("{alg:?}: {e}"),
        }
    }
    let s = Scenario::paper();
    let t0 = std::time::Instant::now();
    let n = 200;
    for _ in 0..n {
        std::hint::black_box(plan(std::hint::black_box(&s)).unwrap());
    }
    println!(
        "plan: {:.1} us",
        t0.elapsed().as_secs_f64() / n as f64 * 1e6
    );
}
