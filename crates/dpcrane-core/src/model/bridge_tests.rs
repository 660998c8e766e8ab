//! Tests of the 3D bridge crane ([`super`]): the planar models on the x axis and on the z
//! axis, a planar motion rotated into any horizontal direction, the Euler–Lagrange
//! equations by finite differences of L, the kinematics by finite differences of the
//! positions, M symmetric positive definite, energy conservation under RK4, and the
//! integrator against the planar one.

use super::*;
use crate::model::{double, single, Loads};
use crate::random::Stream;
use crate::scenario::CraneModel;

/// The seed of the random states (one stream per test).
const SEED: u64 = 0x3db4_1d9e;

/// Max-norm relative error of `a` against `b` (the planar tests' measure).
fn rel_err(a: &[f64], b: &[f64]) -> f64 {
    let num = a
        .iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    let den = b.iter().map(|y| y.abs()).fold(0.0, f64::max);
    num / den
}

/// The paper's crane (m = 20, m1 = 5, m2 = 1, l2 = 0.4, g = 9.8) on a 50 kg bridge.
fn paper() -> BridgeParams {
    BridgeParams {
        trolley_mass: 20.0,
        bridge_mass: 50.0,
        m1: 5.0,
        m2: 1.0,
        l2: 0.4,
        g: 9.8,
    }
}

fn random_params(rng: &mut Stream) -> BridgeParams {
    BridgeParams {
        trolley_mass: rng.uniform_in(1.0, 50.0),
        bridge_mass: rng.uniform_in(0.0, 200.0),
        m1: rng.uniform_in(0.5, 20.0),
        m2: rng.uniform_in(0.1, 20.0),
        l2: rng.uniform_in(0.1, 1.0),
        g: rng.uniform_in(9.7, 9.9),
    }
}

fn planar(p: &BridgeParams, m: f64) -> (Params, Params) {
    (
        Params::double(m, p.m1, p.m2, p.l2, p.g),
        Params::single(m, p.m2, p.g),
    )
}

/// A random planar state (x, l1, θ1, θ2) and its rates, the angles within ±`r` rad.
fn planar_state(rng: &mut Stream, r: f64) -> ([f64; 4], [f64; 4]) {
    let q = [
        rng.uniform_in(-1.0, 3.0),
        rng.uniform_in(0.2, 5.0),
        rng.uniform_in(-r, r),
        rng.uniform_in(-r, r),
    ];
    let qd: [f64; 4] = std::array::from_fn(|_| rng.uniform_in(-1.0, 1.0));
    (q, qd)
}

#[test]
fn motion_along_x_is_the_planar_model() {
    // b = ḃ = ż = fz = 0: q̈ of the 3D models on (x, l1, a1, a2) is the planar q̈ of
    // eqs (1)–(4) (and of the single pendulum) with m = m_t, at random parameters,
    // states and forces; the out-of-plane accelerations are exactly zero.
    let mut rng = Stream::new(SEED, 0);
    let (mut worst_d, mut worst_s) = (0.0f64, 0.0f64);
    for i in 0..20_000 {
        let p = random_params(&mut rng);
        let (pd, ps) = planar(&p, p.trolley_mass);
        let (q, qd) = planar_state(&mut rng, [0.05, 0.2, 0.6][i % 3]);
        let (fx, fl) = (rng.uniform_in(-20.0, 20.0), rng.uniform_in(-400.0, 0.0));
        let z = rng.uniform_in(-2.0, 2.0);
        let d3 = Bridge::double(p);
        let q3 = [q[0], z, q[1], q[2], 0.0, q[3], 0.0];
        let qd3 = [qd[0], 0.0, qd[1], qd[2], 0.0, qd[3], 0.0];
        let a3 = d3.accelerations(&q3, &qd3, [fx, 0.0, fl]).unwrap();
        let a = double::accelerations(&pd, &q, &qd, fx, fl).unwrap();
        worst_d = worst_d.max(rel_err(&[a3[0], a3[2], a3[3], a3[5]], &a));
        assert_eq!([a3[1], a3[4], a3[6]], [0.0; 3], "out of plane at {q3:?}");
        let s3 = Bridge::single(p);
        let q3 = [q[0], z, q[1], q[2], 0.0];
        let qd3 = [qd[0], 0.0, qd[1], qd[2], 0.0];
        let a3 = s3.accelerations(&q3, &qd3, [fx, 0.0, fl]).unwrap();
        let (qs, qds) = ([q[0], q[1], q[2]], [qd[0], qd[1], qd[2]]);
        let a = single::accelerations(&ps, &qs, &qds, fx, fl, &Loads::default()).unwrap();
        worst_s = worst_s.max(rel_err(&[a3[0], a3[2], a3[3]], &a));
        assert_eq!([a3[1], a3[4]], [0.0; 2], "out of plane at {q3:?}");
    }
    println!("x axis: worst relative error of q̈ against the planar models: double {worst_d:.2e}, single {worst_s:.2e}");
    assert!(worst_d < 1e-12, "double {worst_d}");
    assert!(worst_s < 1e-12, "single {worst_s}");
}

#[test]
fn motion_along_z_is_the_planar_model_with_the_bridge_mass() {
    // a = ȧ = ẋ = fx = 0: the motion is planar in the z–y plane with the angles b, and
    // its q̈ on (z, l1, b1, b2) is the planar model's with m = m_t + m_b (the bridge drive
    // moves both).
    let mut rng = Stream::new(SEED, 1);
    let (mut worst_d, mut worst_s) = (0.0f64, 0.0f64);
    for i in 0..20_000 {
        let p = random_params(&mut rng);
        let (pd, ps) = planar(&p, p.trolley_mass + p.bridge_mass);
        let (q, qd) = planar_state(&mut rng, [0.05, 0.2, 0.6][i % 3]);
        let (fz, fl) = (rng.uniform_in(-20.0, 20.0), rng.uniform_in(-400.0, 0.0));
        let x = rng.uniform_in(-2.0, 2.0);
        let d3 = Bridge::double(p);
        let q3 = [x, q[0], q[1], 0.0, q[2], 0.0, q[3]];
        let qd3 = [0.0, qd[0], qd[1], 0.0, qd[2], 0.0, qd[3]];
        let a3 = d3.accelerations(&q3, &qd3, [0.0, fz, fl]).unwrap();
        let a = double::accelerations(&pd, &q, &qd, fz, fl).unwrap();
        worst_d = worst_d.max(rel_err(&[a3[1], a3[2], a3[4], a3[6]], &a));
        assert_eq!([a3[0], a3[3], a3[5]], [0.0; 3], "out of plane at {q3:?}");
        let s3 = Bridge::single(p);
        let q3 = [x, q[0], q[1], 0.0, q[2]];
        let qd3 = [0.0, qd[0], qd[1], 0.0, qd[2]];
        let a3 = s3.accelerations(&q3, &qd3, [0.0, fz, fl]).unwrap();
        let (qs, qds) = ([q[0], q[1], q[2]], [qd[0], qd[1], qd[2]]);
        let a = single::accelerations(&ps, &qs, &qds, fz, fl, &Loads::default()).unwrap();
        worst_s = worst_s.max(rel_err(&[a3[1], a3[2], a3[4]], &a));
        assert_eq!([a3[0], a3[3]], [0.0; 2], "out of plane at {q3:?}");
    }
    println!("z axis: worst relative error of q̈ against the planar models: double {worst_d:.2e}, single {worst_s:.2e}");
    assert!(worst_d < 1e-12, "double {worst_d}");
    assert!(worst_s < 1e-12, "single {worst_s}");
}

/// The chart's (a, b, ȧ, ḃ) of a planar angle θ (rate θ̇) swung in the vertical plane of
/// the horizontal direction (cos ψ, 0, sin ψ): u = (sin θ cos ψ, cos θ, sin θ sin ψ),
/// ȧ = u̇ · u_a / cos² b and ḃ = u̇ · u_b (the tangents are orthogonal).
fn rotated_angle(th: f64, w: f64, psi: f64) -> [f64; 4] {
    let (st, ct) = th.sin_cos();
    let (sp, cp) = psi.sin_cos();
    let (a, b) = angles_of([st * cp, ct, st * sp]);
    let lk = link(a, b, 0.0, 0.0);
    let ud = [w * ct * cp, -w * st, w * ct * sp];
    let cb = b.cos();
    [a, b, dot(&ud, &lk.ua) / (cb * cb), dot(&ud, &lk.ub)]
}

#[test]
fn a_planar_motion_rotated_about_the_vertical_is_the_same_motion() {
    // Without a bridge mass the crane is symmetric about the vertical: a planar state and
    // forces turned into the direction ψ give the same motion turned by ψ (trolley,
    // hook and payload accelerations, hoist), though both angles a and b of each link
    // change with ψ: a test of the chart away from the axes.
    let mut rng = Stream::new(SEED, 2);
    let mut worst = 0.0f64;
    for _ in 0..5000 {
        let p = BridgeParams {
            bridge_mass: 0.0,
            ..random_params(&mut rng)
        };
        let d3 = Bridge::double(p);
        let psi = rng.uniform_in(0.0, std::f64::consts::TAU);
        let (sp, cp) = psi.sin_cos();
        let (x, l1) = (rng.uniform_in(-1.0, 3.0), rng.uniform_in(0.2, 5.0));
        let th = [rng.uniform_in(-0.6, 0.6), rng.uniform_in(-0.6, 0.6)];
        let w = [rng.uniform_in(-0.5, 0.5), rng.uniform_in(-0.5, 0.5)];
        let (xd, l1d) = (rng.uniform_in(-1.0, 1.0), rng.uniform_in(-1.0, 1.0));
        let (f, fl) = (rng.uniform_in(-20.0, 20.0), rng.uniform_in(-400.0, 0.0));
        // The planar motion on the x axis (ψ = 0), then turned.
        let q0 = [x, 0.0, l1, th[0], 0.0, th[1], 0.0];
        let qd0 = [xd, 0.0, l1d, w[0], 0.0, w[1], 0.0];
        let a0 = d3.accelerations(&q0, &qd0, [f, 0.0, fl]).unwrap();
        let p0 = d3.point_accelerations(&q0, &qd0, &a0);
        let (r1, r2) = (
            rotated_angle(th[0], w[0], psi),
            rotated_angle(th[1], w[1], psi),
        );
        let q = [x * cp, x * sp, l1, r1[0], r1[1], r2[0], r2[1]];
        let qd = [xd * cp, xd * sp, l1d, r1[2], r1[3], r2[2], r2[3]];
        let a = d3.accelerations(&q, &qd, [f * cp, f * sp, fl]).unwrap();
        let pa = d3.point_accelerations(&q, &qd, &a);
        let turn = |v: [f64; 3]| [v[0] * cp - v[2] * sp, v[1], v[0] * sp + v[2] * cp];
        let (h, y) = (turn(p0[0]), turn(p0[1]));
        let got = [
            a[0], a[1], a[2], pa[0][0], pa[0][1], pa[0][2], pa[1][0], pa[1][1], pa[1][2],
        ];
        let want = [
            a0[0] * cp,
            a0[0] * sp,
            a0[2],
            h[0],
            h[1],
            h[2],
            y[0],
            y[1],
            y[2],
        ];
        worst = worst.max(rel_err(&got, &want));
        // The swing from the vertical does not depend on the direction.
        for k in 0..2 {
            assert!((d3.swing(&q, k) - th[k].abs()).abs() < 1e-14);
        }
    }
    println!("rotated planar motion: worst relative error {worst:.2e}");
    assert!(worst < 1e-11, "rotation {worst}");
}

/// A smooth test motion through all seven coordinates (b up to ±0.5 rad), with its first
/// and second derivatives.
fn motion(t: f64) -> ([f64; 7], [f64; 7], [f64; 7]) {
    let amp = [0.3, -0.2, 0.4, 0.3, 0.5, -0.25, 0.35];
    let w = [0.9, 1.3, 0.7, 2.1, 1.7, 3.1, 2.5];
    let off = [0.1, 0.0, 2.0, 0.0, 0.05, 0.0, -0.05];
    let q = std::array::from_fn(|i| off[i] + amp[i] * (w[i] * t).sin());
    let qd = std::array::from_fn(|i| amp[i] * w[i] * (w[i] * t).cos());
    let qdd = std::array::from_fn(|i| -amp[i] * w[i] * w[i] * (w[i] * t).sin());
    (q, qd, qdd)
}

/// d/dt ∂L/∂q̇ − ∂L/∂q by central differences of L = T − V along a motion of `model`
/// (N ≤ 7: the first N coordinates of [`motion`]). T is quadratic in q̇, so ∂L/∂q̇ by a
/// central difference of any step is exact up to rounding (step 1).
fn euler_lagrange<const N: usize>(model: &Bridge<N>, t0: f64) -> [f64; N] {
    let at = |t: f64| {
        let (q, qd, _) = motion(t);
        let q: [f64; N] = std::array::from_fn(|i| q[i]);
        let qd: [f64; N] = std::array::from_fn(|i| qd[i]);
        (q, qd)
    };
    let lag = |q: &[f64; N], qd: &[f64; N]| model.kinetic_energy(q, qd) - model.potential_energy(q);
    let dl_dqd = |t: f64, i: usize| {
        let (q, mut qd) = at(t);
        qd[i] += 1.0;
        let a = lag(&q, &qd);
        qd[i] -= 2.0;
        (a - lag(&q, &qd)) / 2.0
    };
    let (q, qd) = at(t0);
    let (ht, hq) = (1e-4, 1e-5);
    std::array::from_fn(|i| {
        let ddt = (dl_dqd(t0 + ht, i) - dl_dqd(t0 - ht, i)) / (2.0 * ht);
        let (mut a, mut b) = (q, q);
        a[i] += hq;
        b[i] -= hq;
        ddt - (lag(&a, &qd) - lag(&b, &qd)) / (2.0 * hq)
    })
}

#[test]
fn equations_are_the_euler_lagrange_equations_by_finite_differences() {
    // τ = M q̈ + h along a 3D motion against d/dt ∂L/∂q̇ − ∂L/∂q from differences of the
    // Lagrangian alone (the energies: no M, no h, no c), both models.
    let d3 = Bridge::double(paper());
    let s3 = Bridge::single(paper());
    let mut worst = 0.0f64;
    for k in 0..20 {
        let t0 = 0.37 * k as f64;
        let (q, qd, qdd) = motion(t0);
        let tau = d3.generalized_forces(&q, &qd, &qdd);
        let el = euler_lagrange(&d3, t0);
        let scale = tau.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        for i in 0..7 {
            worst = worst.max((el[i] - tau[i]).abs() / scale);
        }
        let (q5, qd5, qdd5) = (
            std::array::from_fn(|i| q[i]),
            std::array::from_fn(|i| qd[i]),
            std::array::from_fn(|i| qdd[i]),
        );
        let tau = s3.generalized_forces(&q5, &qd5, &qdd5);
        let el = euler_lagrange(&s3, t0);
        let scale = tau.iter().fold(1.0f64, |m, v| m.max(v.abs()));
        for i in 0..5 {
            worst = worst.max((el[i] - tau[i]).abs() / scale);
        }
    }
    println!("Euler–Lagrange residual by finite differences: {worst:.2e} of the largest force");
    assert!(worst < 1e-7, "Euler–Lagrange {worst}");
}

#[test]
fn kinematics_are_the_derivatives_of_the_positions() {
    // ṗ = J q̇ and p̈ = J q̈ + c against central differences of the positions along the
    // motion (second differences for p̈).
    let d3 = Bridge::double(paper());
    let h = 1e-4;
    let mut worst = (0.0f64, 0.0f64);
    for k in 0..20 {
        let t0 = 0.41 * k as f64;
        let (q, qd, qdd) = motion(t0);
        let p = |t: f64| d3.positions(&motion(t).0);
        let (pp, p0, pm) = (p(t0 + h), p(t0), p(t0 - h));
        let v = d3.velocities(&q, &qd);
        let a = d3.point_accelerations(&q, &qd, &qdd);
        for j in 0..2 {
            for d in 0..3 {
                worst.0 = worst
                    .0
                    .max((v[j][d] - (pp[j][d] - pm[j][d]) / (2.0 * h)).abs());
                let fd = (pp[j][d] - 2.0 * p0[j][d] + pm[j][d]) / (h * h);
                worst.1 = worst.1.max((a[j][d] - fd).abs());
            }
        }
    }
    println!(
        "kinematics against differences: velocity {:.2e} m/s, acceleration {:.2e} m/s²",
        worst.0, worst.1
    );
    assert!(worst.0 < 1e-7 && worst.1 < 1e-5, "{worst:?}");
}

#[test]
fn mass_matrix_is_symmetric_positive_definite_and_the_hessian_of_t() {
    // At random states with large swings (|a|, |b| ≤ 1.2 rad): M symmetric, Cholesky
    // succeeds, M = ∂²T/∂q̇² (T is quadratic in q̇: the second difference with step 1 is
    // exact up to rounding), and h(q, 0) = ∂V/∂q (the gravity rows) by differences.
    let mut rng = Stream::new(SEED, 3);
    let (mut worst_m, mut worst_g) = (0.0f64, 0.0f64);
    for _ in 0..2000 {
        let d3 = Bridge::double(random_params(&mut rng));
        let mut q: [f64; 7] = std::array::from_fn(|_| rng.uniform_in(-1.2, 1.2));
        q[2] = rng.uniform_in(0.2, 5.0);
        let qd: [f64; 7] = std::array::from_fn(|_| rng.uniform_in(-1.0, 1.0));
        let (m, _) = d3.mass_matrix_and_bias(&q, &qd);
        let scale = m.iter().flatten().fold(0.0f64, |a, v| a.max(v.abs()));
        for i in 0..7 {
            for j in 0..7 {
                assert_eq!(m[i][j], m[j][i]);
                let t = |si: f64, sj: f64| {
                    let mut v = [0.0; 7];
                    v[i] += si;
                    v[j] += sj;
                    d3.kinetic_energy(&q, &v)
                };
                let hess = (t(1.0, 1.0) - t(1.0, -1.0) - t(-1.0, 1.0) + t(-1.0, -1.0)) / 4.0;
                worst_m = worst_m.max((hess - m[i][j]).abs() / scale);
            }
        }
        assert!(cholesky_solve(&m, &[1.0; 7]).is_some(), "M not PD at {q:?}");
        let (_, h0) = d3.mass_matrix_and_bias(&q, &[0.0; 7]);
        let hq = 1e-6;
        for i in 0..7 {
            let (mut a, mut b) = (q, q);
            a[i] += hq;
            b[i] -= hq;
            let dv = (d3.potential_energy(&a) - d3.potential_energy(&b)) / (2.0 * hq);
            let gs = d3.params().g * (d3.params().m1 + d3.params().m2) * q[2];
            worst_g = worst_g.max((dv - h0[i]).abs() / gs);
        }
    }
    println!(
        "M against the Hessian of T: {worst_m:.2e}; gravity rows against ∂V/∂q: {worst_g:.2e}"
    );
    assert!(worst_m < 1e-13, "Hessian {worst_m}");
    assert!(worst_g < 1e-8, "gravity {worst_g}");
}

#[test]
fn forces_invert_accelerations_and_bad_states_give_none() {
    let d3 = Bridge::double(paper());
    let (q, qd, _) = motion(0.8);
    let u = [3.0, -2.0, -55.0];
    let a = d3.accelerations(&q, &qd, u).unwrap();
    let tau = d3.generalized_forces(&q, &qd, &a);
    let want = [u[0], u[1], u[2], 0.0, 0.0, 0.0, 0.0];
    assert!(rel_err(&tau, &want) < 1e-13, "{tau:?}");
    for l1 in [0.0, -0.5, f64::NAN] {
        let mut bad = q;
        bad[2] = l1;
        assert!(d3.accelerations(&bad, &qd, u).is_none());
    }
    let mut bad = q;
    bad[4] = f64::NAN;
    assert!(d3.accelerations(&bad, &qd, u).is_none());
    assert!(d3
        .accelerations(&q, &qd, [f64::INFINITY, 0.0, -55.0])
        .is_none());
    // The chart: the swing from the vertical and the angles of a direction.
    for (a, b) in [(0.3, -0.2), (-0.7, 0.9), (0.0, 0.4), (0.25, 0.0)] {
        let lk = link(a, b, 0.0, 0.0);
        let (ga, gb) = angles_of(lk.u);
        assert!((ga - a).abs() < 1e-15 && (gb - b).abs() < 1e-15);
        let phi = swing_from_vertical(a, b);
        assert!((phi.cos() - a.cos() * b.cos()).abs() < 1e-15);
    }
    assert_eq!(swing_from_vertical(0.0, 0.0), 0.0);
    assert!((swing_from_vertical(1e-9, -1e-9) - 2f64.sqrt() * 1e-9).abs() < 1e-24);
}

/// The relative energy drift max |H(t) − H(0)| / |H(0)| and the drift relative to the
/// swing energy H(0) − H_rest over 20 s of RK4 at step `dt` from a swinging 3D state, with
/// fx = fz = 0 and the hoist either free (fl = 0) or held at the constant static force
/// fl = −(m1 + m2) g (H = E − fl l1, a constant force is conservative).
fn drift<const N: usize>(
    model: &Bridge<N>,
    q0: [f64; N],
    qd0: [f64; N],
    dt: f64,
    held: bool,
) -> (f64, f64) {
    let p = model.params();
    let hook = if N == 7 { p.m1 } else { 0.0 };
    let fl = if held { -(hook + p.m2) * p.g } else { 0.0 };
    let steps = (20.0 / dt).round() as usize;
    let run = simulate_bridge(model, q0, qd0, dt, steps, |_, _, _| [0.0, 0.0, fl]).unwrap();
    let ham = |s: &BridgeSample<N>| model.energy(&s.q, &s.qd) - fl * s.q[2];
    let h0 = ham(&run[0]);
    let mut rest = q0;
    for v in rest.iter_mut().skip(3) {
        *v = 0.0;
    }
    let swing = h0 - (model.energy(&rest, &[0.0; N]) - fl * q0[2]);
    let worst = run.iter().map(|s| (ham(s) - h0).abs()).fold(0.0, f64::max);
    (worst / h0.abs(), worst / swing)
}

#[test]
fn energy_is_conserved_over_20_s() {
    // A swing of 11°–15° from the vertical in every link, in a direction off both axes,
    // with the trolley and the bridge moving. The step 1 ms: RK4's energy error is
    // O(dt⁴); the fastest mode (the payload on the sling, ≈ √(g (m1 + m2) / (m1 l2)) =
    // 5.4 rad/s) is resolved with ω dt = 0.005. With the hoist held the doubled step's
    // drift is ≥ 8× larger (the drift is the scheme's truncation, not rounding); with the
    // hoist free the load falls (l1 ≈ 2000 m after 20 s), T and V grow to ≈ 1e5 J, and
    // what is left is rounding. Both are well inside 1e-9.
    let d3 = Bridge::double(paper());
    let s3 = Bridge::single(paper());
    let q0 = [0.0, 0.0, 2.0, 0.2, -0.15, 0.25, 0.1];
    let qd0 = [0.3, -0.2, 0.1, 0.1, 0.2, -0.3, 0.25];
    let q5 = [0.0, 0.0, 2.0, 0.2, -0.15];
    let qd5 = [0.3, -0.2, 0.1, 0.1, 0.2];
    for held in [true, false] {
        let (d1, d1s) = drift(&d3, q0, qd0, 1e-3, held);
        let (d2, _) = drift(&d3, q0, qd0, 2e-3, held);
        let (s1, s1s) = drift(&s3, q5, qd5, 1e-3, held);
        println!(
            "energy drift over 20 s (hoist {}): double {d1:.2e} relative ({d1s:.2e} of the swing energy), \
             at 2 ms {d2:.2e}; single {s1:.2e} ({s1s:.2e})",
            if held { "held" } else { "free" }
        );
        assert!(d1 <= 1e-9 && s1 <= 1e-9, "{d1} {s1}");
        if held {
            assert!(d2 >= 8.0 * d1, "dt⁴: {d2} vs {d1}");
        }
    }
}

/// Classic RK4 on the planar double pendulum (eqs 1–4, closed form) with fx = 0 and the
/// constant hoist force `fl`: the planar reference for [`simulate_bridge`].
fn planar_rk4(p: &Params, z0: [f64; 8], dt: f64, steps: usize, fl: f64) -> [f64; 8] {
    let f = |z: &[f64; 8]| {
        let a = double::accelerations(
            p,
            &[z[0], z[1], z[2], z[3]],
            &[z[4], z[5], z[6], z[7]],
            0.0,
            fl,
        )
        .unwrap();
        [z[4], z[5], z[6], z[7], a[0], a[1], a[2], a[3]]
    };
    let axpy = |z: &[f64; 8], h: f64, k: &[f64; 8]| -> [f64; 8] {
        std::array::from_fn(|i| h.mul_add(k[i], z[i]))
    };
    let mut z = z0;
    for _ in 0..steps {
        let k1 = f(&z);
        let k2 = f(&axpy(&z, 0.5 * dt, &k1));
        let k3 = f(&axpy(&z, 0.5 * dt, &k2));
        let k4 = f(&axpy(&z, dt, &k3));
        z = std::array::from_fn(|i| {
            (dt / 6.0).mul_add(k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i], z[i])
        });
    }
    z
}

#[test]
fn the_integrator_along_x_is_the_planar_one() {
    // The crane swinging in the x–y plane: simulate_bridge against RK4 on the planar
    // model at the same step, over 20 s with the hoist held at the static force (a live
    // swing), and over 10 s fully unforced (the load falls: l1 ≈ 490 m at the end, a
    // weaker test of the swing). The planar RK4 is local: the model layer does not import
    // the simulator (no import cycle).
    let p = paper();
    let pd = Params::double(p.trolley_mass, p.m1, p.m2, p.l2, p.g);
    let d3 = Bridge::double(p);
    let z0 = [0.0, 2.0, 0.1, -0.15, 0.2, 0.05, 0.1, -0.2];
    let q0 = [z0[0], 0.0, z0[1], z0[2], 0.0, z0[3], 0.0];
    let qd0 = [z0[4], 0.0, z0[5], z0[6], 0.0, z0[7], 0.0];
    let dt = 1e-3;
    let fl = -(p.m1 + p.m2) * p.g;
    for (held, steps) in [(true, 20_000), (false, 10_000)] {
        let planar = if held {
            planar_rk4(&pd, z0, dt, steps, fl)
        } else {
            planar_rk4(&pd, z0, dt, steps, 0.0)
        };
        let u = [0.0, 0.0, if held { fl } else { 0.0 }];
        let run = simulate_bridge(&d3, q0, qd0, dt, steps, |_, _, _| u).unwrap();
        let s = run.last().unwrap();
        // The drives' block (x, l1 and rates) and the swing block (angles and rates),
        // each on its own scale.
        let drives = [s.q[0], s.q[2], s.qd[0], s.qd[2]];
        let swing = [s.q[3], s.q[5], s.qd[3], s.qd[5]];
        let e_drives = rel_err(&drives, &[planar[0], planar[1], planar[4], planar[5]]);
        let e_swing = rel_err(&swing, &[planar[2], planar[3], planar[6], planar[7]]);
        println!(
            "{} s along x against the planar integrator (hoist {}): drives {e_drives:.2e}, swing {e_swing:.2e} relative",
            steps / 1000,
            if held { "held" } else { "free" }
        );
        assert!(e_drives < 1e-12 && e_swing < 1e-12, "{e_drives} {e_swing}");
        assert_eq!(
            [s.q[1], s.q[4], s.q[6], s.qd[1], s.qd[4], s.qd[6]],
            [0.0; 6]
        );
    }
    assert_eq!(pd.model, CraneModel::Double);
}
