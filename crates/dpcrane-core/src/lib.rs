//! # dpcrane-core
//!
//! Time-optimal, swing-free, obstacle-avoiding motions for double-pendulum overhead
//! cranes (trolley + hoist rope + hook + slung payload), after Zhang et al., "Time Optimal
//! Trajectory Planning Method for Double-Pendulum Crane Systems With Obstacle Avoidance",
//! IEEE Access 9 (2021), and their proof on the full nonlinear model.
//!
//! The payload coordinates (x2, y2) are flat outputs of the linearized crane: l1 = y2 − l2
//! (12), θ2 = ẍ2/(ÿ2 − g) (22), θ1 = θ2 − m1 l2 θ̈2/((m1+m2)(ÿ2 − g)) (21), x = x2 − l1 θ1 − l2 θ2
//! (11). x2 is the order-15 smoothstep (41)–(43), y2 a piecewise smoothstep through the
//! obstacle (44)–(45), and the smallest transport time T that keeps the limits (30)–(32)
//! is found by bisection (Algorithm 1). [`simulate()`] integrates the nonlinear dynamics
//! (1)–(4) with RK4 under a tracking controller.
//!
//! ```
//! use dpcrane_core::{plan, Scenario};
//!
//! let scenario = Scenario::paper();
//! let p = plan(&scenario).expect("the paper's scenario is feasible");
//! assert!(p.transport_time > 8.0 && p.transport_time < 11.0);
//! // T* keeps every limit, 0.1 % less does not.
//! assert!(p.usage.max() <= 1.0);
//! println!("T* = {:.4} s, ts = {:.4} s, active: {}", p.transport_time,
//!          p.obstacle_time.unwrap(), p.active_constraint);
//! ```
#![warn(missing_docs)]
// Numeric kernels index several arrays in lockstep; iterator chains would hide that.
#![allow(clippy::needless_range_loop)]

pub mod basis;
pub mod cancel;
pub mod constraints;
mod dispatch;
pub mod dynamics;
pub mod error;
pub mod export;
pub mod flatness;
pub mod hoist;
pub mod jet;
pub mod kernel;
pub mod model;
pub mod names;
pub mod numeric;
pub mod obstacle;
pub mod optimal;
pub mod physics;
pub mod plan;
pub mod plan_file;
pub(crate) mod problem;
pub mod quantity;
pub mod random;
pub mod rope;
pub mod sample;
pub mod scenario;
pub mod search;
pub mod simd;
pub mod simulate;
pub mod single;
pub mod sweep;
pub mod text;

pub use error::{Error, InfeasibleReason, Result, Violation};
pub use plan::{Plan, PlanReport, Reference, StartMethod};
pub use quantity::{ConstraintKind, PerQuantity, Quantity, Usage};
pub use scenario::{Method, Scenario};
pub use simulate::{simulate, simulate_streaming, Controller, SimOptions, Simulation, Tracker};

/// Plans a scenario with the method it names (`planner.method`). Validates first.
/// Returns [`Error::Cancelled`] when the caller's stop flag ([`cancel::scoped`]) is set.
pub fn plan(scenario: &Scenario) -> Result<Plan> {
    cancel::guarded(|| dispatch::plan_scenario(scenario))
}

/// The plan of [`plan()`] before its rope and hook clearance step (issue 31 item 5): the
/// planner's plan as it keeps the payload's clearance only, for comparison. [`plan()`]
/// returns this plan unchanged when its rope and hook keep `task.clearance`
/// ([`rope::rope_clearance`]).
pub fn plan_payload_clearance_only(scenario: &Scenario) -> Result<Plan> {
    cancel::guarded(|| dispatch::plan_payload_only(scenario))
}
