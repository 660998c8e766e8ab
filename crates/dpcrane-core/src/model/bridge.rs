//! The bridge crane in three dimensions (issue 31, item 1): a trolley on a bridge, the
//! bridge on its runway, a hoist rope, and a double pendulum (hook and payload) or a
//! single one (payload only) swinging in any direction.
//!
//! **Frame.** World axes (x, y, z): x along the bridge (the trolley's travel), y downward
//! (as in the planar models), z along the runway (the bridge's travel). The trolley is at
//! (x, 0, z).
//!
//! **Generalized coordinates.** Double pendulum, [`BridgeDouble`], N = 7:
//! q = (x, z, l1, a1, b1, a2, b2); single pendulum, [`BridgeSingle`], N = 5:
//! q = (x, z, l, a, b). Each rope or sling has the unit direction (eq B1)
//!
//! ```text
//! u(a, b) = (sin a cos b,  cos a cos b,  sin b)          (x, y down, z)
//! ```
//!
//! so a = atan(u_x / u_y) is the rope's angle in the trolley's plane x–y (its projection
//! there), the planar model's θ, and b = asin(u_z) its tilt out of that plane toward +z.
//! Why this chart: its tangent vectors u_a = (cos a cos b, −sin a cos b, 0) and
//! u_b = (−sin a sin b, −cos a sin b, cos b) are orthogonal to each other and to u with
//! |u_a| = cos b, |u_b| = 1, so the metric is diag(cos² b, 1): regular everywhere except
//! at b = ±90° (a rope lying horizontal along z), and the identity at the vertical. The
//! polar/azimuth angles from the vertical, the other obvious choice, are singular exactly
//! at the vertical, where a crane spends its life. With b = 0 the chart is the planar
//! model's angle; with a = 0 it is the planar angle in the z–y plane (b), which is how
//! the tests reduce it to [`super::double`] and [`super::single`] on either axis. The
//! swing from the vertical is φ with cos φ = cos a cos b ([`swing_from_vertical`]).
//!
//! **Points and masses.** Trolley m_t at (x, 0, z); bridge m_b at z (the bridge drive
//! moves m_b + m_t, the trolley drive m_t); hook m1 at p1 = (x, 0, z) + l1 u(a1, b1);
//! payload m2 at p2 = p1 + l2 u(a2, b2). The single pendulum has the payload m2 at
//! p1 = (x, 0, z) + l u(a, b) and no hook (m1, l2 unused).
//!
//! **Equations (Lagrange, derived once).** With L = T − V,
//! T = ½ m_t (ẋ² + ż²) + ½ m_b ż² + ½ Σ_k m_k |ṗ_k|², V = −g Σ_k m_k y_k, write each
//! point's velocity as ṗ_k = J_k(q) q̇ (J_k = ∂p_k/∂q, 3 × N). Then
//! ∂T/∂q̇ = Σ m_k J_kᵀ J_k q̇ (plus the drives' diagonal), and the standard identity
//! d/dt ∂T/∂q̇ − ∂T/∂q = Σ_k m_k J_kᵀ p̈_k (∂T/∂q = Σ m_k J̇_kᵀ ṗ_k cancels the J̇ term) with
//! p̈_k = J_k q̈ + c_k(q, q̇) gives the Euler–Lagrange equations (eq B2)
//!
//! ```text
//! M(q) q̈ + h(q, q̇) = τ
//! M = diag(m_t, m_t + m_b, 0, …) + Σ_k m_k J_kᵀ J_k                  (symmetric, PD)
//! h = Σ_k m_k J_kᵀ (c_k − g e_y)                  (Coriolis/centripetal and gravity)
//! τ = (fx, fz, fl, 0, …)                          (trolley, bridge and hoist forces)
//! ```
//!
//! (−∂V/∂q = g Σ m_k J_kᵀ e_y). The Jacobian columns of one link of length L and angles
//! (a, b) are u (on its length, for the rope), L u_a and L u_b (on a, b); its
//! velocity-only acceleration (eq B3) is
//!
//! ```text
//! c_link = 2 L̇ (u_a ȧ + u_b ḃ) + L (u_aa ȧ² + 2 u_ab ȧ ḃ + u_bb ḃ²)
//! u_aa = (−sin a cos b, −cos a cos b, 0),  u_ab = (−cos a sin b, sin a sin b, 0),  u_bb = −u
//! ```
//!
//! (L̇ = 0 for the sling), and c_k sums the links from the trolley to point k. The hoist
//! force fl acts along increasing l1 (fl = −(m1 + m2) g at rest, as in eqs 1–2).
//! q̈ = M⁻¹ (τ − h) by a Cholesky factorization of M (N ≤ 7: no closed form is needed for
//! correctness; `model/bridge_tests.rs` checks the equations against finite differences
//! of L, the planar models on both axes, a rotated planar motion and energy
//! conservation). With b1 = b2 = 0, ḃ = ż = 0 and fz = 0 the out-of-plane rows of τ − h
//! vanish exactly and M is block diagonal, so the motion stays in the plane and the
//! in-plane rows are eqs (1)–(4) (with m = m_t); a motion along z alone is the planar
//! model with m = m_t + m_b.
//!
//! [`simulate_bridge`] integrates the model with fixed-step RK4 under inputs given as a
//! function of (t, q, q̇); the planar simulator (the `simulate` module) does not take this
//! model (its seam, `Model`, has two inputs and planar trigonometry).

use super::trig::sin_cos;
use super::Params;
use crate::error::{Error, Result};

/// Physical parameters of the bridge crane.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BridgeParams {
    /// Trolley mass m_t, kg (moved by the trolley drive and, with the bridge, by the
    /// bridge drive).
    pub trolley_mass: f64,
    /// Bridge mass m_b, kg (the bridge drive moves m_b + m_t).
    pub bridge_mass: f64,
    /// Hook mass m1, kg (not used by the single pendulum).
    pub m1: f64,
    /// Payload mass m2, kg.
    pub m2: f64,
    /// Sling length l2, m (not used by the single pendulum).
    pub l2: f64,
    /// Gravity g, m/s².
    pub g: f64,
}

impl BridgeParams {
    /// The planar crane `p` on a bridge of mass `bridge_mass`: its trolley mass m is m_t.
    pub fn from_planar(p: &Params, bridge_mass: f64) -> Self {
        Self {
            trolley_mass: p.m,
            bridge_mass,
            m1: p.m1,
            m2: p.m2,
            l2: p.l2,
            g: p.g,
        }
    }
}

/// The bridge crane with N generalized coordinates (module docs): N = 7 is the double
/// pendulum ([`BridgeDouble`]), N = 5 the single one ([`BridgeSingle`]); only these two
/// can be built.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Bridge<const N: usize> {
    p: BridgeParams,
}

/// q = (x, z, l1, a1, b1, a2, b2): hook and payload.
pub type BridgeDouble = Bridge<7>;
/// q = (x, z, l, a, b): payload on the rope, no hook.
pub type BridgeSingle = Bridge<5>;

impl Bridge<7> {
    /// The double pendulum on the bridge crane `p`.
    pub fn double(p: BridgeParams) -> Self {
        Self { p }
    }
}

impl Bridge<5> {
    /// The single pendulum on the bridge crane `p` (m1 and l2 are not used).
    pub fn single(p: BridgeParams) -> Self {
        Self { p }
    }
}

/// One link's direction u(a, b), its tangents u_a, u_b and its velocity-only second
/// derivative w = u_aa ȧ² + 2 u_ab ȧ ḃ + u_bb ḃ² (eqs B1, B3).
struct Link {
    u: [f64; 3],
    ua: [f64; 3],
    ub: [f64; 3],
    w: [f64; 3],
}

fn link(a: f64, b: f64, ad: f64, bd: f64) -> Link {
    let (sa, ca) = sin_cos(a);
    let (sb, cb) = sin_cos(b);
    let u = [sa * cb, ca * cb, sb];
    let ua = [ca * cb, -(sa * cb), 0.0];
    let ub = [-(sa * sb), -(ca * sb), cb];
    let (a2, ab, b2) = (ad * ad, ad * bd, bd * bd);
    // u_aa ȧ² + u_bb ḃ² = −(sa cb, ca cb, ·)(ȧ² + ḃ²) on x, y (u_aa and u_bb share them),
    // − sb ḃ² on z; 2 u_ab ȧ ḃ on x, y only.
    let r = a2 + b2;
    let w = [
        -(u[0] * r) - 2.0 * ca * sb * ab,
        -(u[1] * r) + 2.0 * sa * sb * ab,
        -(sb * b2),
    ];
    Link { u, ua, ub, w }
}

fn dot(a: &[f64; 3], b: &[f64; 3]) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}

/// The kinematics of the pendulum's points at (q, q̇): each point's Jacobian (column i:
/// ∂p_k/∂q_i) and its velocity-only acceleration c_k, so ṗ_k = J_k q̇ and
/// p̈_k = J_k q̈ + c_k.
pub(crate) struct Kinematics<const N: usize> {
    /// Point k's Jacobian columns (k = 0: hook, 1: payload; the single pendulum's
    /// payload is point 0).
    pub(crate) jac: [[[f64; 3]; N]; 2],
    /// Point k's velocity-only acceleration c_k.
    pub(crate) conv: [[f64; 3]; 2],
}

impl<const N: usize> Bridge<N> {
    /// The number of links (pendulum points): 2 for the double pendulum, 1 for the single.
    pub const LINKS: usize = (N - 3) / 2;

    /// The parameters.
    pub fn params(&self) -> &BridgeParams {
        &self.p
    }

    /// The mass at the end of link k.
    fn point_mass(&self, k: usize) -> f64 {
        if Self::LINKS == 2 && k == 0 {
            self.p.m1
        } else {
            self.p.m2
        }
    }

    /// The length of link k (the rope's is `q[2]`).
    fn length(&self, q: &[f64; N], k: usize) -> f64 {
        if k == 0 {
            q[2]
        } else {
            self.p.l2
        }
    }

    /// The Jacobians and velocity-only accelerations of the points (eqs B1–B3): point
    /// k's columns are those of point k − 1 plus its own link's.
    pub(crate) fn kinematics(&self, q: &[f64; N], qd: &[f64; N]) -> Kinematics<N> {
        let mut jac = [[[0.0; 3]; N]; 2];
        let mut conv = [[0.0; 3]; 2];
        let mut cols = [[0.0; 3]; N];
        cols[0] = [1.0, 0.0, 0.0];
        cols[1] = [0.0, 0.0, 1.0];
        let mut c = [0.0; 3];
        for k in 0..Self::LINKS {
            let (ia, ib) = (3 + 2 * k, 4 + 2 * k);
            let lk = link(q[ia], q[ib], qd[ia], qd[ib]);
            let len = self.length(q, k);
            for i in 0..3 {
                cols[ia][i] = len * lk.ua[i];
                cols[ib][i] = len * lk.ub[i];
                c[i] += len * lk.w[i];
            }
            if k == 0 {
                cols[2] = lk.u;
                // 2 l̇ u̇ of the hoisted rope.
                let ld2 = 2.0 * qd[2];
                for i in 0..3 {
                    c[i] += ld2 * (lk.ua[i] * qd[ia] + lk.ub[i] * qd[ib]);
                }
            }
            jac[k] = cols;
            conv[k] = c;
        }
        Kinematics { jac, conv }
    }

    /// The mass matrix M(q) and the rest h(q, q̇) of eq B2: M q̈ + h = τ.
    pub fn mass_matrix_and_bias(&self, q: &[f64; N], qd: &[f64; N]) -> ([[f64; N]; N], [f64; N]) {
        let kin = self.kinematics(q, qd);
        let mut m = [[0.0; N]; N];
        let mut h = [0.0; N];
        m[0][0] = self.p.trolley_mass;
        m[1][1] = self.p.trolley_mass + self.p.bridge_mass;
        let g = self.p.g;
        for k in 0..Self::LINKS {
            let mk = self.point_mass(k);
            let jk = &kin.jac[k];
            let mut r = kin.conv[k];
            r[1] -= g;
            for i in 0..N {
                h[i] += mk * dot(&jk[i], &r);
                for j in 0..N {
                    m[i][j] += mk * dot(&jk[i], &jk[j]);
                }
            }
        }
        (m, h)
    }

    /// q̈ under the trolley, bridge and hoist forces u = (fx, fz, fl) at (q, q̇), eq B2;
    /// `None` if the rope length is not positive, M is not positive definite or the
    /// result is not finite.
    pub fn accelerations(&self, q: &[f64; N], qd: &[f64; N], u: [f64; 3]) -> Option<[f64; N]> {
        if q[2].is_nan() || q[2] <= 0.0 {
            return None;
        }
        let (m, h) = self.mass_matrix_and_bias(q, qd);
        let mut rhs = h.map(|v| -v);
        for i in 0..3 {
            rhs[i] += u[i];
        }
        let a = cholesky_solve(&m, &rhs)?;
        a.iter().all(|v| v.is_finite()).then_some(a)
    }

    /// The generalized forces τ = M q̈ + h that give q̈ = `qdd` at (q, q̇): rows 0–2 are the
    /// actuator forces (fx, fz, fl), the swing rows the residuals (zero for a motion the
    /// crane can make).
    pub fn generalized_forces(&self, q: &[f64; N], qd: &[f64; N], qdd: &[f64; N]) -> [f64; N] {
        let (m, mut h) = self.mass_matrix_and_bias(q, qd);
        for i in 0..N {
            for j in 0..N {
                h[i] += m[i][j] * qdd[j];
            }
        }
        h
    }

    /// The hook and payload positions (x, y down, z); the single pendulum's hook is its
    /// payload.
    pub fn positions(&self, q: &[f64; N]) -> [[f64; 3]; 2] {
        let mut p = [q[0], 0.0, q[1]];
        let mut out = [[0.0; 3]; 2];
        for k in 0..Self::LINKS {
            let lk = link(q[3 + 2 * k], q[4 + 2 * k], 0.0, 0.0);
            let len = self.length(q, k);
            for i in 0..3 {
                p[i] += len * lk.u[i];
            }
            out[k] = p;
        }
        if Self::LINKS == 1 {
            out[1] = out[0];
        }
        out
    }

    /// The hook and payload velocities J_k q̇ (the single pendulum's twice).
    pub fn velocities(&self, q: &[f64; N], qd: &[f64; N]) -> [[f64; 3]; 2] {
        let kin = self.kinematics(q, qd);
        let mut v = [[0.0; 3]; 2];
        for (k, vk) in v.iter_mut().enumerate().take(Self::LINKS) {
            for i in 0..N {
                for d in 0..3 {
                    vk[d] += kin.jac[k][i][d] * qd[i];
                }
            }
        }
        if Self::LINKS == 1 {
            v[1] = v[0];
        }
        v
    }

    /// The hook and payload accelerations J_k q̈ + c_k (the single pendulum's twice).
    pub fn point_accelerations(
        &self,
        q: &[f64; N],
        qd: &[f64; N],
        qdd: &[f64; N],
    ) -> [[f64; 3]; 2] {
        let kin = self.kinematics(q, qd);
        let mut a = kin.conv;
        for (k, ak) in a.iter_mut().enumerate().take(Self::LINKS) {
            for i in 0..N {
                for d in 0..3 {
                    ak[d] += kin.jac[k][i][d] * qdd[i];
                }
            }
        }
        if Self::LINKS == 1 {
            a[1] = a[0];
        }
        a
    }

    /// The kinetic energy T: drives plus the pendulum's points.
    pub fn kinetic_energy(&self, q: &[f64; N], qd: &[f64; N]) -> f64 {
        let v = self.velocities(q, qd);
        let p = &self.p;
        let mut t = 0.5 * p.trolley_mass * (qd[0] * qd[0] + qd[1] * qd[1])
            + 0.5 * p.bridge_mass * qd[1] * qd[1];
        for (k, vk) in v.iter().enumerate().take(Self::LINKS) {
            t += 0.5 * self.point_mass(k) * dot(vk, vk);
        }
        t
    }

    /// The potential energy V = −g Σ m_k y_k (y downward).
    pub fn potential_energy(&self, q: &[f64; N]) -> f64 {
        let pos = self.positions(q);
        (0..Self::LINKS)
            .map(|k| -self.p.g * self.point_mass(k) * pos[k][1])
            .sum()
    }

    /// The total energy T + V (conserved when τ = 0).
    pub fn energy(&self, q: &[f64; N], qd: &[f64; N]) -> f64 {
        self.kinetic_energy(q, qd) + self.potential_energy(q)
    }

    /// The swing of link k from the vertical, rad ([`swing_from_vertical`] of its angles).
    pub fn swing(&self, q: &[f64; N], k: usize) -> f64 {
        swing_from_vertical(q[3 + 2 * k], q[4 + 2 * k])
    }
}

/// The angle φ of the direction u(a, b) from the vertical, cos φ = cos a cos b, by atan2
/// (accurate near 0, where acos is not).
pub fn swing_from_vertical(a: f64, b: f64) -> f64 {
    let (sa, ca) = sin_cos(a);
    let (sb, cb) = sin_cos(b);
    (sa * cb).hypot(sb).atan2(ca * cb)
}

/// The chart's angles (a, b) of a direction `u` (x, y down, z; any length > 0 with
/// u_y > 0 for a hanging rope): a = atan2(u_x, u_y), b = asin(u_z / |u|).
pub fn angles_of(u: [f64; 3]) -> (f64, f64) {
    let n = dot(&u, &u).sqrt();
    (u[0].atan2(u[1]), (u[2] / n).asin())
}

/// Solves M a = r for a symmetric positive-definite M by Cholesky (M = L Lᵀ); `None` if M
/// is not positive definite (or not finite).
fn cholesky_solve<const N: usize>(m: &[[f64; N]; N], r: &[f64; N]) -> Option<[f64; N]> {
    let mut l = [[0.0; N]; N];
    for j in 0..N {
        let mut d = m[j][j];
        for k in 0..j {
            d -= l[j][k] * l[j][k];
        }
        // Not positive, or NaN: M is not positive definite.
        if d.is_nan() || d <= 0.0 {
            return None;
        }
        let d = d.sqrt();
        l[j][j] = d;
        for i in j + 1..N {
            let mut s = m[i][j];
            for k in 0..j {
                s -= l[i][k] * l[j][k];
            }
            l[i][j] = s / d;
        }
    }
    let mut y = *r;
    for i in 0..N {
        for k in 0..i {
            y[i] -= l[i][k] * y[k];
        }
        y[i] /= l[i][i];
    }
    for i in (0..N).rev() {
        for k in i + 1..N {
            y[i] -= l[k][i] * y[k];
        }
        y[i] /= l[i][i];
    }
    Some(y)
}

/// One recorded instant of [`simulate_bridge`]: time, q, q̇ and the inputs (fx, fz, fl)
/// at that instant.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct BridgeSample<const N: usize> {
    /// Time, s.
    pub t: f64,
    /// Generalized coordinates q.
    pub q: [f64; N],
    /// Their rates q̇.
    pub qd: [f64; N],
    /// The inputs (fx, fz, fl) at (t, q, q̇), N.
    pub u: [f64; 3],
}

/// Integrates `model` from (q0, q̇0) at t = 0 for `steps` classic RK4 steps of `dt` (the
/// planar simulator's scheme), with the inputs (fx, fz, fl) = `input(t, q, q̇)` evaluated
/// at every stage (a feedback law or a feedforward of t). Returns the steps + 1 samples
/// from t = 0, or [`Error::Diverged`] with the time and reason when a stage has l1 ≤ 0,
/// a singular mass matrix or non-finite values.
pub fn simulate_bridge<const N: usize>(
    model: &Bridge<N>,
    q0: [f64; N],
    qd0: [f64; N],
    dt: f64,
    steps: usize,
    mut input: impl FnMut(f64, &[f64; N], &[f64; N]) -> [f64; 3],
) -> Result<Vec<BridgeSample<N>>> {
    let mut f = |t: f64, q: &[f64; N], qd: &[f64; N]| -> Result<([f64; N], [f64; 3])> {
        let u = input(t, q, qd);
        let a = model
            .accelerations(q, qd, u)
            .ok_or_else(|| Error::Diverged {
                time: t,
                reason: if q[2] > 0.0 {
                    "non-finite accelerations (mass matrix singular or forces overflowed)"
                } else {
                    "rope length l1 <= 0"
                }
                .to_string(),
            })?;
        Ok((a, u))
    };
    let step = |q: &[f64; N], k: &[f64; N], h: f64| -> [f64; N] {
        std::array::from_fn(|i| h.mul_add(k[i], q[i]))
    };
    let (mut q, mut qd) = (q0, qd0);
    let mut out = Vec::with_capacity(steps + 1);
    for n in 0..=steps {
        let t = n as f64 * dt;
        let (a1, u) = f(t, &q, &qd)?;
        out.push(BridgeSample { t, q, qd, u });
        if n == steps {
            break;
        }
        // Stage derivatives of z = (q, q̇): (q̇_s, a_s).
        let (q2, v2) = (step(&q, &qd, 0.5 * dt), step(&qd, &a1, 0.5 * dt));
        let (a2, _) = f(t + 0.5 * dt, &q2, &v2)?;
        let (q3, v3) = (step(&q, &v2, 0.5 * dt), step(&qd, &a2, 0.5 * dt));
        let (a3, _) = f(t + 0.5 * dt, &q3, &v3)?;
        let (q4, v4) = (step(&q, &v3, dt), step(&qd, &a3, dt));
        let (a4, _) = f(t + dt, &q4, &v4)?;
        let h6 = dt / 6.0;
        for i in 0..N {
            q[i] = h6.mul_add(2.0f64.mul_add(v2[i] + v3[i], qd[i]) + v4[i], q[i]);
            qd[i] = h6.mul_add(2.0f64.mul_add(a2[i] + a3[i], a1[i]) + a4[i], qd[i]);
        }
        if !(q.iter().chain(qd.iter()).all(|v| v.is_finite())) {
            return Err(Error::Diverged {
                time: t + dt,
                reason: "non-finite state".to_string(),
            });
        }
    }
    Ok(out)
}

#[cfg(test)]
#[path = "bridge_tests.rs"]
mod tests;
