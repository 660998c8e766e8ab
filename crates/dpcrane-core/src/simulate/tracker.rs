//! The tracking laws, and a plan as a controller for any simulator.
//!
//! A force-driven controller is a [`ForceLaw`]: the PD terms on trolley position and rope
//! length that every law shares,
//!
//! Fx = −kp1(x − x_r) − kd1(ẋ − ẋ_r) + bx,  Fl = −kp2(l1 − l1_r) − kd2(l̇1 − l̇1_r) + bl,
//!
//! clamped to the optional actuator limits, plus the law's bias (bx, bl): for `pd` the
//! paper's static gravity compensation (0, −(m1 + m2) g), for `flatness_pd` the
//! feedforward forces of eqs (1)–(2) along the plan. [`forces`] is the one implementation
//! of that law: the simulator's RK4 stages call it (monomorphized per law) and so does
//! [`Tracker`], which evaluates the reference at any time and hands the forces to
//! someone else's integrator. The `lqr` law ([`super::lqr`]) feeds back every state,
//! the angles included, and the tracker calls it the same way, on the plan's crane model
//! (its state read from the tracker's 8-state order, a single pendulum's θ from θ2).

use crate::error::{format_value, Error, Result, Violation};
use crate::plan::{Plan, Reference};
use crate::scenario::{Control, Scenario};

use super::state::{for_model, ForModel, SimModel};
use super::{lqr, Controller};

/// A force-driven tracking law: what it adds to the shared PD terms (see the module docs).
/// One impl per force-driven [`Controller`]; the simulator's step loop is generic over it.
pub trait ForceLaw {
    /// The controller this law implements.
    const CONTROLLER: Controller;
    /// Whether [`ForceLaw::bias`] reads the reference's feedforward forces
    /// ([`Reference::force`]), so the simulator computes them only when needed.
    const FEEDFORWARD: bool;
    /// The forces (bx, bl) the law applies on the reference; `m12g` = (m1 + m2) g.
    fn bias(r: &Reference, m12g: f64) -> (f64, f64);
}

/// The paper's PD laws with static gravity compensation: (bx, bl) = (0, −(m1 + m2) g).
#[derive(Debug, Clone, Copy)]
pub struct PdLaw;

impl ForceLaw for PdLaw {
    const CONTROLLER: Controller = Controller::Pd;
    const FEEDFORWARD: bool = false;
    #[inline(always)]
    fn bias(_r: &Reference, m12g: f64) -> (f64, f64) {
        (0.0, -m12g)
    }
}

/// PD plus the flatness feedforward: (bx, bl) = (fx, fl) of eqs (1)–(2) along the plan.
#[derive(Debug, Clone, Copy)]
pub struct FlatnessPdLaw;

impl ForceLaw for FlatnessPdLaw {
    const CONTROLLER: Controller = Controller::FlatnessPd;
    const FEEDFORWARD: bool = true;
    #[inline(always)]
    fn bias(r: &Reference, _m12g: f64) -> (f64, f64) {
        (r.force[0], r.force[1])
    }
}

/// The forces (fx, fl) of law `L` at trolley position and rope length `pos` = (x, l1) with
/// velocities `vel` = (ẋ, l̇1), tracking `r` with gains and saturations `k`.
///
/// The velocities are the newest inputs of a simulator stage (they carry the previous
/// stage's accelerations), so each force is one fused multiply-add on its velocity, the
/// rest formed from the positions and the reference.
#[inline(always)]
pub fn forces<L: ForceLaw>(
    k: &Control,
    m12g: f64,
    pos: [f64; 2],
    vel: [f64; 2],
    r: &Reference,
) -> (f64, f64) {
    // −kp (q − q_r) + kd q̇_r + bias, then − kd q̇.
    let (bx, bl) = L::bias(r, m12g);
    let off_x = k.kd1.mul_add(r.x[1], (-k.kp1).mul_add(pos[0] - r.x[0], bx));
    let off_l = k
        .kd2
        .mul_add(r.l1[1], (-k.kp2).mul_add(pos[1] - r.l1[0], bl));
    let mut fx = (-k.kd1).mul_add(vel[0], off_x);
    let mut fl = (-k.kd2).mul_add(vel[1], off_l);
    if let Some(m) = k.max_trolley_force {
        fx = fx.clamp(-m, m);
    }
    if let Some(m) = k.max_hoist_force {
        fl = fl.clamp(-m, m);
    }
    (fx, fl)
}

/// Column names of [`reference_row`] (Python's `Plan.reference` keys): the
/// reference in the tracker's state order, SI units (angles in rad), and the feedforward.
pub const REFERENCE_COLUMNS: [&str; 15] = [
    "t",
    "x_r",
    "xdot_r",
    "xddot_r",
    "l1_r",
    "l1dot_r",
    "l1ddot_r",
    "theta1_r",
    "theta1dot_r",
    "theta2_r",
    "theta2dot_r",
    "x2_r",
    "y2_r",
    "fx_ff",
    "fl_ff",
];

/// The row of [`REFERENCE_COLUMNS`] of reference `r` at time t.
pub fn reference_row(r: &Reference, t: f64) -> [f64; 15] {
    [
        t,
        r.x[0],
        r.x[1],
        r.x[2],
        r.l1[0],
        r.l1[1],
        r.l1[2],
        r.theta1[0],
        r.theta1[1],
        r.theta2[0],
        r.theta2[1],
        r.payload[0],
        r.payload[1],
        r.force[0],
        r.force[1],
    ]
}

/// The tracker's state (x, ẋ, l1, l̇1, θ1, θ̇1, θ2, θ̇2) on reference `r`.
pub fn reference_state(r: &Reference) -> [f64; 8] {
    [
        r.x[0],
        r.x[1],
        r.l1[0],
        r.l1[1],
        r.theta1[0],
        r.theta1[1],
        r.theta2[0],
        r.theta2[1],
    ]
}

/// The names of the tracker's state components, in order (for error messages).
pub const STATE_NAMES: [&str; 8] = [
    "x",
    "xdot",
    "l1",
    "l1dot",
    "theta1",
    "theta1dot",
    "theta2",
    "theta2dot",
];

type LawFn = fn(&Control, f64, [f64; 2], [f64; 2], &Reference) -> (f64, f64);

/// The law of a tracker: a PD-form [`ForceLaw`], or `lqr` with its gain schedule on the
/// plan's model.
#[derive(Debug, Clone)]
enum Law {
    Force(LawFn),
    Lqr(std::sync::Arc<dyn StateLaw>),
}

/// A state-feedback law of one crane model on the tracker's state.
trait StateLaw: std::fmt::Debug + Send + Sync {
    /// The forces at `state` (the tracker's order) on reference `r` with saturations `k`.
    fn forces(&self, k: &Control, state: &[f64; 8], r: &Reference) -> (f64, f64);
}

/// The `lqr` law on model `M`: the simulator's schedule and forces.
struct ModelLqr<M, const S: usize> {
    schedule: lqr::Schedule<S>,
    model: std::marker::PhantomData<fn() -> M>,
}

impl<M, const S: usize> std::fmt::Debug for ModelLqr<M, S> {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("ModelLqr")
            .field("schedule", &self.schedule)
            .finish()
    }
}

impl<M: SimModel<S>, const S: usize> StateLaw for ModelLqr<M, S> {
    fn forces(&self, k: &Control, state: &[f64; 8], r: &Reference) -> (f64, f64) {
        lqr::model_forces::<M, S>(&self.schedule, k, &M::from_tracker(state), r)
    }
}

/// Builds the `lqr` law of `plan` with `gains` on the plan's model.
struct LqrOf<'a> {
    plan: &'a Plan,
    gains: &'a Control,
}

impl ForModel for LqrOf<'_> {
    type Out = Result<std::sync::Arc<dyn StateLaw>>;

    fn run<M: SimModel<S>, const S: usize>(self) -> Self::Out {
        let schedule = lqr::Schedule::<S>::for_model::<M>(self.plan, self.gains)?;
        Ok(std::sync::Arc::new(ModelLqr::<M, S> {
            schedule,
            model: std::marker::PhantomData,
        }))
    }
}

/// A plan as a controller: the reference at any time (the rest state from T* on, as the
/// simulator holds it) and the forces of a tracking law at any (t, state), for use in
/// another simulator. The law is the simulator's ([`forces`]).
///
/// The state is (x, ẋ, l1, l̇1, θ1, θ̇1, θ2, θ̇2) in m, m/s and rad, rad/s.
///
/// ```
/// use dpcrane_core::simulate::Tracker;
/// use dpcrane_core::{plan, Controller, Scenario};
///
/// let s = Scenario::paper();
/// let p = plan(&s).unwrap();
/// let tracker = Tracker::new(&p, Controller::FlatnessPd, &s.control).unwrap();
/// let r = tracker.reference(1.0);
/// // On the reference, flatness_pd applies the feedforward forces (to rounding).
/// let on = dpcrane_core::simulate::tracker::reference_state(&r);
/// let (fx, fl) = tracker.control(1.0, &on).unwrap();
/// assert!((fx - r.force[0]).abs() < 1e-12 && (fl - r.force[1]).abs() < 1e-12);
/// ```
#[derive(Debug, Clone)]
pub struct Tracker {
    plan: Plan,
    controller: Controller,
    law: Law,
    gains: Control,
    m12g: f64,
    hold: Reference,
}

impl Tracker {
    /// A tracker of `plan` with `controller` (`pd`, `flatness_pd` or `lqr`) and the gains
    /// and saturations `gains` (the simulator's are the scenario's `control` section).
    /// The static compensation of `pd` and the gain schedule of `lqr` use the plan's
    /// crane (and model); the schedule is the simulator's.
    ///
    /// Errors ([`Error::Invalid`]): `prescribed` (not a force law), or gains that break
    /// the scenario's rules for `control.*` (or, for `lqr`, weights without an accurate
    /// Riccati solution).
    pub fn new(plan: &Plan, controller: Controller, gains: &Control) -> Result<Self> {
        // The rules for the gains are the scenario's (one place): the paper's scenario is
        // valid, so every violation of this one is in `control`.
        let check = Scenario {
            control: gains.clone(),
            ..Scenario::paper()
        };
        check.validate()?;
        let law = match controller {
            Controller::Pd => Law::Force(forces::<PdLaw>),
            Controller::FlatnessPd => Law::Force(forces::<FlatnessPdLaw>),
            Controller::Lqr => Law::Lqr(for_model(plan.params.model, LqrOf { plan, gains })?),
            Controller::Prescribed => {
                return Err(Error::Invalid(vec![Violation {
                    field: "controller".into(),
                    value: controller.name().into(),
                    rule: "a tracker needs a force law: pd, flatness_pd or lqr".into(),
                }]))
            }
        };
        let p = &plan.params;
        Ok(Self {
            plan: plan.clone(),
            controller,
            law,
            gains: gains.clone(),
            m12g: (p.m1 + p.m2) * p.g,
            hold: plan.reference_lanes().hold().to_owned(),
        })
    }

    /// The plan tracked.
    pub fn plan(&self) -> &Plan {
        &self.plan
    }

    /// The controller.
    pub fn controller(&self) -> Controller {
        self.controller
    }

    /// The gains and saturations.
    pub fn gains(&self) -> &Control {
        &self.gains
    }

    /// The reference at time t: [`Plan::reference`] before T*, the held final state from
    /// T* on (the simulator's rest reference), the start state before 0. Any t, even
    /// non-finite (NaN gives NaN); [`Tracker::control`] checks its inputs.
    pub fn reference(&self, t: f64) -> Reference {
        if t >= self.plan.transport_time {
            self.hold
        } else {
            self.plan.reference(t)
        }
    }

    /// The forces (fx, fl) at time t and `state` = (x, ẋ, l1, l̇1, θ1, θ̇1, θ2, θ̇2).
    ///
    /// Errors ([`Error::Invalid`]): a non-finite t or state component (named), or a state
    /// so far off that the forces overflow.
    pub fn control(&self, t: f64, state: &[f64; 8]) -> Result<(f64, f64)> {
        if !t.is_finite() {
            return Err(Error::Invalid(vec![Violation::number(
                "t",
                t,
                "must be finite",
            )]));
        }
        if let Some(i) = state.iter().position(|v| !v.is_finite()) {
            return Err(Error::Invalid(vec![Violation::number(
                format!("state[{i}] ({})", STATE_NAMES[i]),
                state[i],
                "must be finite",
            )]));
        }
        let r = self.reference(t);
        let (fx, fl) = match &self.law {
            Law::Force(law) => law(
                &self.gains,
                self.m12g,
                [state[0], state[2]],
                [state[1], state[3]],
                &r,
            ),
            Law::Lqr(law) => law.forces(&self.gains, state, &r),
        };
        if !(fx.is_finite() && fl.is_finite()) {
            // A force past the f64 range is "unbounded" (the state is too large for the
            // gains), NaN "undefined" (inf - inf); finite ones as every number is shown.
            let force = |f: f64| match f {
                f if f.is_nan() => "undefined".to_string(),
                f if f.is_infinite() => "unbounded".to_string(),
                f => format_value(f),
            };
            let shown: Vec<String> = state.iter().map(|&v| format_value(v)).collect();
            return Err(Error::Invalid(vec![Violation {
                field: "state".into(),
                value: format!("[{}]", shown.join(", ")),
                rule: format!(
                    "gives forces past the f64 range (fx {}, fl {})",
                    force(fx),
                    force(fl)
                ),
            }]));
        }
        Ok((fx, fl))
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::simulate::{simulate, SimOptions};

    /// The state of a simulation row (series columns, angles back to rad).
    fn row_state(r: &[f64; 24]) -> [f64; 8] {
        let rad = std::f64::consts::PI / 180.0;
        [
            r[1],
            r[2],
            r[4],
            r[5],
            r[6] * rad,
            r[7] * rad,
            r[8] * rad,
            r[9] * rad,
        ]
    }

    fn paper() -> (Scenario, Plan) {
        let s = Scenario::paper();
        let p = crate::plan(&s).unwrap();
        (s, p)
    }

    #[test]
    fn reference_is_the_plans_and_held_outside_it() {
        let (s, p) = paper();
        let tr = Tracker::new(&p, Controller::Pd, &s.control).unwrap();
        let tt = p.transport_time;
        for t in [0.0, 0.37, 0.5 * tt, tt * (1.0 - 1e-12)] {
            assert_eq!(tr.reference(t), p.reference(t), "t = {t}");
        }
        // From T* on: the simulator's rest reference, which is where the plan ends.
        for t in [tt, tt + 1e-9, 2.0 * tt, 1e5] {
            assert_eq!(tr.reference(t), p.reference(2.0 * tt), "t = {t}");
            assert_eq!(tr.reference(t), p.reference(t), "t = {t}");
        }
        let end = tr.reference(tt);
        assert_eq!(end.x, [s.task.target, 0.0, 0.0]);
        assert_eq!([end.l1[1], end.l1[2]], [0.0, 0.0]);
        assert_eq!(tr.reference(-3.0), p.reference(0.0));
        let row = reference_row(&end, tt);
        assert_eq!(row.len(), REFERENCE_COLUMNS.len());
        assert_eq!(
            (row[0], row[1], row[13], row[14]),
            (tt, end.x[0], end.force[0], end.force[1])
        );
    }

    #[test]
    fn tracker_forces_are_the_simulators() {
        // Fed the simulated states, the tracker gives the forces the simulator applied
        // (its references are pointwise, the simulator's lane batches: equal to rounding).
        let (mut s, p) = paper();
        for saturated in [false, true] {
            if saturated {
                s.control.max_trolley_force = Some(4.0);
                s.control.max_hoist_force = Some(60.0);
            }
            for c in [Controller::Pd, Controller::FlatnessPd, Controller::Lqr] {
                let o = SimOptions {
                    controller: c,
                    ..SimOptions::default()
                };
                let sim = simulate(&s, &p, &o).unwrap();
                let tr = Tracker::new(&p, c, &s.control).unwrap();
                let mut worst = 0.0f64;
                let mut clamped = 0;
                for r in &sim.rows {
                    let (fx, fl) = tr.control(r[0], &row_state(r)).unwrap();
                    worst = worst.max((fx - r[10]).abs()).max((fl - r[11]).abs());
                    clamped += usize::from(fx.abs() == 4.0 || fl.abs() == 60.0);
                }
                assert!(worst < 1e-9, "{c:?} saturated {saturated}: {worst}");
                assert_eq!(clamped > 0, saturated, "{c:?}");
            }
        }
    }

    #[test]
    fn a_single_pendulum_trackers_forces_are_the_simulators() {
        // The plan's model picks the law's state: a single pendulum's θ is θ2 (θ1, the
        // hook the crane does not have, is not read).
        let mut s = Scenario::paper();
        s.crane.model = crate::scenario::CraneModel::Single;
        s.plant.wind_force = 0.5;
        let p = crate::plan(&s).unwrap();
        for c in [Controller::Pd, Controller::FlatnessPd, Controller::Lqr] {
            let o = SimOptions {
                controller: c,
                ..SimOptions::default()
            };
            let sim = simulate(&s, &p, &o).unwrap();
            let tr = Tracker::new(&p, c, &s.control).unwrap();
            let mut worst = 0.0f64;
            for r in &sim.rows {
                let mut z = row_state(r);
                let (fx, fl) = tr.control(r[0], &z).unwrap();
                worst = worst.max((fx - r[10]).abs()).max((fl - r[11]).abs());
                z[4] += 0.3;
                z[5] -= 2.0;
                assert_eq!(tr.control(r[0], &z).unwrap(), (fx, fl), "{c:?}");
            }
            assert!(worst < 1e-9, "{c:?}: {worst}");
        }
    }

    #[test]
    fn an_rk4_loop_driven_by_the_tracker_reproduces_simulate() {
        // Classic RK4 with the controller evaluated at every stage, written out plainly
        // on the public dynamics: the simulator's scheme, so equal to rounding.
        let (s, p) = paper();
        let dt = 1e-3;
        for c in [Controller::Pd, Controller::FlatnessPd, Controller::Lqr] {
            let o = SimOptions {
                controller: c,
                dt,
                ..SimOptions::default()
            };
            let sim = simulate(&s, &p, &o).unwrap();
            let tr = Tracker::new(&p, c, &s.control).unwrap();
            let f = |t: f64, y: &[f64; 8]| -> [f64; 8] {
                let (fx, fl) = tr.control(t, y).unwrap();
                let q = [y[0], y[2], y[4], y[6]];
                let qd = [y[1], y[3], y[5], y[7]];
                let a = crate::dynamics::accelerations(&p.params, &q, &qd, fx, fl).unwrap();
                [y[1], a[0], y[3], a[1], y[5], a[2], y[7], a[3]]
            };
            let step = |y: &[f64; 8], h: f64, k: &[f64; 8]| -> [f64; 8] {
                std::array::from_fn(|i| y[i] + h * k[i])
            };
            let mut y = row_state(&sim.rows[0]);
            let mut worst = 0.0f64;
            for (n, r) in sim.rows.iter().enumerate() {
                let want = row_state(r);
                for i in 0..8 {
                    worst = worst.max((y[i] - want[i]).abs());
                }
                let t = n as f64 * dt;
                let k1 = f(t, &y);
                let k2 = f(t + 0.5 * dt, &step(&y, 0.5 * dt, &k1));
                let k3 = f(t + 0.5 * dt, &step(&y, 0.5 * dt, &k2));
                let k4 = f(t + dt, &step(&y, dt, &k3));
                y = std::array::from_fn(|i| {
                    y[i] + dt / 6.0 * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])
                });
            }
            assert!(worst < 1e-10, "{c:?}: {worst}");
        }
    }

    #[test]
    fn on_the_reference_the_law_applies_its_bias() {
        let (s, p) = paper();
        let m12g = (p.params.m1 + p.params.m2) * p.params.g;
        for t in [0.0f64, 1.3, 4.4, 8.0, 20.0] {
            let r = p.reference(t.min(p.transport_time));
            let on = reference_state(&r);
            let ff = Tracker::new(&p, Controller::FlatnessPd, &s.control).unwrap();
            let (fx, fl) = ff.control(t, &on).unwrap();
            assert!((fx - r.force[0]).abs() < 1e-12 && (fl - r.force[1]).abs() < 1e-12);
            let pd = Tracker::new(&p, Controller::Pd, &s.control).unwrap();
            let (fx, fl) = pd.control(t, &on).unwrap();
            assert!(fx.abs() < 1e-12 && (fl + m12g).abs() < 1e-12, "{fx} {fl}");
            // Off the reference: the PD terms, signs as in the paper's laws.
            let mut off = on;
            off[0] += 0.01;
            off[3] -= 0.02;
            let (fx2, fl2) = pd.control(t, &off).unwrap();
            assert!((fx2 - fx + s.control.kp1 * 0.01).abs() < 1e-9);
            assert!((fl2 - fl - s.control.kd2 * 0.02).abs() < 1e-9);
        }
    }

    #[test]
    fn bad_input_is_named() {
        let (s, p) = paper();
        let msg = |e: Error| e.to_string();
        let e = Tracker::new(&p, Controller::Prescribed, &s.control).unwrap_err();
        assert!(msg(e).contains("controller = prescribed"));
        let mut g = s.control.clone();
        g.kd1 = -1.0;
        let e = Tracker::new(&p, Controller::Pd, &g).unwrap_err();
        assert!(msg(e).contains("control.kd1 = -1"), "kd1");
        g.kd1 = 100.0;
        g.max_hoist_force = Some(f64::NAN);
        let e = Tracker::new(&p, Controller::Pd, &g).unwrap_err();
        assert!(msg(e).contains("control.max_hoist_force = NaN"));
        let tr = Tracker::new(&p, Controller::FlatnessPd, &s.control).unwrap();
        let z = [0.0, 0.0, 2.2, 0.0, 0.0, 0.0, 0.0, 0.0];
        assert!(msg(tr.control(f64::INFINITY, &z).unwrap_err()).contains("t = inf"));
        let mut bad = z;
        bad[5] = f64::NAN;
        let e = msg(tr.control(1.0, &bad).unwrap_err());
        assert!(e.contains("state[5] (theta1dot) = NaN"), "{e}");
        bad[5] = 1e308;
        bad[1] = -1e308;
        let e = msg(tr.control(1.0, &bad).unwrap_err());
        assert!(e.contains("forces past the f64 range"), "{e}");
        // Every component 1e308: both forces overflow; the line names them unbounded
        // and stays short (no `inf` arithmetic, no long decimals).
        let e = msg(tr.control(1.0, &[1e308; 8]).unwrap_err());
        assert!(e.contains("fx unbounded, fl unbounded"), "{e}");
        assert!(e.contains("[1e308, 1e308,"), "{e}");
        assert!(e.len() < 200, "{} chars: {e}", e.len());
    }
}
