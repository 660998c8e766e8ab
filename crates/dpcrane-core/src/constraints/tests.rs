//! Tests of the grid and its checks against the jet oracle and dense sampling.

use super::grid::MIN_MOVE_POINTS;
use super::reference::state_magnitudes;
use super::*;
use crate::dynamics::Params;

fn paper_grid(points: usize) -> (Grid, Params) {
    let mut s = Scenario::paper();
    s.search.grid_points = points;
    let p = crate::plan::flat_profile_polynomial(&s);
    (
        Grid::new(p, &GridSpec::from_scenario(&s)),
        Params::from(&s.crane),
    )
}

/// The paper scenario with both jerk limits (|x⁽³⁾| ≤ 5, |l1⁽³⁾| ≤ 5 m/s³) and hoist
/// limits 1 m/s, 1 m/s².
fn jerk_scenario(points: usize) -> Scenario {
    let mut s = Scenario::paper();
    s.search.grid_points = points;
    s.limits.trolley_jerk = Some(5.0);
    s.limits.hoist_jerk = Some(5.0);
    s.limits.hoist_velocity = Some(1.0);
    s.limits.hoist_acceleration = Some(1.0);
    s
}

/// The kernel's quantities (with and without the jerk's order) against the jet
/// oracle [`crate::flatness::crane_state`] at every grid point.
#[test]
fn kernel_equals_time_domain_flatness_map() {
    for s in [Scenario::paper(), jerk_scenario(101)] {
        let mut s = s;
        s.search.grid_points = 101;
        let g = Grid::new(
            crate::plan::flat_profile_polynomial(&s),
            &GridSpec::from_scenario(&s),
        );
        let params = Params::from(&s.crane);
        let jerk = s.limits.trolley_jerk.is_some();
        assert_eq!(g.checks_jerk(), jerk);
        let t = 9.3;
        let big_g = params.g * t * t;
        let mut jerk_peak = 0.0f64;
        for i in 0..g.len() {
            let tau = g.taus[i];
            let (x, y) = g.profile.jets::<8>(tau, g.right_side[i]);
            let st = crate::flatness::crane_state(&params, &x.rescale_time(t), &y.rescale_time(t));
            let q = if jerk {
                g.exact_quantities::<NQ>(tau, g.right_side[i], big_g)
            } else {
                g.exact_quantities::<NQ_BASE>(tau, g.right_side[i], big_g)
            };
            // SI values times Tᵏ are the τ-unit values.
            let mut expect = state_magnitudes(&st);
            for (v, quantity) in expect.iter_mut().zip(KERNEL_QUANTITIES) {
                *v *= t.powi(quantity.spec().time_power);
            }
            let nk = if jerk { NQ } else { NQ_BASE };
            for k in 0..nk {
                assert!(
                    (q[k] - expect[k]).abs() <= 1e-12 * (1.0 + expect[k]),
                    "jerk={jerk} i={i} k={k}: {} vs {}",
                    q[k],
                    expect[k]
                );
            }
            if !jerk {
                assert_eq!(q[NQ_BASE], 0.0, "no jerk without its inputs");
            }
            jerk_peak = jerk_peak.max(q[NQ_BASE]);
        }
        assert_eq!(jerk_peak > 0.0, jerk);
    }
}

/// With jerk limits the dense check (both jerks) agrees with the reference check
/// through the jet oracle, and the unlimited quantities agree with the check without
/// jerk limits bit for bit.
#[test]
fn jerk_check_matches_reference_check() {
    let s = jerk_scenario(4001);
    let params = Params::from(&s.crane);
    let g = Grid::new(
        crate::plan::flat_profile_polynomial(&s),
        &GridSpec::from_scenario(&s),
    );
    let (plain, _) = paper_grid(4001);
    for &t in &[8.0, 9.4, 12.0] {
        let fast = g.check(t);
        let slow = g.check_reference(t, &params);
        for q in [Quantity::TrolleyJerk, Quantity::HoistJerk] {
            let v = slow.get(q);
            assert!(v > 0.0);
            assert!(
                (fast.usage.get(q) - v).abs() <= 1e-9 * v,
                "T={t} {q}: {} vs {v}",
                fast.usage.get(q)
            );
        }
        let p = plain.check(t);
        for q in Quantity::PAPER {
            assert_eq!(p.usage.get(q).to_bits(), fast.usage.get(q).to_bits(), "{q}");
        }
    }
    // A grid built without the jerk's columns does not match a jerk-limited spec.
    assert!(!plain.columns_match(plain.profile(), &GridSpec::from_scenario(&s)));
}

/// Hoist jerk from the grid (located once, scaled by T³) against a plain dense
/// sampling of Y‴, and the trolley jerk against central differences of the
/// trolley acceleration (Richardson-extrapolated) at the grid's jerk peak.
#[test]
fn jerks_match_finite_differences() {
    let s = jerk_scenario(4001);
    let params = Params::from(&s.crane);
    let g = Grid::new(
        crate::plan::flat_profile_polynomial(&s),
        &GridSpec::from_scenario(&s),
    );
    let t = 9.0;
    let c = g.check(t);
    let y2 = &g.profile().y2;
    let n = 200_000;
    let mut jmax = 0.0f64;
    for i in 0..=n {
        let tau = i as f64 / n as f64;
        for right in [false, true] {
            let j = y2.jet_side::<4>(tau, right);
            jmax = jmax.max(6.0 * j.0[3].abs() / (t * t * t));
        }
    }
    let u = c.usage.get(Quantity::HoistJerk);
    assert!(jmax > 0.0);
    assert!(u >= jmax / 5.0 * (1.0 - 1e-12) && u <= jmax / 5.0 * (1.0 + 1e-6));
    // ẍ(t) from the oracle; x⁽³⁾ by Richardson on central differences.
    let acc = |time: f64| {
        let (x, y) = g.profile.jets::<8>(time / t, true);
        crate::flatness::crane_state(&params, &x.rescale_time(t), &y.rescale_time(t)).x[2]
    };
    let at = c.peak_fraction[Quantity::TrolleyJerk] * t;
    let d = |h: f64| (acc(at + h) - acc(at - h)) / (2.0 * h);
    let h = 1e-3;
    let richardson = (4.0 * d(h / 2.0) - d(h)) / 3.0;
    let usage = c.usage.get(Quantity::TrolleyJerk);
    assert!(
        (richardson.abs() / 5.0 - usage).abs() <= 1e-6 * usage,
        "{} vs {usage}",
        richardson.abs() / 5.0
    );
}

/// The grid's points against their definition, sorted plainly: every uniform point,
/// both sides of every breakpoint (only the left one on a uniform point, whose own
/// entry is the right side) and the extra points of short moves; at equal τ the order
/// is left side, right side, uniform point, extra point. Also checks that a grid
/// built in a dropped grid's buffers equals one built fresh.
#[test]
fn grid_points_are_the_merged_point_sets() {
    let mut scenarios = Vec::new();
    for (points, obstacles) in [
        (3, vec![]),
        (21, vec![(0.8, 1.1, 1.2)]),
        (101, vec![(0.3, 0.4, 0.9), (1.2, 1.25, 1.1)]),
        (4001, vec![]),
        (
            4001,
            vec![(0.5, 0.52, 1.3), (0.9, 1.0, 1.0), (1.5, 1.9, 1.2)],
        ),
    ] {
        let mut s = Scenario::paper();
        s.search.grid_points = points;
        s.obstacles = obstacles
            .into_iter()
            .map(|(left, right, top)| crate::scenario::Obstacle { left, right, top })
            .collect();
        scenarios.push(s);
    }
    for s in &scenarios {
        let profile = crate::plan::flat_profile_polynomial(s);
        let npts = s.search.grid_points.max(3);
        let last = (npts - 1) as f64;
        // (τ, rank, right side)
        let mut want: Vec<(f64, u8, bool)> =
            (0..npts).map(|j| (j as f64 / last, 2, true)).collect();
        for b in profile.y2.breakpoints() {
            want.push((b, 0, false));
            if !(0..npts).any(|j| j as f64 / last == b) {
                want.push((b, 1, true));
            }
        }
        for (a, b) in profile.y2.move_spans() {
            if ((b - a) * last) < MIN_MOVE_POINTS as f64 {
                for i in 1..=MIN_MOVE_POINTS {
                    let e = a + (b - a) * i as f64 / (MIN_MOVE_POINTS + 1) as f64;
                    want.push((e, 3, true));
                }
            }
        }
        want.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
        let fresh = Grid::new(profile.clone(), &GridSpec::from_scenario(s));
        let got: Vec<(u64, bool)> = fresh.taus[..fresh.n]
            .iter()
            .zip(&fresh.right_side)
            .map(|(t, r)| (t.to_bits(), *r))
            .collect();
        let want: Vec<(u64, bool)> = want.iter().map(|w| (w.0.to_bits(), w.2)).collect();
        assert_eq!(got, want, "grid_points = {npts}");
        // Built again in the buffers of a dropped (larger or smaller) grid.
        for other in &scenarios {
            drop(Grid::new(
                crate::plan::flat_profile_polynomial(other),
                &GridSpec::from_scenario(other),
            ));
            let again = Grid::new(profile.clone(), &GridSpec::from_scenario(s));
            let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
            assert_eq!(bits(&again.taus), bits(&fresh.taus));
            assert_eq!(again.right_side, fresh.right_side);
            for (a, b) in [
                (&again.cols.xdd, &fresh.cols.xdd),
                (&again.cols.ydd, &fresh.cols.ydd),
            ] {
                for k in 0..5 {
                    assert_eq!(bits(&a[k]), bits(&b[k]));
                }
            }
            for k in 0..2 {
                assert_eq!(bits(&again.cols.x12[k]), bits(&fresh.cols.x12[k]));
            }
            for k in 0..3 {
                assert_eq!(bits(&again.cols.l1[k]), bits(&fresh.cols.l1[k]));
            }
        }
    }
}

/// The hoist quantities' usage (y2 alone, located once per grid and scaled by the
/// table's power of T) against a plain dense sampling of the hoist jets.
#[test]
fn hoist_usage_matches_dense_sampling_of_the_hoist_profile() {
    let mut s = Scenario::paper();
    s.limits.hoist_velocity = Some(0.5);
    s.limits.hoist_acceleration = Some(0.8);
    s.limits.min_rope_length = Some(0.3);
    let grid = Grid::new(
        crate::plan::flat_profile_polynomial(&s),
        &GridSpec::from_scenario(&s),
    );
    let t = 9.5;
    let usage = grid.check(t).usage;
    let y2 = &grid.profile().y2;
    let (mut vmax, mut amax, mut lmin) = (0.0f64, 0.0f64, f64::INFINITY);
    let n = 200_000;
    for i in 0..=n {
        let tau = i as f64 / n as f64;
        for right in [false, true] {
            let j = y2.jet_side::<3>(tau, right);
            vmax = vmax.max(j.0[1].abs() / t);
            amax = amax.max(2.0 * j.0[2].abs() / (t * t));
            lmin = lmin.min(j.0[0] - s.crane.sling_length);
        }
    }
    assert!(vmax > 0.0 && amax > 0.0, "the paper's plan hoists");
    for (q, sampled) in [
        (Quantity::HoistVelocity, vmax / 0.5),
        (Quantity::HoistAcceleration, amax / 0.8),
        (Quantity::MinRopeLength, 0.3 / lmin),
    ] {
        let u = usage.get(q);
        // The grid's refined extremum is at least the sampled one, and the sampling
        // on 2e5 points misses the true extremum by far less than 1e-6.
        assert!(
            u >= sampled * (1.0 - 1e-12),
            "{q}: {u} vs sampled {sampled}"
        );
        assert!(u <= sampled * (1.0 + 1e-6), "{q}: {u} vs sampled {sampled}");
    }
}

/// A grid built for one scenario and retargeted to another's constants and limits
/// (same profile, grid size and sling length) checks bit for bit like a fresh one.
#[test]
fn retargeted_grid_checks_like_a_fresh_one() {
    let a = Scenario::paper();
    let mut b = Scenario::paper();
    b.crane.hook_mass = 7.0;
    b.crane.gravity = 9.81;
    b.limits.trolley_velocity = 0.4;
    let profile = crate::plan::flat_profile_polynomial(&a);
    assert_eq!(profile, crate::plan::flat_profile_polynomial(&b));
    let spec_b = GridSpec::from_scenario(&b);
    let mut grid = Grid::new(profile.clone(), &GridSpec::from_scenario(&a));
    assert!(grid.columns_match(&profile, &spec_b));
    grid.retarget(&spec_b);
    let fresh = Grid::new(profile, &spec_b);
    for t in [8.0, 9.4, 12.0] {
        let (x, y) = (grid.check(t), fresh.check(t));
        assert_eq!(format!("{:?}", x.usage), format!("{:?}", y.usage));
        assert_eq!(x.peak_fraction, y.peak_fraction);
    }
    let mut c = b.clone();
    c.search.grid_points = 2001;
    assert!(!grid.columns_match(
        &crate::plan::flat_profile_polynomial(&c),
        &GridSpec::from_scenario(&c)
    ));
}

#[test]
fn fast_check_matches_reference_check() {
    let (g, params) = paper_grid(4001);
    for &t in &[8.0, 9.4, 12.0] {
        let fast = g.check(t).usage;
        let slow = g.check_reference(t, &params);
        for (k, v) in slow.iter() {
            assert!(
                (fast.get(k) - v).abs() <= 1e-9 * v.max(1e-3),
                "T={t} {k}: {} vs {v}",
                fast.get(k)
            );
        }
    }
}

#[test]
fn refinement_finds_peaks_between_samples() {
    // With only 11 points the sampled peaks are far off; refinement must move every
    // peak up toward the dense value, never above it.
    let (coarse, params) = paper_grid(11);
    let (dense, _) = paper_grid(20001);
    let t = 10.0;
    let c = coarse.check(t).usage;
    let d = dense.check_reference(t, &params);
    for (k, v) in d.iter() {
        assert!(c.get(k) <= v * (1.0 + 1e-9), "{k}");
    }
    assert!(coarse.check(t).refinements > 0);
}

/// The module stays split by concern: none of its files is over the core's 1,000 lines.
#[test]
fn module_files_stay_under_a_thousand_lines() {
    for (file, text) in [
        ("mod.rs", include_str!("mod.rs")),
        ("check.rs", include_str!("check.rs")),
        ("columns.rs", include_str!("columns.rs")),
        ("grid.rs", include_str!("grid.rs")),
        ("peaks.rs", include_str!("peaks.rs")),
        ("probe.rs", include_str!("probe.rs")),
        ("profile.rs", include_str!("profile.rs")),
        ("reference.rs", include_str!("reference.rs")),
        ("tests.rs", include_str!("tests.rs")),
    ] {
        let lines = text.lines().count();
        assert!(lines <= 1000, "constraints/{file}: {lines} lines");
    }
}
