//! Physics of the simulator: conservation laws of the unforced crane and RK4's order.

use dpcrane_core::dynamics::{energy, horizontal_momentum, Params};
use dpcrane_core::simulate::integrate_free;

fn params() -> Params {
    Params {
        model: dpcrane_core::scenario::CraneModel::Double,
        m: 20.0,
        m1: 5.0,
        m2: 1.0,
        l2: 0.4,
        g: 9.8,
    }
}

/// A swinging start: hook and payload displaced, trolley moving.
fn swinging() -> [f64; 8] {
    [0.0, 2.2, 0.08, -0.05, 0.1, 0.0, 0.0, 0.2]
}

#[test]
fn energy_and_horizontal_momentum_are_conserved_without_forces() {
    let p = params();
    let z0 = swinging();
    let q0 = [z0[0], z0[1], z0[2], z0[3]];
    let qd0 = [z0[4], z0[5], z0[6], z0[7]];
    let e0 = energy(&p, &q0, &qd0);
    let p0 = horizontal_momentum(&p, &q0, &qd0);
    let mut worst_e = 0.0f64;
    let mut worst_p = 0.0f64;
    let mut scale = 0.0f64;
    // With fl = 0 the rope pays out freely: the energy moves between kinetic and potential
    // parts of growing size; the drift is measured relative to their magnitude.
    integrate_free(&p, z0, 1e-3, 10_000, |z| {
        let q = [z[0], z[1], z[2], z[3]];
        let qd = [z[4], z[5], z[6], z[7]];
        let e = energy(&p, &q, &qd);
        let pos = dpcrane_core::dynamics::positions(&p, &q);
        let pot = p.g * (p.m1 * pos[1] + p.m2 * pos[3]);
        scale = scale.max(pot.abs());
        worst_e = worst_e.max((e - e0).abs());
        worst_p = worst_p.max((horizontal_momentum(&p, &q, &qd) - p0).abs());
    })
    .unwrap();
    let rel = worst_e / scale;
    println!("energy drift {worst_e:.3e} J, relative {rel:.3e}; momentum drift {worst_p:.3e}");
    assert!(rel < 1e-6, "relative energy drift {rel}");
    assert!(
        worst_p < 1e-9 * (1.0 + p0.abs()),
        "momentum drift {worst_p}"
    );
}

#[test]
fn rk4_is_fourth_order() {
    let p = params();
    let z0 = swinging();
    let t_end = 2.0;
    let run = |dt: f64| integrate_free(&p, z0, dt, (t_end / dt).round() as usize, |_| {}).unwrap();
    let reference = run(1e-4);
    let err = |dt: f64| {
        let z = run(dt);
        z.iter()
            .zip(reference.iter())
            .map(|(a, b)| (a - b).abs())
            .fold(0.0, f64::max)
    };
    let e1 = err(0.02);
    let e2 = err(0.01);
    let e3 = err(0.005);
    let r1 = e1 / e2;
    let r2 = e2 / e3;
    println!("errors {e1:.3e} {e2:.3e} {e3:.3e}, ratios {r1:.2} {r2:.2}");
    assert!((12.0..20.0).contains(&r1), "ratio {r1}");
    assert!((12.0..20.0).contains(&r2), "ratio {r2}");
}
