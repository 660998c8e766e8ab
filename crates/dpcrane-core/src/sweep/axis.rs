//! Sweep axes and their points: the values of an axis (a list, or a range generated on
//! demand), `--vary` parsing, the point count and the values of point `i`, and the checks
//! that every point's values can be set.

use crate::error::{Error, Result, Violation};
use crate::sample::MonteCarlo;
use crate::scenario::{echo, Scenario};

/// Most points a sweep may have: a sweep of 10¹² points runs for years at any speed this
/// planner reaches, so a larger count is a typo or an attack; the bound also keeps every
/// point index and the range formula `a + (b − a)·i/(n − 1)` exact in f64 (< 2⁵³).
pub const MAX_POINTS: usize = 1_000_000_000_000;

/// Most values one listed axis ([`Values::List`]) may hold: 800 MB as `f64`. A longer
/// list is a mistake (a zero-stride view or `range(10**13)` in Python) that would exhaust
/// memory before any point runs; a range axis ([`Values::Range`]) holds no values.
pub const MAX_LIST_VALUES: usize = 100_000_000;

/// The values of an axis: a list, or an evenly spaced range generated on demand (a range
/// of 10¹² values takes no memory).
#[derive(Debug, Clone, PartialEq)]
pub enum Values {
    /// These values, in order.
    List(Vec<f64>),
    /// `count` evenly spaced values from `start` to `stop`, both included.
    Range {
        /// First value.
        start: f64,
        /// Last value (when `count` > 1).
        stop: f64,
        /// Number of values, 1..=[`MAX_POINTS`].
        count: usize,
    },
}

impl From<Vec<f64>> for Values {
    fn from(v: Vec<f64>) -> Self {
        Values::List(v)
    }
}

impl Values {
    /// Number of values.
    pub fn len(&self) -> usize {
        match self {
            Values::List(v) => v.len(),
            Values::Range { count, .. } => *count,
        }
    }

    /// True when there are no values.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// Value `i` (`i < len()`). A range's values are `numpy.linspace(start, stop, count)`
    /// bit for bit (numpy's operations in numpy's order: `i * step + start` with `step =
    /// (stop − start) / (count − 1)`, `(i / (count − 1)) * (stop − start) + start` when
    /// that step is 0, and `stop` itself last), so that a CLI sweep and a Python sweep
    /// over `np.linspace` have the same rows.
    pub fn get(&self, i: usize) -> f64 {
        match self {
            Values::List(v) => v[i],
            Values::Range {
                start, count: 1, ..
            } => *start,
            Values::Range { stop, count, .. } if i + 1 == *count => *stop,
            Values::Range { start, stop, count } => {
                let div = (count - 1) as f64;
                let delta = stop - start;
                let step = delta / div;
                if step == 0.0 {
                    (i as f64 / div) * delta + start
                } else {
                    i as f64 * step + start
                }
            }
        }
    }
}

/// One sweep axis: a scenario field path and its values.
#[derive(Debug, Clone, PartialEq)]
pub struct Axis {
    /// Dotted scenario path, e.g. `crane.payload_mass`.
    pub path: String,
    /// Values, in order.
    pub values: Values,
}

impl Axis {
    /// An axis of listed values.
    pub fn list(path: impl Into<String>, values: Vec<f64>) -> Self {
        Self {
            path: path.into(),
            values: Values::List(values),
        }
    }

    /// Parses `KEY=START:STOP:COUNT` (COUNT evenly spaced values, both ends included,
    /// at most [`MAX_POINTS`], every one finite) or `KEY=V1,V2,...`.
    pub fn parse(spec: &str) -> Result<Self> {
        let bad = |rule: &str| {
            Error::Invalid(vec![Violation {
                field: "vary".into(),
                value: echo(spec),
                rule: rule.to_string(),
            }])
        };
        let (path, rest) = spec
            .split_once('=')
            .ok_or_else(|| bad("must be KEY=START:STOP:COUNT or KEY=V1,V2,..."))?;
        let path = path.trim();
        if path.is_empty() {
            return Err(bad("names no field"));
        }
        let num = |t: &str| -> Result<f64> {
            let v: f64 = t
                .trim()
                .parse()
                .map_err(|_| bad(&format!("`{}` is not a number (an axis takes numbers; a true/false or named field is set with --set)", echo(t.trim()))))?;
            // An integer the f64 of a sweep value would round (past 2^53): refused as
            // written, so that an integer field never runs a neighbour of what was asked.
            let exact = t.trim().parse::<i128>().map_or(true, |i| v as i128 == i);
            if !exact {
                Err(bad(&format!(
                    "`{}` is an integer past 2^53 = 9007199254740992 that a sweep value (f64) cannot hold exactly",
                    echo(t.trim())
                )))
            } else if v.is_finite() {
                Ok(v)
            } else {
                Err(bad(&format!("`{}` is not finite", echo(t.trim()))))
            }
        };
        let values = if rest.contains(':') {
            let parts: Vec<&str> = rest.split(':').collect();
            if parts.len() != 3 {
                return Err(bad("a range must be START:STOP:COUNT"));
            }
            let (start, stop) = (num(parts[0])?, num(parts[1])?);
            let count_text = parts[2].trim();
            let count: u128 = count_text.parse().map_err(|_| {
                bad(&format!(
                    "COUNT `{}` is not a positive integer",
                    echo(count_text)
                ))
            })?;
            if count == 0 {
                return Err(bad("COUNT must be >= 1"));
            }
            let count = usize::try_from(count)
                .ok()
                .filter(|&n| n <= MAX_POINTS)
                .ok_or_else(|| {
                    bad(&format!(
                        "COUNT {count} is more than the {MAX_POINTS} points a sweep may have"
                    ))
                })?;
            let values = Values::Range { start, stop, count };
            // The points are monotone in i, so the ends bound them all; STOP − START
            // overflows for ends of opposite sign near ±f64::MAX.
            if !(stop - start).is_finite() || !values.get(count - 1).is_finite() {
                return Err(bad(
                    "the range's points are not all finite (STOP − START overflows)",
                ));
            }
            values
        } else {
            Values::List(rest.split(',').map(num).collect::<Result<Vec<f64>>>()?)
        };
        if values.is_empty() {
            return Err(bad("has no values"));
        }
        Ok(Self {
            path: path.to_string(),
            values,
        })
    }
}

/// Number of points of the cartesian product (saturating; [`checked_point_count`] refuses
/// more than [`MAX_POINTS`]).
pub fn point_count(axes: &[Axis]) -> usize {
    axes.iter()
        .fold(1usize, |a, x| a.saturating_mul(x.values.len()))
}

/// Number of points of the cartesian product, or [`Error::Invalid`] (field `vary`) when it
/// exceeds [`MAX_POINTS`].
pub fn checked_point_count(axes: &[Axis]) -> Result<usize> {
    let mut n: u128 = 1;
    for a in axes {
        n = n.saturating_mul(a.values.len() as u128);
    }
    match usize::try_from(n) {
        Ok(n) if n <= MAX_POINTS => Ok(n),
        _ => Err(Error::Invalid(vec![Violation {
            field: "vary".into(),
            value: axes
                .iter()
                .map(|a| a.values.len().to_string())
                .collect::<Vec<_>>()
                .join(" × "),
            rule: format!(
                "the sweep has {} points, more than the {MAX_POINTS} a sweep may have",
                if n == u128::MAX {
                    "over 2^128".to_string()
                } else {
                    n.to_string()
                }
            ),
        }])),
    }
}

/// The axis values of point `index`.
pub fn point_values(axes: &[Axis], index: usize) -> Vec<f64> {
    let mut rem = index;
    let mut out = vec![0.0; axes.len()];
    for (a, axis) in axes.iter().enumerate().rev() {
        let n = axis.values.len();
        out[a] = axis.values.get(rem % n);
        rem /= n;
    }
    out
}

/// Checks that every axis has values, names a numeric scenario field that accepts every
/// one of its values, and that the product has at most [`MAX_POINTS`] points (before any
/// point runs): a sweep that passes has no point whose values cannot be set.
pub fn validate_axes(base: &Scenario, axes: &[Axis]) -> Result<()> {
    for axis in axes {
        if axis.values.is_empty() {
            return Err(Error::Invalid(vec![Violation {
                field: "vary".into(),
                value: echo(&axis.path),
                rule: "an axis needs at least one value".into(),
            }]));
        }
        if let Values::List(v) = &axis.values {
            if v.len() > MAX_LIST_VALUES {
                return Err(Error::Invalid(vec![Violation {
                    field: echo(&axis.path),
                    value: format!("{} listed values", v.len()),
                    rule: format!(
                        "an axis may list at most {MAX_LIST_VALUES} values (use a range axis)"
                    ),
                }]));
            }
            // As `Axis::parse` refuses them: a NaN or infinite value makes only invalid rows.
            if let Some(bad) = v.iter().find(|x| !x.is_finite()) {
                return Err(Error::Invalid(vec![Violation::number(
                    echo(&axis.path),
                    *bad,
                    "axis values must be finite",
                )]));
            }
        }
        check_values(base, axis)?;
    }
    checked_point_count(axes)?;
    Ok(())
}

/// Checks that the axis' field accepts every value of the axis
/// ([`Scenario::set_number`]; the first value it refuses is the error).
///
/// The real-valued fields accept every finite number, and only the count and choice
/// fields refuse some (a fraction, a negative count); those are the fields that refuse
/// 0.5. A range on a field that takes 0.5 and both of the range's ends therefore has
/// every value accepted (its values are finite, checked when it was made) and is not
/// walked: a range of 10¹² values is checked at once. Every other axis is checked value
/// by value (a list holds at most [`MAX_LIST_VALUES`]; a range over a count field stops
/// at its first fraction, and one of integers is walked at well under the time its
/// points take to plan).
fn check_values(base: &Scenario, axis: &Axis) -> Result<()> {
    let mut s = base.clone();
    let n = axis.values.len();
    if let Values::Range { .. } = axis.values {
        let real = [0.5, axis.values.get(0), axis.values.get(n - 1)]
            .iter()
            .all(|&v| s.set_number(&axis.path, v).is_ok());
        if real {
            return Ok(());
        }
    }
    for i in 0..n {
        s.set_number(&axis.path, axis.values.get(i))?;
    }
    Ok(())
}

/// Number of points of a sweep: the grid's times N with a Monte Carlo (saturating).
pub fn total_points(axes: &[Axis], mc: Option<&MonteCarlo>) -> usize {
    point_count(axes).saturating_mul(mc.map_or(1, |m| m.samples))
}

/// The grid point and sample of point `index`: the samples vary fastest, so point
/// `index` is sample `index % N` of grid point `index / N` (without a Monte Carlo, the
/// grid point `index` and no sample).
pub fn point_of(mc: Option<&MonteCarlo>, index: usize) -> (usize, Option<usize>) {
    match mc {
        Some(m) => (index / m.samples, Some(index % m.samples)),
        None => (index, None),
    }
}

/// Checks the axes ([`validate_axes`]), the Monte Carlo ([`MonteCarlo::validate`]: no
/// key both sampled and varied) and that the sweep has at most [`MAX_POINTS`] points;
/// returns that number.
pub fn validate_sweep(base: &Scenario, axes: &[Axis], mc: Option<&MonteCarlo>) -> Result<usize> {
    validate_axes(base, axes)?;
    let grid = checked_point_count(axes)?;
    let Some(mc) = mc else {
        return Ok(grid);
    };
    let varied: Vec<&str> = axes.iter().map(|a| a.path.as_str()).collect();
    mc.validate(base, &varied)?;
    grid.checked_mul(mc.samples)
        .filter(|&n| n <= MAX_POINTS)
        .ok_or_else(|| {
            Error::Invalid(vec![Violation {
                field: "samples".into(),
                value: mc.samples.to_string(),
                rule: format!(
                    "{grid} grid points × {} samples is more than the {MAX_POINTS} points a sweep may have",
                    mc.samples
                ),
            }])
        })
}
