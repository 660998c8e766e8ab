//! Exact flatness maps: crane states and forces from the flat outputs x2(t), y2(t).
//!
//! With y measured downward and the linearized relations of the paper,
//!
//! * l1 = y2 − l2                                               (12)
//! * θ2 = ẍ2 / (ÿ2 − g)                                         (22)
//! * θ1 = θ2 − m1 l2 θ̈2 / ((m1 + m2)(ÿ2 − g))                   (21)
//! * x  = x2 − l1 θ1 − l2 θ2                                    (11), i.e. (24)
//!
//! and the actuator forces fx, fl of the nonlinear eqs (1)–(2) evaluated along those states
//! (the feedforward of the `flatness_pd` controller). Every derivative is formed by jet
//! arithmetic ([`crate::jet`]) from the jets of x2 and y2; nothing is expanded by hand.
//!
//! Derivative budget: with x2, y2 known to order 7, ÿ2 − g and θ2 carry orders 0…5, θ1
//! (which needs θ̈2) orders 0…3, and x orders 0…3 (so x⁽³⁾ needs x2⁽⁷⁾ and y2⁽⁷⁾).

use crate::dynamics::{self, Params};
use crate::jet::Jet;
use crate::simd::multiversion;

/// Jet length used for time-domain maps: derivatives 0…7 of the flat outputs.
pub const ORDER: usize = 8;

/// Crane states along the plan at one instant (SI units, radians).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct CraneState {
    /// Trolley x, ẋ, ẍ, x⁽³⁾.
    pub x: [f64; 4],
    /// Rope length l1, l̇1, l̈1, l1⁽³⁾.
    pub l1: [f64; 4],
    /// Hook swing θ1, θ̇1, θ̈1.
    pub theta1: [f64; 3],
    /// Payload swing θ2, θ̇2, θ̈2.
    pub theta2: [f64; 3],
    /// Payload position x2, ẋ2 and depth y2, ẏ2.
    pub x2: [f64; 2],
    /// Payload depth y2, ẏ2.
    pub y2: [f64; 2],
    /// Trolley force fx of eq (1), N.
    pub fx: f64,
    /// Hoist force fl of eq (2), N (≈ −(m1 + m2) g at rest).
    pub fl: f64,
    /// ÿ2 − g: must stay < 0 (the maps are singular where it vanishes).
    pub denominator: f64,
}

/// Jets of θ2 (orders 0…5 valid), θ1 (0…3) and x (0…3) from the flat-output jets.
/// `g` may be a scaled gravity: the same formulas hold in normalized time τ with
/// `g → g T²` (see [`crate::constraints`]).
#[inline(always)]
pub fn angle_and_trolley_jets<const N: usize>(
    x2: &Jet<N>,
    y2: &Jet<N>,
    l2: f64,
    hook_ratio: f64,
    g: f64,
) -> (Jet<N>, Jet<N>, Jet<N>) {
    let x2dd = x2.derivative().derivative();
    let den = y2.derivative().derivative() - g;
    let theta2 = x2dd / den; // (22)
    let theta2dd = theta2.derivative().derivative();
    let theta1 = theta2 - (theta2dd / den).scale(hook_ratio); // (21)
    let l1 = *y2 - l2; // (12)
    let x = *x2 - l1 * theta1 - theta2.scale(l2); // (11)
    (theta2, theta1, x)
}

/// The full crane state from time-domain jets of x2 and y2 (derivatives 0…7). Runs in the
/// process's SIMD path ([`crate::simd`]).
pub fn crane_state(p: &Params, x2: &Jet<ORDER>, y2: &Jet<ORDER>) -> CraneState {
    crane_state_mv(p, x2, y2)
}

multiversion! {
    fn crane_state_mv(p: &Params, x2: &Jet<ORDER>, y2: &Jet<ORDER>) -> CraneState {
        crane_state_inline(p, x2, y2)
    }
}

/// [`crane_state`] inlined into the caller's SIMD path.
#[inline(always)]
pub(crate) fn crane_state_inline(p: &Params, x2: &Jet<ORDER>, y2: &Jet<ORDER>) -> CraneState {
    let hook_ratio = crate::kernel::hook_ratio(p.m1, p.m2, p.l2);
    let (th2, th1, x) = angle_and_trolley_jets(x2, y2, p.l2, hook_ratio, p.g);
    let xd = x.derivatives();
    let t1 = th1.derivatives();
    let t2 = th2.derivatives();
    let yd = y2.derivatives();
    let x2d = x2.derivatives();
    let l1 = [yd[0] - p.l2, yd[1], yd[2], yd[3]];
    let q = [xd[0], l1[0], t1[0], t2[0]];
    let qd = [xd[1], l1[1], t1[1], t2[1]];
    let qdd = [xd[2], l1[2], t1[2], t2[2]];
    let (fx, fl) = dynamics::actuator_forces(p, &q, &qd, &qdd);
    CraneState {
        x: [xd[0], xd[1], xd[2], xd[3]],
        l1,
        theta1: [t1[0], t1[1], t1[2]],
        theta2: [t2[0], t2[1], t2[2]],
        x2: [x2d[0], x2d[1]],
        y2: [yd[0], yd[1]],
        fx,
        fl,
        denominator: yd[2] - p.g,
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> Params {
        Params {
            model: crate::scenario::CraneModel::Double,
            m: 20.0,
            m1: 5.0,
            m2: 1.0,
            l2: 0.4,
            g: 9.8,
        }
    }

    fn poly(c: &[f64], t: f64) -> Jet<ORDER> {
        crate::basis::smoothstep::taylor_shift::<ORDER>(c, t)
    }

    #[test]
    fn static_payload_gives_rest_state() {
        let p = params();
        let s = crane_state(&p, &Jet::constant(1.0), &Jet::constant(2.6));
        assert_eq!(s.x[0], 1.0);
        assert_eq!(s.theta1[0], 0.0);
        assert!((s.l1[0] - 2.2).abs() < 1e-15);
        assert!((s.fl + 6.0 * 9.8).abs() < 1e-12);
        assert_eq!(s.fx, 0.0);
    }

    #[test]
    fn constant_acceleration_tilts_the_rope() {
        // x2 = a t²/2, y2 const: θ2 = θ1 = -a/g, x = x2 + (l1 + l2) a / g.
        let p = params();
        let a = 0.3;
        let s = crane_state(&p, &poly(&[0.0, 0.0, a / 2.0], 1.2), &Jet::constant(2.6));
        assert!((s.theta2[0] + a / 9.8).abs() < 1e-15);
        assert!((s.theta1[0] + a / 9.8).abs() < 1e-15);
        let x2 = a / 2.0 * 1.44;
        assert!((s.x[0] - (x2 + 2.6 * a / 9.8)).abs() < 1e-14);
        assert!((s.x[2] - a).abs() < 1e-14);
    }
}
