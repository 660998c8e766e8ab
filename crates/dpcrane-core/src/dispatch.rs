//! Which planner plans a problem: the method it names (`planner.method`) and, with
//! `[planner.robust]`, robust planning (issue 29). Its own module so that `plan.rs` (the
//! polynomial planner and the plan value) and `optimal/` (which returns plans) do not
//! import each other.

use crate::error::Result;
use crate::error::{format_rounded, format_value, Error};
use crate::plan::Plan;
use crate::problem::{PlanOptions, Problem};
use crate::rope::rope_clearance;
use crate::scenario::{Method, Scenario};

/// Plans a scenario with the method it names (`planner.method`), validated first: the
/// body of [`crate::plan`].
pub(crate) fn plan_scenario(s: &Scenario) -> Result<Plan> {
    keep_rope_clear(s, plan_payload_only(s)?)
}

/// The plan of the method before the rope clearance step: the body of
/// [`crate::plan_payload_clearance_only`].
pub(crate) fn plan_payload_only(s: &Scenario) -> Result<Plan> {
    s.validate()?;
    let p = Problem::new(s);
    plan_on(&p, &p.options)
}

/// Rounds of [`keep_rope_clear`] that widen a box before the plan is refused.
pub const ROPE_ROUNDS: usize = 8;

/// The rope and hook clearance of a plan (issue 31 item 5): the plan is checked densely
/// ([`rope_clearance`]) against the scenario's boxes, and a plan whose rope or hook comes
/// closer to a box than `task.clearance` (0 for the paper form, whose wall the payload
/// passes at its top) is planned again with that box widened (for
/// the planner only) on the side where the payload is at that moment — by twice the
/// deficit plus 5 mm times the round — so that the payload keeps its level farther past
/// the edge before it is lowered. A plan that still breaks the rope clearance after
/// [`ROPE_ROUNDS`] rounds, whose widened box would reach the start or the target, or of
/// the paper form (a wall, not widened), is refused with an [`Error::Solver`] naming the
/// rope clearance. A plan that keeps it is returned unchanged.
fn keep_rope_clear(s: &Scenario, mut plan: Plan) -> Result<Plan> {
    // The margin the planner keeps (`Problem::clearance_margin`): `task.clearance` with
    // boxes, 0 for the paper form's wall.
    let need = if s.obstacles.is_empty() {
        0.0
    } else {
        s.task.clearance
    };
    let mut widened = s.clone();
    for round in 0..=ROPE_ROUNDS {
        let Some(c) = rope_clearance(&plan, s) else {
            return Ok(plan);
        };
        let (value, tau, k, what) = if c.rope <= c.hook {
            (c.rope, c.rope_tau, c.rope_box, "rope")
        } else {
            (c.hook, c.hook_tau, c.hook_box, "hook")
        };
        if value >= need - ROPE_TOLERANCE {
            return Ok(plan);
        }
        let refuse = |why: &str| {
            Error::Solver(format!(
                "the plan's {what} comes within {} m of obstacle {} at t/T = {} (task.clearance = {} m){why}: the plan breaks the rope clearance",
                format_rounded(value, 6),
                k + 1,
                format_rounded(tau, 6),
                format_value(need)
            ))
        };
        if round == ROPE_ROUNDS {
            return Err(refuse(&format!(" after widening it {ROPE_ROUNDS} times")));
        }
        if widened.obstacles.is_empty() {
            return Err(refuse(" (the paper form's wall is not widened)"));
        }
        let x2 = plan.reference(tau * plan.transport_time).payload[0];
        let grow = 2.0 * (need - value) + 5e-3 * (round + 1) as f64;
        let b = &mut widened.obstacles[k];
        if x2 >= b.right {
            b.right += grow;
        } else if x2 <= b.left {
            b.left -= grow;
        } else {
            (b.left, b.right) = (b.left - grow, b.right + grow);
        }
        if let Err(e) = widened.validate() {
            return Err(refuse(&format!(
                " (the obstacle widened for the planner is refused: {e})"
            )));
        }
        let p = Problem::new(&widened);
        plan = plan_on(&p, &p.options)?;
    }
    unreachable!("the last round returns")
}

/// A rope or hook clearance this far (m) below the required one counts as kept: the
/// rounding of the distances and of the planner's clearance (a payload planned exactly at
/// a level ends the rope there).
pub const ROPE_TOLERANCE: f64 = 1e-6;

/// The plan of a problem (validated) for options `o`, by the method they name, and the
/// one place where robust planning (`[planner.robust]`, issue 29) joins in.
pub(crate) fn plan_on(p: &Problem<'_>, o: &PlanOptions) -> Result<Plan> {
    match &o.robust {
        None => match o.method {
            Method::Polynomial => crate::plan::plan_polynomial_on(p, o, &mut None),
            Method::Optimal => crate::optimal::plan_optimal_on(p, o),
        },
        // Robust planning (issue 29): the robust plan for the optimal method, the
        // nominal plan verified over the ranges for the polynomial one.
        Some(robust) => crate::optimal::robust::plan_with_report(p, o, robust),
    }
}
