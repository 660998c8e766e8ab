//! The flat outputs of one plan in normalized time τ = t/T: the trolley's x2 profile
//! (the paper's smoothstep or the optimal planner's B-spline) and the hoist's y2 profile,
//! whose τ-jets every check evaluates.

use crate::basis::Smoothstep;
use crate::hoist::HoistProfile;
use crate::jet::Jet;

/// The x2 profile in normalized time (the basis of the flat output x2).
#[derive(Debug, Clone, PartialEq)]
pub enum X2Profile {
    /// x2 = start + (target − start) s(τ) with the order-15 smoothstep (eq 41–43).
    Polynomial {
        /// xi, m.
        start: f64,
        /// xd − xi, m.
        distance: f64,
        /// The smoothstep (order 15 for the paper).
        basis: Smoothstep,
    },
    /// x2 = start + a clamped B-spline in τ (the optimal planner's free-form profile).
    /// The curve is x2 − xi, so that a short travel far from the origin keeps its digits.
    Spline {
        /// xi, m.
        start: f64,
        /// x2 − xi.
        curve: crate::basis::bspline::BSplineCurve,
    },
}

impl X2Profile {
    /// Jet of X(τ) (τ-derivatives).
    #[inline]
    pub fn jet<const N: usize>(&self, tau: f64) -> Jet<N> {
        match self {
            X2Profile::Polynomial {
                start,
                distance,
                basis,
            } => basis.jet::<N>(tau).scale(*distance).add_constant(*start),
            X2Profile::Spline { start, curve } => curve.jet::<N>(tau).add_constant(*start),
        }
    }

    /// [`X2Profile::jet`] inlined into the caller's SIMD path.
    #[inline(always)]
    pub(crate) fn jet_inline<const N: usize>(&self, tau: f64) -> Jet<N> {
        match self {
            X2Profile::Polynomial {
                start,
                distance,
                basis,
            } => basis
                .jet_inline::<N>(tau)
                .scale(*distance)
                .add_constant(*start),
            X2Profile::Spline { start, curve } => curve.jet::<N>(tau).add_constant(*start),
        }
    }

    /// τ at which X(τ) = x (first crossing).
    pub fn crossing(&self, x: f64) -> f64 {
        match self {
            X2Profile::Polynomial {
                start,
                distance,
                basis,
            } => basis.inverse((x - start) / distance),
            X2Profile::Spline { start, curve } => curve.crossing(x - start),
        }
    }
}

/// Flat outputs of one plan in normalized time: x2 profile and hoist profile.
#[derive(Debug, Clone, PartialEq)]
pub struct FlatProfile {
    /// X(τ).
    pub x2: X2Profile,
    /// Y(τ).
    pub y2: HoistProfile,
}

impl FlatProfile {
    /// τ-jets of X and Y at τ (`right` picks the piece at a hoist breakpoint).
    #[inline]
    pub fn jets<const N: usize>(&self, tau: f64, right: bool) -> (Jet<N>, Jet<N>) {
        (self.x2.jet::<N>(tau), self.y2.jet_side::<N>(tau, right))
    }

    /// [`FlatProfile::jets`] inlined into the caller's SIMD path.
    #[inline(always)]
    pub(crate) fn jets_inline<const N: usize>(&self, tau: f64, right: bool) -> (Jet<N>, Jet<N>) {
        (
            self.x2.jet_inline::<N>(tau),
            self.y2.jet_side_inline::<N>(tau, right),
        )
    }
}
