//! Field paths: the `--fields` list, the nearest-name hint for an unknown path, and the
//! overrides by dotted path ([`Scenario::set`], [`Scenario::set_number`]) that the CLI's
//! `--set`, sweep axes and Python's keyword arguments go through.

use super::fields::{Access, Field, FIELDS, UNKNOWN_FIELD};
use super::Scenario;
use crate::error::{format_value, Error, Result};
use crate::obstacle::{ObstacleField, OBSTACLE_FIELDS};
use crate::text::echo;

#[derive(Clone, Copy)]
enum Slot {
    Field(&'static Field),
    Obstacle(usize, ObstacleField),
}

/// True for a non-empty run of ASCII digits.
fn digits(s: &str) -> bool {
    !s.is_empty() && s.bytes().all(|b| b.is_ascii_digit())
}

/// The JSON value of an override's text, as a file would hold it: `none`/`null` for an
/// unset optional field, a string for a name (`choice`), else an integer, a finite
/// number or a boolean, in that order.
pub(super) fn leaf_value(
    text: &str,
    choice: bool,
) -> std::result::Result<serde_json::Value, String> {
    use serde_json::Value;
    Ok(
        if text.eq_ignore_ascii_case("none") || text.eq_ignore_ascii_case("null") {
            Value::Null
        } else if choice {
            Value::String(text.to_string())
        } else if let Ok(i) = text.parse::<i64>() {
            Value::from(i)
        } else if let Ok(u) = text.parse::<u64>() {
            // Above i64::MAX: still an integer (a usize field reports its own range).
            Value::from(u)
        } else if let Ok(x) = text.parse::<f64>() {
            match serde_json::Number::from_f64(x) {
                Some(n) => Value::Number(n),
                None => return Err(format!("value `{}` must be a finite number", echo(text))),
            }
        } else if let Ok(b) = text.parse::<bool>() {
            Value::Bool(b)
        } else {
            return Err(format!("value `{}` is not a number", echo(text)));
        },
    )
}

/// The JSON value of a boolean override's text: `true` or `false`, as TOML writes them.
pub(super) fn bool_value(text: &str) -> std::result::Result<serde_json::Value, String> {
    match text {
        "true" => Ok(serde_json::Value::Bool(true)),
        "false" => Ok(serde_json::Value::Bool(false)),
        _ => Err(format!("value `{}` must be true or false", echo(text))),
    }
}

/// The JSON value of a range override's text ([`FieldKind::Range`](super::FieldKind::Range)):
/// `none`/`null` for an unset range, else two numbers `lo,hi`, optionally in brackets as
/// the TOML array writes them (`[lo, hi]`), each read as [`leaf_value`] reads a number.
pub(super) fn range_value(text: &str) -> std::result::Result<serde_json::Value, String> {
    use serde_json::Value;
    if text.eq_ignore_ascii_case("none") || text.eq_ignore_ascii_case("null") {
        return Ok(Value::Null);
    }
    let not_range = || {
        format!(
            "value `{}` is not a range: expected two numbers `lo,hi` or `[lo, hi]`",
            echo(text)
        )
    };
    let inner = match text.strip_prefix('[') {
        Some(rest) => rest.strip_suffix(']').ok_or_else(not_range)?,
        None => text,
    };
    let ends: Vec<&str> = inner.split(',').map(str::trim).collect();
    if ends.len() != 2 {
        return Err(not_range());
    }
    let mut out = Vec::with_capacity(2);
    for end in ends {
        match leaf_value(end, false)? {
            v @ Value::Number(_) => out.push(v),
            _ => return Err(not_range()),
        }
    }
    Ok(Value::Array(out))
}

impl Scenario {
    /// All dotted field paths that [`Scenario::set`] accepts (for help texts): the
    /// [`FIELDS`] and `obstacles.<i>.<name>` for every obstacle, in sorted order (each
    /// level by name, obstacles by index).
    pub fn field_paths(&self) -> Vec<String> {
        let mut out: Vec<String> = FIELDS.iter().map(|f| f.path.to_string()).collect();
        out.sort();
        let mut names: Vec<&str> = OBSTACLE_FIELDS.iter().map(|f| f.name).collect();
        names.sort();
        let boxes = (0..self.obstacles.len())
            .flat_map(|i| names.iter().map(move |n| format!("obstacles.{i}.{n}")));
        let at = out.partition_point(|p| p.as_str() < "obstacles");
        out.splice(at..at, boxes);
        out
    }

    /// The message of a path that names no field: where the list is, and the nearest
    /// field path when one is close ([`Scenario::did_you_mean`]).
    pub fn unknown_field(&self, path: &str) -> String {
        format!("{UNKNOWN_FIELD}{}", self.did_you_mean(path))
    }

    /// `; did you mean `P`?` for the field path P nearest to `path`, empty when none is
    /// close (clap's rule for its "similar" tip: Jaro similarity above 0.7; the first of
    /// equally near paths in sorted order, fields before sections). The sections as deep
    /// as `path` are candidates too, so that a misspelled table (`[limts]`,
    /// `[planner.optimle]`) is named as a table.
    pub fn did_you_mean(&self, path: &str) -> String {
        let depth = path.matches('.').count();
        let sections = FIELDS
            .iter()
            .flat_map(|f| f.path.match_indices('.').map(|(i, _)| &f.path[..i]))
            .chain(["obstacles"])
            .filter(|p| p.matches('.').count() == depth)
            .map(str::to_string);
        let mut sections: Vec<String> = sections.collect();
        sections.sort();
        sections.dedup();
        let mut near: Option<(f64, String)> = None;
        for p in self.field_paths().into_iter().chain(sections) {
            let c = strsim::jaro(path, &p);
            if c > 0.7 && near.as_ref().is_none_or(|(b, _)| c > *b) {
                near = Some((c, p));
            }
        }
        match near {
            Some((_, p)) => format!("; did you mean `{}`?", echo(&p)),
            None => String::new(),
        }
    }

    /// The field `path` names, or why it names none.
    fn locate(&self, path: &str) -> std::result::Result<Slot, &'static str> {
        if let Some(f) = FIELDS.iter().find(|f| f.path == path) {
            return Ok(Slot::Field(f));
        }
        const UNKNOWN: &str = UNKNOWN_FIELD;
        const SECTION: &str = "names a section, not a field";
        // An index as a list index reads it (`+0` and `00` are 0).
        let index = |i: &str| {
            i.parse::<usize>()
                .ok()
                .filter(|&i| i < self.obstacles.len())
        };
        if let Some(rest) = path.strip_prefix("obstacles.") {
            let mut parts = rest.split('.');
            let (i, name, extra) = (parts.next(), parts.next(), parts.next());
            return match (i.and_then(index), name, extra) {
                (Some(_), None, _) => Err(SECTION),
                (Some(i), Some(name), None) => OBSTACLE_FIELDS
                    .iter()
                    .find(|f| f.name == name)
                    .map(|&f| Slot::Obstacle(i, f))
                    .ok_or(UNKNOWN),
                _ => Err(UNKNOWN),
            };
        }
        let section = if path == "obstacles" {
            !self.obstacles.is_empty()
        } else {
            FIELDS.iter().any(|f| {
                f.path
                    .strip_prefix(path)
                    .is_some_and(|r| r.starts_with('.'))
            })
        };
        Err(if section { SECTION } else { UNKNOWN })
    }

    /// Overrides one field by its dotted path, e.g. `crane.payload_mass` = `"5"`, or
    /// `obstacles.0.top`. Numbers, `none` (unsets an optional field), enum names and
    /// ranges (`0.3,0.5` or `[0.3, 0.5]`) are accepted. An unknown path or an
    /// unparsable value is an [`Error::Override`]. Does not validate the result; no other
    /// field changes, except that a field of `[planner.robust]` creates that section
    /// (with its defaults) when it is unset.
    pub fn set(&mut self, path: &str, value: &str) -> Result<()> {
        let err = |message: String| Error::Override {
            path: echo(path),
            message,
        };
        let slot = self.locate(path).map_err(|m| {
            err(if m == UNKNOWN_FIELD {
                self.unknown_field(path)
            } else {
                m.into()
            })
        })?;
        let choice = matches!(slot, Slot::Field(f) if matches!(f.access, Access::Choice(_)));
        let range = matches!(slot, Slot::Field(f) if matches!(f.access, Access::Range(_)));
        let boolean = matches!(slot, Slot::Field(f) if matches!(f.access, Access::Bool(_)));
        let leaf = if range {
            range_value(value.trim())
        } else if boolean {
            bool_value(value.trim())
        } else {
            leaf_value(value.trim(), choice)
        }
        .map_err(err)?;
        // The field's own serde type reads the value (so `2.5` for an integer and an
        // unknown enum name are refused in serde's words, as in a file).
        let set = match slot {
            Slot::Field(f) => (f.set)(self, leaf),
            Slot::Obstacle(i, f) => {
                serde_json::from_value(leaf).map(|x| *(f.place)(&mut self.obstacles[i]) = x)
            }
        };
        set.map_err(|e| {
            err(format!(
                "value `{}` is not accepted: {}",
                echo(value.trim()),
                echo(&e.to_string())
            ))
        })
    }

    /// Sets a numeric field by its dotted path without a text round trip (the fast path
    /// of sweeps); any other path falls back to [`Scenario::set`]. Non-finite values are
    /// stored as given so that validation reports them by name.
    pub fn set_number(&mut self, path: &str, v: f64) -> Result<()> {
        let fast = match self.locate(path) {
            Ok(Slot::Field(f)) => match f.access {
                Access::Number(_, place) => {
                    *place(self) = v;
                    true
                }
                Access::OptionalNumber(_, place) => {
                    *place(self) = Some(v);
                    true
                }
                Access::Integer(_) | Access::Choice(_) | Access::Bool(_) | Access::Range(_) => {
                    false
                }
            },
            // Only a plain index (digits) takes the fast path.
            Ok(Slot::Obstacle(i, f)) if path.split('.').nth(1).is_some_and(digits) => {
                *(f.place)(&mut self.obstacles[i]) = v;
                true
            }
            _ => false,
        };
        if fast {
            return Ok(());
        }
        if !v.is_finite() {
            return Err(Error::Override {
                path: echo(path),
                message: format!("value `{}` must be a finite number", format_value(v)),
            });
        }
        // The message format (exponents for extremes) parses back to the same value, and
        // an error that echoes it stays short.
        let text = if v.fract() == 0.0 && v.abs() < 1e15 {
            format!("{}", v as i64)
        } else {
            format_value(v)
        };
        self.set(path, &text)
    }
}
