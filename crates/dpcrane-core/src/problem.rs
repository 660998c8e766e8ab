//! The planning problem: a scenario read once ([`Problem`]) and the options a planner
//! is asked to plan with ([`PlanOptions`]).
//!
//! A [`Problem`] holds what every planner reads: the limits (through the quantity
//! table, [`LimitSet`]), the maps' constants, the dense grid's spec, the obstacle spans,
//! the travel, the polynomial hoist profile's order and the crane's parameters. Planners
//! take a `&Problem` and explicit [`PlanOptions`] and call each other with edited
//! options (the co-optimizer's fixed-hoist start: `hoist = Fixed`; the ladder of a fixed
//! duration: `duration = Some(g)`), never with an edited copy of the scenario. What
//! changes the problem itself (a limit dropped or tightened) derives a new one by a
//! method ([`Problem::without_limit`], [`Problem::with_limits`]); a denser grid is
//! [`GridSpec::with_points`] of [`Problem::grid`].

use crate::constraints::{GridSpec, LimitSet, MapConstants};
use crate::dynamics::Params;
use crate::error::Result;
use crate::obstacle::ObstacleSpan;
use crate::quantity::Quantity;
use crate::scenario::{HoistMode, Limits, Method, OptimalOptions, RobustOptions, Scenario, Search};

/// What a planner is asked to do besides the problem: the scenario's `[planner]` and
/// `[search]` options as a plain struct, which planners edit when they call each other.
/// The grid size of the dense check is the problem's ([`Problem::grid`]), not
/// `search.grid_points` here.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct PlanOptions {
    /// `planner.method`.
    pub method: Method,
    /// `planner.duration`: plan at this T instead of the shortest.
    pub duration: Option<f64>,
    /// `[search]`: the bracket of T and its tolerance.
    pub search: Search,
    /// `[planner.optimal]`: the optimal planner's options (hoist mode, spline sizes…).
    pub optimal: OptimalOptions,
    /// `[planner.robust]`: the parameter ranges the plan must hold for (`None`: the
    /// crane's own values only).
    pub robust: Option<RobustOptions>,
}

impl PlanOptions {
    /// The options of a scenario.
    pub fn from_scenario(s: &Scenario) -> Self {
        Self {
            method: s.planner.method,
            duration: s.planner.duration,
            search: s.search.clone(),
            optimal: s.planner.optimal.clone(),
            robust: s.planner.robust.clone(),
        }
    }

    /// The same options with `planner.duration` = `duration`.
    pub fn with_duration(&self, duration: Option<f64>) -> Self {
        Self {
            duration,
            ..self.clone()
        }
    }

    /// The same options with the optimal planner's hoist mode `hoist`.
    pub fn with_hoist(&self, hoist: HoistMode) -> Self {
        let mut out = self.clone();
        out.optimal.hoist = hoist;
        out
    }

    /// The same options with `search.upper` = `upper`.
    pub fn with_upper(&self, upper: f64) -> Self {
        let mut out = self.clone();
        out.search.upper = upper;
        out
    }

    /// The same options with the planner `method`.
    pub fn with_method(&self, method: Method) -> Self {
        Self {
            method,
            ..self.clone()
        }
    }
}

/// A scenario read once: everything the planners need that does not depend on the
/// options they are called with (module docs).
#[derive(Debug, Clone)]
pub(crate) struct Problem<'a> {
    /// The scenario it was read from. Read only for what is not a planner's input: the
    /// validation of a planner other than the scenario's (`validate_as`) and the
    /// simulation of the co-optimizer's nonlinear verification (on the ideal plant).
    scenario: &'a Scenario,
    /// The `[limits]` section in scenario units (tightened by [`Problem::with_limits`]).
    pub limits_section: Limits,
    /// The limits in kernel units, through the quantity table.
    pub limits: LimitSet,
    /// The constants of the maps (21), (22), (11) of each crane model planned for;
    /// index 0 is the nominal crane's, the only one today. Robust planning (issue 29)
    /// will stack one entry per model and give each its own rows.
    pub models: Vec<MapConstants>,
    /// The dense check's grid: `search.grid_points` points, the nominal model's
    /// constants and the limits.
    pub grid: GridSpec,
    /// The obstacle spans (entry, exit, level), in the order of travel.
    pub spans: Vec<ObstacleSpan>,
    /// `task.start`, `task.target` (xi, xd) and `task.depth` (li), m.
    pub start: f64,
    pub target: f64,
    pub depth: f64,
    /// `planner.hoist_order`: the order of the polynomial planner's hoist pieces.
    pub hoist_order: usize,
    /// The crane's parameters (the plans' `params`).
    pub params: Params,
    /// The scenario's own options.
    pub options: PlanOptions,
}

impl<'a> Problem<'a> {
    /// Reads a scenario (not validated here: the planners validate first).
    pub fn new(s: &'a Scenario) -> Self {
        let grid = GridSpec::from_scenario(s);
        Self {
            scenario: s,
            limits_section: s.limits.clone(),
            limits: grid.limits,
            models: vec![grid.consts],
            grid,
            spans: s.obstacle_spans(),
            start: s.task.start,
            target: s.task.target,
            depth: s.task.depth,
            hoist_order: s.planner.hoist_order,
            params: Params::from(&s.crane),
            options: PlanOptions::from_scenario(s),
        }
    }

    /// The nominal crane's map constants (`models[0]`).
    pub fn consts(&self) -> MapConstants {
        self.models[0]
    }

    /// The same problem with the `[limits]` section `limits` (the co-optimizer's
    /// tightened swing limits).
    pub fn with_limits(&self, limits: Limits) -> Self {
        let set = LimitSet::from_limits(&limits);
        Self {
            limits_section: limits,
            limits: set,
            grid: GridSpec {
                limits: set,
                ..self.grid
            },
            ..self.clone()
        }
    }

    /// The same problem without the limit of `q` (the trolley jerk, which the LP does
    /// not see: the plan without it is slowed down to it afterwards).
    pub fn without_limit(&self, q: Quantity) -> Self {
        let mut limits = self.limits_section.clone();
        if let Some(field) = limits.optional_mut(q) {
            *field = None;
        }
        self.with_limits(limits)
    }

    /// Whether a limit is set for `q`.
    pub fn limits_quantity(&self, q: Quantity) -> bool {
        self.limits.get(q).is_some()
    }

    /// |xd − xi|, m.
    pub fn distance(&self) -> f64 {
        (self.target - self.start).abs()
    }

    /// Validates the scenario as if its `planner.method` were `method` (the
    /// co-optimizer's polynomial start is refused where the polynomial planner would
    /// refuse the scenario).
    pub fn validate_as(&self, method: Method) -> Result<()> {
        self.scenario.validate_as(method)
    }

    /// The scenario with the ideal plant (no damping, loads, initial swing or
    /// parameter errors), for a simulation of a plan on the planner's own model.
    pub fn ideal_plant(&self) -> Scenario {
        self.scenario.with_ideal_plant()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A derived problem changes its limits everywhere they are held (the `LimitSet`,
    /// the dense grid's spec, the section) and nothing else; the options of a scenario are
    /// its own, and their `with_*` edit one field.
    #[test]
    fn derived_problems_and_options_change_what_they_name() {
        let mut s = Scenario::paper();
        s.limits.trolley_jerk = Some(30.0);
        let p = Problem::new(&s);
        assert_eq!(p.limits, LimitSet::from_scenario(&s));
        assert_eq!(p.grid, GridSpec::from_scenario(&s));
        assert_eq!(p.models, [p.grid.consts]);
        let q = Quantity::TrolleyJerk;
        let w = p.without_limit(q);
        assert!(p.limits_quantity(q) && !w.limits_quantity(q));
        assert_eq!(w.grid.limits, w.limits);
        assert_eq!(w.limits_section.trolley_jerk, None);
        for other in Quantity::ALL.into_iter().filter(|&o| o != q) {
            assert_eq!(w.limits.get(other), p.limits.get(other), "{other}");
        }
        // A required limit has no `None`: it stays.
        let v = p.without_limit(Quantity::TrolleyVelocity);
        assert_eq!(v.limits, p.limits);
        let mut tight = s.limits.clone();
        tight.payload_swing_deg *= 0.5;
        let t = p.with_limits(tight);
        let rad = Quantity::PayloadSwing
            .spec()
            .to_kernel_units(s.limits.payload_swing_deg * 0.5);
        assert_eq!(t.limits.get(Quantity::PayloadSwing), Some(rad));
        assert_eq!(t.grid.limits, t.limits);
        assert_eq!(
            (t.grid.grid_points, t.grid.consts),
            (p.grid.grid_points, p.grid.consts)
        );
        assert_eq!(p.grid.with_points(7).grid_points, 7);

        let o = PlanOptions::from_scenario(&s);
        assert_eq!(o, p.options);
        assert_eq!(o.with_duration(Some(9.0)).duration, Some(9.0));
        assert_eq!(
            o.with_hoist(HoistMode::Fixed).optimal.hoist,
            HoistMode::Fixed
        );
        assert_eq!(o.with_method(Method::Optimal).method, Method::Optimal);
        assert_eq!(o.with_upper(77.0).search.upper, 77.0);
        assert_eq!(o.with_upper(77.0).search.lower, o.search.lower);
        assert_eq!(o.robust, None);
        let mut r = s.clone();
        r.set("planner.robust.payload_mass", "0.5,5").unwrap();
        let o = PlanOptions::from_scenario(&r);
        assert_eq!(o.robust.as_ref().unwrap().payload_mass, Some([0.5, 5.0]));
        assert_eq!(o.robust, r.planner.robust);
    }

    /// The co-optimizer's polynomial start is validated as the polynomial planner would
    /// validate the scenario: a trolley jerk limit needs a hoist of order 15 there, which
    /// the optimal planner does not (its hoist order is its own).
    #[test]
    fn validate_as_checks_the_rules_of_the_planner_named() {
        let mut s = Scenario::paper();
        s.planner.method = Method::Optimal;
        s.limits.trolley_jerk = Some(30.0);
        s.planner.hoist_order = 7;
        s.validate().unwrap();
        let p = Problem::new(&s);
        p.validate_as(Method::Optimal).unwrap();
        let e = p.validate_as(Method::Polynomial).unwrap_err().to_string();
        assert!(e.contains("planner.hoist_order"), "{e}");
    }
}
