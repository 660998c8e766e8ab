//! What a controller makes of one RK4 stage: the run's constants ([`Env`]), a stage's
//! derivative and forces ([`Stage`]), the [`Drive`] trait the step loop is generic over,
//! and the double pendulum's drives: [`Forced`] (a force law of [`super::tracker`]),
//! [`Prescribed`] (kinematic trolley and hoist) and [`Loaded`] (any drive on the loaded
//! plant). The `lqr` drive is in [`super::lqr`], the single pendulum's in `single`.

use std::marker::PhantomData;

use super::lqr;
use super::tracker::{self, ForceLaw};
use crate::error::Result;
use crate::model::double::Solver;
use crate::model::trig::Trig;
use crate::model::{Loads, Model, Params};
use crate::plan::{Plan, Reference};
use crate::scenario::Control;

/// What one stage needs besides the state and the reference: constants of the run.
pub(super) struct Env {
    /// The plant's dynamics.
    pub(super) solver: Solver,
    /// The controller's gains and saturations (a copy: no pointer to chase per stage).
    pub(super) gains: Control,
    /// (m1 + m2) g of the planning crane, the static hoist compensation of `pd`.
    pub(super) m12g: f64,
    /// The gain schedule of `lqr` (empty for the other controllers).
    pub(super) lqr: lqr::Schedule,
    /// The plant's damping and the payload force of the current step (read by the
    /// [`Loaded`] drives only).
    pub(super) loads: Loads,
    /// The plant's dynamics as a single pendulum (read by the single-pendulum drives
    /// only, [`single`]).
    pub(super) single: crate::single::Solver,
}

impl Env {
    /// The run of the plant `p` under the controller whose model is the planning crane
    /// `model` (the scenario's `crane`).
    pub(super) fn new(p: &Params, model: &Params, control: &Control, loads: Loads) -> Self {
        Self {
            solver: <Solver as Model>::new(p),
            gains: control.clone(),
            m12g: (model.m1 + model.m2) * model.g,
            lqr: lqr::Schedule::default(),
            loads,
            single: <crate::single::Solver as Model>::new(p),
        }
    }
}

/// One stage of RK4: ż, the forces applied, the trigonometry of the stage's angles and
/// whether the stage is admissible (l1 > 0 for the force-driven controllers, a positive
/// definite swing block for `prescribed`).
pub(super) struct Stage {
    pub(super) k: [f64; 8],
    pub(super) fx: f64,
    pub(super) fl: f64,
    pub(super) trig: Trig,
    pub(super) ok: bool,
}

/// What a controller makes of one RK4 stage: one impl per [`Controller`], so that the
/// step loop, generic over it, is specialized for each.
pub(super) trait Drive {
    /// Whether the stages read the references' feedforward forces.
    const FEEDFORWARD: bool;
    /// Whether the stages apply the plant's loads ([`Env::loads`]), so that the step
    /// loop sets the payload force of each step.
    const LOADED: bool = false;

    /// Completes the run's constants for this controller, once before the first step.
    fn prepare(_e: &mut Env, _plan: &Plan, _control: &Control) -> Result<()> {
        Ok(())
    }

    /// ż at one stage, unchecked (see [`Stage::ok`] and [`Drive::admissible`]).
    fn stage(e: &Env, z: &[f64; 8], r: &Reference) -> Stage;

    /// [`Drive::stage`] with the generalized forces of [`Env::loads`].
    fn stage_loaded(e: &Env, z: &[f64; 8], r: &Reference) -> Stage;

    /// Whether a stage has a derivative (the conditions under which the dynamics' solves
    /// return `Some`).
    fn admissible(s: &Stage) -> bool;

    /// Trolley and rope coordinates (q, q̇) as observed at state z on reference r.
    #[inline(always)]
    fn observed(z: &[f64; 8], _r: &Reference) -> ([f64; 4], [f64; 4]) {
        ([z[0], z[1], z[2], z[3]], [z[4], z[5], z[6], z[7]])
    }

    /// Corrects the new state of a step whose end reference is `re` (kinematic inputs).
    #[inline(always)]
    fn pin(_zn: &mut [f64; 8], _re: &Reference) {}
}

/// The forces of the law `L` drive eqs (1)–(4); a stage is admissible with l1 > 0 and
/// finite accelerations.
pub(super) struct Forced<L>(PhantomData<L>);

impl<L: ForceLaw> Drive for Forced<L> {
    const FEEDFORWARD: bool = L::FEEDFORWARD;

    #[inline(always)]
    fn stage(e: &Env, z: &[f64; 8], r: &Reference) -> Stage {
        let f = tracker::forces::<L>(&e.gains, e.m12g, [z[0], z[1]], [z[4], z[5]], r);
        force_stage(e, z, f)
    }

    #[inline(always)]
    fn stage_loaded(e: &Env, z: &[f64; 8], r: &Reference) -> Stage {
        let f = tracker::forces::<L>(&e.gains, e.m12g, [z[0], z[1]], [z[4], z[5]], r);
        force_stage_loaded(e, z, f)
    }

    #[inline(always)]
    fn admissible(s: &Stage) -> bool {
        forced_admissible(s)
    }
}

/// The stage of a force-driven controller applying `(fx, fl)` at state z.
#[inline(always)]
pub(super) fn force_stage(e: &Env, z: &[f64; 8], (fx, fl): (f64, f64)) -> Stage {
    let (q, qd) = coords(z);
    let trig = Solver::trig(&q);
    let a = e.solver.accel(&trig, &q, &qd, fx, fl);
    Stage {
        k: [z[4], z[5], z[6], z[7], a[0], a[1], a[2], a[3]],
        fx,
        fl,
        trig,
        ok: z[1] > 0.0,
    }
}

/// [`force_stage`] with the generalized forces of [`Env::loads`].
#[inline(always)]
pub(super) fn force_stage_loaded(e: &Env, z: &[f64; 8], (fx, fl): (f64, f64)) -> Stage {
    let (q, qd) = coords(z);
    let trig = Solver::trig(&q);
    let a = e.solver.accel_loaded(&trig, &q, &qd, fx, fl, &e.loads);
    Stage {
        k: [z[4], z[5], z[6], z[7], a[0], a[1], a[2], a[3]],
        fx,
        fl,
        trig,
        ok: z[1] > 0.0,
    }
}

// The state z = (q, q̇) of the step loop is the double pendulum's.
const _: () = assert!(2 * <Solver as Model>::DOF == 8);

/// The double pendulum's (q, q̇) of the state z.
#[inline(always)]
pub(super) fn coords(z: &[f64; 8]) -> ([f64; 4], [f64; 4]) {
    ([z[0], z[1], z[2], z[3]], [z[4], z[5], z[6], z[7]])
}

/// A force-driven stage is admissible with l1 > 0 and finite accelerations.
#[inline(always)]
pub(super) fn forced_admissible(s: &Stage) -> bool {
    s.ok && s.k[4..].iter().all(|v| v.is_finite())
}

/// The drive `D` on the loaded plant: every stage is [`Drive::stage_loaded`].
pub(super) struct Loaded<D>(PhantomData<D>);

impl<D: Drive> Drive for Loaded<D> {
    const FEEDFORWARD: bool = D::FEEDFORWARD;
    const LOADED: bool = true;

    fn prepare(e: &mut Env, plan: &Plan, control: &Control) -> Result<()> {
        D::prepare(e, plan, control)
    }

    #[inline(always)]
    fn stage(e: &Env, z: &[f64; 8], r: &Reference) -> Stage {
        D::stage_loaded(e, z, r)
    }

    #[inline(always)]
    fn stage_loaded(e: &Env, z: &[f64; 8], r: &Reference) -> Stage {
        D::stage_loaded(e, z, r)
    }

    #[inline(always)]
    fn admissible(s: &Stage) -> bool {
        D::admissible(s)
    }

    #[inline(always)]
    fn observed(z: &[f64; 8], r: &Reference) -> ([f64; 4], [f64; 4]) {
        D::observed(z, r)
    }

    #[inline(always)]
    fn pin(zn: &mut [f64; 8], re: &Reference) {
        D::pin(zn, re)
    }
}

/// `prescribed`: x(t), l1(t) follow the reference exactly and only the swing is
/// integrated, eqs (3)–(4); the forces reported are those of eqs (1)–(2) on that motion.
pub(super) struct Prescribed;

impl Drive for Prescribed {
    const FEEDFORWARD: bool = false;

    #[inline(always)]
    fn stage(e: &Env, z: &[f64; 8], r: &Reference) -> Stage {
        let trig = Solver::trig(&[r.x[0], r.l1[0], z[2], z[3]]);
        let (l1, l1d) = (r.l1[0], r.l1[1]);
        let (a, ok) = e
            .solver
            .swing_accelerations(&trig, l1, l1d, z[6], z[7], r.x[2], r.l1[2]);
        let (fx, fl) = e.solver.inverse_dynamics(
            &trig,
            &[r.x[0], l1, z[2], z[3]],
            &[r.x[1], l1d, z[6], z[7]],
            &[r.x[2], r.l1[2], a[0], a[1]],
        );
        Stage {
            k: [r.x[1], l1d, z[6], z[7], r.x[2], r.l1[2], a[0], a[1]],
            fx,
            fl,
            trig,
            ok,
        }
    }

    /// Damping and the payload force act on the swing rows only (trolley and hoist are
    /// kinematic); the forces reported are the actuators' against them.
    #[inline(always)]
    fn stage_loaded(e: &Env, z: &[f64; 8], r: &Reference) -> Stage {
        let trig = Solver::trig(&[r.x[0], r.l1[0], z[2], z[3]]);
        let (l1, l1d) = (r.l1[0], r.l1[1]);
        let qd = [r.x[1], l1d, z[6], z[7]];
        let (a, ok) = e
            .solver
            .swing_accelerations_loaded(&trig, l1, &qd, r.x[2], r.l1[2], &e.loads);
        let (fx, fl) = e.solver.inverse_dynamics_loaded(
            &trig,
            &[r.x[0], l1, z[2], z[3]],
            &qd,
            &[r.x[2], r.l1[2], a[0], a[1]],
            &e.loads,
        );
        Stage {
            k: [r.x[1], l1d, z[6], z[7], r.x[2], r.l1[2], a[0], a[1]],
            fx,
            fl,
            trig,
            ok,
        }
    }

    /// A positive definite swing block ([`Stage::ok`]).
    #[inline(always)]
    fn admissible(s: &Stage) -> bool {
        s.ok
    }

    /// The reference's trolley and rope coordinates.
    #[inline(always)]
    fn observed(z: &[f64; 8], r: &Reference) -> ([f64; 4], [f64; 4]) {
        ([r.x[0], r.l1[0], z[2], z[3]], [r.x[1], r.l1[1], z[6], z[7]])
    }

    /// Trolley and rope are kinematic: taken from the reference exactly.
    #[inline(always)]
    fn pin(zn: &mut [f64; 8], re: &Reference) {
        zn[0] = re.x[0];
        zn[1] = re.l1[0];
        zn[4] = re.x[1];
        zn[5] = re.l1[1];
    }
}
