//! The nonlinear verification of a robust plan: the plan prescribed to the nonlinear
//! model (eqs (3)–(4), the `prescribed` simulation on the ideal plant) of every model of
//! a grid, its residual swing amplitude over [`SETTLE`] seconds after the move, its
//! swing peaks against the limits and its clearance over the obstacles.

use crate::error::Result;
use crate::plan::Plan;
use crate::problem::Problem;
use crate::simulate::{simulate, Controller, SimOptions};

use super::ltv::Model;

/// Window after T over which the residual swing is measured, s.
pub const SETTLE: f64 = 10.0;

/// What the nonlinear model does under the plan, for one model.
#[derive(Debug, Clone, Copy)]
pub(super) struct Verdict {
    /// The model.
    pub model: Model,
    /// max(hook, payload) residual swing amplitude, degrees.
    pub residual_deg: f64,
    /// Peak usage of the four swing limits (θ1, θ1′, θ2, θ2′ in the LTV state's order).
    pub swing: [f64; 4],
    /// Smallest clearance over the obstacles beyond the required margin (`task.clearance`
    /// with `[[obstacles]]`), m (`None` without obstacles).
    pub clearance: Option<f64>,
}

/// The verdicts of `plan` on every model of `models`.
pub(super) fn verify(p: &Problem<'_>, plan: &Plan, models: &[Model]) -> Result<Vec<Verdict>> {
    let options = SimOptions {
        controller: Controller::Prescribed,
        settle: SETTLE,
        record_every: 0,
        ..Default::default()
    };
    let l = &p.limits_section;
    let margin = p.clearance_margin();
    models
        .iter()
        .map(|&model| {
            crate::cancel::check(crate::cancel::Loop::Certification)?;
            let m = simulate(
                &p.model_plant(model.sling_length, model.hook_mass, model.payload_mass),
                plan,
                &options,
            )?
            .metrics;
            Ok(Verdict {
                model,
                residual_deg: m
                    .residual_hook_swing_amplitude_deg
                    .max(m.residual_payload_swing_amplitude_deg),
                swing: [
                    m.max_hook_swing_deg / l.hook_swing_deg,
                    m.max_hook_swing_rate_deg / l.hook_swing_rate_deg,
                    m.max_payload_swing_deg / l.payload_swing_deg,
                    m.max_payload_swing_rate_deg / l.payload_swing_rate_deg,
                ],
                clearance: m.min_obstacle_clearance.map(|c| c - margin),
            })
        })
        .collect()
}
