//! Fixed durations (`planner.duration`) of the optimal planner, both hoist modes: the
//! ladder of durations T* · √2^k (`optimal::LADDER_RATIO`, docs/duration.md) makes the
//! usage at a duration at most that of the searched plan and of every ladder point's plan
//! below it; within one rung of the ladder the planner is local (issue 26 item 2, the
//! fourth hostile pass's W1 and W2).

use dpcrane_core::optimal::LADDER_RATIO;
use dpcrane_core::random::Stream;
use dpcrane_core::scenario::{HoistMode, Method};
use dpcrane_core::{plan, Scenario};

mod common;

/// Held plans are checked again at their duration: the peaks agree to rounding.
const HELD_TOLERANCE: f64 = 1e-9;

fn optimal(mut s: Scenario, mode: HoistMode) -> Scenario {
    s.planner.method = Method::Optimal;
    s.planner.optimal.hoist = mode;
    s
}

/// The README's two boxes.
fn two_boxes(mode: HoistMode) -> Scenario {
    optimal(common::two_boxes(), mode)
}

/// The peak usage of the plan at duration `d` (it must plan).
fn usage_at(s: &Scenario, d: f64) -> f64 {
    let mut at = s.clone();
    at.planner.duration = Some(d);
    let p = plan(&at).unwrap_or_else(|e| panic!("duration {d} s: {e}"));
    assert_eq!(p.transport_time, d);
    let u = p.usage.max();
    assert!(u <= 1.0, "duration {d} s: usage {u}");
    u
}

/// For `s`: T*, the ladder points up to `up_to` × T*, and `n` seeded durations in
/// (T*, `up_to` × T*): each duration's usage is at most the T* plan's and each ladder
/// point's below it.
fn check_ladder(name: &str, s: &Scenario, up_to: f64, n: usize, seed: u64) {
    let star = plan(s).unwrap();
    let t = star.transport_time;
    let bound = star.usage.max();
    let mut rungs = Vec::new();
    // The ladder points as the planner forms them.
    for k in 1.. {
        let g = t * LADDER_RATIO.powi(k);
        if g >= up_to * t {
            break;
        }
        let u = usage_at(s, g);
        eprintln!("{name}: ladder {g:.4} s usage {u:.6}");
        rungs.push((g, u));
    }
    let mut rng = Stream::new(seed, 0);
    for _ in 0..n {
        let d = t * (1.0 + (up_to - 1.0) * rng.uniform());
        let u = usage_at(s, d);
        eprintln!("{name}: T* {t:.4} s, duration {d:.4} s usage {u:.6}");
        assert!(
            u <= bound + HELD_TOLERANCE,
            "{name}: {d} s: {u} > T* plan's {bound}"
        );
        for &(g, ug) in rungs.iter().filter(|(g, _)| *g < d) {
            assert!(
                u <= ug + HELD_TOLERANCE,
                "{name}: {d} s: usage {u} above the ladder point {g} s's {ug}"
            );
        }
    }
}

/// The fixed hoist on the paper scenario and the two boxes: seeded durations up to
/// 2.2 T*. W1: 5.62 s planned 0.99964 where 5.61 s planned 0.97860 (the certification at
/// a fixed T ended at its first certified candidate, whose dense trolley acceleration was
/// 2.7 % above the LP's optimum); now 0.97578.
#[test]
fn fixed_hoist_usage_never_rises_above_the_ladder() {
    let paper = optimal(Scenario::paper(), HoistMode::Fixed);
    let (a, b) = (usage_at(&paper, 5.61), usage_at(&paper, 5.62));
    eprintln!("fixed hoist: 5.61 s {a:.6}, 5.62 s {b:.6}");
    assert!(b <= a, "5.62 s: {b} > 5.61 s: {a}");
    check_ladder("paper, fixed hoist", &paper, 2.2, 4, 26);
    check_ladder(
        "two boxes, fixed hoist",
        &two_boxes(HoistMode::Fixed),
        2.2,
        4,
        27,
    );
}

/// The co-optimizer on the paper scenario: seeded durations up to 1.6 T* (one ladder
/// point below them).
#[test]
fn co_optimized_usage_never_rises_above_the_ladder_on_the_paper_scenario() {
    let paper = optimal(Scenario::paper(), HoistMode::Optimized);
    check_ladder("paper, co-optimized", &paper, 1.6, 2, 28);
}

/// W2, the co-optimizer on the two boxes (T* = 6.5193 s): 7.0 s planned 0.9288 and
/// 7.5 s 0.999997, the T* plan held at rest: the SLP started from the fit of that held
/// plan (usage 13.8 and a clearance violation of 0.12 m on the LP grid) and found
/// nothing better. It now starts from the shape of least merit (the T* shape at 7.5 s):
/// 7.0 s 0.8701, 7.5 s 0.8138.
#[test]
fn co_optimized_usage_on_the_two_boxes_falls_from_7_to_7_5_s() {
    let boxes = two_boxes(HoistMode::Optimized);
    let star = plan(&boxes).unwrap();
    let (a, b) = (usage_at(&boxes, 7.0), usage_at(&boxes, 7.5));
    eprintln!(
        "two boxes, co-optimized: T* {:.4} s, 7.0 s {a:.6}, 7.5 s {b:.6}",
        star.transport_time
    );
    assert!(a < star.usage.max() && b <= a, "7.0 s: {a}, 7.5 s: {b}");
    common::assert_doc_says(
        "duration.md",
        &format!("the searched and previous plans' own shapes: {a:.4} / {b:.4}"),
    );
}
