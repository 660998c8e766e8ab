//! The one error type of dpcrane. Every variant carries the numbers that explain it.

use std::fmt;

use crate::constraints::{ConstraintKind, Usage};

/// One broken validation rule: the dotted field path, the offending value and the rule.
#[derive(Debug, Clone, PartialEq)]
pub struct Violation {
    /// Dotted path of the field, e.g. `crane.payload_mass` or `obstacles.0.top`.
    pub field: String,
    /// The value found, as text (numbers printed in full precision).
    pub value: String,
    /// The rule it breaks, e.g. `must be finite and > 0`.
    pub rule: String,
}

impl Violation {
    /// A violation for a numeric field.
    pub fn number(field: impl Into<String>, value: f64, rule: impl Into<String>) -> Self {
        Self {
            field: field.into(),
            value: format_value(value),
            rule: rule.into(),
        }
    }
}

impl fmt::Display for Violation {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(f, "{} = {}: {}", self.field, self.value, self.rule)
    }
}

/// Prints a number so that it round-trips, and names the non-finite ones plainly.
pub fn format_value(v: f64) -> String {
    if v.is_nan() {
        "NaN".into()
    } else if v.is_infinite() {
        if v > 0.0 {
            "inf".into()
        } else {
            "-inf".into()
        }
    } else {
        format!("{v}")
    }
}

fn invalid_prefix(v: &[Violation]) -> &'static str {
    if v.iter().any(|x| x.field.contains('.')) {
        "invalid scenario"
    } else {
        "invalid options"
    }
}

fn join(v: &[Violation]) -> String {
    v.iter()
        .map(|x| x.to_string())
        .collect::<Vec<_>>()
        .join("; ")
}

/// Why the time search found no feasible transport time.
#[derive(Debug, Clone, PartialEq)]
pub enum InfeasibleReason {
    /// The upper end of the search interval already breaks a limit.
    UpperBoundInfeasible {
        /// `search.upper`, s.
        upper: f64,
    },
    /// The flatness maps are singular: ÿ2 − g → 0 (the payload would be in free fall).
    Singular {
        /// `search.upper`, s.
        upper: f64,
        /// Normalized time t/T at which ÿ2 reaches g.
        at_fraction: f64,
    },
    /// The optimal (LP) planner found no feasible coefficients up to `search.upper`.
    NoFeasibleProgram {
        /// `search.upper`, s.
        upper: f64,
    },
}

/// Errors of dpcrane.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum Error {
    /// The scenario (or options) break one or more validation rules; all are listed.
    /// Printed as `invalid scenario: …` when a scenario field (a dotted path) is named,
    /// `invalid options: …` otherwise (`dt`, `controller`, `vary`, …).
    #[error("{}: {}", invalid_prefix(.0), join(.0))]
    Invalid(Vec<Violation>),

    /// A scenario text could not be parsed.
    #[error("cannot parse scenario ({format}): {message}")]
    Parse {
        /// `toml` or `json`.
        format: &'static str,
        /// The parser's message (names the key and line where it can).
        message: String,
    },

    /// A dotted override path does not name a scenario field, or its value does not parse.
    #[error("cannot set `{path}`: {message}")]
    Override {
        /// The dotted path given.
        path: String,
        /// What went wrong.
        message: String,
    },

    /// No transport time in the search interval keeps every limit.
    #[error("{}", infeasible_message(.reason, .usage))]
    Infeasible {
        /// Why.
        reason: InfeasibleReason,
        /// Peak usage (peak / limit) of each constraint at `search.upper`.
        usage: Box<Usage>,
    },

    /// The simulation left the physical domain or produced a non-finite state.
    #[error("simulation diverged at t = {time} s: {reason}")]
    Diverged {
        /// Simulated time of the failure, s.
        time: f64,
        /// What happened (non-finite state, rope length ≤ 0, singular mass matrix).
        reason: String,
    },

    /// A numerical solver (the LP of the optimal planner) failed.
    #[error("solver failure: {0}")]
    Solver(String),
}

fn infeasible_message(reason: &InfeasibleReason, usage: &Usage) -> String {
    let active: ConstraintKind = usage.active();
    match reason {
        InfeasibleReason::UpperBoundInfeasible { upper } => format!(
            "infeasible: no transport time up to search.upper = {} s keeps every limit; at T = {} s the peak usage is {:.4} of the {} limit (usage: {})",
            format_value(*upper),
            format_value(*upper),
            usage.get(active),
            active.name(),
            usage.summary()
        ),
        InfeasibleReason::Singular { upper, at_fraction } => format!(
            "infeasible: the flatness maps are singular at T = {} s, t/T = {:.6}: the hoist acceleration reaches g (ÿ2 − g → 0, payload in free fall)",
            format_value(*upper),
            at_fraction
        ),
        InfeasibleReason::NoFeasibleProgram { upper } => format!(
            "infeasible: the optimal planner's linear program has no solution for any T up to search.upper = {} s (usage of the polynomial plan at upper: {})",
            format_value(*upper),
            usage.summary()
        ),
    }
}

impl Error {
    /// True for [`Error::Infeasible`].
    pub fn is_infeasible(&self) -> bool {
        matches!(self, Error::Infeasible { .. })
    }
}

/// Result alias of dpcrane.
pub type Result<T> = std::result::Result<T, Error>;
