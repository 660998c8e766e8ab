//! The T-independent extrema of the hoist profile, located once per grid: max Y″ (the
//! singularity of the maps) and the τ-peaks of the hoist quantities, which depend on y2
//! alone, refined by golden section.

use crate::hoist::HoistProfile;
use crate::kernel::DD_FACTORS;
use crate::numeric::{golden_section_max, Interior};
use crate::quantity::{Bound, Quantity};

use super::columns::LANES;
use super::Grid;

/// The hoist quantities, which depend on y2 alone: their extrema are located once per
/// grid ([`Grid::new`]), in this order after max Y″ (the singularity).
const HOIST_QUANTITIES: [Quantity; 4] = [
    Quantity::HoistVelocity,
    Quantity::HoistAcceleration,
    Quantity::MinRopeLength,
    Quantity::HoistJerk,
];
/// Golden-section steps refining each hoist extremum over the two grid intervals around
/// its sampled location: the bracket shrinks by 0.618⁶⁰ ≈ 3e-13, to about one ulp of τ
/// on the default 4001-point grid, so the extremum's location is as exact as τ can be.
const HOIST_REFINE_STEPS: usize = 60;

impl Grid {
    /// T-independent hoist extrema with refinement: max Y″ (singularity), max |Y′|,
    /// max |Y″|, min (Y − l2), max |Y‴|.
    #[inline(always)]
    pub(super) fn hoist_extrema(&mut self) {
        let n = self.n;
        // Quantity q at τ from a fresh jet (a function, not a closure: closures are not
        // inlined into the SIMD copies reliably, see `crate::simd`).
        #[inline(always)]
        fn quantity(y2: &HoistProfile, l2: f64, tau: f64, right: bool, q: usize) -> f64 {
            if q == 4 {
                // Y‴ = 6 Y₃ (the column Y″₁ = DD_FACTORS[1]·Y₃).
                let j = y2.jet_side_inline::<4>(tau, right);
                return (DD_FACTORS[1] * j.0[3]).abs();
            }
            let j = y2.jet_side_inline::<3>(tau, right);
            match q {
                0 => 2.0 * j.0[2],
                1 => j.0[1].abs(),
                2 => 2.0 * j.0[2].abs(),
                _ => -(j.0[0] - l2),
            }
        }
        // Sampled peaks: the maximum of each quantity (a branch-free max reduction), then
        // its first grid index.
        let ydd0 = &self.cols.ydd[0][..n];
        let yddd = &self.cols.ydd[1][..n];
        let yd = &self.cols.l1[1][..n];
        let depth = &self.cols.l1[0][..n];
        // Eight independent running maxima, then across them: a single running maximum is
        // a chain of dependent max instructions, 4 cycles per point. The maximum of a set
        // does not depend on the order, so this is the plain fold's value.
        #[inline(always)]
        fn fmax(v: &[f64], f: impl Fn(f64) -> f64) -> f64 {
            let m = |a: f64, x: f64| if x > a { x } else { a };
            let mut acc = [f64::NEG_INFINITY; LANES];
            let chunks = v.chunks_exact(LANES);
            let rest = chunks.remainder();
            for c in chunks {
                for l in 0..LANES {
                    acc[l] = m(acc[l], f(c[l]));
                }
            }
            for &x in rest {
                acc[0] = m(acc[0], f(x));
            }
            acc.iter().fold(f64::NEG_INFINITY, |a, &x| m(a, x))
        }
        let peak = [
            fmax(ydd0, |v| v),
            fmax(yd, f64::abs),
            fmax(ydd0, f64::abs),
            fmax(depth, |v| -v),
            fmax(yddd, f64::abs),
        ];
        let value = |q: usize, i: usize| match q {
            0 => ydd0[i],
            1 => yd[i].abs(),
            2 => ydd0[i].abs(),
            3 => -depth[i],
            _ => yddd[i].abs(),
        };
        // The first index where f(v[i]) equals the peak (0 if none): a plain loop per
        // quantity, which compiles into the SIMD copies (a `position` closure does not).
        #[inline(always)]
        fn first_index(v: &[f64], f: impl Fn(f64) -> f64, target: f64) -> usize {
            for (i, &x) in v.iter().enumerate() {
                if f(x) == target {
                    return i;
                }
            }
            0
        }
        let best_i = [
            first_index(ydd0, |v| v, peak[0]),
            first_index(yd, f64::abs, peak[1]),
            first_index(ydd0, f64::abs, peak[2]),
            first_index(depth, |v| -v, peak[3]),
            first_index(yddd, f64::abs, peak[4]),
        ];
        let mut best = [(f64::NEG_INFINITY, 0.0); 5];
        for q in 0..5 {
            let i = best_i[q];
            best[q] = (value(q, i), self.taus[i]);
        }
        let h = 1.0 / (n.max(2) - 1) as f64;
        for q in 0..5 {
            // Golden-section refinement on the neighbouring interval of the sampled peak.
            let i = best_i[q];
            let right = self.right_side[i];
            let (y2, l2) = (&self.profile.y2, self.l2);
            let (a, b) = ((self.taus[i] - h).max(0.0), (self.taus[i] + h).min(1.0));
            let best_q = &mut best[q];
            golden_section_max(
                a,
                b,
                HOIST_REFINE_STEPS,
                Interior::Carried,
                #[inline(always)]
                |tau| quantity(y2, l2, tau, right, q),
                #[inline(always)]
                |m, fv| {
                    if fv > best_q.0 {
                        *best_q = (fv, m);
                    }
                },
            );
        }
        self.max_ydd = best[0];
        for (q, (v, tau)) in HOIST_QUANTITIES.into_iter().zip(&best[1..]) {
            // A minimum was searched for as the maximum of its negative.
            let v = match q.spec().bound {
                Bound::Magnitude => *v,
                Bound::Minimum => -*v,
            };
            self.hoist_peaks[q] = (v, *tau);
        }
    }
}
