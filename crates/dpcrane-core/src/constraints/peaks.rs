//! The T-independent extrema of the hoist profile, located once per grid: max Y″ (the
//! singularity of the maps) and the τ-peaks of the hoist quantities (the constraint
//! table's [`hoist`](crate::quantity::QuantitySpec::hoist) rows), which depend on y2
//! alone, refined by golden section.
//!
//! A hoist quantity of time power k is l1 = Y − l2 or its k-th τ-derivative (the power
//! of T its peak is divided by is the order of the derivative), read by its bound: its
//! magnitude, or its negative for a minimum. So the table alone says what is located;
//! the grid keeps the columns of l1 and its first three derivatives.

use crate::hoist::HoistProfile;
use crate::kernel::DD_FACTORS;
use crate::numeric::{golden_section_max, Interior};
use crate::quantity::{Bound, Quantity, SPECS};

use super::columns::LANES;
use super::Grid;

/// Golden-section steps refining each hoist extremum over the two grid intervals around
/// its sampled location: the bracket shrinks by 0.618⁶⁰ ≈ 3e-13, to about one ulp of τ
/// on the default 4001-point grid, so the extremum's location is as exact as τ can be.
const HOIST_REFINE_STEPS: usize = 60;

/// The highest derivative of l1 the grid's columns hold (Y‴, the column Y″₁).
const MAX_HOIST_ORDER: i32 = 3;

// Every hoist quantity is l1 or one of its first MAX_HOIST_ORDER τ-derivatives: a row
// beyond them would have no column to be located in, so it does not compile.
const _: () = {
    let mut i = 0;
    while i < SPECS.len() {
        let s = &SPECS[i];
        assert!(
            !s.hoist || (s.time_power >= 0 && s.time_power <= MAX_HOIST_ORDER),
            "a hoist quantity's time power is the order of a derivative of l1 the grid keeps"
        );
        i += 1;
    }
};

/// How an extremum reads a value of l1 or one of its derivatives.
#[derive(Clone, Copy)]
enum Read {
    /// The value itself (max Y″, the singularity).
    Signed,
    /// Its magnitude (a [`Bound::Magnitude`] quantity).
    Magnitude,
    /// Its negative (a [`Bound::Minimum`] quantity: a minimum is searched for as the
    /// maximum of its negative).
    Negated,
}

impl Read {
    #[inline(always)]
    fn apply(self, v: f64) -> f64 {
        match self {
            Read::Signed => v,
            Read::Magnitude => v.abs(),
            Read::Negated => -v,
        }
    }
}

/// The k-th τ-derivative of l1 = Y − l2 at τ from a fresh jet (k ≤ [`MAX_HOIST_ORDER`];
/// a function, not a closure: closures are not inlined into the SIMD copies reliably,
/// see `crate::simd`).
#[inline(always)]
fn l1_derivative(y2: &HoistProfile, l2: f64, tau: f64, right: bool, k: usize) -> f64 {
    if k >= 3 {
        // Y‴ = 6 Y₃ (the column Y″₁ = DD_FACTORS[1]·Y₃).
        let j = y2.jet_side_inline::<4>(tau, right);
        return DD_FACTORS[1] * j.0[3];
    }
    let j = y2.jet_side_inline::<3>(tau, right);
    match k {
        0 => j.0[0] - l2,
        1 => j.0[1],
        _ => 2.0 * j.0[2],
    }
}

/// The maximum of `f` over `v`. Eight independent running maxima, then across them: a
/// single running maximum is a chain of dependent max instructions, 4 cycles per point.
/// The maximum of a set does not depend on the order, so this is the plain fold's value.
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

/// The first index where f(v[i]) equals the target (0 if none): a plain loop, which
/// compiles into the SIMD copies (a `position` closure does not).
#[inline(always)]
fn first_index(v: &[f64], f: impl Fn(f64) -> f64, target: f64) -> usize {
    for (i, &x) in v.iter().enumerate() {
        if f(x) == target {
            return i;
        }
    }
    0
}

/// The first grid index of the sampled maximum of `f` over `v` (a branch-free max
/// reduction, then a search).
#[inline(always)]
fn sampled_peak(v: &[f64], f: impl Fn(f64) -> f64 + Copy) -> usize {
    first_index(v, f, fmax(v, f))
}

impl Grid {
    /// T-independent hoist extrema with refinement: max Y″ (the singularity), then the
    /// τ-peak of every hoist quantity of the table (max |Y′|, max |Y″|, min (Y − l2),
    /// max |Y‴| for the four it has).
    #[inline(always)]
    pub(super) fn hoist_extrema(&mut self) {
        self.max_ydd = self.hoist_extremum(2, Read::Signed);
        for q in Quantity::ALL {
            let spec = q.spec();
            if !spec.hoist {
                continue;
            }
            let k = spec.time_power as usize;
            self.hoist_peaks[q] = match spec.bound {
                Bound::Magnitude => self.hoist_extremum(k, Read::Magnitude),
                Bound::Minimum => {
                    let (v, tau) = self.hoist_extremum(k, Read::Negated);
                    (-v, tau)
                }
            };
        }
    }

    /// The column of l1's k-th τ-derivative at the grid points (k ≤ [`MAX_HOIST_ORDER`]).
    #[inline(always)]
    fn l1_column(&self, k: usize) -> &[f64] {
        let n = self.n;
        match k {
            0 => &self.cols.l1[0][..n],
            1 => &self.cols.l1[1][..n],
            2 => &self.cols.ydd[0][..n],
            _ => &self.cols.ydd[1][..n],
        }
    }

    /// The largest value of `read` applied to l1's k-th τ-derivative, and its τ: the
    /// sampled peak (its first grid index), then golden section on the grid intervals
    /// on both sides of it.
    #[inline(always)]
    fn hoist_extremum(&self, k: usize, read: Read) -> (f64, f64) {
        let v = self.l1_column(k);
        // One copy of the sampled reduction per reading (the reading is not decided per
        // point).
        let i = match read {
            Read::Signed => sampled_peak(v, |x| x),
            Read::Magnitude => sampled_peak(v, f64::abs),
            Read::Negated => sampled_peak(v, |x| -x),
        };
        let mut best = (read.apply(v[i]), self.taus[i]);
        let h = 1.0 / (self.n.max(2) - 1) as f64;
        let right = self.right_side[i];
        let (y2, l2) = (&self.profile.y2, self.l2);
        let (a, b) = ((self.taus[i] - h).max(0.0), (self.taus[i] + h).min(1.0));
        golden_section_max(
            a,
            b,
            HOIST_REFINE_STEPS,
            Interior::Carried,
            #[inline(always)]
            |tau| read.apply(l1_derivative(y2, l2, tau, right, k)),
            #[inline(always)]
            |m, fv| {
                if fv > best.0 {
                    best = (fv, m);
                }
            },
        );
        best
    }
}
