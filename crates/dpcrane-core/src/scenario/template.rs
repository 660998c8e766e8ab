//! The scenario template that `dpcrane scenario` prints: the scenario as TOML, and below
//! each section its optional fields that are unset, commented out, with unit, a typical
//! value and what setting them does.

use super::{Scenario, FIELDS};

/// An optional field as the template shows it when unset.
#[derive(Debug, Clone, Copy)]
pub struct OptionalField {
    /// Dotted path (a row of [`FIELDS`] of kind [`super::FieldKind::OptionalNumber`]).
    pub path: &'static str,
    /// Unit as written after the value.
    pub unit: &'static str,
    /// A typical value (the template's example, not a default).
    pub typical: f64,
    /// What the field does when set.
    pub what: &'static str,
}

/// Every optional number field of a scenario, in the order of [`FIELDS`] (a test checks
/// that the two lists agree).
pub const OPTIONAL_FIELDS: &[OptionalField] = &[
    OptionalField {
        path: "limits.hoist_velocity",
        unit: "m/s",
        typical: 1.0,
        what: "bound on the rope speed |dl1/dt|; unset, the optimal hoist is not limited",
    },
    OptionalField {
        path: "limits.hoist_acceleration",
        unit: "m/s^2",
        typical: 1.0,
        what: "bound on the rope acceleration |d2l1/dt2|",
    },
    OptionalField {
        path: "limits.min_rope_length",
        unit: "m",
        typical: 0.2,
        what: "lower bound on the rope length l1 (below obstacle top - sling over a wall)",
    },
    OptionalField {
        path: "limits.trolley_jerk",
        unit: "m/s^3",
        typical: 5.0,
        what: "bound on the trolley jerk |d3x/dt3| (the polynomial method needs planner.hoist_order >= 15 with it)",
    },
    OptionalField {
        path: "limits.hoist_jerk",
        unit: "m/s^3",
        typical: 5.0,
        what: "bound on the rope jerk |d3l1/dt3|",
    },
    OptionalField {
        path: "control.max_trolley_force",
        unit: "N",
        typical: 100.0,
        what: "actuator saturation |fx| of the simulated trolley drive",
    },
    OptionalField {
        path: "control.max_hoist_force",
        unit: "N",
        typical: 200.0,
        what: "actuator saturation |fl| of the simulated hoist",
    },
    OptionalField {
        path: "task.obstacle_position",
        unit: "m",
        typical: 0.6,
        what: "the paper-form wall: its position, with obstacle_top",
    },
    OptionalField {
        path: "task.obstacle_top",
        unit: "m",
        typical: 0.8,
        what: "the paper-form wall: depth of its top below the rail, with obstacle_position",
    },
    OptionalField {
        path: "planner.duration",
        unit: "s",
        typical: 10.0,
        what: "plan this transport time instead of the shortest",
    },
    OptionalField {
        path: "plant.trolley_mass",
        unit: "kg",
        typical: 20.0,
        what: "the simulated crane's trolley mass; unset, crane.trolley_mass",
    },
    OptionalField {
        path: "plant.hook_mass",
        unit: "kg",
        typical: 5.0,
        what: "the simulated crane's hook mass; unset, crane.hook_mass",
    },
    OptionalField {
        path: "plant.payload_mass",
        unit: "kg",
        typical: 1.0,
        what: "the simulated crane's payload mass; unset, crane.payload_mass",
    },
    OptionalField {
        path: "plant.sling_length",
        unit: "m",
        typical: 0.4,
        what: "the simulated crane's sling length; unset, crane.sling_length",
    },
    OptionalField {
        path: "plant.gravity",
        unit: "m/s^2",
        typical: 9.8,
        what: "the simulated crane's gravity; unset, crane.gravity",
    },
];

/// The section of a dotted path (`limits` of `limits.hoist_velocity`).
fn section(path: &str) -> &str {
    path.rsplit_once('.').map_or("", |(s, _)| s)
}

impl Scenario {
    /// The scenario as TOML (as [`Scenario::to_toml_string`]), with the unset optional
    /// fields of each section ([`OPTIONAL_FIELDS`]) as comments at the section's end:
    /// `# hoist_velocity = 1.0  # m/s: bound on …`. It parses back to the same scenario.
    pub fn to_toml_template(&self) -> String {
        let unset: Vec<&OptionalField> = OPTIONAL_FIELDS
            .iter()
            .filter(|o| {
                FIELDS
                    .iter()
                    .find(|f| f.path == o.path)
                    .is_some_and(|f| f.number(self).is_none())
            })
            .collect();
        // The comments go after the section's last field, before its blank line.
        let comments = |sec: &str, out: &mut String| {
            let blank = out.ends_with("\n\n");
            if blank {
                out.pop();
            }
            for o in unset.iter().filter(|o| section(o.path) == sec) {
                let name = &o.path[sec.len() + 1..];
                out.push_str(&format!(
                    "# {name} = {:?}  # {}: {}\n",
                    o.typical, o.unit, o.what
                ));
            }
            if blank {
                out.push('\n');
            }
        };
        let mut out = String::new();
        let mut current: Option<String> = None;
        for line in self.to_toml_string().lines() {
            let header = line
                .strip_prefix('[')
                .and_then(|l| l.strip_suffix(']'))
                .filter(|h| !h.starts_with('['));
            if line.starts_with('[') {
                if let Some(sec) = current.take() {
                    comments(&sec, &mut out);
                }
                if let Some(h) = header {
                    current = Some(h.to_string());
                }
            }
            out.push_str(line);
            out.push('\n');
        }
        if let Some(sec) = current {
            comments(&sec, &mut out);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::FieldKind;

    #[test]
    fn every_optional_number_field_is_in_the_template_list_in_order() {
        let optional: Vec<&str> = FIELDS
            .iter()
            .filter(|f| f.kind() == FieldKind::OptionalNumber)
            .map(|f| f.path)
            .collect();
        let listed: Vec<&str> = OPTIONAL_FIELDS.iter().map(|o| o.path).collect();
        assert_eq!(optional, listed);
    }

    #[test]
    fn the_template_parses_back_and_lists_each_unset_optional_field_once() {
        for s in [Scenario::paper(), {
            let mut s = Scenario::paper();
            s.limits.hoist_velocity = Some(0.7);
            s.task.obstacle_position = None;
            s.task.obstacle_top = None;
            s
        }] {
            let t = s.to_toml_template();
            assert_eq!(Scenario::from_toml_str(&t).unwrap(), s, "{t}");
            for o in OPTIONAL_FIELDS {
                let name = o.path.rsplit_once('.').unwrap().1;
                let commented = t.matches(&format!("\n# {name} = ")).count();
                let set = FIELDS
                    .iter()
                    .find(|f| f.path == o.path)
                    .unwrap()
                    .number(&s)
                    .is_some();
                assert_eq!(commented, usize::from(!set), "{} in\n{t}", o.path);
            }
            // The commented value of an unset field, uncommented, is a valid scenario.
            let on = t.replace("# hoist_jerk = 5.0  #", "hoist_jerk = 5.0  #");
            let back = Scenario::from_toml_str(&on).unwrap();
            assert_eq!(back.limits.hoist_jerk, Some(5.0));
        }
    }
}
