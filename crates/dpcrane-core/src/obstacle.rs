//! Obstacles: the `[[obstacles]]` boxes of a scenario, their validation rules, and the
//! spans the hoist profile is planned through (eq (44) generalized: [`crate::hoist`]).
//!
//! A leaf below both [`crate::scenario`] (which holds the boxes and runs the rules) and
//! [`crate::hoist`] (which receives the spans): it takes plain numbers ([`Corridor`]),
//! not the scenario.
//!
//! General obstacles (boxes `[left, right]` with a top depth) need the payload centre at or
//! above `top − payload_half_height − clearance` while x2 is over the box. The levels are
//! made unimodal — rise in steps up to the tallest requirement, then lower in steps — so
//! the payload is never lowered between two obstacles only to be raised again; boxes that
//! touch or overlap are merged. Each step happens in the gap between two boxes.

use serde::{Deserialize, Serialize};

use crate::error::{format_value, Violation};

/// A box-shaped obstacle on the floor (general form, `[[obstacles]]`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Obstacle {
    /// Left edge of the obstacle, m.
    pub left: f64,
    /// Right edge of the obstacle, m (≥ left).
    pub right: f64,
    /// Depth of the obstacle top below the rail, m.
    pub top: f64,
}

/// A numeric field of an [`Obstacle`] (dotted path `obstacles.<i>.<name>`).
#[derive(Clone, Copy)]
pub struct ObstacleField {
    /// The field's name.
    pub name: &'static str,
    /// Its value.
    pub get: fn(&Obstacle) -> f64,
    /// Its place, for the setters.
    pub place: fn(&mut Obstacle) -> &mut f64,
}

/// The fields of an [`Obstacle`], in declaration order (the scenario's setters and field
/// listing, and the rules below, all read this list).
pub const OBSTACLE_FIELDS: [ObstacleField; 3] = [
    ObstacleField {
        name: "left",
        get: |o| o.left,
        place: |o| &mut o.left,
    },
    ObstacleField {
        name: "right",
        get: |o| o.right,
        place: |o| &mut o.right,
    },
    ObstacleField {
        name: "top",
        get: |o| o.top,
        place: |o| &mut o.top,
    },
];

/// What the spans and the rules need of the task besides the boxes.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Corridor {
    /// `task.start`, m.
    pub start: f64,
    /// `task.target`, m.
    pub target: f64,
    /// `task.depth`: the payload depth at rest, m.
    pub depth: f64,
    /// `task.payload_half_height + task.clearance`: how far above each top the payload
    /// centre must pass, m.
    pub margin: f64,
}

/// One obstacle as the planner sees it, in the direction of travel.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ObstacleSpan {
    /// Position where the payload must already be at `level` (first edge met), m.
    pub entry: f64,
    /// Position after which the payload may leave `level` (last edge met), m.
    pub exit: f64,
    /// Required payload-centre depth (at most), m.
    pub level: f64,
    /// Obstacle top depth, m (for clearance reports).
    pub top: f64,
}

/// The obstacles in the direction of travel, with required levels, merged where they
/// touch. The paper form `paper = Some((xb, lb))` gives one zero-width span at xb with
/// level lb (and the boxes are not read).
pub fn obstacle_spans(
    c: &Corridor,
    paper: Option<(f64, f64)>,
    boxes: &[Obstacle],
) -> Vec<ObstacleSpan> {
    if let Some((xb, lb)) = paper {
        return vec![ObstacleSpan {
            entry: xb,
            exit: xb,
            level: lb,
            top: lb,
        }];
    }
    let dir = if c.target >= c.start { 1.0 } else { -1.0 };
    let margin = c.margin;
    // Work in the travel coordinate u = dir * x so that entry < exit.
    let mut boxes: Vec<(f64, f64, f64, f64)> = boxes
        .iter()
        .map(|o| {
            let (a, b) = if dir > 0.0 {
                (o.left, o.right)
            } else {
                (-o.right, -o.left)
            };
            (a, b, (o.top - margin).min(c.depth), o.top)
        })
        .collect();
    boxes.sort_by(|p, q| p.0.total_cmp(&q.0));
    let mut merged: Vec<(f64, f64, f64, f64)> = Vec::new();
    for b in boxes {
        if let Some(last) = merged.last_mut() {
            if b.0 <= last.1 {
                last.1 = last.1.max(b.1);
                last.2 = last.2.min(b.2);
                last.3 = last.3.min(b.3);
                continue;
            }
        }
        merged.push(b);
    }
    // Unimodal levels: L_i = max(min_{j<=i} r_j, min_{j>=i} r_j) <= r_i.
    let n = merged.len();
    let mut prefix = vec![f64::INFINITY; n];
    let mut suffix = vec![f64::INFINITY; n];
    for i in 0..n {
        prefix[i] = if i == 0 {
            merged[i].2
        } else {
            prefix[i - 1].min(merged[i].2)
        };
    }
    for i in (0..n).rev() {
        suffix[i] = if i + 1 == n {
            merged[i].2
        } else {
            suffix[i + 1].min(merged[i].2)
        };
    }
    merged
        .iter()
        .enumerate()
        .map(|(i, b)| ObstacleSpan {
            entry: dir * b.0,
            exit: dir * b.1,
            level: prefix[i].max(suffix[i]),
            top: b.3,
        })
        .collect()
}

/// Appends the violations of the `[[obstacles]]` list (field paths `obstacles.<i>.…`),
/// given the crane's `sling_length` (0 for a single pendulum, whose rope length is the
/// depth) and the optional `limits.min_rope_length`.
pub fn obstacle_violations(
    c: &Corridor,
    sling_length: f64,
    min_rope_length: Option<f64>,
    boxes: &[Obstacle],
    v: &mut Vec<Violation>,
) {
    let l2 = sling_length;
    let (lo, hi) = (c.start.min(c.target), c.start.max(c.target));
    let margin = c.margin;
    for (i, o) in boxes.iter().enumerate() {
        let f = |name: &str| format!("obstacles.{i}.{name}");
        let mut ok = true;
        for field in OBSTACLE_FIELDS {
            let x = (field.get)(o);
            if !x.is_finite() {
                v.push(Violation::number(f(field.name), x, "must be finite"));
                ok = false;
            }
        }
        if !ok {
            continue;
        }
        if o.left > o.right {
            v.push(Violation::number(
                f("left"),
                o.left,
                format!("must be <= obstacles.{i}.right = {}", format_value(o.right)),
            ));
        }
        if !(o.left > lo && o.right < hi) {
            v.push(Violation::number(
                f("left"),
                o.left,
                format!("obstacle [{}, {}] must lie strictly between task.start = {} and task.target = {}", format_value(o.left), format_value(o.right), format_value(c.start), format_value(c.target)),
            ));
        }
        let level = o.top - margin;
        if l2.is_finite() && level <= l2 {
            v.push(Violation::number(
                f("top"),
                o.top,
                // A sling length of 0 is a single pendulum's (a double pendulum's is > 0).
                if l2 == 0.0 {
                    format!(
                        "obstacle too tall for the rope: the payload centre would have to rise to top − payload_half_height − clearance = {}, but the rope length (that depth) must stay > 0", format_value(level)
                    )
                } else {
                    format!(
                        "obstacle too tall for the rope: the payload centre would have to rise to top − payload_half_height − clearance = {}, but the rope length (that minus crane.sling_length = {}) must stay > 0", format_value(level), format_value(l2)
                    )
                },
            ));
        } else if let Some(minr) = min_rope_length {
            // Over a box the payload centre is at most at `level`, so l1 ≥ level − l2,
            // equal only without any swing: at equality the limit could only be met
            // exactly, which no planner can certify (issue 26 item 5). A box below the
            // depth needs no rise (the rope at rest is checked on task.depth).
            let over = level.min(c.depth) - l2;
            let short = if level < c.depth {
                over <= minr
            } else {
                over < minr
            };
            if l2.is_finite() && minr.is_finite() && short {
                v.push(Violation::number(
                    f("top"),
                    o.top,
                    format!("obstacle too tall for the rope: rope length over it {} must be > limits.min_rope_length = {} (equal only without swing)", format_value(level - l2), format_value(minr)),
                ));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn levels_are_unimodal_and_merged() {
        let boxes = [
            (0.2, 0.3, 1.5),
            (0.5, 0.6, 1.0),
            (0.6, 0.7, 1.2),
            (0.9, 1.0, 2.0),
            (1.1, 1.2, 1.8),
        ]
        .map(|(left, right, top)| Obstacle { left, right, top });
        let c = Corridor {
            start: 0.0,
            target: 1.5,
            depth: 2.6,
            margin: 0.0,
        };
        let sp = obstacle_spans(&c, None, &boxes);
        assert_eq!(sp.len(), 4);
        let levels: Vec<f64> = sp.iter().map(|x| x.level).collect();
        assert_eq!(levels, vec![1.5, 1.0, 1.8, 1.8]);
        // Travelling the other way meets the same boxes in reverse order.
        let back = obstacle_spans(
            &Corridor {
                start: 1.5,
                target: 0.0,
                ..c
            },
            None,
            &boxes,
        );
        let levels: Vec<f64> = back.iter().map(|x| x.level).collect();
        assert_eq!(levels, vec![1.8, 1.8, 1.0, 1.5]);
        assert_eq!((back[0].entry, back[0].exit), (1.2, 1.1));
    }
}
