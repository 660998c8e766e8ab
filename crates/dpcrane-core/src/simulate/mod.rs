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
//! generalized forces of [`crate::dynamics::Loads`]; with none of them the step loop is the
//! ideal model's (the loaded one is a separate monomorphization, `Loaded`). The
//! payload force of step n is `wind_force` plus the gust g_n of [`Gusts`], held over
//! the step's four stages. The initial swing angles of the plant are added to the
//! plan's start state.

//!
//! **Files.** `options` (the controller and the options), `series` (what a run returns),
//! `stream` (the references at half steps), `drive` (a controller's stage: the
//! `Drive` trait and the double pendulum's drives), `rk4` (the step and its checks),
//! `lqr`, `tracker`, `single` (the single pendulum's drives), `metrics`, `gust`,
//! `stability`; this file holds the plant of a scenario and the entry points, with the
//! step loop of one controller in the process's SIMD path.

mod drive;
mod gust;
pub mod lqr;
mod metrics;
mod options;
mod rk4;
mod series;
mod single;
mod stability;
mod stream;
#[cfg(test)]
mod tests;
pub mod tracker;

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
use crate::plan::{Plan, Reference, ReferenceBlock};
use crate::scenario::{CraneModel, Scenario};
use crate::simd::multiversion;
use drive::{Drive, Env, Forced, Loaded, Prescribed};
use rk4::Run;
use stream::{RefStream, BUF};
use tracker::{FlatnessPdLaw, PdLaw};
// For the drives of `lqr` and `single` (`super::…`).
use drive::{force_stage, force_stage_loaded, forced_admissible, Stage};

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
