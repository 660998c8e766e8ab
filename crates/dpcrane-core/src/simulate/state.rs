//! A crane model as the simulator integrates it ([`SimModel`]): its state z = (q, q̇) of
//! `S` = 2·DOF values, the derivative ż of a stage, the start state on a plan, the
//! observation map onto the series' and metrics' coordinates (x, l1, θ1, θ2), the kinematic
//! stage of `prescribed`, and what the `lqr` law and the step check need (the error in the
//! LQR order, the linearization about hanging, the closed loop). The step loop, the drives,
//! the gain schedule and the tracker are generic over it; each model is one impl here,
//! its equations of motion are its [`Model`] impl in [`crate::model`].
//!
//! * the double pendulum (`double::Solver`): z = (x, l1, θ1, θ2, ẋ, l̇1, θ̇1, θ̇2), observed
//!   as it is;
//! * the single pendulum (`single::Solver`): z = (x, l, θ, ẋ, l̇, θ̇), observed with the
//!   hook columns equal to the payload's (θ1 = θ2 = θ; it has no hook).

use nalgebra::{DMatrix, SMatrix};

use super::drive::Stage;
use crate::model::trig::Trig;
use crate::model::{double, single, Loads, Model, Params};
use crate::plan::Reference;

/// A crane model as the simulator integrates it (module docs), with a state of `S` values.
pub(crate) trait SimModel<const S: usize>: Model + 'static {
    /// Indices into the weights of `control.lqr_q_*` (the double pendulum's order x, ẋ,
    /// l1, l̇1, θ1, θ̇1, θ2, θ̇2) of the model's LQR state.
    const LQR_WEIGHTS: [usize; S];

    /// (q, q̇) of the state z.
    fn coords(z: &[f64; S]) -> (Self::Coords, Self::Coords);

    /// ż of q̇ and q̈.
    fn derivative(qd: &Self::Coords, qdd: &Self::Coords) -> [f64; S];

    /// The state on the reference `r` (a plan's start) with the plant's initial swing
    /// angles `swing` = (hook, payload), rad, added where they are not 0.
    fn initial(r: &Reference, swing: [f64; 2]) -> [f64; S];

    /// The observation map: (x, l1, θ1, θ2) and their rates at z, the coordinates of the
    /// series and the metrics.
    fn observe(z: &[f64; S]) -> ([f64; 4], [f64; 4]);

    /// The payload position (x2, y2) of the observed coordinates `q` (of
    /// [`SimModel::observe`]) with the stage's trigonometry.
    fn payload(&self, t: &Trig, q: &[f64; 4]) -> [f64; 2];

    /// Whether a force-driven stage at z is admissible before its accelerations are
    /// looked at.
    fn force_ok(z: &[f64; S]) -> bool;

    /// The stage of `prescribed` at z: x, l1 follow `r` exactly, the swing is integrated;
    /// `loads` on the loaded plant.
    fn prescribed(&self, z: &[f64; S], r: &Reference, loads: Option<&Loads>) -> Stage<S>;

    /// Whether a `prescribed` stage has a derivative.
    fn prescribed_admissible(s: &Stage<S>) -> bool;

    /// z − z_r in the LQR state order (each coordinate followed by its rate).
    fn lqr_error(z: &[f64; S], r: &Reference) -> [f64; S];

    /// A (S×S) and B (S×2) linearized about hanging at rope length `l`, the LQR order.
    fn linearize(p: &Params, l: f64) -> (DMatrix<f64>, DMatrix<f64>);

    /// A − B K of the plant `p` linearized about hanging at rope length `l` with the
    /// damping of `loads`, under gains `g` (the LQR order).
    fn closed_loop(p: &Params, l: f64, loads: &Loads, g: &[[f64; S]; 2]) -> DMatrix<f64>;

    /// The model's state from the tracker's (x, ẋ, l1, l̇1, θ1, θ̇1, θ2, θ̇2).
    fn from_tracker(state: &[f64; 8]) -> [f64; S];
}

/// `a`, tilted by `b` where `b` is not 0.
#[inline(always)]
fn tilt(a: f64, b: f64) -> f64 {
    if b == 0.0 {
        a
    } else {
        a + b
    }
}

impl SimModel<8> for double::Solver {
    const LQR_WEIGHTS: [usize; 8] = [0, 1, 2, 3, 4, 5, 6, 7];

    #[inline(always)]
    fn coords(z: &[f64; 8]) -> ([f64; 4], [f64; 4]) {
        ([z[0], z[1], z[2], z[3]], [z[4], z[5], z[6], z[7]])
    }

    #[inline(always)]
    fn derivative(qd: &[f64; 4], a: &[f64; 4]) -> [f64; 8] {
        [qd[0], qd[1], qd[2], qd[3], a[0], a[1], a[2], a[3]]
    }

    fn initial(r: &Reference, swing: [f64; 2]) -> [f64; 8] {
        [
            r.x[0],
            r.l1[0],
            tilt(r.theta1[0], swing[0]),
            tilt(r.theta2[0], swing[1]),
            r.x[1],
            r.l1[1],
            r.theta1[1],
            r.theta2[1],
        ]
    }

    #[inline(always)]
    fn observe(z: &[f64; 8]) -> ([f64; 4], [f64; 4]) {
        Self::coords(z)
    }

    #[inline(always)]
    fn payload(&self, t: &Trig, q: &[f64; 4]) -> [f64; 2] {
        let p = self.positions(t, q);
        [p[2], p[3]]
    }

    #[inline(always)]
    fn force_ok(z: &[f64; 8]) -> bool {
        z[1] > 0.0
    }

    #[inline(always)]
    fn prescribed(&self, z: &[f64; 8], r: &Reference, loads: Option<&Loads>) -> Stage<8> {
        let trig = Self::trig(&[r.x[0], r.l1[0], z[2], z[3]]);
        let (l1, l1d) = (r.l1[0], r.l1[1]);
        let q = [r.x[0], l1, z[2], z[3]];
        let qd = [r.x[1], l1d, z[6], z[7]];
        let ((a, ok), (fx, fl)) = match loads {
            None => {
                let (a, ok) = self.swing_accelerations(&trig, l1, l1d, z[6], z[7], r.x[2], r.l1[2]);
                let f = self.inverse_dynamics(&trig, &q, &qd, &[r.x[2], r.l1[2], a[0], a[1]]);
                ((a, ok), f)
            }
            // Damping and the payload force act on the swing rows only (trolley and hoist
            // are kinematic); the forces reported are the actuators' against them.
            Some(loads) => {
                let (a, ok) =
                    self.swing_accelerations_loaded(&trig, l1, &qd, r.x[2], r.l1[2], loads);
                let qdd = [r.x[2], r.l1[2], a[0], a[1]];
                let f = self.inverse_dynamics_loaded(&trig, &q, &qd, &qdd, loads);
                ((a, ok), f)
            }
        };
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
    fn prescribed_admissible(s: &Stage<8>) -> bool {
        s.ok
    }

    #[inline(always)]
    fn lqr_error(z: &[f64; 8], r: &Reference) -> [f64; 8] {
        [
            z[0] - r.x[0],
            z[4] - r.x[1],
            z[1] - r.l1[0],
            z[5] - r.l1[1],
            z[2] - r.theta1[0],
            z[6] - r.theta1[1],
            z[3] - r.theta2[0],
            z[7] - r.theta2[1],
        ]
    }

    fn linearize(p: &Params, l: f64) -> (DMatrix<f64>, DMatrix<f64>) {
        let (a, b) = super::lqr::linearize(p, l);
        (
            DMatrix::from_column_slice(8, 8, a.as_slice()),
            DMatrix::from_column_slice(8, 2, b.as_slice()),
        )
    }

    fn closed_loop(p: &Params, l: f64, loads: &Loads, g: &[[f64; 8]; 2]) -> DMatrix<f64> {
        let (a, b) = super::lqr::linearize_damped(p, l, loads);
        let k = SMatrix::<f64, 2, 8>::from_fn(|r, c| g[r][c]);
        let closed = a - b * k;
        DMatrix::from_column_slice(8, 8, closed.as_slice())
    }

    fn from_tracker(s: &[f64; 8]) -> [f64; 8] {
        [s[0], s[2], s[4], s[6], s[1], s[3], s[5], s[7]]
    }
}

/// Whether the angle and the rates of the single pendulum's z are within 1e12 (rad, m/s,
/// rad/s). Its accelerations are polynomial in the state with no division that could
/// overflow, so an unstable run stays finite far beyond any physical motion (a trolley
/// error of 4e199 m was reported as a result); beyond this bound it has diverged.
/// Positions are not bounded: the task may lie far from the origin.
#[inline(always)]
fn bounded(z: &[f64; 6]) -> bool {
    z[2..].iter().all(|v| v.abs() <= 1e12)
}

impl SimModel<6> for single::Solver {
    /// The trolley, rope and payload-swing weights (no hook).
    const LQR_WEIGHTS: [usize; 6] = [0, 1, 2, 3, 6, 7];

    #[inline(always)]
    fn coords(z: &[f64; 6]) -> ([f64; 3], [f64; 3]) {
        ([z[0], z[1], z[2]], [z[3], z[4], z[5]])
    }

    #[inline(always)]
    fn derivative(qd: &[f64; 3], a: &[f64; 3]) -> [f64; 6] {
        [qd[0], qd[1], qd[2], a[0], a[1], a[2]]
    }

    /// θ from the reference's payload angle (a single pendulum's θ1 and θ2 references
    /// are equal), tilted by the initial payload swing.
    fn initial(r: &Reference, swing: [f64; 2]) -> [f64; 6] {
        [
            r.x[0],
            r.l1[0],
            tilt(r.theta2[0], swing[1]),
            r.x[1],
            r.l1[1],
            r.theta2[1],
        ]
    }

    /// The hook columns are the payload's: θ1 = θ2 = θ.
    #[inline(always)]
    fn observe(z: &[f64; 6]) -> ([f64; 4], [f64; 4]) {
        ([z[0], z[1], z[2], z[2]], [z[3], z[4], z[5], z[5]])
    }

    /// (x + l sin θ, l cos θ) + 0·(sin θ, cos θ): the sum with the zero sling is kept so
    /// that the series' x2, y2 keep their bits (it turns a −0 into +0).
    #[inline(always)]
    fn payload(&self, t: &Trig, q: &[f64; 4]) -> [f64; 2] {
        let (x1, y1) = (q[0] + q[1] * t.s1, q[1] * t.c1);
        [x1 + 0.0 * t.s2, y1 + 0.0 * t.c2]
    }

    #[inline(always)]
    fn force_ok(z: &[f64; 6]) -> bool {
        z[1] > 0.0 && bounded(z)
    }

    /// θ̈ from the θ equation with ẍ, l̈ given; the forces reported are the actuators' on
    /// that motion (against the loads on the loaded plant).
    #[inline(always)]
    fn prescribed(&self, z: &[f64; 6], r: &Reference, loads: Option<&Loads>) -> Stage<6> {
        let loads = loads.copied().unwrap_or_default();
        let q = [r.x[0], r.l1[0], z[2]];
        let trig = Self::trig(&q);
        let (l, ld) = (r.l1[0], r.l1[1]);
        let v = [r.x[1], ld, z[5]];
        let gq = Self::generalized(&trig, l, &v, &loads);
        let thdd = self.swing_acceleration(&trig, l, &v, r.x[2], gq[2]);
        let a = [r.x[2], r.l1[2], thdd];
        let (fx, fl) = self.inverse_dynamics_loaded(&trig, &q, &v, &a, &loads);
        Stage {
            k: Self::derivative(&v, &a),
            fx,
            fl,
            trig,
            ok: l > 0.0 && bounded(z),
        }
    }

    #[inline(always)]
    fn prescribed_admissible(s: &Stage<6>) -> bool {
        s.ok && s.k[5].is_finite()
    }

    #[inline(always)]
    fn lqr_error(z: &[f64; 6], r: &Reference) -> [f64; 6] {
        [
            z[0] - r.x[0],
            z[3] - r.x[1],
            z[1] - r.l1[0],
            z[4] - r.l1[1],
            z[2] - r.theta2[0],
            z[5] - r.theta2[1],
        ]
    }

    fn linearize(p: &Params, l: f64) -> (DMatrix<f64>, DMatrix<f64>) {
        let (a, b) = super::lqr::linearize_single(p, l);
        (
            DMatrix::from_column_slice(6, 6, a.as_slice()),
            DMatrix::from_column_slice(6, 2, b.as_slice()),
        )
    }

    fn closed_loop(p: &Params, l: f64, loads: &Loads, g: &[[f64; 6]; 2]) -> DMatrix<f64> {
        let (a, b) = super::lqr::linearize_single_damped(p, l, loads);
        let k = SMatrix::<f64, 2, 6>::from_fn(|r, c| g[r][c]);
        let closed = a - b * k;
        DMatrix::from_column_slice(6, 6, closed.as_slice())
    }

    /// The payload's angle and rate (θ2, θ̇2) are θ, θ̇.
    fn from_tracker(s: &[f64; 8]) -> [f64; 6] {
        [s[0], s[2], s[6], s[1], s[3], s[7]]
    }
}

/// The run of `F` on the simulator's form of the crane model `model`: the one place a
/// model is picked.
pub(crate) trait ForModel {
    /// What the run returns.
    type Out;
    /// The run on model `M` with states of `S` values.
    fn run<M: SimModel<S>, const S: usize>(self) -> Self::Out;
}

/// [`ForModel::run`] on the model named by `model`.
pub(crate) fn for_model<F: ForModel>(model: crate::scenario::CraneModel, f: F) -> F::Out {
    use crate::scenario::CraneModel;
    match model {
        CraneModel::Double => f.run::<double::Solver, 8>(),
        CraneModel::Single => f.run::<single::Solver, 6>(),
    }
}

// Each model's state holds (q, q̇): twice its coordinates.
const _: () = assert!(2 * <double::Solver as Model>::DOF == 8);
const _: () = assert!(2 * <single::Solver as Model>::DOF == 6);
