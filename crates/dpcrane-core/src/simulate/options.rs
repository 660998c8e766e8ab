//! The options of a simulation run: the tracking [`Controller`] (its names and parsing) and
//! [`SimOptions`] (step, settle window, duration, recording) with their validation, the
//! rules that depend on a plan included.

use serde::{Deserialize, Serialize};

use crate::error::{format_rounded, format_value, Error, Result, Violation};
use crate::plan::Plan;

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
        self.validate_span(plan.transport_time, "plan's transport time")
    }

    /// [`SimOptions::validate`] against a motion of length `t` (s) that the messages call
    /// `what` (`plan's transport time`, `command's duration`).
    pub(crate) fn validate_span(&self, t: f64, what: &str) -> Result<()> {
        let mut v = Vec::new();
        if !(self.dt.is_finite() && self.dt > 0.0) {
            v.push(Violation::number("dt", self.dt, "must be finite and > 0"));
        } else if self.dt > t {
            v.push(Violation::number(
                "dt",
                self.dt,
                format!("must not exceed the {what} {} s", format_value(t)),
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
                    format!("must be finite and >= the {what} {} s", format_value(t)),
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
