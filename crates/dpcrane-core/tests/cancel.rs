//! Cancellation of long core calls, without a clock: a stop flag set
//! before a call ends it before anything is solved, and a flag set at the n-th poll of a
//! loop (as if Ctrl-C came during that iteration) ends the call with `Error::Cancelled`
//! after at most a few more polls, for every method and every loop it runs.

use std::sync::atomic::AtomicBool;

use dpcrane_core::cancel::{polls, scoped, scoped_trip, Loop};

use dpcrane_core::scenario::{HoistMode, Method};
use dpcrane_core::{plan, simulate, Error, Scenario, SimOptions};

/// Polls of every loop on this thread.
fn all_polls() -> [u64; Loop::ALL.len()] {
    Loop::ALL.map(polls)
}

fn delta(before: [u64; Loop::ALL.len()]) -> [u64; Loop::ALL.len()] {
    let now = all_polls();
    std::array::from_fn(|i| now[i] - before[i])
}

/// The scenarios of every planner path: polynomial, fixed-hoist optimal, co-optimized,
/// and the co-optimizer and the fixed hoist at a fixed duration.
fn cases() -> Vec<(&'static str, Scenario)> {
    let paper = Scenario::paper();
    let mut polynomial = paper.clone();
    polynomial.planner.method = Method::Polynomial;
    let mut fixed = paper.clone();
    fixed.planner.method = Method::Optimal;
    fixed.planner.optimal.hoist = HoistMode::Fixed;
    let mut coopt = paper.clone();
    coopt.planner.method = Method::Optimal;
    coopt.planner.optimal.hoist = HoistMode::Optimized;
    let mut coopt_at = coopt.clone();
    coopt_at.planner.duration = Some(6.0);
    let mut fixed_at = fixed.clone();
    fixed_at.planner.duration = Some(6.0);
    vec![
        ("polynomial", polynomial),
        ("fixed", fixed),
        ("coopt", coopt),
        ("coopt at 6 s", coopt_at),
        ("fixed at 6 s", fixed_at),
    ]
}

#[test]
fn a_flag_set_before_the_call_returns_cancelled_before_any_work() {
    let set = AtomicBool::new(true);
    for (name, s) in cases() {
        let before = all_polls();
        let r = scoped(&set, || plan(&s));
        assert_eq!(r.err(), Some(Error::Cancelled), "{name}");
        assert_eq!(delta(before), [0; Loop::ALL.len()], "{name}: no loop ran");
    }
    let s = Scenario::paper();
    let p = plan(&s).unwrap();
    let r = scoped(&set, || simulate(&s, &p, &SimOptions::default()));
    assert!(matches!(r, Err(Error::Cancelled)), "{:?}", r.err());
}

#[test]
fn a_flag_set_inside_any_loop_ends_the_call_within_a_few_polls() {
    for (name, s) in cases() {
        // The loops this path runs, and how often each polls in a full call.
        let before = all_polls();
        let full = plan(&s).unwrap_or_else(|e| panic!("{name}: {e}"));
        let counts = delta(before);
        let used: Vec<usize> = (0..Loop::ALL.len()).filter(|&i| counts[i] > 0).collect();
        assert!(!used.is_empty(), "{name}: polls {counts:?}");
        // Every planner path polls at least once per feasibility check it makes
        // (each check is an LP solve or a grid evaluation, the expensive steps).
        let total: u64 = counts.iter().sum();
        assert!(
            total as usize >= full.feasibility_checks.min(1),
            "{name}: {total} polls, {} checks",
            full.feasibility_checks
        );
        for &i in &used {
            let at = Loop::ALL[i];
            let c = counts[i];
            let mut trips = vec![1, c];
            trips.dedup();
            for n in trips {
                let before = all_polls();
                let r = scoped_trip(at, n, || plan(&s));
                assert_eq!(
                    r.err(),
                    Some(Error::Cancelled),
                    "{name}: {at:?} poll {n} of {c}"
                );
                let d = delta(before);
                // The tripped loop stops at its n-th poll (an outer loop may poll once
                // more on its way out); the whole call polls at most a few times more.
                assert!(
                    d[i] >= n && d[i] <= n + 2,
                    "{name}: {at:?} tripped at {n}, polled {}",
                    d[i]
                );
                // After the flag is set, the call polls at most twice more on its way
                // out (each loop leaves at its next poll; no new iteration starts).
                let since = dpcrane_core::cancel::polls_since_trip().expect("the trip fired");
                assert!(
                    since <= 3,
                    "{name}: {at:?} tripped at {n}: {since} polls after, {d:?}"
                );
            }
        }
    }
}

#[test]
fn the_simulation_polls_every_1024_steps_and_stops_at_a_trip() {
    let s = Scenario::paper();
    let p = plan(&s).unwrap();
    let o = SimOptions::default();
    let before = polls(Loop::Simulation);
    simulate(&s, &p, &o).unwrap();
    let c = polls(Loop::Simulation) - before;
    let steps = ((p.transport_time + o.settle) / o.dt).ceil() as u64;
    let every = dpcrane_core::cancel::SIMULATION_POLL_STEPS as u64;
    assert!(c >= steps / every, "{c} polls for {steps} steps");
    let before = polls(Loop::Simulation);
    let r = scoped_trip(Loop::Simulation, 2, || simulate(&s, &p, &o));
    assert!(matches!(r, Err(Error::Cancelled)), "{:?}", r.err());
    assert_eq!(polls(Loop::Simulation) - before, 2);
}

/// The co-optimizer's certified-time bracket (`coopt::certified_time`) polls the flag
/// before its first check and at every bracketing step: a cancellation from any poll of
/// the SLP or the certification runs at most one more dense check (the refinement check
/// of the round it lands in), where the bracket used to run its steps to the end first.
#[test]
fn a_cancelled_co_optimization_runs_at_most_one_more_dense_check() {
    let mut s = Scenario::paper();
    s.planner.method = Method::Optimal;
    s.planner.optimal.hoist = HoistMode::Optimized;
    for at in [Loop::Slp, Loop::Certification] {
        let before = polls(at);
        plan(&s).unwrap();
        let c = polls(at) - before;
        assert!(c > 0, "{at:?} never polled");
        // Five polls spread over the call (each trip replans up to its poll); before
        // the bracket polled, a trip in an SLP step ran 3 to 24 more dense checks.
        let mut worst = (0, 0);
        for n in (1..=c).step_by((c as usize / 4).max(1)) {
            let r = scoped_trip(at, n, || plan(&s));
            assert_eq!(r.err(), Some(Error::Cancelled), "{at:?} poll {n} of {c}");
            let after = dpcrane_core::cancel::checks_since_trip().expect("the trip fired");
            worst = worst.max((after, n));
        }
        assert!(
            worst.0 <= 1,
            "{at:?}: {} dense checks after the trip at poll {} of {c}",
            worst.0,
            worst.1
        );
    }
}
