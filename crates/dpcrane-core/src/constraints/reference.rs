//! The slow reference check: every grid point through the full time-domain flatness map
//! ([`crate::flatness::crane_state`]) and golden-section refinement of every local
//! maximum, for tests and certification.

use crate::kernel::{KERNEL_QUANTITIES, NQ};
use crate::numeric::{golden_section_max, Interior};
use crate::quantity::{Quantity, Usage};
use crate::simd::multiversion;

use super::{FlatProfile, Grid, SINGULAR_MARGIN};

/// Golden-section steps of the reference check around each sampled local maximum: the
/// bracket shrinks by 0.618⁴⁰ ≈ 4e-9, so the value found is below the peak by about
/// ½|q″|·(4e-9·2h)², far below rounding for every grid of at least 101 points.
const REFERENCE_REFINE_STEPS: usize = 40;

/// The magnitude of one of the kernel's quantities in a crane state of the jet oracle
/// ([`crate::flatness::crane_state`]), in SI units, read by name (so that the reference
/// check does not depend on [`KERNEL_QUANTITIES`]'s order, and the tests comparing it
/// with the kernel check that order).
#[inline(always)]
fn state_magnitude(q: Quantity, s: &crate::flatness::CraneState) -> f64 {
    match q {
        Quantity::TrolleyVelocity => s.x[1].abs(),
        Quantity::TrolleyAcceleration => s.x[2].abs(),
        Quantity::HookSwing => s.theta1[0].abs(),
        Quantity::HookSwingRate => s.theta1[1].abs(),
        Quantity::PayloadSwing => s.theta2[0].abs(),
        Quantity::PayloadSwingRate => s.theta2[1].abs(),
        // The hoist quantities are not the kernel's (they depend on y2 alone).
        Quantity::HoistVelocity => s.l1[1].abs(),
        Quantity::HoistAcceleration => s.l1[2].abs(),
        Quantity::MinRopeLength => s.l1[0],
        Quantity::TrolleyJerk => s.x[3].abs(),
        Quantity::HoistJerk => s.l1[3].abs(),
    }
}

/// [`state_magnitude`] of the kernel's quantities, in the kernel's order.
#[inline(always)]
pub(super) fn state_magnitudes(s: &crate::flatness::CraneState) -> [f64; NQ] {
    let mut v = [0.0; NQ];
    for (v, q) in v.iter_mut().zip(KERNEL_QUANTITIES) {
        *v = state_magnitude(q, s);
    }
    v
}

impl Grid {
    /// A slow reference check: every grid point through the full time-domain flatness map
    /// ([`crate::flatness::crane_state`]) and golden-section refinement of every local
    /// maximum. For tests and certification, not for the search.
    pub fn check_reference(&self, t: f64, params: &crate::dynamics::Params) -> Usage {
        grid_check_reference(self, t, params)
    }

    /// The body of [`Grid::check_reference`], inlined into its SIMD copies.
    #[inline(always)]
    fn check_reference_inline(&self, t: f64, params: &crate::dynamics::Params) -> Usage {
        let n = self.n;
        if t <= self.singular_time() * (1.0 + SINGULAR_MARGIN) {
            // ÿ2 reaches g somewhere: the maps are singular, nothing is feasible.
            return self.usage_from(&[f64::INFINITY; NQ], t);
        }
        // A function, not a closure, so that it is inlined into the SIMD copies.
        #[inline(always)]
        fn eval(
            profile: &FlatProfile,
            params: &crate::dynamics::Params,
            t: f64,
            tau: f64,
            right: bool,
        ) -> [f64; NQ] {
            let (x, y) = profile.jets_inline::<8>(tau, right);
            let s =
                crate::flatness::crane_state_inline(params, &x.rescale_time(t), &y.rescale_time(t));
            state_magnitudes(&s)
        }
        let mut vals: Vec<[f64; NQ]> = Vec::with_capacity(n);
        for i in 0..n {
            vals.push(eval(
                &self.profile,
                params,
                t,
                self.taus[i],
                self.right_side[i],
            ));
        }
        let mut peaks = [0.0f64; NQ];
        for k in 0..NQ {
            for i in 0..n {
                // NaN must not be dropped by f64::max: it makes the usage NaN (> nothing),
                // so propagate it as +inf (infeasible).
                peaks[k] = if vals[i][k].is_nan() {
                    f64::INFINITY
                } else {
                    peaks[k].max(vals[i][k])
                };
                let local = i > 0
                    && i + 1 < n
                    && vals[i][k] >= vals[i - 1][k]
                    && vals[i][k] >= vals[i + 1][k];
                if local {
                    let right = self.right_side[i];
                    let peak = &mut peaks[k];
                    golden_section_max(
                        self.taus[i - 1],
                        self.taus[i + 1],
                        REFERENCE_REFINE_STEPS,
                        Interior::Recomputed,
                        #[inline(always)]
                        |tau| eval(&self.profile, params, t, tau, right)[k],
                        #[inline(always)]
                        |_, v| *peak = peak.max(v),
                    );
                }
            }
        }
        // Time-domain peaks (SI) to τ units, the inverse of usage_from's scaling: one
        // multiplication by T per power (p·T·T, as usage_from divides by T·T).
        let mut tau_peaks = peaks;
        for (v, q) in tau_peaks.iter_mut().zip(KERNEL_QUANTITIES) {
            for _ in 0..q.spec().time_power {
                *v *= t;
            }
        }
        self.usage_from(&tau_peaks, t)
    }
}

multiversion! {
    fn grid_check_reference(grid: &Grid, t: f64, params: &crate::dynamics::Params) -> Usage {
        grid.check_reference_inline(t, params)
    }
}
