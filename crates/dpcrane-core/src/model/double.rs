//! The double pendulum's equations of motion, eqs (1)–(4) of the paper: the mass matrix, the
//! closed-form solver of the integrator, the generalized forces of the loads, the inverse
//! dynamics, positions, energy and momentum.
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
//!
//! **Solving for q̈ in closed form.** Order the unknowns as (ẍ, θ̈2 | l̈1, θ̈1). Because
//! M\[1\]\[2\] = 0, the (l1, θ1) block D = diag(m12, m12 l1²) is diagonal, and its Schur
//! complement S = A − B D⁻¹ Bᵀ on the (x, θ2) block is, with s1² + c1² = 1,
//! sδ² + cδ² = 1 and s1 sδ + c1 cδ = c2,
//!
//! ```text
//! S = diag(m,  m1 m2 l2² / m12)        (constant: no trigonometry, no q dependence)
//! ```
//!
//! and the reduced right-hand sides collapse the same way (the velocity terms cancel), so
//!
//! ```text
//! ẍ  = (fx − fl sθ1) / m                 (the trolley's own Newton equation)
//! θ̈2 = −fl sδ / (m1 l2)                 (the payload swing relative to the hook)
//! l̈1 = l1 θ̇1² + ρ θ̇2² cδ + g cθ1 + fl / m12 − sθ1 ẍ − ρ sδ θ̈2        ρ = m2 l2 / m12
//! θ̈1 = (−2 l̇1 θ̇1 − ρ θ̇2² sδ − g sθ1 − cθ1 ẍ − ρ cδ θ̈2) / l1
//! ```
//!
//! (back substitution through the diagonal D). This is the exact inverse of M(q) applied
//! to f; `Solver` evaluates it with one division (by l1, off the critical path) and
//! short chains from the forces to q̈; the unit tests check it against nalgebra's LU
//! solve and the Euler–Lagrange equations.
//!
//! **Damping and disturbance ([`Loads`], the `[plant]` section).** They enter as a
//! generalized force Q(q, q̇) added to f: M(q) q̈ = f(q, q̇, fx, fl) + Q with
//!
//! ```text
//! Q = −diag(cx, cl, 0, 0) q̇ − cs (θ̇1 − (θ̇2 − θ̇1), θ̇2 − θ̇1) on the (θ1, θ2) rows + F Jᵀ
//! J = ∂x2/∂q = (1, sθ1, l1 cθ1, l2 cθ2)
//! ```
//!
//! cx, cl: viscous friction of trolley and hoist (N·s/m), to which the Coulomb friction
//! of each drive adds −Fx tanh(ẋ / v_s) to Q0 and −Fl tanh(l̇1 / v_s) to Q1
//! ([`super::coulomb`], v_s = [`super::FRICTION_VELOCITY`]); cs: viscous damping of each
//! joint (N·m·s/rad: torque −cs θ̇1 at the trolley joint, −cs (θ̇2 − θ̇1) at the hook
//! joint, so that the dissipated power is cs (θ̇1² + (θ̇2 − θ̇1)²)); F: the horizontal
//! force on the payload (wind and gusts), through the Jacobian of the payload position
//! x2 = x + l1 sθ1 + l2 sθ2 (virtual work F δx2). Q0 and Q1 add to fx and fl; Q2 and Q3
//! pass through the same inverse (with r = Q2 / l1):
//!
//! ```text
//! Δẍ = −cθ1 r / m      Δθ̈2 = (Q3 − ρ cδ r) (m1 + m2) / (m1 m2 l2²)
//! Δl̈1 = −sθ1 Δẍ − ρ sδ Δθ̈2      Δθ̈1 = (r / (m1 + m2) − cθ1 Δẍ − ρ cδ Δθ̈2) / l1
//! ```
//!
//! (for F alone the sums collapse to ẍ unchanged and θ̈2 += F cθ2 / (m2 l2)). With
//! kinematic trolley and hoist only Q2 and Q3 act on the motion (rows 3–4). The power of
//! Q is Q · q̇ = −cx ẋ² − cl l̇1² − cs (θ̇1² + (θ̇2 − θ̇1)²) + F ẋ2, so
//! dE/dt = fx ẋ + fl l̇1 + Q · q̇ for [`energy`].

use nalgebra::{Matrix4, Vector4};

use super::trig::{trig, trig_lanes, Trig};
use super::{coulomb, Loads, Model, Params};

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
impl Loads {
    /// The generalized force Q = (Qx, Ql, Qθ1, Qθ2) at rope length l1 and velocities q̇,
    /// with the angles' trigonometry `t` and sling length `l2` (module docs).
    #[inline(always)]
    pub(crate) fn generalized(&self, t: &Trig, l1: f64, l2: f64, qd: &[f64; 4]) -> [f64; 4] {
        let [xd, l1d, w1, w2] = *qd;
        let f = self.payload_force;
        let rel = w2 - w1;
        [
            (-self.trolley_damping).mul_add(xd, f) - coulomb(self.trolley_friction, xd),
            (-self.hoist_damping).mul_add(l1d, f * t.s1) - coulomb(self.hoist_friction, l1d),
            self.swing_damping.mul_add(rel - w1, f * (l1 * t.c1)),
            (-self.swing_damping).mul_add(rel, f * (l2 * t.c2)),
        ]
    }

    /// `Loads::generalized` at configuration q (any sign of the angles).
    pub fn generalized_force(&self, p: &Params, q: &[f64; 4], qd: &[f64; 4]) -> [f64; 4] {
        self.generalized(&trig(q[2], q[3]), q[1], p.l2, qd)
    }
}
/// Constants of the closed-form solve of M(q) q̈ = f (module docs), computed once per
/// parameter set so that a stage of the integrator only multiplies and adds.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Solver {
    g: f64,
    l2: f64,
    m12: f64,
    /// m + m1 + m2.
    mt: f64,
    /// m2 l2.
    ml: f64,
    /// 1 / m.
    inv_m: f64,
    /// 1 / (m1 + m2).
    inv_m12: f64,
    /// ρ = m2 l2 / (m1 + m2).
    rho: f64,
    /// −1 / (m1 l2): θ̈2 = −fl sδ / (m1 l2).
    k2: f64,
    /// (m1 + m2) / (m1 m2 l2²): θ̈2 per unit of the reduced θ2 row (the loads' path).
    k3: f64,
    /// 1 / (m2 l2).
    inv_ml: f64,
}

impl Solver {
    #[inline]
    pub(crate) fn new(p: &Params) -> Self {
        let m12 = p.m1 + p.m2;
        let ml = p.m2 * p.l2;
        Self {
            g: p.g,
            l2: p.l2,
            m12,
            mt: p.m + m12,
            ml,
            inv_m: 1.0 / p.m,
            inv_m12: 1.0 / m12,
            rho: ml / m12,
            k2: -1.0 / (p.m1 * p.l2),
            k3: m12 / (p.m1 * ml * p.l2),
            inv_ml: 1.0 / ml,
        }
    }

    /// [`Solver::accelerations`] with the generalized forces of `loads` (module docs),
    /// velocities q̇ = `qd`.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub(crate) fn accelerations_loaded(
        &self,
        t: &Trig,
        l1: f64,
        qd: &[f64; 4],
        fx: f64,
        fl: f64,
        loads: &Loads,
    ) -> [f64; 4] {
        let q = loads.generalized(t, l1, self.l2, qd);
        let [xdd, l1dd, th1dd, th2dd] =
            self.accelerations(t, l1, qd[1], qd[2], qd[3], fx + q[0], fl + q[1]);
        let Trig { s1, c1, sd, cd, .. } = *t;
        let r = q[2] / l1;
        let dx = -c1 * r * self.inv_m;
        let d2 = (-self.rho * cd).mul_add(r, q[3]) * self.k3;
        let dl = (-s1).mul_add(dx, -self.rho * sd * d2);
        let d1 = (-self.rho * cd).mul_add(d2, (-c1).mul_add(dx, r * self.inv_m12)) / l1;
        [xdd + dx, l1dd + dl, th1dd + d1, th2dd + d2]
    }

    /// [`Solver::swing_accelerations`] with the generalized forces of `loads` on the
    /// swing rows (3–4; the kinematic trolley and hoist take the rest), velocities
    /// q̇ = `qd`.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub(crate) fn swing_accelerations_loaded(
        &self,
        t: &Trig,
        l1: f64,
        qd: &[f64; 4],
        xdd: f64,
        l1dd: f64,
        loads: &Loads,
    ) -> ([f64; 2], bool) {
        let q = loads.generalized(t, l1, self.l2, qd);
        let (w1, w2) = (qd[2], qd[3]);
        let Trig { s1, c1, sd, cd, .. } = *t;
        let rw2 = self.rho * (w2 * w2);
        // Rows 3 / (m12 l1) and 4 / (m2 l2) as in `swing_accelerations`, each with its
        // share of Q.
        let u2 = q[2] * self.inv_m12 / l1;
        let a = (-c1).mul_add(
            xdd,
            (-2.0 * qd[1]).mul_add(w1, (-rw2).mul_add(sd, -self.g * s1)),
        ) + u2;
        let e = l1.mul_add(
            w1 * w1,
            rw2.mul_add(cd, self.g.mul_add(c1, (-s1).mul_add(xdd, -l1dd))),
        );
        let den = (-self.rho * cd).mul_add(cd, self.l2);
        let ok = self.m12 * l1 * l1 > 0.0 && den > 0.0;
        let th2dd = (-cd).mul_add(u2, sd.mul_add(e, q[3] * self.inv_ml)) / den;
        let th1dd = (-self.rho * cd).mul_add(th2dd, a) / l1;
        ([th1dd, th2dd], ok)
    }

    /// q̈ of the free crane under (fx, fl) at rope length l1 and velocities (l̇1, θ̇1, θ̇2)
    /// (ẋ and x do not enter), with the angles' trigonometry `t`. No checks: l1 ≤ 0 gives
    /// garbage, non-finite inputs give non-finite output.
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub(crate) fn accelerations(
        &self,
        t: &Trig,
        l1: f64,
        l1d: f64,
        w1: f64,
        w2: f64,
        fx: f64,
        fl: f64,
    ) -> [f64; 4] {
        let Trig {
            s1,
            c1,
            s2: _,
            c2: _,
            sd,
            cd,
        } = *t;
        let rw2 = self.rho * (w2 * w2);
        // Velocity and gravity terms of rows 2 and 3 after elimination (D⁻¹ f).
        let b1 = l1.mul_add(w1 * w1, rw2.mul_add(cd, self.g * c1));
        let b2 = (-2.0 * l1d).mul_add(w1, (-rw2).mul_add(sd, -self.g * s1));
        let inv_l1 = 1.0 / l1;
        // The Schur-complement unknowns.
        let xdd = (-fl).mul_add(s1, fx) * self.inv_m;
        let th2dd = fl * (sd * self.k2);
        // Back substitution through D = diag(m12, m12 l1²).
        let l1dd = (-s1).mul_add(
            xdd,
            (-self.rho * sd).mul_add(th2dd, fl.mul_add(self.inv_m12, b1)),
        );
        let th1dd = (-c1).mul_add(xdd, (-self.rho * cd).mul_add(th2dd, b2)) * inv_l1;
        [xdd, l1dd, th1dd, th2dd]
    }

    /// θ̈1, θ̈2 from rows 3–4 when ẍ and l̈1 are prescribed, by elimination on the 2×2 swing
    /// block (the same as its Cholesky solve), with a flag that the block is positive
    /// definite (m12 l1² > 0 and its Schur complement l2 − ρ cδ² > 0).
    #[allow(clippy::too_many_arguments)]
    #[inline(always)]
    pub(crate) fn swing_accelerations(
        &self,
        t: &Trig,
        l1: f64,
        l1d: f64,
        w1: f64,
        w2: f64,
        xdd: f64,
        l1dd: f64,
    ) -> ([f64; 2], bool) {
        let Trig { s1, c1, sd, cd, .. } = *t;
        let rw2 = self.rho * (w2 * w2);
        // Row 3 / (m12 l1): l1 θ̈1 + ρ cδ θ̈2 = a;  row 4 / (m2 l2) − cδ · that: the θ̈1 terms
        // cancel and the rest collapses to sδ (…) by the same identities as above.
        let a = (-c1).mul_add(
            xdd,
            (-2.0 * l1d).mul_add(w1, (-rw2).mul_add(sd, -self.g * s1)),
        );
        let e = l1.mul_add(
            w1 * w1,
            rw2.mul_add(cd, self.g.mul_add(c1, (-s1).mul_add(xdd, -l1dd))),
        );
        let den = (-self.rho * cd).mul_add(cd, self.l2);
        let ok = self.m12 * l1 * l1 > 0.0 && den > 0.0;
        let th2dd = sd * e / den;
        let th1dd = (-self.rho * cd).mul_add(th2dd, a) / l1;
        ([th1dd, th2dd], ok)
    }

    /// (fx, fl): rows 1–2 of M q̈ − f(q, q̇, 0, 0), the inverse dynamics of the actuated
    /// coordinates.
    #[inline(always)]
    pub(crate) fn actuator_forces(
        &self,
        t: &Trig,
        l1: f64,
        qd: &[f64; 4],
        qdd: &[f64; 4],
    ) -> (f64, f64) {
        let Trig {
            s1,
            c1,
            s2,
            c2,
            sd,
            cd,
        } = *t;
        let [_, l1d, w1, w2] = *qd;
        let [xdd, l1dd, th1dd, th2dd] = *qdd;
        let m12 = self.m12;
        let ml = self.ml;
        let w1s = w1 * w1;
        let w2s = w2 * w2;
        let b0 = -m12 * (2.0 * l1d * w1 * c1 - l1 * w1s * s1) + ml * w2s * s2;
        let b1 = m12 * l1 * w1s + ml * w2s * cd + m12 * self.g * c1;
        let fx = self.mt * xdd + m12 * s1 * l1dd + m12 * l1 * c1 * th1dd + ml * c2 * th2dd - b0;
        let fl = m12 * s1 * xdd + m12 * l1dd + ml * sd * th2dd - b1;
        (fx, fl)
    }
}

impl Solver {
    /// [`Solver::actuator_forces`] less the loads' Q0, Q1: the actuator forces that give
    /// q̈ at (q, q̇) against damping and the force on the payload.
    #[inline(always)]
    pub(crate) fn actuator_forces_loaded(
        &self,
        t: &Trig,
        l1: f64,
        qd: &[f64; 4],
        qdd: &[f64; 4],
        loads: &Loads,
    ) -> (f64, f64) {
        let (fx, fl) = self.actuator_forces(t, l1, qd, qdd);
        let q = loads.generalized(t, l1, self.l2, qd);
        (fx - q[0], fl - q[1])
    }

    /// [`Solver::actuator_forces`] at `L` states at once (lane by lane the same values),
    /// coordinates, velocities and accelerations given lane-major (`q[i][l]`). Always
    /// inlined: it runs in its caller's SIMD path ([`crate::simd`]).
    #[inline(always)]
    pub(crate) fn actuator_forces_lanes_inline<const L: usize>(
        &self,
        q: &[[f64; L]; 4],
        qd: &[[f64; L]; 4],
        qdd: &[[f64; L]; 4],
    ) -> [[f64; L]; 2] {
        let tr = trig_lanes(&q[2], &q[3]);
        let mut f = [[0.0; L]; 2];
        for l in 0..L {
            let v = [qd[0][l], qd[1][l], qd[2][l], qd[3][l]];
            let a = [qdd[0][l], qdd[1][l], qdd[2][l], qdd[3][l]];
            (f[0][l], f[1][l]) = self.actuator_forces(&tr[l], q[1][l], &v, &a);
        }
        f
    }
}

impl Model for Solver {
    const DOF: usize = 4;
    type Coords = [f64; 4];

    #[inline(always)]
    fn new(p: &Params) -> Self {
        Solver::new(p)
    }

    #[inline(always)]
    fn trig(q: &[f64; 4]) -> Trig {
        trig(q[2], q[3])
    }

    #[inline(always)]
    fn accel(&self, t: &Trig, q: &[f64; 4], qd: &[f64; 4], fx: f64, fl: f64) -> [f64; 4] {
        self.accelerations(t, q[1], qd[1], qd[2], qd[3], fx, fl)
    }

    #[inline(always)]
    fn accel_loaded(
        &self,
        t: &Trig,
        q: &[f64; 4],
        qd: &[f64; 4],
        fx: f64,
        fl: f64,
        loads: &Loads,
    ) -> [f64; 4] {
        self.accelerations_loaded(t, q[1], qd, fx, fl, loads)
    }

    #[inline(always)]
    fn inverse_dynamics(
        &self,
        t: &Trig,
        q: &[f64; 4],
        qd: &[f64; 4],
        qdd: &[f64; 4],
    ) -> (f64, f64) {
        self.actuator_forces(t, q[1], qd, qdd)
    }

    #[inline(always)]
    fn inverse_dynamics_loaded(
        &self,
        t: &Trig,
        q: &[f64; 4],
        qd: &[f64; 4],
        qdd: &[f64; 4],
        loads: &Loads,
    ) -> (f64, f64) {
        self.actuator_forces_loaded(t, q[1], qd, qdd, loads)
    }

    #[inline(always)]
    fn positions(&self, t: &Trig, q: &[f64; 4]) -> [f64; 4] {
        positions_trig(self.l2, q, t)
    }
}

/// q̈ from M(q) q̈ = f(q, q̇, fx, fl) by the closed form of the module docs (exact inverse
/// of M, which is symmetric positive definite while l1 > 0). `None` if l1 ≤ 0 (or NaN) or
/// the solution is not finite.
#[inline(always)]
pub fn accelerations(
    p: &Params,
    q: &[f64; 4],
    qd: &[f64; 4],
    fx: f64,
    fl: f64,
) -> Option<[f64; 4]> {
    if q[1].is_nan() || q[1] <= 0.0 {
        return None;
    }
    let t = trig(q[2], q[3]);
    let a = Solver::new(p).accelerations(&t, q[1], qd[1], qd[2], qd[3], fx, fl);
    a.iter().all(|v| v.is_finite()).then_some(a)
}

/// [`accelerations`] with the generalized forces of `loads` (damping and a force on the
/// payload, module docs): q̈ from M(q) q̈ = f(q, q̇, fx, fl) + Q(q, q̇).
#[inline(always)]
pub fn accelerations_loaded(
    p: &Params,
    q: &[f64; 4],
    qd: &[f64; 4],
    fx: f64,
    fl: f64,
    loads: &Loads,
) -> Option<[f64; 4]> {
    if q[1].is_nan() || q[1] <= 0.0 {
        return None;
    }
    let t = trig(q[2], q[3]);
    let a = Solver::new(p).accelerations_loaded(&t, q[1], qd, fx, fl, loads);
    a.iter().all(|v| v.is_finite()).then_some(a)
}

/// [`swing_accelerations`] with the generalized forces of `loads` on the swing rows.
#[inline(always)]
pub fn swing_accelerations_loaded(
    p: &Params,
    q: &[f64; 4],
    qd: &[f64; 4],
    xdd: f64,
    l1dd: f64,
    loads: &Loads,
) -> Option<[f64; 2]> {
    let t = trig(q[2], q[3]);
    let (a, ok) = Solver::new(p).swing_accelerations_loaded(&t, q[1], qd, xdd, l1dd, loads);
    ok.then_some(a)
}

/// θ̈1, θ̈2 from eqs (3)–(4) when ẍ and l̈1 are prescribed (kinematic trolley and hoist);
/// `None` if the swing block of M is not positive definite (l1 = 0).
#[inline(always)]
pub fn swing_accelerations(
    p: &Params,
    q: &[f64; 4],
    qd: &[f64; 4],
    xdd: f64,
    l1dd: f64,
) -> Option<[f64; 2]> {
    let t = trig(q[2], q[3]);
    let (a, ok) = Solver::new(p).swing_accelerations(&t, q[1], qd[1], qd[2], qd[3], xdd, l1dd);
    ok.then_some(a)
}

/// (fx, fl) of eqs (1)–(2) that produce q̈ at (q, q̇): the inverse dynamics of the
/// actuated rows.
#[inline(always)]
pub fn actuator_forces(p: &Params, q: &[f64; 4], qd: &[f64; 4], qdd: &[f64; 4]) -> (f64, f64) {
    let t = trig(q[2], q[3]);
    Solver::new(p).actuator_forces(&t, q[1], qd, qdd)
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
    positions_trig(p.l2, q, &trig(q[2], q[3]))
}

/// [`positions`] of the sling length `l2` with the angles' trigonometry already at hand.
#[inline(always)]
fn positions_trig(l2: f64, q: &[f64; 4], t: &Trig) -> [f64; 4] {
    let [x, l1, _, _] = *q;
    let Trig { s1, c1, s2, c2, .. } = *t;
    let x1 = x + l1 * s1;
    let y1 = l1 * c1;
    [x1, y1, x1 + l2 * s2, y1 + l2 * c2]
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
    use crate::model::trig::sin_cos;

    /// Deterministic xorshift64* uniform numbers in [lo, hi).
    struct Rng(u64);
    impl Rng {
        fn next(&mut self, lo: f64, hi: f64) -> f64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            let u = (self.0.wrapping_mul(0x2545_f491_4f6c_dd1d) >> 11) as f64 / (1u64 << 53) as f64;
            lo + (hi - lo) * u
        }
    }

    /// Max-norm relative error of `a` against `b`.
    fn rel_err(a: &[f64], b: &[f64]) -> f64 {
        let num = a
            .iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max);
        let den = b.iter().map(|y| y.abs()).fold(0.0, f64::max);
        num / den
    }

    #[test]
    fn closed_form_solve_matches_nalgebra_lu_and_inverse() {
        // Random crane parameters and configurations (swing angles up to ±0.6 rad, so both
        // branches of `sin_cos` are exercised), velocities and forces: the closed form of
        // M(q) q̈ = f must agree with nalgebra's LU solve and closed-form inverse of the
        // assembled M, which must be SPD (Cholesky succeeds), to 1e-12 relative.
        let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
        let (mut worst_lu, mut worst_inv, mut worst_swing, mut worst_f) =
            (0.0f64, 0.0f64, 0.0f64, 0.0f64);
        for _ in 0..20_000 {
            let p = Params {
                model: crate::scenario::CraneModel::Double,
                m: rng.next(1.0, 50.0),
                m1: rng.next(0.5, 20.0),
                m2: rng.next(0.1, 20.0),
                l2: rng.next(0.1, 1.0),
                g: rng.next(9.7, 9.9),
            };
            let q = [
                rng.next(-1.0, 3.0),
                rng.next(0.2, 5.0),
                rng.next(-0.6, 0.6),
                rng.next(-0.6, 0.6),
            ];
            let qd = [
                rng.next(-1.0, 1.0),
                rng.next(-1.0, 1.0),
                rng.next(-0.5, 0.5),
                rng.next(-0.5, 0.5),
            ];
            let fx = rng.next(-20.0, 20.0);
            let fl = rng.next(-400.0, 0.0);
            let (mm, mut b) = mass_matrix_and_bias(&p, &q, &qd);
            b[0] += fx;
            b[1] += fl;
            assert!(mm.cholesky().is_some(), "M must be SPD at {q:?}");
            let lu = mm.lu().solve(&b).unwrap();
            let inv = mm.try_inverse().unwrap() * b;
            let a = accelerations(&p, &q, &qd, fx, fl).unwrap();
            worst_lu = worst_lu.max(rel_err(&a, lu.as_slice()));
            worst_inv = worst_inv.max(rel_err(&a, inv.as_slice()));
            // The prescribed-input solve against the Cholesky solve of the swing block.
            let (xdd, l1dd) = (rng.next(-1.0, 1.0), rng.next(-1.0, 1.0));
            let blk = nalgebra::Matrix2::new(mm[(2, 2)], mm[(2, 3)], mm[(3, 2)], mm[(3, 3)]);
            let r = nalgebra::Vector2::new(
                b[2] - mm[(2, 0)] * xdd - mm[(2, 1)] * l1dd,
                b[3] - mm[(3, 0)] * xdd - mm[(3, 1)] * l1dd,
            );
            let chol = blk.cholesky().unwrap().solve(&r);
            let sw = swing_accelerations(&p, &q, &qd, xdd, l1dd).unwrap();
            worst_swing = worst_swing.max(rel_err(&sw, chol.as_slice()));
            // Inverse dynamics: rows 1–2 of M q̈ − f against the assembled product.
            let (gx, gl) = actuator_forces(&p, &q, &qd, &a);
            let lhs = mm * Vector4::new(a[0], a[1], a[2], a[3]);
            let (b0, b1) = (b[0] - fx, b[1] - fl);
            worst_f = worst_f.max(rel_err(&[gx, gl], &[lhs[0] - b0, lhs[1] - b1]));
            assert!(
                rel_err(&[gx, gl], &[fx, fl]) < 1e-12,
                "{gx} {gl} vs {fx} {fl}"
            );
        }
        println!("worst relative error: LU {worst_lu:.2e}, inverse {worst_inv:.2e}, swing {worst_swing:.2e}, forces {worst_f:.2e}");
        assert!(worst_lu < 1e-12, "LU {worst_lu}");
        assert!(worst_inv < 1e-12, "inverse {worst_inv}");
        assert!(worst_swing < 1e-12, "swing {worst_swing}");
        assert!(worst_f < 1e-12, "forces {worst_f}");
    }

    #[test]
    fn loaded_solves_match_nalgebra_with_the_generalized_force() {
        // M q̈ = f + Q assembled and solved by LU (all four rows) and by Cholesky on the
        // swing block (kinematic ẍ, l̈1), against the closed forms with loads.
        let mut rng = Rng(0x51f1_5eed_0bad_cafe);
        let mut worst = (0.0f64, 0.0f64, 0.0f64);
        for _ in 0..20_000 {
            let p = Params {
                model: crate::scenario::CraneModel::Double,
                m: rng.next(1.0, 50.0),
                m1: rng.next(0.5, 20.0),
                m2: rng.next(0.1, 20.0),
                l2: rng.next(0.1, 1.0),
                g: rng.next(9.7, 9.9),
            };
            let q = [
                rng.next(-1.0, 3.0),
                rng.next(0.2, 5.0),
                rng.next(-0.6, 0.6),
                rng.next(-0.6, 0.6),
            ];
            let qd = [
                rng.next(-1.0, 1.0),
                rng.next(-1.0, 1.0),
                rng.next(-0.5, 0.5),
                rng.next(-0.5, 0.5),
            ];
            let loads = Loads {
                trolley_damping: rng.next(0.0, 20.0),
                hoist_damping: rng.next(0.0, 20.0),
                swing_damping: rng.next(0.0, 5.0),
                trolley_friction: rng.next(0.0, 10.0),
                hoist_friction: rng.next(0.0, 10.0),
                payload_force: rng.next(-10.0, 10.0),
            };
            let (fx, fl) = (rng.next(-20.0, 20.0), rng.next(-400.0, 0.0));
            let gq = loads.generalized_force(&p, &q, &qd);
            let (mm, mut b) = mass_matrix_and_bias(&p, &q, &qd);
            for i in 0..4 {
                b[i] += gq[i];
            }
            b[0] += fx;
            b[1] += fl;
            let lu = mm.lu().solve(&b).unwrap();
            let a = accelerations_loaded(&p, &q, &qd, fx, fl, &loads).unwrap();
            worst.0 = worst.0.max(rel_err(&a, lu.as_slice()));
            let (xdd, l1dd) = (rng.next(-1.0, 1.0), rng.next(-1.0, 1.0));
            let blk = nalgebra::Matrix2::new(mm[(2, 2)], mm[(2, 3)], mm[(3, 2)], mm[(3, 3)]);
            let r = nalgebra::Vector2::new(
                b[2] - mm[(2, 0)] * xdd - mm[(2, 1)] * l1dd,
                b[3] - mm[(3, 0)] * xdd - mm[(3, 1)] * l1dd,
            );
            let chol = blk.cholesky().unwrap().solve(&r);
            let sw = swing_accelerations_loaded(&p, &q, &qd, xdd, l1dd, &loads).unwrap();
            worst.1 = worst.1.max(rel_err(&sw, chol.as_slice()));
            // The actuator forces against the loads invert the loaded solve.
            let s = Solver::new(&p);
            let (gx, gl) = s.actuator_forces_loaded(&trig(q[2], q[3]), q[1], &qd, &a, &loads);
            worst.2 = worst.2.max(rel_err(&[gx, gl], &[fx, fl]));
        }
        assert!(worst.0 < 1e-12, "LU {}", worst.0);
        assert!(worst.1 < 1e-12, "swing {}", worst.1);
        assert!(worst.2 < 1e-11, "forces {}", worst.2);
    }

    #[test]
    fn wind_is_virtual_work_and_loads_have_the_stated_power() {
        // Q of a payload force F is F ∂x2/∂q (central differences of the payload
        // position), and Q · q̇ = −cx ẋ² − cl l̇1² − cs (θ̇1² + (θ̇2 − θ̇1)²) + F ẋ2.
        let p = Params {
            model: crate::scenario::CraneModel::Double,
            m: 20.0,
            m1: 5.0,
            m2: 1.0,
            l2: 0.4,
            g: 9.8,
        };
        let q = [0.3, 2.1, 0.07, -0.12];
        let qd = [0.2, -0.3, 0.1, 0.4];
        let wind = Loads {
            payload_force: 1.7,
            ..Loads::default()
        };
        let gq = wind.generalized_force(&p, &q, &qd);
        let h = 1e-6;
        for i in 0..4 {
            let (mut a, mut b) = (q, q);
            a[i] += h;
            b[i] -= h;
            let dx2 = (positions(&p, &a)[2] - positions(&p, &b)[2]) / (2.0 * h);
            assert!(
                (gq[i] - 1.7 * dx2).abs() < 1e-8,
                "row {i}: {} vs {}",
                gq[i],
                1.7 * dx2
            );
        }
        let loads = Loads {
            trolley_damping: 3.0,
            hoist_damping: 5.0,
            swing_damping: 0.7,
            trolley_friction: 4.0,
            hoist_friction: 6.0,
            payload_force: -1.1,
        };
        let gq = loads.generalized_force(&p, &q, &qd);
        let power: f64 = gq.iter().zip(&qd).map(|(a, b)| a * b).sum();
        let [xd, l1d, w1, w2] = qd;
        let v_s = crate::model::FRICTION_VELOCITY;
        let want = -3.0 * xd * xd
            - 5.0 * l1d * l1d
            - 0.7 * (w1 * w1 + (w2 - w1) * (w2 - w1))
            - 4.0 * (xd / v_s).tanh() * xd
            - 6.0 * (l1d / v_s).tanh() * l1d
            - 1.1 * payload_velocity(&p, &q, &qd)[0];
        assert!((power - want).abs() < 1e-14, "{power} vs {want}");
    }

    #[test]
    fn lane_trigonometry_and_forces_are_the_scalar_ones_bit_for_bit() {
        let p = Params {
            model: crate::scenario::CraneModel::Double,
            m: 20.0,
            m1: 5.0,
            m2: 1.0,
            l2: 0.4,
            g: 9.8,
        };
        let solver = Solver::new(&p);
        let mut rng = Rng(0x1234_5678_9abc_def1);
        for i in 0..4000 {
            // Both angles in the first tier, one beyond it, both in the second, libm.
            let r = [0.05, 0.06, 0.2, 2.0][i % 4];
            let th1: [f64; 8] = std::array::from_fn(|_| rng.next(-r, r));
            let th2: [f64; 8] = std::array::from_fn(|_| rng.next(-0.05, 0.05));
            let lanes = trig_lanes(&th1, &th2);
            for l in 0..8 {
                let t = trig(th1[l], th2[l]);
                let (s1, c1) = sin_cos(th1[l]);
                let (s2, c2) = sin_cos(th2[l]);
                let want = Trig::of(s1, c1, s2, c2);
                assert_eq!(t, want, "{} {}", th1[l], th2[l]);
                assert_eq!(lanes[l], want);
            }
            let q = [
                [0.3; 8],
                std::array::from_fn(|_| rng.next(0.4, 2.6)),
                th1,
                th2,
            ];
            let qd: [[f64; 8]; 4] =
                std::array::from_fn(|_| std::array::from_fn(|_| rng.next(-1.0, 1.0)));
            let qdd: [[f64; 8]; 4] =
                std::array::from_fn(|_| std::array::from_fn(|_| rng.next(-1.0, 1.0)));
            let f = solver.actuator_forces_lanes_inline(&q, &qd, &qdd);
            for l in 0..8 {
                let col = |a: &[[f64; 8]; 4]| [a[0][l], a[1][l], a[2][l], a[3][l]];
                let (fx, fl) = actuator_forces(&p, &col(&q), &col(&qd), &col(&qdd));
                assert_eq!(
                    (f[0][l].to_bits(), f[1][l].to_bits()),
                    (fx.to_bits(), fl.to_bits())
                );
            }
        }
    }

    #[test]
    fn singular_or_non_finite_configurations_give_none() {
        let p = Params {
            model: crate::scenario::CraneModel::Double,
            m: 20.0,
            m1: 5.0,
            m2: 1.0,
            l2: 0.4,
            g: 9.8,
        };
        let qd = [0.1, 0.0, 0.0, 0.2];
        for l1 in [0.0, -0.5, f64::NAN] {
            assert!(accelerations(&p, &[0.0, l1, 0.01, 0.0], &qd, 1.0, -60.0).is_none());
        }
        assert!(swing_accelerations(&p, &[0.0, 0.0, 0.01, 0.0], &qd, 0.0, 0.0).is_none());
        assert!(accelerations(&p, &[0.0, 2.0, f64::NAN, 0.0], &qd, 1.0, -60.0).is_none());
        assert!(accelerations(&p, &[0.0, 2.0, 0.01, 0.0], &qd, f64::INFINITY, -60.0).is_none());
        assert!(accelerations(&p, &[0.0, 2.0, 0.01, 0.0], &qd, 1.0, -60.0).is_some());
    }

    #[test]
    fn forces_invert_accelerations() {
        let p = Params {
            model: crate::scenario::CraneModel::Double,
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
            model: crate::scenario::CraneModel::Double,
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
