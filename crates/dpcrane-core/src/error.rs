//! The one error type of dpcrane. Every variant carries the numbers that explain it.

use std::fmt;

use crate::quantity::{ConstraintKind, Usage};

/// The most samples one call produces: `Plan::sample_times` (the CLI's `--sample-dt`)
/// and `Plan.sample` in Python refuse more. At 16 columns of `f64` that is 12.8 GB.
pub const MAX_SAMPLES: usize = 100_000_000;

/// One broken validation rule: the dotted field path, the offending value and the rule.
#[derive(Debug, Clone, PartialEq)]
pub struct Violation {
    /// Dotted path of the field, e.g. `crane.payload_mass` or `obstacles.0.top`.
    pub field: String,
    /// The value found, as text (numbers as [`format_value`] prints them).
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

/// Prints a number for a message: the shortest decimal that parses back to the same
/// `f64`, in plain notation for magnitudes in [1e-5, 1e16) (and 0), with an exponent
/// otherwise (`1e300`, `2.5e-12`, never a 300-digit decimal). Non-finite values are
/// `NaN`, `inf` and `-inf`, the spellings a scenario file and `--set` accept. This is the
/// one number format of every message; [`format_rounded`] and [`format_usage`] build on it.
pub fn format_value(v: f64) -> String {
    if v.is_nan() {
        return "NaN".into();
    }
    if v.is_infinite() {
        return if v > 0.0 { "inf" } else { "-inf" }.into();
    }
    let a = v.abs();
    if a == 0.0 || (1e-5..1e16).contains(&a) {
        format!("{v}")
    } else {
        format!("{v:e}")
    }
}

/// `v` rounded to `digits` significant digits (at least 1), printed as [`format_value`]
/// prints the rounded number: for derived quantities whose last digits carry no meaning.
pub fn format_rounded(v: f64, digits: usize) -> String {
    if !v.is_finite() {
        return format_value(v);
    }
    let text = format!("{:.*e}", digits.max(1) - 1, v);
    format_value(text.parse().unwrap_or(v))
}

/// A usage (peak / limit) for messages: 4 significant digits, except that a usage other
/// than exactly 1 is never shown as `1` (then all digits are printed, so a peak just
/// above its limit reads as above it); `unbounded` for an infinite peak.
pub fn format_usage(u: f64) -> String {
    if u == f64::INFINITY {
        return "unbounded".into();
    }
    let r = format_rounded(u, 4);
    if r == "1" && u != 1.0 {
        format_value(u)
    } else {
        r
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
    /// The optimal (LP) planner found no feasible coefficients at the transport times and
    /// crossing parameters it tried up to `search.upper` (a search result, not a proof).
    NoFeasibleProgram {
        /// `search.upper`, s.
        upper: f64,
    },
    /// The fixed transport time `planner.duration` breaks a limit: the usage is that of
    /// the plan at that T (the optimal method's smallest peak usage found there).
    Duration {
        /// `planner.duration`, s.
        duration: f64,
        /// t/T at which the flatness maps are singular (ÿ2 reaches g) at that T, if
        /// they are; the usage is then unbounded.
        at_fraction: Option<f64>,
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

    /// A Monte Carlo sample (`KEY=uniform(A,B)`, …) does not parse or breaks a rule of
    /// its distribution: the key, the spec and the rule.
    #[error("invalid distribution: {0}")]
    Distribution(Violation),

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
    #[error("simulation diverged at t = {} s: {reason}", format_rounded(*.time, TIME_DIGITS))]
    Diverged {
        /// Simulated time of the failure, s.
        time: f64,
        /// What happened (non-finite state, rope length ≤ 0, singular mass matrix).
        reason: String,
    },

    /// A numerical solver (the LP of the optimal planner) failed.
    #[error("solver failure: {0}")]
    Solver(String),

    /// A plan file ([`crate::plan_file`]) is not one this version reads, or its plan does
    /// not fit its scenario; the message names the key and the rule.
    #[error("invalid plan file: {0}")]
    PlanFile(String),

    /// The call was cancelled by its caller (Ctrl-C, a stopped sweep) through the stop
    /// flag of [`crate::cancel`]; no result is returned.
    #[error("cancelled")]
    Cancelled,
}

/// Significant digits of a simulated time in messages: a time is a step count times the
/// step, whose last bits are rounding noise (`0.009000000000000001`); 12 digits keep every
/// step of a run apart (10^6 s at a 1 µs step).
const TIME_DIGITS: usize = 12;

/// How many broken limits an infeasibility message names (the largest usages first);
/// the full usage is in the error's `usage` field.
const BROKEN_LISTED: usize = 3;

/// ` (4 limits broken: a=…, b=…, c=…, +1 more)` for the limits whose usage is above 1
/// (empty when at most one is: the message names that one already).
fn broken_limits(usage: &Usage) -> String {
    let mut broken: Vec<(ConstraintKind, f64)> = usage
        .iter()
        .filter(|(_, u)| *u > 1.0 || u.is_nan())
        .collect();
    if broken.len() < 2 {
        return String::new();
    }
    // Largest first; a NaN usage (a peak that could not be evaluated) sorts first too.
    broken.sort_by(|a, b| b.1.partial_cmp(&a.1).unwrap_or(std::cmp::Ordering::Greater));
    let listed: Vec<String> = broken
        .iter()
        .take(BROKEN_LISTED)
        .map(|(k, u)| format!("{}={}", k.name(), format_usage(*u)))
        .collect();
    let more = broken.len().saturating_sub(BROKEN_LISTED);
    let rest = if more > 0 {
        format!(", +{more} more")
    } else {
        String::new()
    };
    format!(
        " ({} limits broken: {}{rest})",
        broken.len(),
        listed.join(", ")
    )
}

fn infeasible_message(reason: &InfeasibleReason, usage: &Usage) -> String {
    let active: ConstraintKind = usage.active();
    match reason {
        InfeasibleReason::UpperBoundInfeasible { upper } => format!(
            "infeasible: no transport time up to search.upper = {} s keeps every limit; at T = search.upper the largest usage is {} = {}{}",
            format_value(*upper),
            active.name(),
            format_usage(usage.get(active)),
            broken_limits(usage)
        ),
        InfeasibleReason::Singular { upper, at_fraction } => format!(
            "infeasible: the flatness maps are singular at T = {} s, t/T = {}: the hoist acceleration reaches g (ÿ2 − g → 0, payload in free fall)",
            format_value(*upper),
            format_rounded(*at_fraction, 6)
        ),
        InfeasibleReason::NoFeasibleProgram { upper } => format!(
            "infeasible: the optimal planner found no feasible plan at the durations it tried up to search.upper = {} s (no proof that none exists; raise search.upper); the polynomial plan's largest usage at T = search.upper is {} = {}",
            format_value(*upper),
            active.name(),
            format_usage(usage.get(active))
        ),
        InfeasibleReason::Duration {
            duration,
            at_fraction: Some(at),
        } => format!(
            "infeasible: planner.duration = {} s is too short: the flatness maps are singular at t/T = {} (the hoist acceleration reaches g)",
            format_value(*duration),
            format_rounded(*at, 6)
        ),
        InfeasibleReason::Duration {
            duration,
            at_fraction: None,
        } => format!(
            "infeasible: planner.duration = {} s breaks a limit: the largest usage is {} = {}{}",
            format_value(*duration),
            active.name(),
            format_usage(usage.get(active)),
            broken_limits(usage)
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
