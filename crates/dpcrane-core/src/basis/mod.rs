//! Bases for the flat outputs, in normalized time τ = t/T ∈ [0, 1].
//!
//! * [`Smoothstep`]: the polynomial of order 2k+1 that rises from 0 to 1 with derivatives
//!   1…k zero at both ends; order 15 gives the paper's α (eq 43), order 7 its β (eq 45).
//! * [`BSplineCurve`]: a clamped B-spline X(τ) = Σ c_j B_{j,p}(τ), the free-form x2 of the
//!   optimal planner ([`crate::optimal`]).

pub mod bspline;
pub mod smoothstep;

pub use bspline::{BSplineBasis, BSplineCurve};
pub use smoothstep::Smoothstep;
