//! Nonlinear double-pendulum crane dynamics, eqs (1)–(4) of the paper.
//!
//! Generalized coordinates q = (x, l1, θ1, θ2), y downward, M = m + m1 + m2, m12 = m1 + m2,
//! δ = θ1 − θ2. The four equations are linear in q̈ and read M(q) q̈ = f(q, q̇, fx, fl):
//!
//! ```text
//! ⎡ M            m12 sθ1      m12 l1 cθ1     m2 l2 cθ2    ⎤ ⎡ẍ ⎤   ⎡ fx − m12(2 l̇1 θ̇1 cθ1 − l1 θ̇1² sθ1) + m2 l2 θ̇2² sθ2 ⎤
//! ⎢ m12 sθ1      m12          0              m2 l2 sδ     ⎥ ⎢l̈1⎥ = ⎢ fl + m12 l1 θ̇1² + m2 l2 θ̇2² cδ + m12 g cθ1         ⎥
//! ⎢ m12 l1 cθ1   0            m12 l1²        m2 l2 l1 cδ  ⎥ ⎢θ̈1⎥   ⎢ −2 m12 l1 l̇1 θ̇1 − m2 l2 l1 θ̇2² sδ − m12 g l1 sθ1     ⎥
//! ⎣ m2 l2 cθ2    m2 l2 sδ     m2 l2 l1 cδ    m2 l2²       ⎦ ⎣θ̈2⎦   ⎣ m2 l2 (l1 θ̇1² sδ − 2 l̇1 θ̇1 cδ) − m2 l2 g sθ2         ⎦
//! ```
//!
//! Rows 1–4 are eqs (1)–(4); M(q) is the symmetric positive-definite Euler–Lagrange mass
//! matrix of the kinetic energy ½ m ẋ² + ½ m1 |ṗ_hook|² + ½ m2 |ṗ_payload|² with potential
//! −m1 g y1 − m2 g y2, which [`energy`] evaluates (conserved when fx = fl = 0).

use nalgebra::{Matrix2, Matrix4, Vector2, Vector4};

use crate::scenario::Crane;

/// Physical parameters (m, m1, m2, l2, g).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Params {
    /// Trolley mass m, kg.
    pub m: f64,
    /// Hook mass m1, kg.
    pub m1: f64,
    /// Payload mass m2, kg.
    pub m2: f64,
    /// Sling length l2, m.
    pub l2: f64,
    /// Gravity g, m/s².
    pub g: f64,
}

impl From<&Crane> for Params {
    fn from(c: &Crane) -> Self {
        Self {
            m: c.trolley_mass,
            m1: c.hook_mass,
            m2: c.payload_mass,
            l2: c.sling_length,
            g: c.gravity,
        }
    }
}

/// sin and cos; exact to rounding, with a short polynomial for the small swing angles of a
/// crane (|θ| ≤ 0.2 rad: the truncation error θ¹⁵/15! < 1e-23) and libm beyond.
#[inline(always)]
pub fn sin_cos(t: f64) -> (f64, f64) {
    if t.abs() <= 0.2 {
        let t2 = t * t;
        let s = t
            * (1.0
                + t2 * (-1.0 / 6.0
                    + t2 * (1.0 / 120.0
                        + t2 * (-1.0 / 5040.0
                            + t2 * (1.0 / 362880.0
                                + t2 * (-1.0 / 39916800.0 + t2 * (1.0 / 6227020800.0)))))));
        let c = 1.0
            + t2 * (-0.5
                + t2 * (1.0 / 24.0
                    + t2 * (-1.0 / 720.0
                        + t2 * (1.0 / 40320.0
                            + t2 * (-1.0 / 3628800.0
                                + t2 * (1.0 / 479001600.0 + t2 * (-1.0 / 87178291200.0)))))));
        (s, c)
    } else {
        t.sin_cos()
    }
}

/// Trigonometric terms shared by the equations.
#[derive(Clone, Copy)]
struct Trig {
    s1: f64,
    c1: f64,
    s2: f64,
    c2: f64,
    sd: f64,
    cd: f64,
}

#[inline(always)]
fn trig(th1: f64, th2: f64) -> Trig {
    let (s1, c1) = sin_cos(th1);
    let (s2, c2) = sin_cos(th2);
    // sin(θ1−θ2), cos(θ1−θ2) by the difference identities: no further trig calls.
    Trig {
        s1,
        c1,
        s2,
        c2,
        sd: s1 * c2 - c1 * s2,
        cd: c1 * c2 + s1 * s2,
    }
}

/// Mass matrix M(q) and the right-hand side without the forces (f(q, q̇, 0, 0)).
#[inline(always)]
pub fn mass_matrix_and_bias(
    p: &Params,
    q: &[f64; 4],
    qd: &[f64; 4],
) -> (Matrix4<f64>, Vector4<f64>) {
    let [_, l1, th1, th2] = *q;
    let [_, l1d, w1, w2] = *qd;
    let Trig {
        s1,
        c1,
        s2,
        c2,
        sd,
        cd,
    } = trig(th1, th2);
    let m12 = p.m1 + p.m2;
    let mt = p.m + m12;
    let ml = p.m2 * p.l2;
    #[rustfmt::skip]
    let mm = Matrix4::new(
        mt,           m12 * s1,  m12 * l1 * c1,  ml * c2,
        m12 * s1,     m12,       0.0,            ml * sd,
        m12 * l1 * c1, 0.0,      m12 * l1 * l1,  ml * l1 * cd,
        ml * c2,      ml * sd,   ml * l1 * cd,   ml * p.l2,
    );
    let b = Vector4::new(
        -m12 * (2.0 * l1d * w1 * c1 - l1 * w1 * w1 * s1) + ml * w2 * w2 * s2,
        m12 * l1 * w1 * w1 + ml * w2 * w2 * cd + m12 * p.g * c1,
        -2.0 * m12 * l1 * l1d * w1 - ml * l1 * w2 * w2 * sd - m12 * p.g * l1 * s1,
        ml * (l1 * w1 * w1 * sd - 2.0 * l1d * w1 * cd) - ml * p.g * s2,
    );
    (mm, b)
}

/// q̈ from M(q) q̈ = f(q, q̇, fx, fl), solved with nalgebra's closed-form 4×4 inverse
/// (M is symmetric positive definite while l1 > 0). `None` if M is not.
#[inline(always)]
pub fn accelerations(
    p: &Params,
    q: &[f64; 4],
    qd: &[f64; 4],
    fx: f64,
    fl: f64,
) -> Option<[f64; 4]> {
    let (mm, mut b) = mass_matrix_and_bias(p, q, qd);
    b[0] += fx;
    b[1] += fl;
    if q[1].is_nan() || q[1] <= 0.0 {
        return None;
    }
    // M is SPD while l1 > 0. nalgebra's closed-form 4×4 inverse (cofactors, one division)
    // has a much shorter dependency chain than a factorization, which is what bounds a
    // sequential RK4 stage; a singular M shows up as None or a non-finite solution.
    let inv = mm.try_inverse()?;
    let x = inv * b;
    let a = [x[0], x[1], x[2], x[3]];
    a.iter().all(|v| v.is_finite()).then_some(a)
}

/// θ̈1, θ̈2 from eqs (3)–(4) when ẍ and l̈1 are prescribed (kinematic trolley and hoist).
#[inline(always)]
pub fn swing_accelerations(
    p: &Params,
    q: &[f64; 4],
    qd: &[f64; 4],
    xdd: f64,
    l1dd: f64,
) -> Option<[f64; 2]> {
    let (mm, b) = mass_matrix_and_bias(p, q, qd);
    let a = Matrix2::new(mm[(2, 2)], mm[(2, 3)], mm[(3, 2)], mm[(3, 3)]);
    let r = Vector2::new(
        b[2] - mm[(2, 0)] * xdd - mm[(2, 1)] * l1dd,
        b[3] - mm[(3, 0)] * xdd - mm[(3, 1)] * l1dd,
    );
    let ch = a.cholesky()?;
    let s = ch.solve(&r);
    Some([s[0], s[1]])
}

/// (fx, fl) of eqs (1)–(2) that produce q̈ at (q, q̇): the inverse dynamics of the
/// actuated rows.
#[inline(always)]
pub fn actuator_forces(p: &Params, q: &[f64; 4], qd: &[f64; 4], qdd: &[f64; 4]) -> (f64, f64) {
    let (mm, b) = mass_matrix_and_bias(p, q, qd);
    let a = Vector4::new(qdd[0], qdd[1], qdd[2], qdd[3]);
    let lhs = mm * a;
    (lhs[0] - b[0], lhs[1] - b[1])
}

/// Residuals of eqs (3)–(4) (should vanish along a motion of the free swing).
pub fn swing_residuals(p: &Params, q: &[f64; 4], qd: &[f64; 4], qdd: &[f64; 4]) -> [f64; 2] {
    let (mm, b) = mass_matrix_and_bias(p, q, qd);
    let a = Vector4::new(qdd[0], qdd[1], qdd[2], qdd[3]);
    let lhs = mm * a;
    [lhs[2] - b[2], lhs[3] - b[3]]
}

/// Hook and payload positions (x1, y1), (x2, y2), y downward, eqs (7)–(9).
#[inline(always)]
pub fn positions(p: &Params, q: &[f64; 4]) -> [f64; 4] {
    let [x, l1, th1, th2] = *q;
    let Trig { s1, c1, s2, c2, .. } = trig(th1, th2);
    let x1 = x + l1 * s1;
    let y1 = l1 * c1;
    [x1, y1, x1 + p.l2 * s2, y1 + p.l2 * c2]
}

/// Payload velocity (ẋ2, ẏ2).
#[inline(always)]
pub fn payload_velocity(p: &Params, q: &[f64; 4], qd: &[f64; 4]) -> [f64; 2] {
    let [_, l1, th1, th2] = *q;
    let [xd, l1d, w1, w2] = *qd;
    let Trig { s1, c1, s2, c2, .. } = trig(th1, th2);
    [
        xd + l1d * s1 + l1 * c1 * w1 + p.l2 * c2 * w2,
        l1d * c1 - l1 * s1 * w1 - p.l2 * s2 * w2,
    ]
}

/// Total energy T + V (kinetic minus the work of gravity, y downward).
pub fn energy(p: &Params, q: &[f64; 4], qd: &[f64; 4]) -> f64 {
    let [_, l1, th1, th2] = *q;
    let [xd, l1d, w1, w2] = *qd;
    let Trig { s1, c1, s2, c2, .. } = trig(th1, th2);
    let v1 = [xd + l1d * s1 + l1 * c1 * w1, l1d * c1 - l1 * s1 * w1];
    let v2 = [v1[0] + p.l2 * c2 * w2, v1[1] - p.l2 * s2 * w2];
    let kin = 0.5 * p.m * xd * xd
        + 0.5 * p.m1 * (v1[0] * v1[0] + v1[1] * v1[1])
        + 0.5 * p.m2 * (v2[0] * v2[0] + v2[1] * v2[1]);
    let pos = positions(p, q);
    kin - p.g * (p.m1 * pos[1] + p.m2 * pos[3])
}

/// Horizontal momentum m ẋ + m1 ẋ1 + m2 ẋ2 (conserved when fx = 0).
pub fn horizontal_momentum(p: &Params, q: &[f64; 4], qd: &[f64; 4]) -> f64 {
    let [_, l1, th1, th2] = *q;
    let [xd, l1d, w1, w2] = *qd;
    let Trig { s1, c1, c2, .. } = trig(th1, th2);
    let x1d = xd + l1d * s1 + l1 * c1 * w1;
    p.m * xd + p.m1 * x1d + p.m2 * (x1d + p.l2 * c2 * w2)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_sin_cos_is_exact() {
        for i in -400..=400 {
            let t = i as f64 * 0.0006;
            let (s, c) = sin_cos(t);
            assert!(
                (s - t.sin()).abs() <= 2.0 * f64::EPSILON * t.abs().max(1e-300),
                "t={t}"
            );
            assert!((c - t.cos()).abs() <= 2.0 * f64::EPSILON, "t={t}");
        }
    }

    #[test]
    fn forces_invert_accelerations() {
        let p = Params {
            m: 20.0,
            m1: 5.0,
            m2: 1.0,
            l2: 0.4,
            g: 9.8,
        };
        let q = [0.3, 2.0, 0.05, -0.08];
        let qd = [0.2, -0.3, 0.1, 0.4];
        let a = accelerations(&p, &q, &qd, 3.0, -50.0).unwrap();
        let (fx, fl) = actuator_forces(&p, &q, &qd, &a);
        assert!((fx - 3.0).abs() < 1e-10 && (fl + 50.0).abs() < 1e-10);
        let r = swing_residuals(&p, &q, &qd, &a);
        assert!(r[0].abs() < 1e-10 && r[1].abs() < 1e-10);
        let s = swing_accelerations(&p, &q, &qd, a[0], a[1]).unwrap();
        assert!((s[0] - a[2]).abs() < 1e-10 && (s[1] - a[3]).abs() < 1e-10);
    }

    #[test]
    fn equations_match_euler_lagrange_by_finite_differences() {
        // d/dt ∂L/∂q̇ − ∂L/∂q = Q with L = T − V, checked by central differences of the
        // Lagrangian along a smooth test motion.
        let p = Params {
            m: 20.0,
            m1: 5.0,
            m2: 1.0,
            l2: 0.4,
            g: 9.8,
        };
        let lag = |q: &[f64; 4], qd: &[f64; 4]| {
            let e = energy(&p, q, qd);
            let pos = positions(&p, q);
            let v = -p.g * (p.m1 * pos[1] + p.m2 * pos[3]);
            (e - v) - v // T - V
        };
        let motion = |t: f64| -> ([f64; 4], [f64; 4], [f64; 4]) {
            let q = [
                0.3 * t * t,
                2.0 - 0.2 * t,
                0.05 * (3.0 * t).sin(),
                -0.08 * (2.0 * t).cos(),
            ];
            let qd = [
                0.6 * t,
                -0.2,
                0.15 * (3.0 * t).cos(),
                0.16 * (2.0 * t).sin(),
            ];
            let qdd = [0.6, 0.0, -0.45 * (3.0 * t).sin(), 0.32 * (2.0 * t).cos()];
            (q, qd, qdd)
        };
        let t0 = 0.7;
        let (q, qd, qdd) = motion(t0);
        let h = 1e-5;
        let dl_dqd = |t: f64, i: usize| {
            let (q, mut qd, _) = motion(t);
            qd[i] += h;
            let a = lag(&q, &qd);
            qd[i] -= 2.0 * h;
            (a - lag(&q, &qd)) / (2.0 * h)
        };
        let (fx, fl) = actuator_forces(&p, &q, &qd, &qdd);
        let r = swing_residuals(&p, &q, &qd, &qdd);
        let gen = [fx, fl, r[0], r[1]];
        for i in 0..4 {
            let ddt = (dl_dqd(t0 + h, i) - dl_dqd(t0 - h, i)) / (2.0 * h);
            let mut qp = q;
            qp[i] += h;
            let a = lag(&qp, &qd);
            qp[i] -= 2.0 * h;
            let dl_dq = (a - lag(&qp, &qd)) / (2.0 * h);
            let el = ddt - dl_dq;
            assert!(
                (el - gen[i]).abs() < 1e-4 * (1.0 + gen[i].abs()),
                "row {i}: {el} vs {}",
                gen[i]
            );
        }
    }
}
