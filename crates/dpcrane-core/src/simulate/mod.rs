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
//!   θ1, θ2 are integrated from eqs (3)–(4): the check of the plan itself.
//!
//! The references are tabulated once at every half step before the loop, so the step loop
//! allocates nothing (the recorded series are reserved up front).

mod metrics;

pub use metrics::{Metrics, METRIC_COLUMNS};

use serde::{Deserialize, Serialize};

use crate::dynamics::{self, Params};
use crate::error::{Error, Result, Violation};
use crate::plan::{Plan, Reference};
use crate::scenario::{Control, Scenario};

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
}

impl Controller {
    /// Every controller, in documentation order.
    pub const ALL: [Controller; 3] = [
        Controller::Pd,
        Controller::FlatnessPd,
        Controller::Prescribed,
    ];

    /// Parses `pd`, `flatness_pd` or `prescribed`.
    pub fn parse(name: &str) -> Result<Self> {
        match name {
            "pd" => Ok(Controller::Pd),
            "flatness_pd" => Ok(Controller::FlatnessPd),
            "prescribed" => Ok(Controller::Prescribed),
            other => Err(Error::Invalid(vec![Violation {
                field: "controller".into(),
                value: other.into(),
                rule: "must be one of pd, flatness_pd, prescribed".into(),
            }])),
        }
    }

    /// The name used in the CLI, JSON and Python.
    pub fn name(self) -> &'static str {
        match self {
            Controller::Pd => "pd",
            Controller::FlatnessPd => "flatness_pd",
            Controller::Prescribed => "prescribed",
        }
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
                format!("must not exceed the plan's transport time {t} s"),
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
                    format!("must be finite and >= the plan's transport time {t} s"),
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
                    format!("gives {steps} steps; at most 5e7 are allowed"),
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

/// Forces of the controller at one stage.
#[inline(always)]
fn control_forces(
    ctl: Controller,
    gains: &Control,
    p: &Params,
    z: &[f64; 8],
    r: &Reference,
) -> (f64, f64) {
    let pd_x = -gains.kp1 * (z[0] - r.x[0]) - gains.kd1 * (z[4] - r.x[1]);
    let pd_l = -gains.kp2 * (z[1] - r.l1[0]) - gains.kd2 * (z[5] - r.l1[1]);
    let (mut fx, mut fl) = match ctl {
        Controller::Pd => (pd_x, pd_l - (p.m1 + p.m2) * p.g),
        _ => (r.force[0] + pd_x, r.force[1] + pd_l),
    };
    if let Some(m) = gains.max_trolley_force {
        fx = fx.clamp(-m, m);
    }
    if let Some(m) = gains.max_hoist_force {
        fl = fl.clamp(-m, m);
    }
    (fx, fl)
}

/// ż at one stage; also returns the forces applied.
#[inline(always)]
fn derivative(
    ctl: Controller,
    gains: &Control,
    p: &Params,
    z: &[f64; 8],
    r: &Reference,
) -> Option<([f64; 8], f64, f64)> {
    let q = [z[0], z[1], z[2], z[3]];
    let qd = [z[4], z[5], z[6], z[7]];
    match ctl {
        Controller::Prescribed => {
            let qk = [r.x[0], r.l1[0], z[2], z[3]];
            let qdk = [r.x[1], r.l1[1], z[6], z[7]];
            let a = dynamics::swing_accelerations(p, &qk, &qdk, r.x[2], r.l1[2])?;
            let (fx, fl) = dynamics::actuator_forces(p, &qk, &qdk, &[r.x[2], r.l1[2], a[0], a[1]]);
            Some((
                [r.x[1], r.l1[1], z[6], z[7], r.x[2], r.l1[2], a[0], a[1]],
                fx,
                fl,
            ))
        }
        _ => {
            let (fx, fl) = control_forces(ctl, gains, p, z, r);
            let a = dynamics::accelerations(p, &q, &qd, fx, fl)?;
            Some(([qd[0], qd[1], qd[2], qd[3], a[0], a[1], a[2], a[3]], fx, fl))
        }
    }
}

#[inline(always)]
fn axpy(z: &[f64; 8], h: f64, k: &[f64; 8]) -> [f64; 8] {
    let mut o = [0.0; 8];
    for i in 0..8 {
        o[i] = z[i] + h * k[i];
    }
    o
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

/// Simulates `plan` on the nonlinear model of `scenario` with `opts`.
///
/// Errors: invalid options ([`Error::Invalid`]), or [`Error::Diverged`] with the time and
/// reason when a state turns non-finite, the rope length reaches 0 or the mass matrix is
/// singular. A returned simulation never contains NaN.
pub fn simulate(scenario: &Scenario, plan: &Plan, opts: &SimOptions) -> Result<Simulation> {
    scenario.validate()?;
    opts.validate(plan)?;
    let p = Params::from(&scenario.crane);
    let gains = scenario.control.clone();
    let dt = opts.dt;
    let tt = plan.transport_time;
    let duration = opts.duration.unwrap_or(tt + opts.settle);
    let steps = (duration / dt).ceil() as usize;
    let refs = plan.reference_table(0.5 * dt, 2 * steps + 1);
    let r0 = refs[0];
    let mut z = [
        r0.x[0],
        r0.l1[0],
        r0.theta1[0],
        r0.theta2[0],
        r0.x[1],
        r0.l1[1],
        r0.theta1[1],
        r0.theta2[1],
    ];
    let ctl = opts.controller;
    let record = opts.record_every;
    let mut rows = Vec::with_capacity(steps.checked_div(record).map_or(0, |n| n + 2));
    let mut acc = metrics::Accumulator::new(scenario, tt);
    let deg = 180.0 / std::f64::consts::PI;
    for n in 0..=steps {
        let t = n as f64 * dt;
        let r = &refs[2 * n];
        let (k1, fx, fl) =
            derivative(ctl, &gains, &p, &z, r).ok_or_else(|| diverged(t, divergence_reason(&z)))?;
        // Observables at t (forces and accelerations of the first stage).
        let q = if ctl == Controller::Prescribed {
            [r.x[0], r.l1[0], z[2], z[3]]
        } else {
            [z[0], z[1], z[2], z[3]]
        };
        let qd = if ctl == Controller::Prescribed {
            [r.x[1], r.l1[1], z[6], z[7]]
        } else {
            [z[4], z[5], z[6], z[7]]
        };
        if !(q.iter().chain(qd.iter()).all(|v| v.is_finite())
            && fx.is_finite()
            && fl.is_finite()
            && k1.iter().all(|v| v.is_finite()))
        {
            return Err(diverged(t, "non-finite state"));
        }
        if q[1] <= 0.0 {
            return Err(diverged(t, "rope length l1 <= 0"));
        }
        let pos = dynamics::positions(&p, &q);
        acc.observe(t, &q, &qd, k1[4], fx, fl, pos[2], pos[3], r);
        acc.observe_hoist_acceleration(k1[5]);
        if record > 0 && n % record == 0 {
            rows.push([
                t,
                q[0],
                qd[0],
                k1[4],
                q[1],
                qd[1],
                q[2] * deg,
                qd[2] * deg,
                q[3] * deg,
                qd[3] * deg,
                fx,
                fl,
                pos[2],
                pos[3],
                r.x[0],
                r.x[1],
                r.l1[0],
                r.l1[1],
                r.theta1[0] * deg,
                r.theta2[0] * deg,
                r.payload[0],
                r.payload[1],
                r.force[0],
                r.force[1],
            ]);
        }
        if n == steps {
            break;
        }
        let rm = &refs[2 * n + 1];
        let re = &refs[2 * n + 2];
        let fail = || diverged(t, divergence_reason(&z));
        let (k2, _, _) =
            derivative(ctl, &gains, &p, &axpy(&z, 0.5 * dt, &k1), rm).ok_or_else(fail)?;
        let (k3, _, _) =
            derivative(ctl, &gains, &p, &axpy(&z, 0.5 * dt, &k2), rm).ok_or_else(fail)?;
        let (k4, _, _) = derivative(ctl, &gains, &p, &axpy(&z, dt, &k3), re).ok_or_else(fail)?;
        for i in 0..8 {
            z[i] += dt / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
        }
        if ctl == Controller::Prescribed {
            // Trolley and rope are kinematic: take them from the reference exactly.
            z[0] = re.x[0];
            z[1] = re.l1[0];
            z[4] = re.x[1];
            z[5] = re.l1[1];
        }
    }
    Ok(Simulation {
        rows,
        metrics: acc.finish(plan),
        controller: ctl,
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
    let f = |z: &[f64; 8]| -> Option<[f64; 8]> {
        let a = dynamics::accelerations(
            p,
            &[z[0], z[1], z[2], z[3]],
            &[z[4], z[5], z[6], z[7]],
            0.0,
            0.0,
        )?;
        Some([z[4], z[5], z[6], z[7], a[0], a[1], a[2], a[3]])
    };
    let mut z = z0;
    for _ in 0..steps {
        let k1 = f(&z)?;
        let k2 = f(&axpy(&z, 0.5 * dt, &k1))?;
        let k3 = f(&axpy(&z, 0.5 * dt, &k2))?;
        let k4 = f(&axpy(&z, dt, &k3))?;
        for i in 0..8 {
            z[i] += dt / 6.0 * (k1[i] + 2.0 * (k2[i] + k3[i]) + k4[i]);
        }
        each(&z);
    }
    Some(z)
}
