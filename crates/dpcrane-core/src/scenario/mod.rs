//! The scenario: crane, task, limits, search and controller settings, in SI units.
//!
//! Read from TOML or JSON (unknown keys are rejected by name), overridden by dotted paths
//! ([`Scenario::set`]), and checked by one validation pass ([`Scenario::validate`]) that
//! every entry point runs and that lists every broken rule, not only the first.
//!
//! [`Scenario::paper`] holds the numbers of the paper's Section IV and is the default
//! everywhere: a file gives only what differs from it, or from the file its `base` names
//! ([`io`] holds the merge rules).
//!
//! The module is split by concern: [`Crane`], [`Task`] and the other sections (their
//! serde rules and defaults), the field table [`FIELDS`], the overrides by dotted path
//! ([`Scenario::set`]), validation ([`Scenario::violations`]), the texts ([`io`]) and
//! the commented template ([`template`]); every item is at `scenario::` as before.

use serde::{Deserialize, Serialize};

pub use crate::obstacle::Obstacle;
use crate::obstacle::{obstacle_spans, Corridor, ObstacleSpan};
pub use crate::text::{echo, echo_within, MAX_ECHO_CHARS, MAX_MESSAGE_CHARS};

mod fields;
pub mod io;
mod sections;
mod setters;
pub mod template;
mod validate;

pub use fields::{Field, FieldKind, Rule, FIELDS, MIN_TRANSPORT_TIME};
pub use io::{BaseReader, TextFormat, BASE_KEY, MAX_BASE_DEPTH};
use sections::{paper_crane, paper_limits, paper_task};
pub use sections::{
    Control, Crane, CraneModel, HoistMode, Limits, Method, OptimalOptions, Planner, Plant,
    RobustOptions, Search, SearchAlgorithm, Task, MAX_ROBUST_GRID, MAX_ROBUST_MODELS,
    MIN_JERK_HOIST_ORDER, MIN_SINGLE_HOIST_JERK_ORDER, MIN_SINGLE_HOIST_ORDER,
    SINGLE_UNUSED_FIELDS,
};
pub use template::{OptionalField, OPTIONAL_FIELDS};

/// Largest scenario text (TOML or JSON) accepted, bytes: a scenario is a few KiB, so a
/// larger input is a mistake (`--scenario /dev/zero`) and is refused before parsing.
pub const MAX_SCENARIO_BYTES: usize = 1 << 20;

/// Most points of `search.grid_points`: a plan holds about [`GRID_POINT_BYTES`] bytes a
/// grid point (10^6 points: about 180 MB; a sweep holds one plan per job).
pub const MAX_GRID_POINTS: usize = 1_000_000;

/// Fewest `search.grid_points` accepted. Coarser grids hardly sample the x2 polynomial's
/// peaks (a grid of 3 points sees the trolley acceleration only at 0, ½ and 1, where it
/// vanishes), so the peaks a check refines need not be the highest. With the polish of
/// [`crate::search::dense_check`], 149 random plans (paper-like cranes, tasks and
/// limits) on 11, 51 and 101 points each had the T* of 4001 points to a relative 1e-4,
/// and none exceeded usage 1 + 1e-9 on a 32001-point reference check; 101 leaves a
/// factor 10 over the coarsest of those.
pub const MIN_GRID_POINTS: usize = 101;

/// Most B-spline coefficients (`planner.optimal.coefficients`) accepted. On the paper's
/// scenario T* falls with the coefficients up to 250 (5.5405 s at 40, 5.3897 s at 200,
/// 5.3821 s at 250); at 300 and 400 clarabel stops with `InsufficientProgress` on the LPs
/// near T*, also with iterative refinement, and the plan fails with
/// [`Error::Solver`](crate::Error::Solver): the rows grow like n⁶ (X⁽⁶⁾ of the trolley
/// acceleration) and the interior-point method no longer converges. 200 keeps a margin.
pub const MAX_COEFFICIENTS: usize = 200;

/// Memory of a plan per point of `search.grid_points`, bytes (measured: 10^7 points took
/// about 1.8 GB for one plan).
pub const GRID_POINT_BYTES: usize = 180;

/// A complete planning (and simulation) scenario.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scenario {
    /// Crane parameters.
    #[serde(default = "paper_crane")]
    pub crane: Crane,
    /// Transport task (start, target, depth, paper-form obstacle).
    #[serde(default = "paper_task")]
    pub task: Task,
    /// Motion limits.
    #[serde(default = "paper_limits")]
    pub limits: Limits,
    /// Time search.
    #[serde(default)]
    pub search: Search,
    /// Planner choice.
    #[serde(default)]
    pub planner: Planner,
    /// Controller gains for simulation.
    #[serde(default)]
    pub control: Control,
    /// The true crane of simulations (defaults: the planning crane, no damping, no
    /// disturbance).
    #[serde(default)]
    pub plant: Plant,
    /// General obstacles (boxes); empty for the paper form.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub obstacles: Vec<Obstacle>,
}

impl Default for Scenario {
    fn default() -> Self {
        Self::paper()
    }
}

impl Scenario {
    /// The paper's Section IV scenario (Zhang et al. 2021).
    pub fn paper() -> Self {
        Self {
            crane: paper_crane(),
            task: paper_task(),
            limits: paper_limits(),
            search: Search::default(),
            planner: Planner::default(),
            control: Control::default(),
            plant: Plant::default(),
            obstacles: Vec::new(),
        }
    }

    /// What the obstacle spans and rules read of the task.
    pub fn corridor(&self) -> Corridor {
        let t = &self.task;
        Corridor {
            start: t.start,
            target: t.target,
            depth: t.depth,
            margin: t.payload_half_height + t.clearance,
            clearance: t.clearance,
        }
    }

    /// The same scenario on the ideal plant (`[plant]` at its defaults: the planner's
    /// model without damping, loads, initial swing or parameter errors).
    pub(crate) fn with_ideal_plant(&self) -> Self {
        self.with_plant(Plant::default())
    }

    /// The same scenario with the true crane `plant` (`[plant]`): the robust planner's
    /// nonlinear verification simulates its plan on each model of the verification grid
    /// this way.
    pub fn with_plant(&self, plant: Plant) -> Self {
        Self {
            plant,
            ..self.clone()
        }
    }

    /// The obstacles in the direction of travel, with required levels, merged where they
    /// touch ([`crate::obstacle::obstacle_spans`]); the paper form gives one zero-width
    /// span at `task.obstacle_position` with level `task.obstacle_top`.
    pub fn obstacle_spans(&self) -> Vec<ObstacleSpan> {
        let t = &self.task;
        let paper = t.obstacle_position.zip(t.obstacle_top);
        obstacle_spans(&self.corridor(), paper, &self.obstacles)
    }

    /// The scenario as TOML text (optional fields that are unset are left out).
    pub fn to_toml_string(&self) -> String {
        toml::to_string(self).expect("a scenario always serializes to TOML")
    }

    /// The scenario as pretty JSON (unset optional fields are `null`).
    pub fn to_json_string(&self) -> String {
        serde_json::to_string_pretty(self).expect("a scenario always serializes to JSON")
    }
}

#[cfg(test)]
mod tests;
