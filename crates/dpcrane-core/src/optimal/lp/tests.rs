//! Tests of the LP: the maps against the kernel and the time domain, the row slots,
//! the limits in τ units, and one LP against its analytic bound.

use super::*;
use crate::hoist::HoistProfile;
use crate::scenario::Scenario;

#[test]
fn signed_kernel_matches_time_domain_maps() {
    // Arbitrary smooth X and Y jets; compare with flatness::angle_and_trolley_jets.
    let x = [0.3, 0.9, -0.4, 1.7, -2.2, 0.8, 3.1];
    let y = Jet([2.1, -0.7, 0.9, -0.2, 1.4, 0.3, -0.6]);
    let (c, l2, g) = (0.333, 0.4, 9.8 * 25.0);
    let q = signed_quantities(&x, &y, g, c, l2);
    let xj = Jet([x[0], x[1], x[2], x[3], x[4], x[5], x[6], 0.0]);
    let yj = Jet([y.0[0], y.0[1], y.0[2], y.0[3], y.0[4], y.0[5], y.0[6], 0.0]);
    let (t2, t1, xt) = crate::flatness::angle_and_trolley_jets(&xj, &yj, l2, c, g);
    let expect = [xt.0[1], 2.0 * xt.0[2], t1.0[0], t1.0[1], t2.0[0], t2.0[1]];
    for k in 0..6 {
        assert!(
            (q[k] - expect[k]).abs() < 1e-13,
            "k={k}: {} vs {}",
            q[k],
            expect[k]
        );
    }
    // Linearity: the map reproduces the kernel.
    let m = quantity_map(&y, g, c, l2);
    for k in 0..6 {
        let lin: f64 = (1..=6).map(|i| m[k][i - 1] * x[i]).sum();
        assert!((lin - q[k]).abs() < 1e-13);
    }
}

/// The LP and the dense check see the same numbers: the magnitudes of the LP's
/// signed quantities are the dense check's kernel magnitudes, bit for bit.
#[test]
fn signed_quantities_equal_the_map_kernel() {
    use crate::kernel::{magnitudes, maps, Inputs, KERNEL_QUANTITIES};
    let mut seed = 0x2545_f491_4f6c_dd1du64;
    let mut next = || {
        seed = seed.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
        (seed >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    for _ in 0..500 {
        let x: [f64; 7] = std::array::from_fn(|_| next());
        let mut y: [f64; 7] = std::array::from_fn(|_| 0.3 * next());
        y[0] += 2.5;
        let (c, l2, g) = (
            0.2 + 0.3 * next().abs(),
            0.5,
            9.81 * (1.0 + 30.0 * next().abs()),
        );
        let lp = signed_quantities(&x, &Jet(y), g, c, l2);
        let k = magnitudes::<1, { crate::kernel::NQ_BASE }>(&maps(
            Inputs::from_coefficients(&x, &y, l2).lanes(),
            g,
            c,
            l2,
        ));
        for (q, v) in KERNEL_QUANTITIES.into_iter().zip(k) {
            let w = signed(&lp, q);
            assert_eq!(
                w.abs().to_bits(),
                v[0].to_bits(),
                "{q}: LP {w} vs kernel {}",
                v[0]
            );
        }
    }
}

/// Every row of a point has its own slot in `0..Row::PER_POINT`; the quantity rows
/// come in `QuantityRow::ALL` order (quantity by quantity, upper side first).
#[test]
fn row_slots_are_distinct_and_in_emission_order() {
    let mut rows: Vec<Row> = QuantityRow::ALL.into_iter().map(Row::Quantity).collect();
    rows.extend(Side::BOTH.map(Row::Corridor));
    assert_eq!(rows.len(), Row::PER_POINT);
    for (i, r) in rows.iter().enumerate() {
        assert_eq!(r.slot(), i, "{r:?}");
    }
    for q in LP_QUANTITIES {
        assert!(QuantityRow::ALL
            .iter()
            .any(|r| r.quantity == q && r.side == Side::Lower));
    }
}

/// L_q(T) is the limit times T to the table's power, applied as repeated products:
/// the acceleration limit is (a · T) · T, the swing limits do not scale.
#[test]
fn tau_limits_follow_the_time_power_of_the_table() {
    let limits = LimitSet::from_scenario(&Scenario::paper());
    let t = 5.3f64;
    let lim = tau_limits(&limits, t);
    let a = limits.required(Quantity::TrolleyAcceleration);
    assert_eq!(
        lim[Quantity::TrolleyAcceleration].to_bits(),
        (a * t * t).to_bits()
    );
    for q in LP_QUANTITIES {
        let k = q.spec().time_power;
        let want = limits.required(q) * t.powi(k);
        assert!((lim[q] - want).abs() <= 4.0 * f64::EPSILON * want, "{q}");
    }
    assert_eq!(
        lim[Quantity::HookSwing],
        limits.required(Quantity::HookSwing)
    );
    assert_eq!(lim[Quantity::HoistVelocity], f64::INFINITY);
}

/// No obstacle, constant hoist, every limit loose except the trolley velocity.
/// Every rest-to-rest motion has mean trolley speed d/T, so u*(T) ≥ d/(vmax T)
/// (u*(3 s) > 1 for d = 1.5 m, vmax = 0.5 m/s); a flat-top velocity profile with
/// smooth ramps comes close, so u*(3.5 s) < 1; u* falls with T; and the LP's usage is
/// what the time-domain flatness maps give for its coefficients on its grid.
#[test]
fn velocity_only_lp_is_sane() {
    let mut s = Scenario::paper();
    s.limits.trolley_acceleration = 1e3;
    s.limits.hook_swing_deg = 80.0;
    s.limits.payload_swing_deg = 80.0;
    s.limits.hook_swing_rate_deg = 1e6;
    s.limits.payload_swing_rate_deg = 1e6;
    let basis = BSplineBasis::uniform(9, 40).unwrap();
    let taus: Vec<f64> = (0..=160).map(|i| i as f64 / 160.0).collect();
    let y2 = HoistProfile::constant(2.6);
    let c = &s.crane;
    let limits = LimitSet::from_scenario(&s);
    let setup = LpSetup::new(
        basis,
        &taus,
        &[],
        &y2,
        0.0,
        1.5,
        Vec::new(),
        |_| (None, None),
        MapConstants {
            hook_ratio: c.hook_mass * c.sling_length / (c.hook_mass + c.payload_mass),
            sling_length: c.sling_length,
            gravity: c.gravity,
        },
        limits,
    );
    assert_eq!(setup.free_count(), 24);
    let params = crate::dynamics::Params::from(&s.crane);
    let mut usages = Vec::new();
    for &t in &[3.0, 3.5, 5.0] {
        let sol = match setup.solve(t, None).unwrap().0 {
            LpOutcome::Solved(sol) => sol,
            o => panic!("{o:?}"),
        };
        let bound = 1.5 / (0.5 * t);
        assert!(
            sol.usage >= bound * (1.0 - 1e-9),
            "T={t}: {} < {bound}",
            sol.usage
        );
        assert!(sol.usage <= 1.4 * bound, "T={t}: {} vs {bound}", sol.usage);
        // Independent path: full time-domain maps at the LP grid points.
        let curve = sol.curve(setup.basis()).unwrap();
        let mut peak: f64 = 0.0;
        for &tau in &taus {
            let x: Jet<8> = curve.jet(tau);
            let y: Jet<8> = y2.jet(tau);
            let st = crate::flatness::crane_state(&params, &x.rescale_time(t), &y.rescale_time(t));
            use Quantity::*;
            let m = |q| limits.required(q);
            for v in [
                st.x[1].abs() / m(TrolleyVelocity),
                st.x[2].abs() / m(TrolleyAcceleration),
                st.theta1[0].abs() / m(HookSwing),
                st.theta1[1].abs() / m(HookSwingRate),
                st.theta2[0].abs() / m(PayloadSwing),
                st.theta2[1].abs() / m(PayloadSwingRate),
            ] {
                peak = peak.max(v);
            }
        }
        assert!(
            (peak - sol.usage).abs() <= 1e-7 * sol.usage,
            "T={t}: {peak} vs {}",
            sol.usage
        );
        // Rest conditions (33): x2 from 0 to 1.5 with derivatives 1…7 zero.
        let (a, b): (Jet<8>, Jet<8>) = (curve.jet(0.0), curve.jet(1.0));
        assert!(a.0[0].abs() < 1e-12 && (b.0[0] - 1.5).abs() < 1e-12);
        let (da, db) = (a.derivatives(), b.derivatives());
        for k in 1..8 {
            // Zero up to the cancellation of terms of size p!/(p−k)! · spansᵏ.
            let scale: f64 = (0..k).map(|j| (9 - j) as f64).product::<f64>() * 31f64.powi(k as i32);
            assert!(
                da[k].abs() < 1e-12 * scale && db[k].abs() < 1e-12 * scale,
                "k={k}: {} {}",
                da[k],
                db[k]
            );
        }
        usages.push(sol.usage);
    }
    assert!(usages[0] > 1.0, "u*(3) = {}", usages[0]);
    assert!(usages[1] < 1.0, "u*(3.5) = {}", usages[1]);
    assert!(usages[2] < usages[1] && usages[1] < usages[0]);
}
