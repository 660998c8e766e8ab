//! What a controller makes of one RK4 stage: the run's constants ([`Env`]), a stage's
//! derivative and forces ([`Stage`]), the [`Drive`] trait the step loop is generic over,
//! and the drives of any crane model ([`SimModel`]): [`Forced`] (a force law of
//! [`super::tracker`]), [`Prescribed`] (kinematic trolley and hoist) and [`Loaded`] (any
//! drive on the loaded plant). The `lqr` drive is in [`super::lqr`].

use std::marker::PhantomData;

use super::lqr;
use super::state::SimModel;
use super::tracker::{self, ForceLaw};
use crate::error::Result;
use crate::model::trig::Trig;
use crate::model::{Loads, Params};
use crate::plan::{Plan, Reference};
use crate::scenario::Control;

/// What one stage needs besides the state and the reference: constants of the run on
/// model `M` (states of `S` values).
pub(super) struct Env<M, const S: usize> {
    /// The plant's dynamics.
    pub(super) solver: M,
    /// The controller's gains and saturations (a copy: no pointer to chase per stage).
    pub(super) gains: Control,
    /// (m1 + m2) g of the planning crane, the static hoist compensation of `pd`.
    pub(super) m12g: f64,
    /// The gain schedule of `lqr` (empty for the other controllers).
    pub(super) lqr: lqr::Schedule<S>,
    /// The plant's damping and the payload force of the current step (read by the
    /// [`Loaded`] drives only).
    pub(super) loads: Loads,
}

impl<M: SimModel<S>, const S: usize> Env<M, S> {
    /// The run of the plant `p` under the controller whose model is the planning crane
    /// `model` (the scenario's `crane`).
    pub(super) fn new(p: &Params, model: &Params, control: &Control, loads: Loads) -> Self {
        Self {
            solver: M::new(p),
            gains: control.clone(),
            m12g: (model.m1 + model.m2) * model.g,
            lqr: lqr::Schedule::default(),
            loads,
        }
    }
}

/// One stage of RK4: ż, the forces applied, the trigonometry of the stage's angles and
/// whether the stage is admissible (l1 > 0 for the force-driven controllers, a positive
/// definite swing block for `prescribed`).
pub(crate) struct Stage<const S: usize> {
    pub(crate) k: [f64; S],
    pub(crate) fx: f64,
    pub(crate) fl: f64,
    pub(crate) trig: Trig,
    pub(crate) ok: bool,
}

/// What a controller makes of one RK4 stage of model [`Drive::M`]: one impl per
/// [`Controller`](super::Controller), so that the step loop, generic over it, is
/// specialized for each.
pub(super) trait Drive<const S: usize> {
    /// The crane model integrated.
    type M: SimModel<S>;
    /// Whether the stages read the references' feedforward forces.
    const FEEDFORWARD: bool;
    /// Whether the stages apply the plant's loads ([`Env::loads`]), so that the step
    /// loop sets the payload force of each step.
    const LOADED: bool = false;

    /// Completes the run's constants for this controller, once before the first step.
    fn prepare(_e: &mut Env<Self::M, S>, _plan: &Plan, _control: &Control) -> Result<()> {
        Ok(())
    }

    /// ż at one stage, unchecked (see [`Stage::ok`] and [`Drive::admissible`]).
    fn stage(e: &Env<Self::M, S>, z: &[f64; S], r: &Reference) -> Stage<S>;

    /// [`Drive::stage`] with the generalized forces of [`Env::loads`].
    fn stage_loaded(e: &Env<Self::M, S>, z: &[f64; S], r: &Reference) -> Stage<S>;

    /// Whether a stage has a derivative (the conditions under which the dynamics' solves
    /// return `Some`).
    fn admissible(s: &Stage<S>) -> bool;

    /// Trolley and rope coordinates (q, q̇) as observed at state z on reference r
    /// ([`SimModel::observe`]).
    #[inline(always)]
    fn observed(z: &[f64; S], _r: &Reference) -> ([f64; 4], [f64; 4]) {
        Self::M::observe(z)
    }

    /// Corrects the new state of a step whose end reference is `re` (kinematic inputs).
    #[inline(always)]
    fn pin(_zn: &mut [f64; S], _re: &Reference) {}
}

/// The forces of the law `L` drive model `M`; a stage is admissible with l1 > 0 and
/// finite accelerations.
pub(super) struct Forced<M, L>(PhantomData<(M, L)>);

impl<M: SimModel<S>, L: ForceLaw, const S: usize> Drive<S> for Forced<M, L> {
    type M = M;
    const FEEDFORWARD: bool = L::FEEDFORWARD;

    #[inline(always)]
    fn stage(e: &Env<M, S>, z: &[f64; S], r: &Reference) -> Stage<S> {
        let f = tracker::forces::<L>(&e.gains, e.m12g, [z[0], z[1]], rates(z), r);
        force_stage(e, z, f, false)
    }

    #[inline(always)]
    fn stage_loaded(e: &Env<M, S>, z: &[f64; S], r: &Reference) -> Stage<S> {
        let f = tracker::forces::<L>(&e.gains, e.m12g, [z[0], z[1]], rates(z), r);
        force_stage(e, z, f, true)
    }

    #[inline(always)]
    fn admissible(s: &Stage<S>) -> bool {
        forced_admissible(s)
    }
}

/// (ẋ, l̇1) of the state z: the first two rates.
#[inline(always)]
fn rates<const S: usize>(z: &[f64; S]) -> [f64; 2] {
    [z[S / 2], z[S / 2 + 1]]
}

/// The stage of a force-driven controller applying `(fx, fl)` at state z, with the
/// generalized forces of [`Env::loads`] if `loaded` (a constant where it is inlined).
#[inline(always)]
pub(super) fn force_stage<M: SimModel<S>, const S: usize>(
    e: &Env<M, S>,
    z: &[f64; S],
    (fx, fl): (f64, f64),
    loaded: bool,
) -> Stage<S> {
    let (q, qd) = M::coords(z);
    let trig = M::trig(&q);
    let a = if loaded {
        e.solver.accel_loaded(&trig, &q, &qd, fx, fl, &e.loads)
    } else {
        e.solver.accel(&trig, &q, &qd, fx, fl)
    };
    Stage {
        k: M::derivative(&qd, &a),
        fx,
        fl,
        trig,
        ok: M::force_ok(z),
    }
}

/// A force-driven stage is admissible with l1 > 0 and finite accelerations.
#[inline(always)]
pub(super) fn forced_admissible<const S: usize>(s: &Stage<S>) -> bool {
    s.ok && s.k[S / 2..].iter().all(|v| v.is_finite())
}

/// The drive `D` on the loaded plant: every stage is [`Drive::stage_loaded`].
pub(super) struct Loaded<D>(PhantomData<D>);

impl<D: Drive<S>, const S: usize> Drive<S> for Loaded<D> {
    type M = D::M;
    const FEEDFORWARD: bool = D::FEEDFORWARD;
    const LOADED: bool = true;

    fn prepare(e: &mut Env<D::M, S>, plan: &Plan, control: &Control) -> Result<()> {
        D::prepare(e, plan, control)
    }

    #[inline(always)]
    fn stage(e: &Env<D::M, S>, z: &[f64; S], r: &Reference) -> Stage<S> {
        D::stage_loaded(e, z, r)
    }

    #[inline(always)]
    fn stage_loaded(e: &Env<D::M, S>, z: &[f64; S], r: &Reference) -> Stage<S> {
        D::stage_loaded(e, z, r)
    }

    #[inline(always)]
    fn admissible(s: &Stage<S>) -> bool {
        D::admissible(s)
    }

    #[inline(always)]
    fn observed(z: &[f64; S], r: &Reference) -> ([f64; 4], [f64; 4]) {
        D::observed(z, r)
    }

    #[inline(always)]
    fn pin(zn: &mut [f64; S], re: &Reference) {
        D::pin(zn, re)
    }
}

/// `prescribed`: x(t), l1(t) follow the reference exactly and only the swing is
/// integrated ([`SimModel::prescribed`]; eqs (3)–(4) for the double pendulum); the forces
/// reported are those of the actuated rows on that motion.
pub(super) struct Prescribed<M>(PhantomData<M>);

impl<M: SimModel<S>, const S: usize> Drive<S> for Prescribed<M> {
    type M = M;
    const FEEDFORWARD: bool = false;

    #[inline(always)]
    fn stage(e: &Env<M, S>, z: &[f64; S], r: &Reference) -> Stage<S> {
        e.solver.prescribed(z, r, None)
    }

    /// Damping and the payload force act on the swing rows only (trolley and hoist are
    /// kinematic); the forces reported are the actuators' against them.
    #[inline(always)]
    fn stage_loaded(e: &Env<M, S>, z: &[f64; S], r: &Reference) -> Stage<S> {
        e.solver.prescribed(z, r, Some(&e.loads))
    }

    #[inline(always)]
    fn admissible(s: &Stage<S>) -> bool {
        M::prescribed_admissible(s)
    }

    /// The reference's trolley and rope coordinates.
    #[inline(always)]
    fn observed(z: &[f64; S], r: &Reference) -> ([f64; 4], [f64; 4]) {
        let (mut q, mut qd) = M::observe(z);
        (q[0], q[1], qd[0], qd[1]) = (r.x[0], r.l1[0], r.x[1], r.l1[1]);
        (q, qd)
    }

    /// Trolley and rope are kinematic: taken from the reference exactly.
    #[inline(always)]
    fn pin(zn: &mut [f64; S], re: &Reference) {
        zn[0] = re.x[0];
        zn[1] = re.l1[0];
        zn[S / 2] = re.x[1];
        zn[S / 2 + 1] = re.l1[1];
    }
}
