//! Closed-loop simulation of the nonlinear crane, eqs (1)–(4), with fixed-step RK4.
//!
//! State z = (q, q̇), for the double pendulum (x, l1, θ1, θ2, ẋ, l̇1, θ̇1, θ̇2); ż = (q̇,
//! M(q)⁻¹ f(q, q̇, fx, fl)) with M and f from [`crate::dynamics`]. The classic RK4 step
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
//! compensation of `pd`) are the planning crane's. Damping, Coulomb friction, wind and
//! gusts are the generalized forces of [`crate::dynamics::Loads`]; with none of them the
//! step loop is the ideal model's (the loaded one is a separate monomorphization,
//! `Loaded`). With `control.friction_compensation` the feedforward of `flatness_pd` and
//! `lqr` adds the plant's Coulomb friction at the planned velocities
//! ([`crate::model::coulomb`]; the plan's own forces stay without it). The
//! payload force of step n is `wind_force` plus the gust g_n of [`Gusts`], held over
//! the step's four stages. The initial swing angles of the plant are added to the
//! plan's start state.

//!
//! **Models.** The step loop, the drives, the `lqr` schedule and the step check are
//! generic over the crane model's simulator form (`state::SimModel`: its state of
//! 2·DOF values, the observation map onto the series' columns); the run picks the model
//! once (`state::for_model`) and then the controller. A single pendulum integrates its
//! own six states (x, l, θ and rates).
//!
//! **Files.** `options` (the controller and the options), `series` (what a run returns),
//! `stream` (the references at half steps), `state` (each model's state, observation
//! map and linearization), `drive` (a controller's stage: the `Drive` trait and the
//! drives), `rk4` (the step and its checks), `lqr`, `tracker`, `metrics`, `gust`,
//! `stability`; this file holds the plant of a scenario and the entry points, with the
//! step loop of one controller in the process's SIMD path.

mod command;
mod drive;
mod gust;
pub mod lqr;
mod metrics;
mod options;
mod rk4;
mod series;
mod stability;
mod state;
mod stream;
#[cfg(test)]
mod tests;
pub mod tracker;

pub use command::{simulate_command, Command};
pub use gust::{Gusts, GUST_STREAM};
pub use metrics::{
    BrokenLimit, MetricKind, MetricLimit, MetricSpec, Metrics, METRICS, METRIC_COLUMNS,
    METRIC_COLUMN_COUNT,
};
pub use options::{Controller, SimOptions};
pub use rk4::integrate_free;
pub use series::{RowSink, Simulation, SERIES_COLUMNS, STREAM_ROWS};
pub use tracker::{Tracker, REFERENCE_COLUMNS};

use crate::dynamics::{Loads, Params};
use crate::error::Result;
use crate::plan::{Plan, ReferenceBlock};
use crate::scenario::Scenario;
use crate::simd::multiversion;
use drive::{Drive, Env, Forced, Loaded, Prescribed};
use rk4::Run;
use state::{for_model, ForModel, SimModel};
use stream::{RefStream, BUF};
use tracker::{FlatnessPdLaw, PdLaw};
// For the drive of `lqr` (`super::…`).
use drive::{force_stage, forced_admissible, Stage};

/// The plant of a scenario: its parameters, loads (payload force: `wind_force`) and
/// initial swing angles (hook, payload) in rad (a single pendulum's is the payload's).
fn plant_of(s: &Scenario) -> (Params, Loads, [f64; 2]) {
    let pl = &s.plant;
    let loads = Loads {
        trolley_damping: pl.trolley_damping,
        hoist_damping: pl.hoist_damping,
        swing_damping: pl.swing_damping,
        trolley_friction: pl.trolley_friction,
        hoist_friction: pl.hoist_friction,
        payload_force: pl.wind_force,
    };
    let rad = std::f64::consts::PI / 180.0;
    let swing = [
        pl.initial_hook_swing_deg * rad,
        pl.initial_payload_swing_deg * rad,
    ];
    (Params::from(&pl.crane(&s.crane)), loads, swing)
}

/// The Coulomb forces (trolley, hoist) that the feedforward of `flatness_pd` and `lqr`
/// compensates: the plant's, with `control.friction_compensation` and a friction to
/// compensate, else none.
fn friction_feedforward(s: &Scenario) -> Option<[f64; 2]> {
    let f = [s.plant.trolley_friction, s.plant.hoist_friction];
    (s.control.friction_compensation && f != [0.0, 0.0]).then_some(f)
}

/// Simulates `plan` on the nonlinear model of `scenario` with `opts`.
///
/// Errors: invalid options ([`Error::Invalid`](crate::Error::Invalid)), or
/// [`Error::Diverged`](crate::Error::Diverged) with the time and reason when a state turns
/// non-finite, the rope length reaches 0 or the mass matrix is singular. A returned
/// simulation never contains NaN.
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
    for_model(
        scenario.crane.model,
        Run1 {
            scenario,
            plan,
            opts,
            sink,
        },
    )
}

/// One run's arguments, handed to the model picked ([`for_model`]).
struct Run1<'a, 's> {
    scenario: &'a Scenario,
    plan: &'a Plan,
    opts: &'a SimOptions,
    sink: Option<RowSink<'s>>,
}

impl ForModel for Run1<'_, '_> {
    type Out = Result<Simulation>;

    /// The controller's drive on model `M`: one arm per controller.
    fn run<M: SimModel<S>, const S: usize>(self) -> Result<Simulation> {
        let Run1 {
            scenario: s,
            plan: p,
            opts: o,
            sink: k,
        } = self;
        let l = s.plant.loaded();
        match o.controller {
            Controller::Pd => on_plant::<Forced<M, PdLaw>, S>(l, s, p, o, k),
            Controller::FlatnessPd => on_plant::<Forced<M, FlatnessPdLaw>, S>(l, s, p, o, k),
            Controller::Prescribed => on_plant::<Prescribed<M>, S>(l, s, p, o, k),
            Controller::Lqr => on_plant::<lqr::Lqr<M>, S>(l, s, p, o, k),
        }
    }
}

/// The run of drive `D` on the ideal plant, or on the loaded one ([`Loaded`]).
fn on_plant<D: Drive<S>, const S: usize>(
    loaded: bool,
    scenario: &Scenario,
    plan: &Plan,
    opts: &SimOptions,
    sink: Option<RowSink<'_>>,
) -> Result<Simulation> {
    if loaded {
        simulate_with::<Loaded<D>, S>(scenario, plan, opts, sink)
    } else {
        simulate_with::<D, S>(scenario, plan, opts, sink)
    }
}

multiversion! {
    /// The run of one controller, in the process's SIMD path ([`crate::simd`]): the step
    /// loop and everything it inlines.
    fn simulate_with<D: Drive<S>, const S: usize>(
        scenario: &Scenario,
        plan: &Plan,
        opts: &SimOptions,
        sink: Option<RowSink<'_>>,
    ) -> Result<Simulation> {
        simulate_with_inline::<D, S>(scenario, plan, opts, sink)
    }
}

#[inline(always)]
fn simulate_with_inline<D: Drive<S>, const S: usize>(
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
    let mut refs = RefStream::new(plan, half, 2 * steps + 1, forces).with_friction(
        D::FEEDFORWARD
            .then(|| friction_feedforward(scenario))
            .flatten(),
    );
    let r0 = refs.buf.get(0);
    let streaming = sink.is_some();
    let mut env = Env::<D::M, S>::new(&p, &Params::from(&scenario.crane), &scenario.control, loads);
    D::prepare(&mut env, plan, &scenario.control)?;
    stability::check_step::<D::M, S>(scenario, plan, opts, &env.lqr)?;
    let mut run = Run {
        sink,
        env,
        wind: pl.wind_force,
        gusts: (pl.gust_intensity > 0.0)
            .then(|| Gusts::new(pl.gust_intensity, pl.gust_time_constant, dt, pl.seed)),
        dt,
        steps,
        z: D::M::initial(&r0, swing),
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
