//! Closed-loop simulation of the nonlinear crane, eqs (1)–(4), with fixed-step RK4.
//!
//! State z = (x, l1, θ1, θ2, ẋ, l̇1, θ̇1, θ̇2); ż = (q̇, M(q)⁻¹ f(q, q̇, fx, fl)) with M and f
//! from [`crate::dynamics`]. The classic RK4 step
//!
//! z_{n+1} = z_n + h/6 (k1 + 2k2 + 2k3 + k4), k1 = F(t, z), k2 = F(t + h/2, z + h/2 k1), …
//!
//! evaluates the controller at every stage. Controllers ([`Controller`]):
//!
//! * `pd` — the paper's laws: Fx = −kp1(x − x_r) − kd1(ẋ − ẋ_r),
//!   Fl = −kp2(l1 − l1_r) − kd2(l̇1 − l̇1_r) − (m1 + m2) g;
//! * `flatness_pd` — the same PD terms plus the feedforward fx, fl that eqs (1)–(2) give
//!   along the plan (the flatness maps), instead of the static −(m1 + m2) g;
//! * `prescribed` — x(t), l1(t) follow the reference exactly (kinematic inputs) and only
//!   θ1, θ2 are integrated from eqs (3)–(4): the check of the plan itself;
//! * `lqr` — the feedforward of `flatness_pd` minus K(l1)(z − z_r), LQR state feedback on
//!   all eight states, the swing angles and rates included (they are measured states of
//!   this controller only), with gains scheduled on the rope length ([`lqr`]).
//!
//! The references at every half step are streamed through a small buffer (64 at a time, on
//! vector lanes) while the plan runs and are the constant rest state after T*; only what
//! the controller needs is evaluated (no feedforward forces for `pd` unless recorded). The
//! step loop allocates nothing (the recorded series are reserved up front), and each
//! controller has its own specialized loop: the loop is generic over a `Drive` (one impl
//! per controller), the force laws are [`tracker::ForceLaw`]s, shared with [`Tracker`].
//!
//! **The plant.** The crane integrated is the scenario's `[plant]`
//! ([`crate::scenario::Plant::crane`]: the planning crane where a value is not given);
//! the plan and the controllers' models (the feedforward of `flatness_pd`, the static
//! compensation of `pd`) are the planning crane's. Damping, wind and gusts are the
//! generalized forces of [`dynamics::Loads`]; with none of them the step loop is the
//! ideal model's (the loaded one is a separate monomorphization, `Loaded`). The
//! payload force of step n is `wind_force` plus the gust g_n of [`Gusts`], held over
//! the step's four stages. The initial swing angles of the plant are added to the
//! plan's start state.

mod gust;
pub mod lqr;
mod metrics;
mod single;
mod stability;
pub mod tracker;

pub use gust::{Gusts, GUST_STREAM};
pub use metrics::{
    BrokenLimit, MetricKind, MetricLimit, MetricSpec, Metrics, METRICS, METRIC_COLUMNS,
    METRIC_COLUMN_COUNT,
};
pub use tracker::{Tracker, REFERENCE_COLUMNS};

use std::marker::PhantomData;

use serde::{Deserialize, Serialize};

use crate::dynamics::{self, Loads, Params};
use crate::error::{format_rounded, format_value, Error, Result, Violation};
use crate::plan::{Plan, Reference, ReferenceBlock, ReferenceLanes};
use crate::scenario::{Control, CraneModel, Scenario};
use crate::simd::multiversion;
use tracker::{FlatnessPdLaw, ForceLaw, PdLaw};

/// Tracking controller of a simulation run.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum Controller {
    /// The paper's PD laws with static gravity compensation.
    #[default]
    Pd,
    /// PD plus flatness feedforward forces from eqs (1)–(2).
    FlatnessPd,
    /// Kinematic trolley and hoist; only the swing is integrated.
    Prescribed,
    /// The flatness feedforward plus LQR state feedback on all eight states.
    Lqr,
}

crate::names::named_enum!(Controller {
    Pd => "pd": "The paper's PD laws with static gravity compensation",
    FlatnessPd => "flatness_pd": "PD plus the flatness feedforward forces",
    Prescribed => "prescribed": "Kinematic trolley and hoist; only the swing is integrated",
    Lqr => "lqr": "The flatness feedforward plus LQR feedback on all states, angles measured",
});

impl Controller {
    /// Parses a controller name (`pd`, `flatness_pd`, `prescribed` or `lqr`); an unknown one is
    /// an [`Error::Invalid`] of the option `controller`.
    pub fn parse(name: &str) -> Result<Self> {
        name.parse().map_err(|e: crate::names::UnknownName| {
            Error::Invalid(vec![Violation {
                field: "controller".into(),
                value: e.given,
                rule: format!("must be one of {}", crate::names::joined::<Controller>()),
            }])
        })
    }
}

/// Simulation options. Defaults: `controller = pd`, `dt = 1e-3` s, `settle = 5` s,
/// `duration = None` (T* + settle), `record_every = 1` (every step; 0 records nothing,
/// metrics only).
#[derive(Debug, Clone, PartialEq)]
pub struct SimOptions {
    /// Controller.
    pub controller: Controller,
    /// RK4 step, s.
    pub dt: f64,
    /// Window after T* over which residual swing is measured, s.
    pub settle: f64,
    /// Total simulated time, s (≥ T*); default T* + settle.
    pub duration: Option<f64>,
    /// Record every n-th step into the series (0: metrics only).
    pub record_every: usize,
}

impl Default for SimOptions {
    fn default() -> Self {
        Self {
            controller: Controller::Pd,
            dt: 1e-3,
            settle: 5.0,
            duration: None,
            record_every: 1,
        }
    }
}

impl SimOptions {
    /// Checks the rules that do not depend on a plan (dt, settle, duration finite and
    /// positive); [`SimOptions::validate`] checks them against a plan.
    pub fn validate_static(&self) -> Result<()> {
        let mut v = Vec::new();
        if !(self.dt.is_finite() && self.dt > 0.0) {
            v.push(Violation::number("dt", self.dt, "must be finite and > 0"));
        }
        if !(self.settle.is_finite() && self.settle >= 0.0) {
            v.push(Violation::number(
                "settle",
                self.settle,
                "must be finite and >= 0",
            ));
        }
        if let Some(d) = self.duration {
            if !(d.is_finite() && d > 0.0) {
                v.push(Violation::number("duration", d, "must be finite and > 0"));
            }
        }
        if v.is_empty() {
            Ok(())
        } else {
            Err(Error::Invalid(v))
        }
    }

    /// Checks the options against a plan; lists every violation.
    pub fn validate(&self, plan: &Plan) -> Result<()> {
        let mut v = Vec::new();
        let t = plan.transport_time;
        if !(self.dt.is_finite() && self.dt > 0.0) {
            v.push(Violation::number("dt", self.dt, "must be finite and > 0"));
        } else if self.dt > t {
            v.push(Violation::number(
                "dt",
                self.dt,
                format!(
                    "must not exceed the plan's transport time {} s",
                    format_value(t)
                ),
            ));
        }
        if !(self.settle.is_finite() && self.settle >= 0.0) {
            v.push(Violation::number(
                "settle",
                self.settle,
                "must be finite and >= 0",
            ));
        }
        if let Some(d) = self.duration {
            if !(d.is_finite() && d >= t) {
                v.push(Violation::number(
                    "duration",
                    d,
                    format!(
                        "must be finite and >= the plan's transport time {} s",
                        format_value(t)
                    ),
                ));
            } else if d > 1e5 {
                v.push(Violation::number("duration", d, "must be <= 1e5 s"));
            }
        }
        if self.dt.is_finite() && self.dt > 0.0 && self.settle.is_finite() {
            let steps = (self.duration.unwrap_or(t + self.settle) / self.dt).ceil();
            if steps > 5e7 {
                v.push(Violation::number(
                    "dt",
                    self.dt,
                    format!("gives {} steps; at most 5e7 are allowed", step_count(steps)),
                ));
            }
        }
        if v.is_empty() {
            Ok(())
        } else {
            Err(Error::Invalid(v))
        }
    }
}

/// A step count for a message: 3 significant digits (`about 1.39e301`), or
/// `more than 1e308` when it overflows (`dt = 5e-324`), never a 300-digit decimal.
fn step_count(steps: f64) -> String {
    if steps.is_finite() {
        format!("about {}", format_rounded(steps, 3))
    } else {
        "more than 1e308".into()
    }
}

/// Column names of a simulation's series (CSV header, Python dict keys).
pub const SERIES_COLUMNS: [&str; 24] = [
    "t",
    "x",
    "xdot",
    "xddot",
    "l1",
    "l1dot",
    "theta1_deg",
    "theta1dot_deg",
    "theta2_deg",
    "theta2dot_deg",
    "fx",
    "fl",
    "x2",
    "y2",
    "x_r",
    "xdot_r",
    "l1_r",
    "l1dot_r",
    "theta1_r_deg",
    "theta2_r_deg",
    "x2_r",
    "y2_r",
    "fx_ff",
    "fl_ff",
];

/// A simulation run: recorded series (rows of [`SERIES_COLUMNS`]) and metrics.
#[derive(Debug, Clone)]
pub struct Simulation {
    /// Row-major recorded samples, `SERIES_COLUMNS.len()` values per row.
    pub rows: Vec<[f64; 24]>,
    /// Summary metrics.
    pub metrics: Metrics,
    /// Controller used.
    pub controller: Controller,
    /// Step used, s.
    pub dt: f64,
}

impl Simulation {
    /// One column of the series by name.
    pub fn column(&self, name: &str) -> Option<Vec<f64>> {
        let k = SERIES_COLUMNS.iter().position(|c| *c == name)?;
        Some(self.rows.iter().map(|r| r[k]).collect())
    }
}

/// References streamed per refill of the buffer (32 steps), and the buffer length: a
/// refill keeps the last lane batch and computes eight more, all batches aligned as in
/// [`Plan::reference_table`].
const CHUNK: usize = 64;
const BUF: usize = CHUNK + 8;

/// The references of a run at every half step, k·dt/2 for k < `count`: entry k equals
/// entry k of `plan.reference_table(dt / 2, count)` (tested), computed 64 at a time into a
/// small buffer while the plan runs; from `hold_from` on, every entry is the rest state.
struct RefStream<'a> {
    lanes: ReferenceLanes<'a>,
    step: f64,
    count: usize,
    forces: bool,
    buf: ReferenceBlock<BUF>,
    /// Table index of `buf`'s first entry.
    base: usize,
    /// The first k with k·step ≥ T*.
    hold_from: usize,
}

impl<'a> RefStream<'a> {
    fn new(plan: &'a Plan, step: f64, count: usize, forces: bool) -> Self {
        let tt = plan.transport_time;
        let mut hold_from = ((tt / step).ceil() as usize).min(count);
        while hold_from > 0 && (hold_from - 1) as f64 * step >= tt {
            hold_from -= 1;
        }
        while hold_from < count && (hold_from as f64 * step) < tt {
            hold_from += 1;
        }
        let lanes = plan.reference_lanes();
        let mut buf = ReferenceBlock::new();
        lanes.fill(step, count, 0, &mut buf, 0, forces);
        Self {
            lanes,
            step,
            count,
            forces,
            buf,
            base: 0,
            hold_from,
        }
    }

    /// The buffer index of entry k, for k = 0, 2, 4, … in turn (entries k, k + 1, k + 2
    /// are then at hand).
    #[inline(always)]
    fn at(&mut self, k: usize) -> usize {
        let i = k - self.base;
        if i < CHUNK {
            return i;
        }
        self.refill();
        k - self.base
    }

    #[inline(never)]
    fn refill(&mut self) {
        self.buf.shift(CHUNK);
        self.base += CHUNK;
        let keep = BUF - CHUNK;
        let (step, count, forces) = (self.step, self.count, self.forces);
        self.lanes
            .fill(step, count, self.base + keep, &mut self.buf, keep, forces);
    }
}

/// What one stage needs besides the state and the reference: constants of the run.
struct Env {
    /// The plant's dynamics.
    solver: dynamics::Solver,
    /// The controller's gains and saturations (a copy: no pointer to chase per stage).
    gains: Control,
    /// (m1 + m2) g of the planning crane, the static hoist compensation of `pd`.
    m12g: f64,
    /// The gain schedule of `lqr` (empty for the other controllers).
    lqr: lqr::Schedule,
    /// The plant's damping and the payload force of the current step (read by the
    /// [`Loaded`] drives only).
    loads: Loads,
    /// The plant's dynamics as a single pendulum (read by the single-pendulum drives
    /// only, [`single`]).
    single: crate::single::Solver,
}

impl Env {
    /// The run of the plant `p` under the controller whose model is the planning crane
    /// `model` (the scenario's `crane`).
    fn new(p: &Params, model: &Params, control: &Control, loads: Loads) -> Self {
        Self {
            solver: dynamics::Solver::new(p),
            gains: control.clone(),
            m12g: (model.m1 + model.m2) * model.g,
            lqr: lqr::Schedule::default(),
            loads,
            single: crate::single::Solver::new(p),
        }
    }
}

/// The state z = (q, q̇) on the reference `r` (the plan's start), with the plant's
/// initial swing angles `swing` (rad) added where they are not 0.
fn initial_state(r: &Reference, swing: [f64; 2]) -> [f64; 8] {
    let tilt = |a: f64, b: f64| if b == 0.0 { a } else { a + b };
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

/// The plant of a scenario: its parameters, loads (payload force: `wind_force`) and
/// initial swing angles in rad.
fn plant_of(s: &Scenario) -> (Params, Loads, [f64; 2]) {
    let pl = &s.plant;
    // A single pendulum has one swing angle, θ1 = θ2 = θ: the payload's.
    let hook_swing = match s.crane.model {
        CraneModel::Double => pl.initial_hook_swing_deg,
        CraneModel::Single => pl.initial_payload_swing_deg,
    };
    let loads = Loads {
        trolley_damping: pl.trolley_damping,
        hoist_damping: pl.hoist_damping,
        swing_damping: pl.swing_damping,
        payload_force: pl.wind_force,
    };
    let rad = std::f64::consts::PI / 180.0;
    let swing = [hook_swing * rad, pl.initial_payload_swing_deg * rad];
    (Params::from(&pl.crane(&s.crane)), loads, swing)
}

/// One stage of RK4: ż, the forces applied, the trigonometry of the stage's angles and
/// whether the stage is admissible (l1 > 0 for the force-driven controllers, a positive
/// definite swing block for `prescribed`).
struct Stage {
    k: [f64; 8],
    fx: f64,
    fl: f64,
    trig: dynamics::Trig,
    ok: bool,
}

/// What a controller makes of one RK4 stage: one impl per [`Controller`], so that the
/// step loop, generic over it, is specialized for each.
trait Drive {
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
struct Forced<L>(PhantomData<L>);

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
fn force_stage(e: &Env, z: &[f64; 8], (fx, fl): (f64, f64)) -> Stage {
    let trig = dynamics::trig(z[2], z[3]);
    let a = e
        .solver
        .accelerations(&trig, z[1], z[5], z[6], z[7], fx, fl);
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
fn force_stage_loaded(e: &Env, z: &[f64; 8], (fx, fl): (f64, f64)) -> Stage {
    let trig = dynamics::trig(z[2], z[3]);
    let qd = [z[4], z[5], z[6], z[7]];
    let a = e
        .solver
        .accelerations_loaded(&trig, z[1], &qd, fx, fl, &e.loads);
    Stage {
        k: [z[4], z[5], z[6], z[7], a[0], a[1], a[2], a[3]],
        fx,
        fl,
        trig,
        ok: z[1] > 0.0,
    }
}

/// A force-driven stage is admissible with l1 > 0 and finite accelerations.
#[inline(always)]
fn forced_admissible(s: &Stage) -> bool {
    s.ok && s.k[4..].iter().all(|v| v.is_finite())
}

/// The drive `D` on the loaded plant: every stage is [`Drive::stage_loaded`].
struct Loaded<D>(PhantomData<D>);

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
struct Prescribed;

impl Drive for Prescribed {
    const FEEDFORWARD: bool = false;

    #[inline(always)]
    fn stage(e: &Env, z: &[f64; 8], r: &Reference) -> Stage {
        let trig = dynamics::trig(z[2], z[3]);
        let (l1, l1d) = (r.l1[0], r.l1[1]);
        let (a, ok) = e
            .solver
            .swing_accelerations(&trig, l1, l1d, z[6], z[7], r.x[2], r.l1[2]);
        let (fx, fl) = e.solver.actuator_forces(
            &trig,
            l1,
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
        let trig = dynamics::trig(z[2], z[3]);
        let (l1, l1d) = (r.l1[0], r.l1[1]);
        let qd = [r.x[1], l1d, z[6], z[7]];
        let (a, ok) = e
            .solver
            .swing_accelerations_loaded(&trig, l1, &qd, r.x[2], r.l1[2], &e.loads);
        let (fx, fl) = e.solver.actuator_forces_loaded(
            &trig,
            l1,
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

#[inline(always)]
fn axpy(z: &[f64; 8], h: f64, k: &[f64; 8]) -> [f64; 8] {
    let mut o = [0.0; 8];
    for i in 0..8 {
        o[i] = h.mul_add(k[i], z[i]);
    }
    o
}

/// True iff every value is finite (v·0 is 0 for finite v and NaN otherwise; the sum of
/// the products is formed pairwise, a short chain).
#[inline(always)]
fn all_finite<const N: usize>(v: &[f64; N]) -> bool {
    let mut p = [0.0; N];
    for i in 0..N {
        p[i] = v[i] * 0.0;
    }
    let mut n = N;
    while n > 1 {
        let h = n / 2;
        for i in 0..h {
            p[i] += p[n - 1 - i];
        }
        n -= h;
    }
    N == 0 || p[0] == 0.0
}

/// Stages 2–4 and the RK4 update from z with first stage `s1`; with the stages' flags
/// [`Stage::ok`] and whether each stage is [`Drive::admissible`] (unused by the fast path,
/// which lets the compiler drop it there).
#[inline(always)]
fn rk4_rest<D: Drive>(
    e: &Env,
    z: &[f64; 8],
    s1: &Stage,
    rm: &Reference,
    re: &Reference,
    dt: f64,
) -> ([f64; 8], bool, [bool; 3]) {
    // The weighted sum k1 + 2 k2 + 2 k3 + k4, accumulated stage by stage (only one
    // stage's derivative is live at a time).
    let s2 = D::stage(e, &axpy(z, 0.5 * dt, &s1.k), rm);
    let mut sum = [0.0; 8];
    for i in 0..8 {
        sum[i] = 2.0f64.mul_add(s2.k[i], s1.k[i]);
    }
    let s3 = D::stage(e, &axpy(z, 0.5 * dt, &s2.k), rm);
    for i in 0..8 {
        sum[i] = 2.0f64.mul_add(s3.k[i], sum[i]);
    }
    let s4 = D::stage(e, &axpy(z, dt, &s3.k), re);
    let mut zn = [0.0; 8];
    for i in 0..8 {
        zn[i] = (dt / 6.0).mul_add(sum[i] + s4.k[i], z[i]);
    }
    D::pin(&mut zn, re);
    let adm = [D::admissible(&s2), D::admissible(&s3), D::admissible(&s4)];
    (zn, s2.ok & s3.ok & s4.ok, adm)
}

/// Why a stage failed, judged from the state it started from.
fn divergence_reason(z: &[f64; 8]) -> &'static str {
    if !z.iter().all(|v| v.is_finite()) {
        "non-finite state"
    } else if z[1] <= 0.0 {
        "rope length l1 <= 0"
    } else if z.iter().any(|v| v.abs() > 1e12) {
        "state grew beyond 1e12 (numerically unstable: gains too large for dt?)"
    } else {
        "non-finite accelerations (mass matrix singular or forces overflowed)"
    }
}

fn diverged(time: f64, reason: &str) -> Error {
    Error::Diverged {
        time,
        reason: reason.to_string(),
    }
}

/// The checks of one step in their order (first stage, observables, later stages), for a
/// step whose fast path flagged a problem: the error it ends with, if any.
#[inline(never)]
fn check_step<D: Drive, const N: usize>(
    e: &Env,
    z: &[f64; 8],
    refs: (&ReferenceBlock<N>, usize),
    dt: f64,
    t: f64,
    last: bool,
) -> Result<()> {
    let (r0, rm, re) = (
        refs.0.get(refs.1),
        refs.0.get(refs.1 + 1),
        refs.0.get(refs.1 + 2),
    );
    let s1 = D::stage(e, z, &r0);
    if !D::admissible(&s1) {
        return Err(diverged(t, divergence_reason(z)));
    }
    let (q, qd) = D::observed(z, &r0);
    if !(q.iter().chain(qd.iter()).all(|v| v.is_finite())
        && s1.fx.is_finite()
        && s1.fl.is_finite()
        && s1.k.iter().all(|v| v.is_finite()))
    {
        return Err(diverged(t, "non-finite state"));
    }
    if q[1] <= 0.0 {
        return Err(diverged(t, "rope length l1 <= 0"));
    }
    if !last {
        let (_, _, adm) = rk4_rest::<D>(e, z, &s1, &rm, &re, dt);
        if adm.contains(&false) {
            return Err(diverged(t, divergence_reason(z)));
        }
    }
    Ok(())
}

/// Rows a streaming run ([`simulate_streaming`]) keeps before it hands them to its sink.
pub const STREAM_ROWS: usize = 4096;

/// Where a streaming run's recorded rows go, [`STREAM_ROWS`] at a time, in order.
pub type RowSink<'s> = &'s mut dyn FnMut(&[[f64; 24]]);

/// The state of a run between steps.
struct Run<'s> {
    sink: Option<RowSink<'s>>,
    env: Env,
    /// The plant's constant payload force (`wind_force`), N.
    wind: f64,
    /// The gust record, when `gust_intensity` > 0.
    gusts: Option<Gusts>,
    p: Params,
    dt: f64,
    steps: usize,
    z: [f64; 8],
    acc: metrics::Accumulator,
    rows: Vec<[f64; 24]>,
    record: usize,
    next_record: usize,
}

impl Run<'_> {
    /// Step n from t = n·dt with the references at t, t + dt/2, t + dt (entries i, i + 1,
    /// i + 2 of `blk`): observes the state at t and (unless n is the last step) advances z.
    ///
    /// The fast path computes the whole step and only then tests one combined flag
    /// (every stage admissible, the new state and the first stage's forces finite, the
    /// observed rope length > 0); when it fails, [`check_step`] replays the step with the
    /// individual checks in their order, so a divergence is reported at the same time
    /// with the same reason. A non-finite stage always shows in the new state (every
    /// stage enters the update with a nonzero weight), so nothing is missed.
    #[inline(always)]
    fn step<D: Drive, const N: usize>(
        &mut self,
        n: usize,
        blk: &ReferenceBlock<N>,
        i: usize,
    ) -> Result<()> {
        if n.is_multiple_of(crate::cancel::SIMULATION_POLL_STEPS) {
            crate::cancel::check(crate::cancel::Loop::Simulation)?;
        }
        assert!(i + 2 < N);
        let (r0, rm, re) = (&blk.get(i), &blk.get(i + 1), &blk.get(i + 2));
        let dt = self.dt;
        let t = n as f64 * dt;
        let last = n == self.steps;
        let z = self.z;
        if D::LOADED {
            // The payload force held over this step: the wind plus the gust g_n.
            self.env.loads.payload_force = match self.gusts.as_mut() {
                Some(g) => {
                    let f = self.wind + g.value();
                    g.advance();
                    f
                }
                None => self.wind,
            };
        }
        let s1 = D::stage(&self.env, &z, r0);
        let (q, qd) = D::observed(&z, r0);
        let pos = dynamics::positions_trig(&self.p, &q, &s1.trig);
        self.acc.observe(
            t, &q, &qd, s1.k[4], s1.k[5], s1.fx, s1.fl, pos[2], pos[3], r0,
        );
        if n == self.next_record {
            self.next_record = self.next_record.saturating_add(self.record);
            let deg = 180.0 / std::f64::consts::PI;
            self.rows.push([
                t,
                q[0],
                qd[0],
                s1.k[4],
                q[1],
                qd[1],
                q[2] * deg,
                qd[2] * deg,
                q[3] * deg,
                qd[3] * deg,
                s1.fx,
                s1.fl,
                pos[2],
                pos[3],
                r0.x[0],
                r0.x[1],
                r0.l1[0],
                r0.l1[1],
                r0.theta1[0] * deg,
                r0.theta2[0] * deg,
                r0.payload[0],
                r0.payload[1],
                r0.force[0],
                r0.force[1],
            ]);
            if self.rows.len() == STREAM_ROWS {
                if let Some(sink) = self.sink.as_mut() {
                    sink(&self.rows);
                    self.rows.clear();
                }
            }
        }
        // Finite accelerations of every stage are implied by a finite new state.
        let first_ok = s1.ok & (q[1] > 0.0) & all_finite(&[s1.fx, s1.fl]);
        if last {
            if !(first_ok && all_finite(&q) && all_finite(&qd) && all_finite(&s1.k)) {
                check_step::<D, N>(&self.env, &z, (blk, i), dt, t, true)?;
            }
            return Ok(());
        }
        let (zn, ok, _) = rk4_rest::<D>(&self.env, &z, &s1, rm, re, dt);
        if !(first_ok & ok & all_finite(&zn)) {
            check_step::<D, N>(&self.env, &z, (blk, i), dt, t, false)?;
        }
        self.z = zn;
        Ok(())
    }
}

/// Simulates `plan` on the nonlinear model of `scenario` with `opts`.
///
/// Errors: invalid options ([`Error::Invalid`]), or [`Error::Diverged`] with the time and
/// reason when a state turns non-finite, the rope length reaches 0 or the mass matrix is
/// singular. A returned simulation never contains NaN.
pub fn simulate(scenario: &Scenario, plan: &Plan, opts: &SimOptions) -> Result<Simulation> {
    simulate_into(scenario, plan, opts, None)
}

/// [`simulate`] that hands the recorded rows to `sink` as it goes ([`STREAM_ROWS`] at a
/// time, in order, the last ones when the run ends) instead of keeping them: the returned
/// simulation has no rows, and memory stays at one batch whatever the run's length. The
/// rows and metrics are those of [`simulate`], bit for bit. On an error the sink has
/// received the rows up to the last full batch before it.
pub fn simulate_streaming(
    scenario: &Scenario,
    plan: &Plan,
    opts: &SimOptions,
    sink: RowSink<'_>,
) -> Result<Simulation> {
    simulate_into(scenario, plan, opts, Some(sink))
}

fn simulate_into(
    scenario: &Scenario,
    plan: &Plan,
    opts: &SimOptions,
    sink: Option<RowSink<'_>>,
) -> Result<Simulation> {
    crate::cancel::guarded(|| simulate_guarded(scenario, plan, opts, sink))
}

fn simulate_guarded(
    scenario: &Scenario,
    plan: &Plan,
    opts: &SimOptions,
    sink: Option<RowSink<'_>>,
) -> Result<Simulation> {
    scenario.validate()?;
    opts.validate(plan)?;
    let loaded = scenario.plant.loaded();
    if scenario.crane.model == CraneModel::Single {
        use single::{SingleForced, SingleLqr, SinglePrescribed};
        return match opts.controller {
            Controller::Pd => on_plant::<SingleForced<PdLaw>>(loaded, scenario, plan, opts, sink),
            Controller::FlatnessPd => {
                on_plant::<SingleForced<FlatnessPdLaw>>(loaded, scenario, plan, opts, sink)
            }
            Controller::Prescribed => {
                on_plant::<SinglePrescribed>(loaded, scenario, plan, opts, sink)
            }
            Controller::Lqr => on_plant::<SingleLqr>(loaded, scenario, plan, opts, sink),
        };
    }
    match opts.controller {
        Controller::Pd => on_plant::<Forced<PdLaw>>(loaded, scenario, plan, opts, sink),
        Controller::FlatnessPd => {
            on_plant::<Forced<FlatnessPdLaw>>(loaded, scenario, plan, opts, sink)
        }
        Controller::Prescribed => on_plant::<Prescribed>(loaded, scenario, plan, opts, sink),
        Controller::Lqr => on_plant::<lqr::Lqr>(loaded, scenario, plan, opts, sink),
    }
}

/// The run of drive `D` on the ideal plant, or on the loaded one ([`Loaded`]).
fn on_plant<D: Drive>(
    loaded: bool,
    scenario: &Scenario,
    plan: &Plan,
    opts: &SimOptions,
    sink: Option<RowSink<'_>>,
) -> Result<Simulation> {
    if loaded {
        simulate_with::<Loaded<D>>(scenario, plan, opts, sink)
    } else {
        simulate_with::<D>(scenario, plan, opts, sink)
    }
}

multiversion! {
    /// The run of one controller, in the process's SIMD path ([`crate::simd`]): the step
    /// loop and everything it inlines.
    fn simulate_with<D: Drive>(
        scenario: &Scenario,
        plan: &Plan,
        opts: &SimOptions,
        sink: Option<RowSink<'_>>,
    ) -> Result<Simulation> {
        simulate_with_inline::<D>(scenario, plan, opts, sink)
    }
}

#[inline(always)]
fn simulate_with_inline<D: Drive>(
    scenario: &Scenario,
    plan: &Plan,
    opts: &SimOptions,
    sink: Option<RowSink<'_>>,
) -> Result<Simulation> {
    let (p, loads, swing) = plant_of(scenario);
    let pl = &scenario.plant;
    let dt = opts.dt;
    let half = 0.5 * dt;
    let tt = plan.transport_time;
    let duration = opts.duration.unwrap_or(tt + opts.settle);
    let steps = (duration / dt).ceil() as usize;
    let record = opts.record_every;
    // Feedforward forces: the `flatness_pd` law, and the recorded series.
    let forces = D::FEEDFORWARD || record > 0;
    let mut refs = RefStream::new(plan, half, 2 * steps + 1, forces);
    let r0 = refs.buf.get(0);
    let streaming = sink.is_some();
    let mut env = Env::new(&p, &Params::from(&scenario.crane), &scenario.control, loads);
    D::prepare(&mut env, plan, &scenario.control)?;
    stability::check_step(scenario, plan, opts, &env.lqr)?;
    let mut run = Run {
        sink,
        env,
        wind: pl.wind_force,
        gusts: (pl.gust_intensity > 0.0)
            .then(|| Gusts::new(pl.gust_intensity, pl.gust_time_constant, dt, pl.seed)),
        p,
        dt,
        steps,
        z: initial_state(&r0, swing),
        acc: metrics::Accumulator::new(scenario, tt),
        rows: Vec::with_capacity(match steps.checked_div(record) {
            Some(n) if streaming => (n + 2).min(STREAM_ROWS),
            Some(n) => n + 2,
            None => 0,
        }),
        record,
        next_record: if record > 0 { 0 } else { usize::MAX },
    };
    // While the plan runs (steps n with 2n < hold_from): streamed references.
    let planned = refs.hold_from.div_ceil(2).min(steps + 1);
    for n in 0..planned {
        let i = refs.at(2 * n);
        run.step::<D, BUF>(n, &refs.buf, i)?;
    }
    // At rest: every reference is the held final state, no maps evaluated.
    let mut hold = ReferenceBlock::<3>::new();
    for i in 0..3 {
        hold.set(i, refs.lanes.hold());
    }
    for n in planned..=steps {
        run.step::<D, 3>(n, &hold, 0)?;
    }
    if let Some(sink) = run.sink.as_mut() {
        if !run.rows.is_empty() {
            sink(&run.rows);
            run.rows.clear();
        }
    }
    Ok(Simulation {
        rows: run.rows,
        metrics: run.acc.finish(plan),
        controller: opts.controller,
        dt,
    })
}

/// Free RK4 integration of the unforced crane (fx = fl = 0) for physics tests: returns
/// the state after `steps` steps of size `dt` from `z0`, or `None` if it diverged.
pub fn integrate_free(
    p: &Params,
    z0: [f64; 8],
    dt: f64,
    steps: usize,
    mut each: impl FnMut(&[f64; 8]),
) -> Option<[f64; 8]> {
    let solver = dynamics::Solver::new(p);
    // The conditions of `dynamics::accelerations`: l1 > 0 and finite accelerations.
    let f = |z: &[f64; 8]| -> Option<[f64; 8]> {
        if z[1].is_nan() || z[1] <= 0.0 {
            return None;
        }
        let t = dynamics::trig(z[2], z[3]);
        let a = solver.accelerations(&t, z[1], z[5], z[6], z[7], 0.0, 0.0);
        a.iter()
            .all(|v| v.is_finite())
            .then_some([z[4], z[5], z[6], z[7], a[0], a[1], a[2], a[3]])
    };
    let mut z = z0;
    for _ in 0..steps {
        let k1 = f(&z)?;
        let k2 = f(&axpy(&z, 0.5 * dt, &k1))?;
        let mut sum = [0.0; 8];
        for i in 0..8 {
            sum[i] = 2.0f64.mul_add(k2[i], k1[i]);
        }
        let k3 = f(&axpy(&z, 0.5 * dt, &k2))?;
        for i in 0..8 {
            sum[i] = 2.0f64.mul_add(k3[i], sum[i]);
        }
        let k4 = f(&axpy(&z, dt, &k3))?;
        for i in 0..8 {
            z[i] = (dt / 6.0).mul_add(sum[i] + k4[i], z[i]);
        }
        each(&z);
    }
    Some(z)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn option_messages_are_short_for_extreme_numbers() {
        let plan = crate::plan(&Scenario::paper()).unwrap();
        let msg = |o: SimOptions| o.validate(&plan).unwrap_err().to_string();
        for (o, want) in [
            (
                SimOptions {
                    dt: 1e-300,
                    ..Default::default()
                },
                "gives about 1.39e301 steps",
            ),
            (
                SimOptions {
                    dt: 5e-324,
                    ..Default::default()
                },
                "gives more than 1e308 steps",
            ),
            (
                SimOptions {
                    settle: 1e300,
                    ..Default::default()
                },
                "gives about 1e303 steps",
            ),
            (
                SimOptions {
                    duration: Some(1e300),
                    ..Default::default()
                },
                "duration = 1e300: must be <= 1e5 s",
            ),
        ] {
            let e = msg(o);
            assert!(e.contains(want), "{e}");
            assert!(e.len() < 200, "{} chars: {e}", e.len());
        }
    }

    #[test]
    fn a_controller_name_is_echoed_escaped_and_cut() {
        let name = "\x1b[2J".repeat(1000);
        let e = Controller::parse(&name).unwrap_err().to_string();
        assert!(!e.contains('\x1b'), "{e}");
        // The one echo of user text, which bounds the length.
        assert!(e.contains(&crate::scenario::echo(&name)), "{e}");
        assert!(e.contains("must be one of pd"), "{e}");
    }

    #[test]
    fn streamed_rows_are_the_kept_rows_bit_for_bit() {
        let s = Scenario::paper();
        let plan = crate::plan(&s).unwrap();
        for (controller, record_every) in [
            (Controller::Pd, 1),
            (Controller::FlatnessPd, 2),
            (Controller::Prescribed, 3),
        ] {
            let opts = SimOptions {
                controller,
                record_every,
                ..SimOptions::default()
            };
            let kept = simulate(&s, &plan, &opts).unwrap();
            let mut got: Vec<[f64; 24]> = Vec::new();
            let mut batches = Vec::new();
            let mut sink = |rows: &[[f64; 24]]| {
                batches.push(rows.len());
                got.extend_from_slice(rows);
            };
            let streamed = simulate_streaming(&s, &plan, &opts, &mut sink).unwrap();
            assert!(streamed.rows.is_empty());
            assert!(kept.rows.len() > STREAM_ROWS, "the run must span batches");
            assert!(batches.iter().all(|&n| n > 0 && n <= STREAM_ROWS));
            let bits = |rows: &[[f64; 24]]| -> Vec<u64> {
                rows.iter().flatten().map(|v| v.to_bits()).collect()
            };
            assert_eq!(bits(&got), bits(&kept.rows), "{controller:?}");
            assert_eq!(
                serde_json::to_string(&streamed.metrics).unwrap(),
                serde_json::to_string(&kept.metrics).unwrap()
            );
        }
    }

    #[test]
    fn streamed_references_are_the_reference_table() {
        for order in [7, 15] {
            let mut s = Scenario::paper();
            s.planner.hoist_order = order;
            let plan = crate::plan(&s).unwrap();
            for dt in [1e-3, 3.7e-3] {
                let steps = ((plan.transport_time + 1.0) / dt).ceil() as usize;
                let count = 2 * steps + 1;
                let table = plan.reference_table(0.5 * dt, count);
                for forces in [true, false] {
                    let mut st = RefStream::new(&plan, 0.5 * dt, count, forces);
                    let planned = st.hold_from.div_ceil(2).min(steps + 1);
                    for n in 0..planned {
                        let i = st.at(2 * n);
                        for j in 0..3.min(count - 2 * n) {
                            let (mut got, mut want) = (st.buf.get(i + j), table[2 * n + j]);
                            if !forces {
                                // Not computed (batches) or computed (pointwise): unused.
                                (got.force, want.force) = ([0.0; 2], [0.0; 2]);
                            }
                            assert_eq!(got, want, "order {order} dt {dt} k {}", 2 * n + j);
                        }
                    }
                    assert!(table[st.hold_from..].iter().all(|r| r == st.lanes.hold()));
                    assert!(table[..st.hold_from]
                        .iter()
                        .enumerate()
                        .all(|(k, _)| (k as f64 * 0.5 * dt) < plan.transport_time));
                }
            }
        }
    }

    /// The step loop read plainly: the whole reference table up front, every stage
    /// checked as soon as it is made, in order (the simulator before the fast path).
    fn simulate_checked<D: Drive>(s: &Scenario, plan: &Plan, opts: &SimOptions) -> Result<Metrics> {
        let (p, loads, swing) = plant_of(s);
        let dt = opts.dt;
        let tt = plan.transport_time;
        let steps = (opts.duration.unwrap_or(tt + opts.settle) / dt).ceil() as usize;
        let refs = plan.reference_table(0.5 * dt, 2 * steps + 1);
        let mut z = initial_state(&refs[0], swing);
        let mut env = Env::new(&p, &Params::from(&s.crane), &s.control, loads);
        D::prepare(&mut env, plan, &s.control)?;
        let mut gusts = Gusts::new(
            s.plant.gust_intensity,
            s.plant.gust_time_constant,
            dt,
            s.plant.seed,
        );
        let mut acc = metrics::Accumulator::new(s, tt);
        for n in 0..=steps {
            let t = n as f64 * dt;
            let r = &refs[2 * n];
            if D::LOADED {
                env.loads.payload_force = s.plant.wind_force + gusts.value();
                gusts.advance();
            }
            let s1 = D::stage(&env, &z, r);
            if !D::admissible(&s1) {
                return Err(diverged(t, divergence_reason(&z)));
            }
            let (q, qd) = D::observed(&z, r);
            if !(q.iter().chain(&qd).chain(&s1.k).all(|v| v.is_finite())
                && s1.fx.is_finite()
                && s1.fl.is_finite())
            {
                return Err(diverged(t, "non-finite state"));
            }
            if q[1] <= 0.0 {
                return Err(diverged(t, "rope length l1 <= 0"));
            }
            let pos = dynamics::positions(&p, &q);
            acc.observe(
                t, &q, &qd, s1.k[4], s1.k[5], s1.fx, s1.fl, pos[2], pos[3], r,
            );
            if n == steps {
                break;
            }
            let (rm, re) = (&refs[2 * n + 1], &refs[2 * n + 2]);
            let fail = || diverged(t, divergence_reason(&z));
            let s2 = D::stage(&env, &axpy(&z, 0.5 * dt, &s1.k), rm);
            if !D::admissible(&s2) {
                return Err(fail());
            }
            let s3 = D::stage(&env, &axpy(&z, 0.5 * dt, &s2.k), rm);
            if !D::admissible(&s3) {
                return Err(fail());
            }
            let s4 = D::stage(&env, &axpy(&z, dt, &s3.k), re);
            if !D::admissible(&s4) {
                return Err(fail());
            }
            for i in 0..8 {
                let sum = 2.0f64.mul_add(s3.k[i], 2.0f64.mul_add(s2.k[i], s1.k[i]));
                z[i] = (dt / 6.0).mul_add(sum + s4.k[i], z[i]);
            }
            D::pin(&mut z, re);
        }
        Ok(acc.finish(plan))
    }

    #[test]
    fn fast_path_gives_the_checked_loops_metrics_and_errors() {
        type Tweak = fn(&mut Scenario);
        let tweaks: [(&str, Tweak); 8] = [
            ("paper", |_| {}),
            ("kp2 = 1e9", |s| (s.control.kp2, s.control.kd2) = (1e9, 0.0)),
            ("kd2 = 1e6", |s| s.control.kd2 = 1e6),
            ("kp1 = 1e9", |s| s.control.kp1 = 1e9),
            ("kd1 = 1e5", |s| s.control.kd1 = 1e5),
            ("kp2 = 1e5", |s| (s.control.kp2, s.control.kd2) = (1e5, 0.0)),
            ("no hoist loop", |s| {
                (s.control.kp2, s.control.kd2) = (0.0, 0.0)
            }),
            ("saturated", |s| {
                s.control.max_trolley_force = Some(5.0);
                s.control.max_hoist_force = Some(70.0);
            }),
        ];
        let base = Scenario::paper();
        let plan = crate::plan(&base).unwrap();
        let mut diverged_runs = 0;
        for (name, tweak) in tweaks {
            let mut s = base.clone();
            tweak(&mut s);
            for ctl in Controller::ALL {
                for dt in [1e-3, 2.9e-3] {
                    let opts = SimOptions {
                        controller: ctl,
                        dt,
                        record_every: 0,
                        ..SimOptions::default()
                    };
                    // A step the stability check refuses: the same run behind force caps
                    // that never bind (they switch the check off), to compare divergence.
                    let s = &unchecked_if_refused(&s, &plan, &opts);
                    let fast = simulate(s, &plan, &opts).map(|sim| sim.metrics);
                    let checked = match ctl {
                        Controller::Pd => simulate_checked::<Forced<PdLaw>>(s, &plan, &opts),
                        Controller::FlatnessPd => {
                            simulate_checked::<Forced<FlatnessPdLaw>>(s, &plan, &opts)
                        }
                        Controller::Prescribed => simulate_checked::<Prescribed>(s, &plan, &opts),
                        Controller::Lqr => simulate_checked::<lqr::Lqr>(s, &plan, &opts),
                    };
                    diverged_runs += usize::from(checked.is_err());
                    assert_eq!(fast, checked, "{name}, {ctl:?}, dt {dt}");
                }
            }
        }
        assert!(diverged_runs >= 8, "only {diverged_runs} runs diverged");
    }

    /// `s`, or, when its step is refused by the stability check (`dt` named), `s` with
    /// force caps of 1e300 N that never bind and switch the check off: the run the
    /// checked loop (which has no pre-check) makes.
    fn unchecked_if_refused(s: &Scenario, plan: &Plan, opts: &SimOptions) -> Scenario {
        let mut s = s.clone();
        if let Err(Error::Invalid(v)) = simulate(&s, plan, opts) {
            if v.iter().any(|x| x.field == "dt") {
                s.control.max_trolley_force.get_or_insert(1e300);
                s.control.max_hoist_force.get_or_insert(1e300);
            }
        }
        s
    }

    #[test]
    fn loaded_fast_path_gives_the_checked_loops_metrics_and_errors() {
        type Tweak = fn(&mut Scenario);
        let tweaks: [(&str, Tweak); 4] = [
            ("wind and gusts", |s| {
                s.plant.wind_force = 1.5;
                s.plant.gust_intensity = 0.5;
                s.plant.gust_time_constant = 0.7;
                s.plant.seed = 11;
            }),
            ("damping", |s| {
                s.plant.trolley_damping = 10.0;
                s.plant.hoist_damping = 30.0;
                s.plant.swing_damping = 0.2;
            }),
            ("other crane, tilted start", |s| {
                s.plant.sling_length = Some(0.55);
                s.plant.payload_mass = Some(3.0);
                s.plant.initial_payload_swing_deg = 2.0;
                s.plant.wind_force = -0.3;
            }),
            ("diverging", |s| {
                s.plant.wind_force = 1.0;
                s.control.kp1 = 1e9;
            }),
        ];
        let base = Scenario::paper();
        let plan = crate::plan(&base).unwrap();
        let mut diverged_runs = 0;
        for (name, tweak) in tweaks {
            let mut s = base.clone();
            tweak(&mut s);
            assert!(s.plant.loaded());
            for ctl in Controller::ALL {
                let opts = SimOptions {
                    controller: ctl,
                    record_every: 0,
                    ..SimOptions::default()
                };
                let s = &unchecked_if_refused(&s, &plan, &opts);
                let fast = simulate(s, &plan, &opts).map(|sim| sim.metrics);
                let checked = match ctl {
                    Controller::Pd => simulate_checked::<Loaded<Forced<PdLaw>>>(s, &plan, &opts),
                    Controller::FlatnessPd => {
                        simulate_checked::<Loaded<Forced<FlatnessPdLaw>>>(s, &plan, &opts)
                    }
                    Controller::Prescribed => {
                        simulate_checked::<Loaded<Prescribed>>(s, &plan, &opts)
                    }
                    Controller::Lqr => simulate_checked::<Loaded<lqr::Lqr>>(s, &plan, &opts),
                };
                diverged_runs += usize::from(checked.is_err());
                assert_eq!(fast, checked, "{name}, {ctl:?}");
            }
        }
        assert!(diverged_runs >= 2, "only {diverged_runs} runs diverged");
    }
}
