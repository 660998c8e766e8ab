//! The single-pendulum drives of the step loop ([`crate::single`]): the 8-state layout
//! of the double pendulum with θ1 ≡ θ2 ≡ θ (both slots carry the same value and
//! derivative, so they stay equal bit for bit), so that the observation, the metrics and
//! the series are those of the double pendulum's loop. One drive per controller: `pd`,
//! `flatness_pd` (the feedforward of the single maps, [`crate::single::crane_state`]),
//! `prescribed`, `lqr` (gains of the single pendulum linearized about hanging,
//! [`super::lqr`]); [`super::simulate`] dispatches to them.

use std::marker::PhantomData;

use super::tracker::{self, ForceLaw};
use super::{forced_admissible, Drive, Env, Prescribed, Stage};
use crate::error::Result;
use crate::model::single::Solver;
use crate::model::{Loads, Model};
use crate::plan::{Plan, Reference};

/// The derivative of the 8-state z from the single pendulum's (ẋ, l̇, θ̇) and
/// accelerations (ẍ, l̈, θ̈).
#[inline(always)]
fn derivative(v: [f64; 3], a: [f64; 3]) -> [f64; 8] {
    [v[0], v[1], v[2], v[2], a[0], a[1], a[2], a[2]]
}

/// The force-driven stage of the single pendulum under (fx, fl) and `loads`.
#[inline(always)]
fn force_stage(e: &Env, z: &[f64; 8], (fx, fl): (f64, f64), loads: &Loads) -> Stage {
    let q = [z[0], z[1], z[2]];
    let trig = Solver::trig(&q);
    let v = [z[4], z[5], z[6]];
    let a = e.single.accel_loaded(&trig, &q, &v, fx, fl, loads);
    Stage {
        k: derivative(v, a),
        fx,
        fl,
        trig,
        ok: z[1] > 0.0 && bounded(z),
    }
}

/// Whether the angles and rates of z are within 1e12 (rad, m/s, rad/s). The single
/// pendulum's accelerations are polynomial in the state with no division that could
/// overflow, so an unstable run stays finite far beyond any physical motion (a trolley
/// error of 4e199 m was reported as a result); beyond this bound it has diverged.
/// Positions are not bounded: the task may lie far from the origin.
#[inline(always)]
fn bounded(z: &[f64; 8]) -> bool {
    z[2..].iter().all(|v| v.abs() <= 1e12)
}

/// The forces of the law `L` drive the single pendulum.
pub(super) struct SingleForced<L>(PhantomData<L>);

impl<L: ForceLaw> Drive for SingleForced<L> {
    const FEEDFORWARD: bool = L::FEEDFORWARD;

    #[inline(always)]
    fn stage(e: &Env, z: &[f64; 8], r: &Reference) -> Stage {
        let f = tracker::forces::<L>(&e.gains, e.m12g, [z[0], z[1]], [z[4], z[5]], r);
        force_stage(e, z, f, &Loads::default())
    }

    #[inline(always)]
    fn stage_loaded(e: &Env, z: &[f64; 8], r: &Reference) -> Stage {
        let f = tracker::forces::<L>(&e.gains, e.m12g, [z[0], z[1]], [z[4], z[5]], r);
        force_stage(e, z, f, &e.loads)
    }

    #[inline(always)]
    fn admissible(s: &Stage) -> bool {
        forced_admissible(s)
    }
}

/// `lqr` on the single pendulum: the feedforward of the single maps minus K(l) e with
/// the single pendulum's gains ([`super::lqr::gain`]; the θ1 columns are 0).
pub(super) struct SingleLqr;

impl Drive for SingleLqr {
    const FEEDFORWARD: bool = true;

    fn prepare(e: &mut Env, plan: &Plan, control: &crate::scenario::Control) -> Result<()> {
        <super::lqr::Lqr as Drive>::prepare(e, plan, control)
    }

    #[inline(always)]
    fn stage(e: &Env, z: &[f64; 8], r: &Reference) -> Stage {
        force_stage(e, z, lqr_forces(e, z, r), &Loads::default())
    }

    #[inline(always)]
    fn stage_loaded(e: &Env, z: &[f64; 8], r: &Reference) -> Stage {
        force_stage(e, z, lqr_forces(e, z, r), &e.loads)
    }

    #[inline(always)]
    fn admissible(s: &Stage) -> bool {
        forced_admissible(s)
    }
}

/// The forces of the `lqr` law at state z on reference r.
#[inline(always)]
fn lqr_forces(e: &Env, z: &[f64; 8], r: &Reference) -> (f64, f64) {
    let q = [z[0], z[1], z[2], z[3]];
    let qd = [z[4], z[5], z[6], z[7]];
    super::lqr::forces(&e.lqr, &e.gains, q, qd, r)
}

/// `prescribed` on the single pendulum: x(t), l(t) follow the reference exactly and only
/// θ is integrated; the forces reported are the actuators' on that motion.
pub(super) struct SinglePrescribed;

impl SinglePrescribed {
    #[inline(always)]
    fn stage_with(e: &Env, z: &[f64; 8], r: &Reference, loads: &Loads) -> Stage {
        let q = [r.x[0], r.l1[0], z[2]];
        let trig = Solver::trig(&q);
        let (l, ld) = (r.l1[0], r.l1[1]);
        let v = [r.x[1], ld, z[6]];
        let gq = Solver::generalized(&trig, l, &v, loads);
        let thdd = e.single.swing_acceleration(&trig, l, &v, r.x[2], gq[2]);
        let a = [r.x[2], r.l1[2], thdd];
        let (fx, fl) = e.single.inverse_dynamics_loaded(&trig, &q, &v, &a, loads);
        Stage {
            k: derivative(v, a),
            fx,
            fl,
            trig,
            ok: l > 0.0 && bounded(z),
        }
    }
}

impl Drive for SinglePrescribed {
    const FEEDFORWARD: bool = false;

    #[inline(always)]
    fn stage(e: &Env, z: &[f64; 8], r: &Reference) -> Stage {
        Self::stage_with(e, z, r, &Loads::default())
    }

    /// Damping and the payload force act on the swing (trolley and hoist are kinematic);
    /// the forces reported are the actuators' against them.
    #[inline(always)]
    fn stage_loaded(e: &Env, z: &[f64; 8], r: &Reference) -> Stage {
        Self::stage_with(e, z, r, &e.loads)
    }

    #[inline(always)]
    fn admissible(s: &Stage) -> bool {
        s.ok && s.k[6].is_finite()
    }

    #[inline(always)]
    fn observed(z: &[f64; 8], r: &Reference) -> ([f64; 4], [f64; 4]) {
        <Prescribed as Drive>::observed(z, r)
    }

    #[inline(always)]
    fn pin(zn: &mut [f64; 8], re: &Reference) {
        <Prescribed as Drive>::pin(zn, re)
    }
}
