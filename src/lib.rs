//! # dpcrane
//!
//! Time-optimal, swing-free, obstacle-avoiding motions for double-pendulum overhead cranes
//! (trolley + hoist rope + hook + slung payload), after Zhang et al., "Time Optimal
//! Trajectory Planning Method for Double-Pendulum Crane Systems With Obstacle Avoidance",
//! IEEE Access 9 (2021), checked on the full nonlinear model.
//!
//! This is the crate to depend on from Rust. It re-exports the public API of
//! `dpcrane-core` (every module and the items at its root), so `dpcrane::plan`,
//! `dpcrane::Scenario` and `dpcrane::scenario::Limits` are the core's own items. The
//! command-line tool is the `dpcrane` binary of `dpcrane-cli`; the Python package
//! (`import dpcrane`) is built from `dpcrane-py`.
//!
//! A scenario (crane, task, limits, planner and search settings; [`Scenario::paper`] is
//! Section IV of the paper) is planned by [`plan()`] with the method it names
//! (`planner.method`: the paper's polynomial planner or the LP-based optimal one), and the
//! plan is tracked on the nonlinear dynamics (1)–(4) by [`simulate()`]:
//!
//! ```
//! use dpcrane::{plan, simulate, Controller, Method, Scenario, SimOptions};
//!
//! let scenario = Scenario::paper();
//! let p = plan(&scenario).expect("the paper's scenario is feasible");
//! assert_eq!(p.method, Method::Polynomial);
//! // T* keeps every limit; the bisection's lower end does not.
//! assert!(p.usage.max() <= 1.0);
//! assert!(p.infeasible_below < p.transport_time);
//!
//! let opts = SimOptions { controller: Controller::FlatnessPd, ..SimOptions::default() };
//! let sim = simulate(&scenario, &p, &opts).expect("the tracked plan does not diverge");
//! // With the flatness feedforward the payload swing stays within the 2° limit.
//! let swing = sim.metrics.max_payload_swing_deg;
//! assert!(swing > 0.0 && swing < 2.0, "{swing}");
//! println!("T* = {:.4} s, active: {}, max payload swing {swing:.3}°",
//!          p.transport_time, p.active_constraint);
//! ```
//!
//! Bad input is an [`Error`] whose message names the field, its value and the rule
//! (`invalid scenario: crane.payload_mass = -1: must be finite and > 0`).
#![warn(missing_docs)]

#[doc(inline)]
pub use dpcrane_core::*;
