//! Simulates the paper's plan with each controller and prints the metrics.
use dpcrane_core::{plan, simulate, Controller, Scenario, SimOptions};

fn main() {
    let s = Scenario::paper();
    let p = plan(&s).unwrap();
    for c in [
        Controller::Pd,
        Controller::FlatnessPd,
        Controller::Prescribed,
    ] {
        let opts = SimOptions {
            controller: c,
            ..Default::default()
        };
        let t0 = std::time::Instant::now();
        let sim = simulate(&s, &p, &opts).unwrap();
        let el = t0.elapsed();
        println!(
            "{:?} ({:.2} ms): {}",
            c,
            el.as_secs_f64() * 1e3,
            serde_json::to_string(&sim.metrics).unwrap()
        );
    }
    let opts = SimOptions {
        record_every: 0,
        ..Default::default()
    };
    let t0 = std::time::Instant::now();
    for _ in 0..20 {
        std::hint::black_box(simulate(&s, &p, &opts).unwrap());
    }
    println!(
        "sim (metrics only): {:.3} ms",
        t0.elapsed().as_secs_f64() / 20.0 * 1e3
    );
}
