//! The single pendulum's equations of motion (`crane.model = "single"`, [`crate::single`]
//! for its flatness maps and check): the payload, a point mass m2, hangs on the hoist rope
//! directly, y downward, x2 = x + l sin θ, y2 = l cos θ.
//!
//! q = (x, l, θ), kinetic energy ½ m ẋ² + ½ m2 |ṗ2|², potential
//! −m2 g l cos θ; fx acts on x, fl on l along increasing l (as in eqs 1–2: fl = −m2 g at
//! rest). The Euler–Lagrange equations
//!
//! ```text
//! (m + m2) ẍ + m2 (l̈ sθ + 2 l̇ θ̇ cθ + l θ̈ cθ − l θ̇² sθ) = fx + Qx
//! m2 (l̈ + ẍ sθ − l θ̇²) − m2 g cθ                    = fl + Ql
//! m2 (l² θ̈ + 2 l l̇ θ̇ + l ẍ cθ) + m2 g l sθ          = Qθ
//! ```
//!
//! solve in closed form (the Schur complement on x is m, as for the double pendulum):
//!
//! ```text
//! ẍ = (fx + Qx − (fl + Ql) sθ − cθ Qθ / l) / m
//! l̈ = (fl + Ql) / m2 + l θ̇² + g cθ − sθ ẍ
//! θ̈ = (Qθ / (m2 l) − 2 l̇ θ̇ − g sθ − cθ ẍ) / l
//! ```
//!
//! The loads of [`Loads`] enter as for the double pendulum:
//! Q = (−cx ẋ − Fx tanh(ẋ / v_s) + F, −cl l̇ − Fl tanh(l̇ / v_s) + F sθ, −cs θ̇ + F l cθ),
//! with F the horizontal force on the payload through the Jacobian ∂x2/∂q = (1, sθ, l cθ)
//! and cs the damping of the one joint. With fx = fl = 0 and no
//! loads, the energy ½ m ẋ² + ½ m2 |ṗ2|² − m2 g l cθ is conserved.

use super::trig::{trig, Trig};
use super::{coulomb, Loads, Model, Params};

/// The single pendulum's equations of motion (module docs), with the constants of one
/// parameter set.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Solver {
    m: f64,
    m2: f64,
    g: f64,
    inv_m: f64,
    inv_m2: f64,
}

impl Solver {
    /// The constants of `p` (m, m2, g; m1 and l2 are not used).
    pub fn new(p: &Params) -> Self {
        Self {
            m: p.m,
            m2: p.m2,
            g: p.g,
            inv_m: 1.0 / p.m,
            inv_m2: 1.0 / p.m2,
        }
    }

    /// Q = (Qx, Ql, Qθ) of the loads at rope length l and velocities (ẋ, l̇, θ̇).
    #[inline(always)]
    pub(crate) fn generalized(t: &Trig, l: f64, qd: &[f64; 3], loads: &Loads) -> [f64; 3] {
        let f = loads.payload_force;
        [
            (-loads.trolley_damping).mul_add(qd[0], f) - coulomb(loads.trolley_friction, qd[0]),
            (-loads.hoist_damping).mul_add(qd[1], f * t.s1) - coulomb(loads.hoist_friction, qd[1]),
            (-loads.swing_damping).mul_add(qd[2], f * (l * t.c1)),
        ]
    }

    /// (ẍ, l̈, θ̈) under (fx, fl) and the loads, at rope length l, velocities
    /// qd = (ẋ, l̇, θ̇) and the trigonometry `t` of θ (its s1, c1).
    #[inline(always)]
    pub(crate) fn accelerations(
        &self,
        t: &Trig,
        l: f64,
        qd: &[f64; 3],
        fx: f64,
        fl: f64,
        loads: &Loads,
    ) -> [f64; 3] {
        let q = Self::generalized(t, l, qd, loads);
        let (s, c) = (t.s1, t.c1);
        let (fx, fl) = (fx + q[0], fl + q[1]);
        let inv_l = 1.0 / l;
        let xdd = ((-fl).mul_add(s, fx) - c * q[2] * inv_l) * self.inv_m;
        let w = qd[2];
        let ldd = (-s).mul_add(xdd, fl.mul_add(self.inv_m2, l.mul_add(w * w, self.g * c)));
        let thdd = self.swing_acceleration(t, l, qd, xdd, q[2]);
        [xdd, ldd, thdd]
    }

    /// θ̈ from the θ equation with ẍ given (kinematic trolley) and the load Qθ = `q_theta`.
    #[inline(always)]
    pub(crate) fn swing_acceleration(
        &self,
        t: &Trig,
        l: f64,
        qd: &[f64; 3],
        xdd: f64,
        q_theta: f64,
    ) -> f64 {
        let (s, c) = (t.s1, t.c1);
        let r = q_theta * self.inv_m2 / l;
        ((-2.0 * qd[1]).mul_add(qd[2], (-self.g).mul_add(s, (-c).mul_add(xdd, r)))) / l
    }

    /// (fx, fl) that give the accelerations qdd = (ẍ, l̈, θ̈) at (l, θ) with velocities
    /// qd against the loads: the inverse dynamics of the actuated rows.
    #[inline(always)]
    pub(crate) fn actuator_forces(
        &self,
        t: &Trig,
        l: f64,
        qd: &[f64; 3],
        qdd: &[f64; 3],
        loads: &Loads,
    ) -> (f64, f64) {
        let q = Self::generalized(t, l, qd, loads);
        let (s, c) = (t.s1, t.c1);
        let [_, ld, w] = *qd;
        let [xdd, ldd, thdd] = *qdd;
        let m2 = self.m2;
        let fx = (self.m + m2) * xdd
            + m2 * (ldd * s + 2.0 * ld * w * c + l * thdd * c - l * w * w * s)
            - q[0];
        let fl = m2 * (ldd + xdd * s - l * w * w) - m2 * self.g * c - q[1];
        (fx, fl)
    }
}

/// (ẍ, l̈, θ̈) of the single pendulum at q = (x, l, θ), q̇ under (fx, fl) and the loads;
/// `None` if l ≤ 0 (or NaN) or the result is not finite.
pub fn accelerations(
    p: &Params,
    q: &[f64; 3],
    qd: &[f64; 3],
    fx: f64,
    fl: f64,
    loads: &Loads,
) -> Option<[f64; 3]> {
    if q[1].is_nan() || q[1] <= 0.0 {
        return None;
    }
    let t = trig(q[2], q[2]);
    let a = Solver::new(p).accelerations(&t, q[1], qd, fx, fl, loads);
    a.iter().all(|v| v.is_finite()).then_some(a)
}

/// (fx, fl) of the single pendulum that give q̈ at (q, q̇) against the loads.
pub fn actuator_forces(
    p: &Params,
    q: &[f64; 3],
    qd: &[f64; 3],
    qdd: &[f64; 3],
    loads: &Loads,
) -> (f64, f64) {
    let t = trig(q[2], q[2]);
    Solver::new(p).actuator_forces(&t, q[1], qd, qdd, loads)
}

/// Total energy ½ m ẋ² + ½ m2 |ṗ2|² − m2 g l cos θ of the single pendulum.
pub fn energy(p: &Params, q: &[f64; 3], qd: &[f64; 3]) -> f64 {
    let [_, l, th] = *q;
    let [xd, ld, w] = *qd;
    let (s, c) = th.sin_cos();
    let v = [xd + ld * s + l * c * w, ld * c - l * s * w];
    0.5 * p.m * xd * xd + 0.5 * p.m2 * (v[0] * v[0] + v[1] * v[1]) - p.m2 * p.g * l * c
}

impl Model for Solver {
    const DOF: usize = 3;
    type Coords = [f64; 3];

    #[inline(always)]
    fn new(p: &Params) -> Self {
        Solver::new(p)
    }

    /// θ in both slots of the trigonometry (its s1, c1 are θ's).
    #[inline(always)]
    fn trig(q: &[f64; 3]) -> Trig {
        trig(q[2], q[2])
    }

    #[inline(always)]
    fn accel(&self, t: &Trig, q: &[f64; 3], qd: &[f64; 3], fx: f64, fl: f64) -> [f64; 3] {
        self.accelerations(t, q[1], qd, fx, fl, &Loads::default())
    }

    #[inline(always)]
    fn accel_loaded(
        &self,
        t: &Trig,
        q: &[f64; 3],
        qd: &[f64; 3],
        fx: f64,
        fl: f64,
        loads: &Loads,
    ) -> [f64; 3] {
        self.accelerations(t, q[1], qd, fx, fl, loads)
    }

    #[inline(always)]
    fn inverse_dynamics(
        &self,
        t: &Trig,
        q: &[f64; 3],
        qd: &[f64; 3],
        qdd: &[f64; 3],
    ) -> (f64, f64) {
        self.actuator_forces(t, q[1], qd, qdd, &Loads::default())
    }

    #[inline(always)]
    fn inverse_dynamics_loaded(
        &self,
        t: &Trig,
        q: &[f64; 3],
        qd: &[f64; 3],
        qdd: &[f64; 3],
        loads: &Loads,
    ) -> (f64, f64) {
        self.actuator_forces(t, q[1], qd, qdd, loads)
    }

    /// The payload (x + l sin θ, l cos θ), twice: there is no hook.
    #[inline(always)]
    fn positions(&self, t: &Trig, q: &[f64; 3]) -> [f64; 4] {
        let x2 = q[0] + q[1] * t.s1;
        let y2 = q[1] * t.c1;
        [x2, y2, x2, y2]
    }
}
