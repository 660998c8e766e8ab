//! Which planner plans a problem: the method it names (`planner.method`) and, with
//! `[planner.robust]`, robust planning (issue 29). Its own module so that `plan.rs` (the
//! polynomial planner and the plan value) and `optimal/` (which returns plans) do not
//! import each other.

use crate::error::Result;
use crate::plan::Plan;
use crate::problem::{PlanOptions, Problem};
use crate::scenario::{Method, Scenario};

/// Plans a scenario with the method it names (`planner.method`), validated first: the
/// body of [`crate::plan`].
pub(crate) fn plan_scenario(s: &Scenario) -> Result<Plan> {
    s.validate()?;
    let p = Problem::new(s);
    plan_on(&p, &p.options)
}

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
