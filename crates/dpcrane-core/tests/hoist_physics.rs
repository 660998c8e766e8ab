//! `Plan::hoist_physics`: the peak rope speed and acceleration and the least rope tension
//! of a plan, checked against a dense sampling of the reference and, where the planner
//! limits the hoist, against the planner's own exact peak (usage × limit).

use dpcrane_core::plan::SAMPLE_COLUMNS;
use dpcrane_core::{plan, Plan, Quantity, Scenario};

fn col(name: &str) -> usize {
    SAMPLE_COLUMNS.iter().position(|c| *c == name).unwrap()
}

/// (max |l̇1|, max |l̈1|, min −fl) over 200,001 uniform samples.
fn sampled(p: &Plan) -> (f64, f64, f64) {
    let n = 200_000;
    let (mut v, mut a, mut t) = (0.0f64, 0.0f64, f64::INFINITY);
    for i in 0..=n {
        let r = p.sample_row(p.transport_time * i as f64 / n as f64);
        v = v.max(r[col("l1dot_r")].abs());
        a = a.max(r[col("l1ddot_r")].abs());
        t = t.min(-r[col("fl_ff")]);
    }
    (v, a, t)
}

#[test]
fn the_peaks_are_the_sampled_peaks_polished() {
    let mut optimal = Scenario::paper();
    optimal.planner.method = dpcrane_core::Method::Optimal;
    optimal.planner.optimal.hoist = dpcrane_core::scenario::HoistMode::Fixed;
    for s in [Scenario::paper(), optimal] {
        let p = plan(&s).unwrap();
        let h = p.hoist_physics();
        let (v, a, t) = sampled(&p);
        // Never below a sample; above the finest sampling only by what it misses.
        assert!(
            h.peak_hoist_velocity >= v && h.peak_hoist_velocity <= v * (1.0 + 1e-7),
            "{h:?} {v}"
        );
        assert!(
            h.peak_hoist_acceleration >= a && h.peak_hoist_acceleration <= a * (1.0 + 1e-7),
            "{h:?} {a}"
        );
        assert!(
            h.min_rope_tension <= t && h.min_rope_tension >= t * (1.0 - 1e-7),
            "{h:?} {t}"
        );
        assert!(
            h.peak_hoist_velocity > 0.1 && h.min_rope_tension > 0.0,
            "{h:?}"
        );
    }
}

#[test]
fn a_limited_hoist_peaks_at_usage_times_limit() {
    let mut s = Scenario::paper();
    s.planner.method = dpcrane_core::Method::Optimal;
    s.planner.optimal.hoist = dpcrane_core::scenario::HoistMode::Fixed;
    s.limits.hoist_velocity = Some(1.0);
    s.limits.hoist_acceleration = Some(1.0);
    let p = plan(&s).unwrap();
    let h = p.hoist_physics();
    let uv = p.usage.try_get(Quantity::HoistVelocity).expect("limited");
    let ua = p
        .usage
        .try_get(Quantity::HoistAcceleration)
        .expect("limited");
    assert!(
        (h.peak_hoist_velocity - uv * 1.0).abs() <= 1e-9,
        "{h:?} {uv}"
    );
    assert!(
        (h.peak_hoist_acceleration - ua * 1.0).abs() <= 1e-9,
        "{h:?} {ua}"
    );
}

#[test]
fn a_level_move_keeps_the_static_tension_as_its_least() {
    // No hoisting: the rope carries (m1 + m2) g, more while the load swings and turns.
    let s = Scenario::from_toml_str("[task]\ntarget = 3.0\n").unwrap();
    let p = plan(&s).unwrap();
    let h = p.hoist_physics();
    let m12g = (s.crane.hook_mass + s.crane.payload_mass) * s.crane.gravity;
    assert_eq!(h.peak_hoist_velocity, 0.0);
    assert!(
        (h.min_rope_tension - m12g).abs() <= 1e-3 * m12g,
        "{h:?} vs {m12g}"
    );
}
