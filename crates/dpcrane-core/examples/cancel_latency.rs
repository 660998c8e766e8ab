//! Measures the time from setting the stop flag to the return of `plan` for every planner
//! path (issue 26 item 11): `cargo run --release -p dpcrane-core --example cancel_latency
//! [NAME]`. The flag is set by another thread at 1/13 … 12/13 of the full call.
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use dpcrane_core::scenario::{HoistMode, Method};
use dpcrane_core::{plan, Scenario};

fn main() {
    let mut cases = Vec::new();
    let mut poly = Scenario::paper();
    poly.planner.method = Method::Polynomial;
    cases.push(("polynomial", poly));
    let mut fixed = Scenario::paper();
    fixed.planner.method = Method::Optimal;
    fixed.planner.optimal.hoist = HoistMode::Fixed;
    cases.push(("fixed", fixed.clone()));
    let mut coopt = Scenario::paper();
    coopt.planner.method = Method::Optimal;
    cases.push(("coopt", coopt.clone()));
    let mut c100 = coopt.clone();
    c100.planner.optimal.coefficients = 100;
    c100.planner.optimal.hoist_coefficients = 100;
    c100.limits.hoist_velocity = Some(1.0);
    c100.limits.hoist_acceleration = Some(1.0);
    cases.push(("coopt 100/100", c100));
    let mut at = coopt.clone();
    at.planner.duration = Some(6.0);
    cases.push(("coopt at 6 s", at));
    let mut fat = fixed.clone();
    fat.planner.duration = Some(6.0);
    cases.push(("fixed at 6 s", fat));
    let mut big = coopt.clone();
    big.task.target = 12.0;
    big.task.obstacle_position = None;
    big.task.obstacle_top = None;
    big.limits.payload_swing_deg = 5.0;
    big.limits.hook_swing_deg = 5.0;
    big.limits.payload_swing_rate_deg = 10.0;
    big.limits.hook_swing_rate_deg = 10.0;
    big.limits.hoist_velocity = Some(0.5);
    big.limits.hoist_acceleration = Some(0.5);
    big.search.upper = 60.0;
    big.obstacles = vec![
        dpcrane_core::obstacle::Obstacle {
            left: 3.0,
            right: 4.0,
            top: 1.0,
        },
        dpcrane_core::obstacle::Obstacle {
            left: 6.0,
            right: 7.0,
            top: 1.2,
        },
        dpcrane_core::obstacle::Obstacle {
            left: 9.0,
            right: 10.0,
            top: 0.8,
        },
    ];
    let mut bigf = big.clone();
    bigf.planner.optimal.hoist = HoistMode::Fixed;
    cases.push(("12 m three boxes coopt", big));
    cases.push(("12 m three boxes fixed", bigf));
    let only: Option<String> = std::env::args().nth(1);
    cases.retain(|(n, _)| only.as_deref().is_none_or(|o| n.contains(o)));
    for (name, s) in cases {
        if let Err(e) = s.validate() {
            println!("{name}: invalid: {e}");
            continue;
        }
        let t0 = Instant::now();
        let r = plan(&s);
        let full = t0.elapsed();
        match &r {
            Ok(p) => println!("{name}: T* {:.4} s", p.transport_time),
            Err(e) => println!("{name}: {e}"),
        }
        let mut worst = Duration::ZERO;
        for k in 1..=12 {
            let flag = AtomicBool::new(false);
            let delay = full.mul_f64(k as f64 / 13.0);
            let set_at = std::thread::scope(|sc| {
                let h = sc.spawn(|| {
                    std::thread::sleep(delay);
                    flag.store(true, Ordering::Relaxed);
                    Instant::now()
                });
                let _ = dpcrane_core::cancel::scoped(&flag, || plan(&s));
                let end = Instant::now();
                let set = h.join().unwrap();
                end.saturating_duration_since(set)
            });
            worst = worst.max(set_at);
        }
        println!(
            "{name}: full {:.3} s, worst latency {:.4} s",
            full.as_secs_f64(),
            worst.as_secs_f64()
        );
    }
}
