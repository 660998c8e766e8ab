//! The field table: every scalar field of a scenario by its dotted path, with its kind,
//! its own rule and accessors ([`FIELDS`]). Overrides, sweeps, the `--fields` list, the
//! merge of a file over its base and the per-field validation rules all read this one
//! table, so a new field is one row here.

use super::sections::integer;
use super::Scenario;
use super::{CraneModel, HoistMode, Method, RobustOptions, SearchAlgorithm, MAX_ROBUST_MODELS};
use crate::error::Violation;

/// What kind of value a scenario field holds (and how [`Scenario::set`] reads its text).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum FieldKind {
    /// A number (`f64`).
    Number,
    /// An optional number: `none` unsets it.
    OptionalNumber,
    /// A non-negative integer.
    Integer,
    /// One of these names.
    Choice(&'static [&'static str]),
    /// `true` or `false`.
    Bool,
    /// An optional range `[lo, hi]` of two numbers: [`Scenario::set`] reads `lo,hi` or
    /// `[lo, hi]` (the TOML array); `none` unsets it.
    Range,
}

/// The rule a field's value keeps by itself (the rules that relate fields are in
/// [`Scenario::violations`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Rule {
    /// No rule of its own.
    Free,
    /// Finite and > 0 (an unset optional field is not checked).
    Positive,
    /// Finite and >= 0.
    NonNegative,
    /// Finite.
    Finite,
    /// An integer in `lo..=hi`, odd when `odd`; `why` follows the rule in the message.
    Integer {
        /// Smallest value.
        lo: usize,
        /// Largest value.
        hi: usize,
        /// Whether the value must be odd.
        odd: bool,
        /// The reason, appended to the rule (empty or ` (…)`).
        why: &'static str,
    },
}

/// How a field is read (and a number written without text) by its place in the scenario.
#[derive(Clone, Copy)]
pub(super) enum Access {
    Number(fn(&Scenario) -> f64, fn(&mut Scenario) -> &mut f64),
    OptionalNumber(
        fn(&Scenario) -> Option<f64>,
        fn(&mut Scenario) -> &mut Option<f64>,
    ),
    Integer(fn(&Scenario) -> usize),
    Choice(&'static [&'static str]),
    Bool(fn(&Scenario) -> bool),
    Range(fn(&Scenario) -> Option<[f64; 2]>),
}

/// One scenario field: its dotted path, its rule and its place. [`FIELDS`] lists them.
#[derive(Clone, Copy)]
pub struct Field {
    /// The dotted path, e.g. `crane.payload_mass` (the serde names of the sections and
    /// the field).
    pub path: &'static str,
    /// The rule its value keeps by itself.
    pub rule: Rule,
    pub(super) access: Access,
    /// Writes a value read by the field's own serde type.
    pub(super) set: fn(&mut Scenario, serde_json::Value) -> serde_json::Result<()>,
    /// Copies the field's value from the first scenario to the second (a partial file
    /// over a base, [`io`](super::io)).
    pub(super) copy: fn(&Scenario, &mut Scenario),
}

impl std::fmt::Debug for Field {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Field")
            .field("path", &self.path)
            .field("kind", &self.kind())
            .field("rule", &self.rule)
            .finish()
    }
}

impl Field {
    /// The kind of value the field holds.
    pub fn kind(&self) -> FieldKind {
        match self.access {
            Access::Number(..) => FieldKind::Number,
            Access::OptionalNumber(..) => FieldKind::OptionalNumber,
            Access::Integer(_) => FieldKind::Integer,
            Access::Choice(names) => FieldKind::Choice(names),
            Access::Bool(_) => FieldKind::Bool,
            Access::Range(_) => FieldKind::Range,
        }
    }

    /// The field's value in `s` as a number (`None` for a choice, a boolean, a range or
    /// an unset optional number; integers as `f64`). A field of `[planner.robust]` reads its
    /// default while the section is unset.
    pub fn number(&self, s: &Scenario) -> Option<f64> {
        match self.access {
            Access::Number(get, _) => Some(get(s)),
            Access::OptionalNumber(get, _) => get(s),
            Access::Integer(get) => Some(get(s) as f64),
            Access::Choice(_) | Access::Bool(_) | Access::Range(_) => None,
        }
    }

    /// The field's value in `s` as a boolean (`None` for any other kind).
    pub fn boolean(&self, s: &Scenario) -> Option<bool> {
        match self.access {
            Access::Bool(get) => Some(get(s)),
            _ => None,
        }
    }

    /// The field's value in `s` as a range `[lo, hi]` (`None` for any other kind and an
    /// unset range).
    pub fn range(&self, s: &Scenario) -> Option<[f64; 2]> {
        match self.access {
            Access::Range(get) => get(s),
            _ => None,
        }
    }

    /// Appends the violation of the field's own rule in `s`, if it breaks it.
    pub(super) fn check(&self, s: &Scenario, v: &mut Vec<Violation>) {
        let rule: String = match (self.rule, self.access) {
            // A range's rules relate its ends and the crane's value
            // (`Scenario::violations`).
            (Rule::Free, _) | (_, Access::Choice(_) | Access::Bool(_) | Access::Range(_)) => return,
            (Rule::Integer { lo, hi, odd, why }, Access::Integer(get)) => {
                let n = get(s);
                if (odd && n.is_multiple_of(2)) || !(lo..=hi).contains(&n) {
                    let rule = match (lo, odd) {
                        (0, false) => format!("must be <= {hi}{why}"),
                        (_, false) => format!("must be in {lo}..={hi}{why}"),
                        (_, true) => format!("must be odd and in {lo}..={hi}{why}"),
                    };
                    // The integer itself (as f64 it would round past 2^53 and the
                    // message could show a value that keeps the rule).
                    v.push(Violation {
                        field: self.path.to_string(),
                        value: n.to_string(),
                        rule,
                    });
                }
                return;
            }
            (Rule::Integer { .. }, _) | (_, Access::Integer(_)) => {
                unreachable!("FIELDS pairs integer rules with integer fields")
            }
            (rule, _) => {
                let Some(x) = self.number(s) else { return };
                let (ok, text) = match rule {
                    Rule::Positive => (x > 0.0, "must be finite and > 0"),
                    Rule::NonNegative => (x >= 0.0, "must be finite and >= 0"),
                    _ => (true, "must be finite"),
                };
                if x.is_finite() && ok {
                    return;
                }
                text.into()
            }
        };
        let x = self.number(s).unwrap_or(f64::NAN);
        v.push(Violation::number(self.path, x, rule));
    }
}

/// A field of [`FIELDS`]: `field!(Kind, rule, section.name)`; the path is the
/// place's own dotted name.
macro_rules! field {
    (@path $first:ident $(. $rest:ident)*) => {
        concat!(stringify!($first) $(, ".", stringify!($rest))*)
    };
    (@set $($f:ident).+) => {
        |s: &mut Scenario, v: serde_json::Value| {
            s.$($f).+ = serde_json::from_value(v)?;
            Ok(())
        }
    };
    (Number, $rule:expr, $($f:ident).+) => {
        Field {
            path: field!(@path $($f).+),
            rule: $rule,
            access: Access::Number(|s| s.$($f).+, |s| &mut s.$($f).+),
            set: field!(@set $($f).+),
            copy: |from, to| to.$($f).+ = from.$($f).+,
        }
    };
    (OptionalNumber, $rule:expr, $($f:ident).+) => {
        Field {
            path: field!(@path $($f).+),
            rule: $rule,
            access: Access::OptionalNumber(|s| s.$($f).+, |s| &mut s.$($f).+),
            set: field!(@set $($f).+),
            copy: |from, to| to.$($f).+ = from.$($f).+,
        }
    };
    (@set_integer $($f:ident).+) => {
        |s: &mut Scenario, v: serde_json::Value| {
            s.$($f).+ = integer(v)?;
            Ok(())
        }
    };
    (Integer, $rule:expr, $($f:ident).+) => {
        Field {
            path: field!(@path $($f).+),
            rule: $rule,
            access: Access::Integer(|s| s.$($f).+),
            set: field!(@set_integer $($f).+),
            copy: |from, to| to.$($f).+ = from.$($f).+,
        }
    };
    (Integer64, $rule:expr, $($f:ident).+) => {
        Field {
            path: field!(@path $($f).+),
            rule: $rule,
            access: Access::Integer(|s| usize::try_from(s.$($f).+).unwrap_or(usize::MAX)),
            set: field!(@set_integer $($f).+),
            copy: |from, to| to.$($f).+ = from.$($f).+,
        }
    };
    // A field of the optional `[planner.robust]` section: read as its default while the
    // section is unset, which a write (a value its serde type accepts) creates.
    (@robust_set $f:ident, $read:expr) => {
        |s: &mut Scenario, v: serde_json::Value| {
            let x = $read(v)?;
            robust_mut(s).$f = x;
            Ok(())
        }
    };
    (@robust_copy $f:ident) => {
        |from: &Scenario, to: &mut Scenario| {
            if let Some(r) = &from.planner.robust {
                robust_mut(to).$f = r.$f;
            }
        }
    };
    (Robust Number, $rule:expr, $f:ident) => {
        Field {
            path: concat!("planner.robust.", stringify!($f)),
            rule: $rule,
            access: Access::Number(
                |s| robust(s).$f,
                |s| &mut robust_mut(s).$f,
            ),
            set: field!(@robust_set $f, serde_json::from_value),
            copy: field!(@robust_copy $f),
        }
    };
    (Robust Integer, $rule:expr, $f:ident) => {
        Field {
            path: concat!("planner.robust.", stringify!($f)),
            rule: $rule,
            access: Access::Integer(|s| robust(s).$f),
            set: field!(@robust_set $f, integer),
            copy: field!(@robust_copy $f),
        }
    };
    (Robust Range, $f:ident) => {
        Field {
            path: concat!("planner.robust.", stringify!($f)),
            rule: Rule::Free,
            access: Access::Range(|s| robust(s).$f),
            set: field!(@robust_set $f, serde_json::from_value),
            copy: field!(@robust_copy $f),
        }
    };
    (Bool, $($f:ident).+) => {
        Field {
            path: field!(@path $($f).+),
            rule: Rule::Free,
            access: Access::Bool(|s| s.$($f).+),
            set: field!(@set $($f).+),
            copy: |from, to| to.$($f).+ = from.$($f).+,
        }
    };
    (Choice($ty:ty), $($f:ident).+) => {
        Field {
            path: field!(@path $($f).+),
            rule: Rule::Free,
            access: Access::Choice(<$ty as crate::names::Named>::NAMES),
            set: field!(@set $($f).+),
            copy: |from, to| to.$($f).+ = from.$($f).+,
        }
    };
}

/// `[planner.robust]` of `s`, or its defaults while it is unset.
fn robust(s: &Scenario) -> RobustOptions {
    s.planner.robust.clone().unwrap_or_default()
}

/// `[planner.robust]` of `s`, created with its defaults if it is unset.
fn robust_mut(s: &mut Scenario) -> &mut RobustOptions {
    s.planner.robust.get_or_insert_with(RobustOptions::default)
}

/// Why a dotted path names no field ([`Scenario::unknown_field`] adds the nearest one).
pub(super) const UNKNOWN_FIELD: &str =
    "unknown scenario field (`dpcrane scenario --fields` lists them)";

/// An odd integer rule.
const fn odd_in(lo: usize, hi: usize, why: &'static str) -> Rule {
    Rule::Integer {
        lo,
        hi,
        odd: true,
        why,
    }
}

/// An integer range rule.
const fn int_in(lo: usize, hi: usize, why: &'static str) -> Rule {
    Rule::Integer {
        lo,
        hi,
        odd: false,
        why,
    }
}

/// The shortest transport time a scenario may give (`search.upper`,
/// `planner.duration`), s.
pub const MIN_TRANSPORT_TIME: f64 = 1e-9;

/// The rule of [`MIN_TRANSPORT_TIME`].
pub(super) const MIN_TRANSPORT_TIME_RULE: &str =
    "must be >= 1e-9 s (T² of shorter times underflows in the limit checks)";

/// Every field of a scenario but the `[[obstacles]]` list
/// ([`crate::obstacle::OBSTACLE_FIELDS`]): the one list from which [`Scenario::set`],
/// [`Scenario::set_number`], [`Scenario::field_paths`] (the CLI's `--fields`) and the
/// per-field rules of [`Scenario::violations`] come. The rules are checked in this
/// order, before the rules that relate fields.
pub static FIELDS: &[Field] = {
    use Rule::{Finite, Free, NonNegative, Positive};
    &[
        field!(Number, Positive, crane.trolley_mass),
        field!(Number, Positive, crane.hook_mass),
        field!(Number, Positive, crane.payload_mass),
        field!(Number, Positive, crane.sling_length),
        field!(Number, Positive, crane.gravity),
        field!(Choice(CraneModel), crane.model),
        field!(Number, Positive, limits.trolley_velocity),
        field!(Number, Positive, limits.trolley_acceleration),
        field!(Number, Positive, limits.hook_swing_deg),
        field!(Number, Positive, limits.payload_swing_deg),
        field!(Number, Positive, limits.hook_swing_rate_deg),
        field!(Number, Positive, limits.payload_swing_rate_deg),
        field!(OptionalNumber, Positive, limits.hoist_velocity),
        field!(OptionalNumber, Positive, limits.hoist_acceleration),
        field!(OptionalNumber, Positive, limits.min_rope_length),
        field!(OptionalNumber, Positive, limits.trolley_jerk),
        field!(OptionalNumber, Positive, limits.hoist_jerk),
        field!(OptionalNumber, Positive, control.max_trolley_force),
        field!(OptionalNumber, Positive, control.max_hoist_force),
        field!(Number, NonNegative, control.kp1),
        field!(Number, NonNegative, control.kd1),
        field!(Number, NonNegative, control.kp2),
        field!(Number, NonNegative, control.kd2),
        field!(Number, Positive, control.lqr_q_trolley),
        field!(Number, Positive, control.lqr_q_trolley_rate),
        field!(Number, Positive, control.lqr_q_rope),
        field!(Number, Positive, control.lqr_q_rope_rate),
        field!(Number, Positive, control.lqr_q_hook_swing),
        field!(Number, Positive, control.lqr_q_hook_swing_rate),
        field!(Number, Positive, control.lqr_q_payload_swing),
        field!(Number, Positive, control.lqr_q_payload_swing_rate),
        field!(Number, Positive, control.lqr_r_trolley),
        field!(Number, Positive, control.lqr_r_hoist),
        field!(Bool, control.friction_compensation),
        field!(Number, Finite, task.start),
        field!(Number, Finite, task.target),
        field!(Number, Finite, task.depth),
        field!(Number, NonNegative, task.payload_half_height),
        field!(Number, NonNegative, task.clearance),
        // The paper-form obstacle, the search interval, the grid and the B-spline sizes
        // have rules that relate fields (in `Scenario::violations`).
        field!(OptionalNumber, Free, task.obstacle_position),
        field!(OptionalNumber, Free, task.obstacle_top),
        field!(Number, Free, search.lower),
        field!(Number, Free, search.upper),
        field!(Number, Free, search.tolerance),
        field!(Integer, Free, search.grid_points),
        field!(Choice(SearchAlgorithm), search.algorithm),
        field!(Choice(Method), planner.method),
        field!(Integer, odd_in(3, 31, ""), planner.hoist_order),
        field!(
            Integer,
            int_in(
                9,
                15,
                " (the trolley acceleration needs a continuous x2⁽⁶⁾)"
            ),
            planner.optimal.degree
        ),
        field!(Integer, Free, planner.optimal.coefficients),
        field!(Integer, Free, planner.optimal.lp_grid_points),
        field!(
            Integer,
            odd_in(15, 31, " (y2 must be C7 for the optimal planner)"),
            planner.optimal.hoist_order
        ),
        field!(Number, Free, planner.optimal.tau_min),
        field!(Number, Free, planner.optimal.tau_max),
        field!(Number, Free, planner.optimal.tau_tolerance),
        field!(
            Integer,
            int_in(2, 1000, ""),
            planner.optimal.certification_factor
        ),
        field!(Integer, int_in(0, 100, ""), planner.optimal.max_refinements),
        field!(OptionalNumber, Positive, planner.duration),
        field!(Choice(HoistMode), planner.optimal.hoist),
        field!(
            Integer,
            int_in(9, 15, " (y2 must be C8)"),
            planner.optimal.hoist_degree
        ),
        field!(
            Integer,
            int_in(20, 100, ""),
            planner.optimal.hoist_coefficients
        ),
        field!(
            Integer,
            int_in(101, 4001, ""),
            planner.optimal.hoist_grid_points
        ),
        // The ranges' rules (lo <= hi, both > 0, the crane's value inside, none for a
        // single pendulum's sling and hook) relate fields (in `Scenario::violations`).
        field!(Robust Range, sling_length),
        field!(Robust Range, payload_mass),
        field!(Robust Range, hook_mass),
        field!(Robust Number, Positive, residual_swing_deg),
        field!(
            Robust Integer,
            int_in(2, MAX_ROBUST_MODELS, " (per range; the corners are 2)"),
            models
        ),
        field!(
            Robust Integer,
            int_in(2, MAX_ROBUST_MODELS, " (per range; the corners are 2)"),
            verification_models
        ),
        field!(OptionalNumber, Positive, plant.trolley_mass),
        field!(OptionalNumber, Positive, plant.hook_mass),
        field!(OptionalNumber, Positive, plant.payload_mass),
        field!(OptionalNumber, Positive, plant.sling_length),
        field!(OptionalNumber, Positive, plant.gravity),
        field!(Number, NonNegative, plant.trolley_damping),
        field!(Number, NonNegative, plant.hoist_damping),
        field!(Number, NonNegative, plant.swing_damping),
        field!(Number, NonNegative, plant.trolley_friction),
        field!(Number, NonNegative, plant.hoist_friction),
        // The initial swing angles also stay below 90° (in `Scenario::violations`).
        field!(Number, Finite, plant.initial_hook_swing_deg),
        field!(Number, Finite, plant.initial_payload_swing_deg),
        field!(Number, Finite, plant.wind_force),
        field!(Number, NonNegative, plant.gust_intensity),
        field!(Number, Positive, plant.gust_time_constant),
        field!(
            Integer64,
            int_in(
                0,
                1 << 53,
                " (so that JSON, Python floats and sweep axes hold it exactly)"
            ),
            plant.seed
        ),
    ]
};
