//! The crane models: their parameters ([`Params`]), the loads beyond the actuators
//! ([`Loads`]), and the seam the integrator and the drives call (`Model`): a model's
//! generalized coordinates, its equations of motion (q̈ under the actuator forces, with
//! and without loads), its inverse dynamics and its hook and payload positions.
//!
//! * [`double`]: the double pendulum of the paper, eqs (1)–(4), q = (x, l1, θ1, θ2);
//! * [`single`]: the single pendulum (no hook), q = (x, l, θ);
//! * [`bridge`]: the bridge crane in 3D (trolley x, bridge z, hoist), double pendulum
//!   q = (x, z, l1, a1, b1, a2, b2) or single q = (x, z, l, a, b), each rope's direction
//!   (sin a cos b, cos a cos b, sin b); its own value type with three inputs, not (yet)
//!   behind the `Model` seam;
//! * [`trig`]: the swing angles' trigonometry both use.
//!
//! [`crate::dynamics`] is the double pendulum's older path (every item re-exported).

pub mod bridge;
pub mod double;
pub mod single;
pub mod trig;

use crate::scenario::{Crane, CraneModel};
use trig::Trig;

/// Physical parameters (m, m1, m2, l2, g) and the pendulum model.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Params {
    /// Double (eqs 1–4) or single pendulum ([`crate::single`]; then m1 = l2 = 0).
    pub model: CraneModel,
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

impl Params {
    /// The double pendulum's parameters m, m1, m2, l2, g.
    pub fn double(m: f64, m1: f64, m2: f64, l2: f64, g: f64) -> Self {
        Self {
            model: CraneModel::Double,
            m,
            m1,
            m2,
            l2,
            g,
        }
    }

    /// A single pendulum's parameters: trolley mass m, payload mass m2, gravity g (no
    /// hook: m1 = l2 = 0, so the payload positions and the energy of this module are the
    /// single pendulum's).
    pub fn single(m: f64, m2: f64, g: f64) -> Self {
        Self {
            model: CraneModel::Single,
            m,
            m1: 0.0,
            m2,
            l2: 0.0,
            g,
        }
    }
}

impl From<&Crane> for Params {
    fn from(c: &Crane) -> Self {
        match c.model {
            CraneModel::Double => Self::double(
                c.trolley_mass,
                c.hook_mass,
                c.payload_mass,
                c.sling_length,
                c.gravity,
            ),
            CraneModel::Single => Self::single(c.trolley_mass, c.payload_mass, c.gravity),
        }
    }
}

/// Generalized forces beyond the actuators (module docs): viscous damping of trolley,
/// hoist and joints, Coulomb friction of trolley and hoist, and a horizontal force on the
/// payload. All zero: the ideal crane.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Loads {
    /// cx: trolley friction, N·s/m.
    pub trolley_damping: f64,
    /// cl: hoist friction, N·s/m.
    pub hoist_damping: f64,
    /// cs: damping of each joint, N·m·s/rad.
    pub swing_damping: f64,
    /// Fx: Coulomb friction of the trolley, N (the force −Fx tanh(ẋ / v_s), [`coulomb`]).
    pub trolley_friction: f64,
    /// Fl: Coulomb friction of the hoist, N (the force −Fl tanh(l̇1 / v_s) on the rope).
    pub hoist_friction: f64,
    /// F: horizontal force on the payload, N.
    pub payload_force: f64,
}

/// v_s of the smooth Coulomb friction model (m/s): the friction force of a drive of
/// Coulomb force Fc at velocity v is Fc tanh(v / v_s) against the motion ([`coulomb`]).
/// At |v| ≥ 3 v_s (3 cm/s) it is within 0.5 % of Fc; near rest it acts as a viscous
/// damping Fc / v_s, which the simulator's step check counts. A smooth model, not
/// stick–slip: the fixed-step RK4 integrates it without events, and a drive at rest
/// under a force below Fc creeps (at the speed where Fc tanh(v / v_s) balances it)
/// instead of sticking.
pub const FRICTION_VELOCITY: f64 = 0.01;

/// The magnitude-signed Coulomb friction Fc tanh(v / v_s) ([`FRICTION_VELOCITY`]) of a
/// drive at velocity v: the force it takes away along v (0 exactly when Fc = 0, so that a
/// plant without friction gives the bits it gives without this term). `libm`'s tanh, the
/// same bits on every platform.
#[inline(always)]
pub fn coulomb(fc: f64, v: f64) -> f64 {
    if fc == 0.0 {
        0.0
    } else {
        fc * libm::tanh(v / FRICTION_VELOCITY)
    }
}

/// A crane model's equations of motion on its own generalized coordinates q (the trolley
/// position x, the rope length, the swing angles), as the integrator's stages call them:
/// the constants of one parameter set (`Self`), q̈ under the actuator forces (fx on the
/// trolley, fl along the rope) with and without [`Loads`], the actuator forces of a
/// motion (the inverse dynamics of the actuated rows), and the hook and payload
/// positions. A stage computes the trigonometry of its angles once ([`Model::trig`]) and
/// passes it to every call. No call checks its input: l ≤ 0 gives garbage.
///
/// The double pendulum (`double::Solver`, 4 coordinates) and the single pendulum
/// ([`single::Solver`], 3) implement it; each method is the model's own closed form, so
/// a call through the trait gives the bits of the direct one.
pub(crate) trait Model: Copy {
    /// The number of generalized coordinates; a state (q, q̇) has twice as many values.
    const DOF: usize;
    /// q, q̇ or q̈: [`Model::DOF`] values.
    type Coords: Copy;

    /// The constants of the parameter set `p`.
    fn new(p: &Params) -> Self;

    /// The trigonometry of the swing angles of `q`.
    fn trig(q: &Self::Coords) -> Trig;

    /// q̈ under (fx, fl) at (q, q̇) on the ideal crane.
    fn accel(
        &self,
        t: &Trig,
        q: &Self::Coords,
        qd: &Self::Coords,
        fx: f64,
        fl: f64,
    ) -> Self::Coords;

    /// q̈ under (fx, fl) and the generalized forces of `loads` at (q, q̇).
    #[allow(clippy::too_many_arguments)]
    fn accel_loaded(
        &self,
        t: &Trig,
        q: &Self::Coords,
        qd: &Self::Coords,
        fx: f64,
        fl: f64,
        loads: &Loads,
    ) -> Self::Coords;

    /// (fx, fl) that give q̈ = `qdd` at (q, q̇) on the ideal crane.
    fn inverse_dynamics(
        &self,
        t: &Trig,
        q: &Self::Coords,
        qd: &Self::Coords,
        qdd: &Self::Coords,
    ) -> (f64, f64);

    /// (fx, fl) that give q̈ = `qdd` at (q, q̇) against `loads`.
    fn inverse_dynamics_loaded(
        &self,
        t: &Trig,
        q: &Self::Coords,
        qd: &Self::Coords,
        qdd: &Self::Coords,
        loads: &Loads,
    ) -> (f64, f64);

    /// Hook and payload positions (x1, y1, x2, y2), y downward (a single pendulum's hook
    /// is its payload).
    fn positions(&self, t: &Trig, q: &Self::Coords) -> [f64; 4];
}

#[cfg(test)]
mod tests {
    use super::*;

    fn bits<const N: usize>(v: [f64; N]) -> [u64; N] {
        v.map(f64::to_bits)
    }

    #[test]
    fn the_model_seam_gives_each_models_own_bits() {
        let dp = Params::double(20.0, 5.0, 1.0, 0.4, 9.8);
        let sp = Params::single(20.0, 1.0, 9.8);
        let (d, s) = (double::Solver::new(&dp), single::Solver::new(&sp));
        assert_eq!(
            (
                <double::Solver as Model>::DOF,
                <single::Solver as Model>::DOF
            ),
            (4, 3)
        );
        let mut rng = crate::random::Stream::new(0x0dd_ba11_cafe_f00d, 0);
        for i in 0..2000 {
            let r = [0.05, 0.2, 1.0][i % 3];
            let loads = Loads {
                trolley_damping: rng.uniform_in(0.0, 20.0),
                hoist_damping: rng.uniform_in(0.0, 20.0),
                swing_damping: rng.uniform_in(0.0, 5.0),
                trolley_friction: rng.uniform_in(0.0, 10.0),
                hoist_friction: rng.uniform_in(0.0, 10.0),
                payload_force: rng.uniform_in(-10.0, 10.0),
            };
            let (fx, fl) = (rng.uniform_in(-20.0, 20.0), rng.uniform_in(-400.0, 0.0));
            // The double pendulum against its public free functions.
            let q = [
                rng.uniform_in(-1.0, 3.0),
                rng.uniform_in(0.2, 5.0),
                rng.uniform_in(-r, r),
                rng.uniform_in(-r, r),
            ];
            let qd: [f64; 4] = std::array::from_fn(|_| rng.uniform_in(-1.0, 1.0));
            let t = <double::Solver as Model>::trig(&q);
            assert_eq!(t, trig::trig(q[2], q[3]));
            let a = d.accel(&t, &q, &qd, fx, fl);
            assert_eq!(
                bits(a),
                bits(double::accelerations(&dp, &q, &qd, fx, fl).unwrap())
            );
            let al = d.accel_loaded(&t, &q, &qd, fx, fl, &loads);
            let want = double::accelerations_loaded(&dp, &q, &qd, fx, fl, &loads).unwrap();
            assert_eq!(bits(al), bits(want));
            let f = d.inverse_dynamics(&t, &q, &qd, &a);
            let want = double::actuator_forces(&dp, &q, &qd, &a);
            assert_eq!(bits([f.0, f.1]), bits([want.0, want.1]));
            let fl_ = d.inverse_dynamics_loaded(&t, &q, &qd, &al, &loads);
            let want = d.actuator_forces_loaded(&t, q[1], &qd, &al, &loads);
            assert_eq!(bits([fl_.0, fl_.1]), bits([want.0, want.1]));
            assert_eq!(bits(d.positions(&t, &q)), bits(double::positions(&dp, &q)));
            // The single pendulum against its public free functions (ideal = no loads).
            let q = [q[0], q[1], q[2]];
            let qd = [qd[0], qd[1], qd[2]];
            let t = <single::Solver as Model>::trig(&q);
            let none = Loads::default();
            let a = s.accel(&t, &q, &qd, fx, fl);
            let want = single::accelerations(&sp, &q, &qd, fx, fl, &none).unwrap();
            assert_eq!(bits(a), bits(want));
            let al = s.accel_loaded(&t, &q, &qd, fx, fl, &loads);
            let want = single::accelerations(&sp, &q, &qd, fx, fl, &loads).unwrap();
            assert_eq!(bits(al), bits(want));
            let f = s.inverse_dynamics_loaded(&t, &q, &qd, &al, &loads);
            let want = single::actuator_forces(&sp, &q, &qd, &al, &loads);
            assert_eq!(bits([f.0, f.1]), bits([want.0, want.1]));
            let f0 = s.inverse_dynamics(&t, &q, &qd, &a);
            let want = single::actuator_forces(&sp, &q, &qd, &a, &none);
            assert_eq!(bits([f0.0, f0.1]), bits([want.0, want.1]));
            // The single pendulum's payload is at x + l sin θ, l cos θ, and is its hook.
            let p = s.positions(&t, &q);
            assert_eq!(bits([p[0], p[1]]), bits([p[2], p[3]]));
            assert!((p[2] - (q[0] + q[1] * q[2].sin())).abs() < 1e-12);
            assert!((p[3] - q[1] * q[2].cos()).abs() < 1e-12);
            // Forces invert accelerations in both models.
            assert!((f.0 - fx).abs() < 1e-9 && (f.1 - fl).abs() < 1e-9, "{f:?}");
        }
    }
}
