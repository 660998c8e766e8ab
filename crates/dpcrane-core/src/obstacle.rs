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

use crate::error::{format_rounded, format_value, Violation};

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
    /// `task.clearance`: how far the rope and hook keep from every box, m.
    pub clearance: f64,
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
        // At rest at the start and the target the rope hangs straight down to the
        // payload: a box closer to it than `task.clearance` breaks the rope clearance
        // before anything moves (no plan keeps it).
        for (end, x) in [("task.start", c.start), ("task.target", c.target)] {
            let d = segment_box_distance(o, [x, 0.0], [x, c.depth]);
            if c.depth.is_finite() && d < c.clearance {
                let (name, value) = if (x - o.left).abs() <= (x - o.right).abs() {
                    ("left", o.left)
                } else {
                    ("right", o.right)
                };
                v.push(Violation::number(
                    f(name),
                    value,
                    format!(
                        "the rope at rest at {end} = {} (hanging to task.depth = {}) is {} m from this box: must be at least task.clearance = {}",
                        format_value(x),
                        format_value(c.depth),
                        format_rounded(d, 6),
                        format_value(c.clearance)
                    ),
                ));
            }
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

/// Signed distance from the point `p` = (x, depth) to the box `[left, right]` from `top`
/// down (depth grows downward; a box is everything at or below its top between its
/// edges, down to the floor): the Euclidean distance to the box outside it, minus the
/// distance to the nearest of its sides and top inside it (0 on its boundary). A
/// zero-width box (`left == right`, the paper form) is a wall.
pub fn point_box_distance(o: &Obstacle, p: [f64; 2]) -> f64 {
    let dx = (o.left - p[0]).max(p[0] - o.right);
    let dy = o.top - p[1];
    let (ox, oy) = (dx.max(0.0), dy.max(0.0));
    (ox * ox + oy * oy).sqrt() + dx.max(dy).min(0.0)
}

/// The smallest [`point_box_distance`] over the segment from `a` to `b`, exactly.
///
/// Inside or on the box the signed distance is g(p) = max(left − x, x − right, top − y)
/// (and g is below it everywhere else), so where the segment meets the box the minimum is
/// the minimum of the piecewise linear, convex g along it: at an end or where two of its
/// three terms are equal. Otherwise the segment and the box are disjoint convex sets and
/// their distance is reached at an end of the segment (its distance to the box) or at one
/// of the box's two top corners (its distance to the segment); a segment that meets a side
/// or the top only where g rounds to just above 0 is at distance 0.
pub fn segment_box_distance(o: &Obstacle, a: [f64; 2], b: [f64; 2]) -> f64 {
    let d = [b[0] - a[0], b[1] - a[1]];
    // The three terms of g along p(s) = a + s d: value at s = 0 and slope.
    let terms = [
        (o.left - a[0], -d[0]),
        (a[0] - o.right, d[0]),
        (o.top - a[1], -d[1]),
    ];
    let g = |s: f64| {
        terms
            .iter()
            .map(|&(c, k)| c + k * s)
            .fold(f64::NEG_INFINITY, f64::max)
    };
    let mut inside = g(0.0).min(g(1.0));
    for i in 0..3 {
        for j in i + 1..3 {
            let (ci, ki) = terms[i];
            let (cj, kj) = terms[j];
            if ki != kj {
                let s = (cj - ci) / (ki - kj);
                if s > 0.0 && s < 1.0 {
                    inside = inside.min(g(s));
                }
            }
        }
    }
    if inside <= 0.0 {
        return inside;
    }
    let corner = |cx: f64| {
        let (px, py) = (cx - a[0], o.top - a[1]);
        let dd = d[0] * d[0] + d[1] * d[1];
        let s = if dd > 0.0 {
            ((px * d[0] + py * d[1]) / dd).clamp(0.0, 1.0)
        } else {
            0.0
        };
        let (ex, ey) = (px - s * d[0], py - s * d[1]);
        (ex * ex + ey * ey).sqrt()
    };
    // A segment that meets a side or the top is at distance 0 (rounding can leave g a
    // few ulps above 0 there, e.g. through a zero-width wall).
    let crosses = |u0: f64, u1: f64, e: f64| (u0 - e) * (u1 - e) <= 0.0 && u0 != u1;
    let mut touch = false;
    for e in [o.left, o.right] {
        if crosses(a[0], b[0], e) {
            let y = a[1] + (e - a[0]) / d[0] * d[1];
            touch |= y >= o.top;
        }
    }
    if crosses(a[1], b[1], o.top) {
        let x = a[0] + (o.top - a[1]) / d[1] * d[0];
        touch |= x >= o.left && x <= o.right;
    }
    if touch {
        return 0.0;
    }
    point_box_distance(o, a)
        .min(point_box_distance(o, b))
        .min(corner(o.left))
        .min(corner(o.right))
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
            clearance: 0.0,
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

    /// The smallest signed distance over `n + 1` evenly spaced points of the segment.
    fn sampled(o: &Obstacle, a: [f64; 2], b: [f64; 2], n: usize) -> f64 {
        (0..=n)
            .map(|i| {
                let s = i as f64 / n as f64;
                point_box_distance(o, [a[0] + s * (b[0] - a[0]), a[1] + s * (b[1] - a[1])])
            })
            .fold(f64::INFINITY, f64::min)
    }

    #[test]
    fn point_and_segment_distances_in_closed_form() {
        let o = Obstacle {
            left: 1.0,
            right: 2.0,
            top: 1.5,
        };
        // Above the top, beside a side, off a corner, inside (nearest: the top).
        assert_eq!(point_box_distance(&o, [1.5, 1.0]), 0.5);
        assert_eq!(point_box_distance(&o, [0.75, 3.0]), 0.25);
        assert!((point_box_distance(&o, [2.3, 1.1]) - 0.5).abs() < 1e-15);
        assert_eq!(point_box_distance(&o, [1.2, 1.6]), 1.5 - 1.6);
        assert_eq!(point_box_distance(&o, [1.9, 2.5]), 1.9 - 2.0);
        // A vertical rope 0.25 m left of the box reaching below its top.
        assert_eq!(segment_box_distance(&o, [0.75, 0.0], [0.75, 2.0]), 0.25);
        // A rope from a trolley left of the box to a payload right of it, over the top:
        // nearest the right corner (2, 1.5), at the distance of that point to the line.
        let (a, b) = ([0.0, 0.0], [3.0, 1.5]);
        let want = (2.0_f64 * 1.5 - 1.5 * 3.0).abs() / (9.0_f64 + 2.25).sqrt();
        assert!((segment_box_distance(&o, a, b) - want).abs() < 1e-15);
        // Across the box: the deepest point is where the rope crosses the middle line.
        let d = segment_box_distance(&o, [1.5, 0.0], [1.5, 4.0]);
        assert_eq!(d, -0.5);
        // A zero-width wall (the paper form) crossed by a tilted segment below its top.
        let wall = Obstacle {
            left: 1.0,
            right: 1.0,
            top: 1.0,
        };
        assert!(segment_box_distance(&wall, [0.9, 2.0], [1.1, 2.2]).abs() < 1e-15);
        assert_eq!(segment_box_distance(&wall, [1.0, 0.2], [1.0, 0.2]), 0.8);
    }

    #[test]
    fn segment_distance_is_the_minimum_over_the_segment() {
        // Seeded random boxes and segments (ends inside, beside, above, far): the exact
        // value is at most every sample (the segment's minimum) and within the sampling
        // spacing of the smallest one (the distance is 1-Lipschitz).
        let mut r = crate::random::Stream::new(31, 5);
        let n = 4000;
        for _ in 0..2000 {
            let left = r.uniform_in(-1.0, 1.0);
            let width = if r.uniform() < 0.2 {
                0.0
            } else {
                r.uniform_in(0.0, 1.0)
            };
            let o = Obstacle {
                left,
                right: left + width,
                top: r.uniform_in(0.5, 2.0),
            };
            let mut pt = || [r.uniform_in(-2.0, 3.0), r.uniform_in(-0.5, 3.0)];
            let (a, b) = (pt(), pt());
            let exact = segment_box_distance(&o, a, b);
            let lo = sampled(&o, a, b, n);
            let len = ((b[0] - a[0]).powi(2) + (b[1] - a[1]).powi(2)).sqrt();
            assert!(exact <= lo + 1e-12, "{o:?} {a:?} {b:?}: {exact} > {lo}");
            assert!(
                exact >= lo - len / n as f64 - 1e-12,
                "{o:?} {a:?} {b:?}: {exact} < {lo}"
            );
            // The ends are points of the segment; a point is a segment of length 0.
            let ends = point_box_distance(&o, a).min(point_box_distance(&o, b));
            assert!(exact <= ends + 1e-12, "{o:?} {a:?} {b:?}: {exact} > {ends}");
            assert_eq!(segment_box_distance(&o, a, a), point_box_distance(&o, a));
        }
    }
}
