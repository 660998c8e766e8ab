//! Small numerical helpers shared by the kernels (a leaf module: it imports nothing from
//! the crate).

/// 1/φ = (√5 − 1)/2, the golden-section ratio: with the interior points at this fraction
/// of the bracket from either end, the point kept after a step sits at the same ratio in
/// the shrunk bracket, so one new evaluation per step suffices and the bracket shrinks by
/// this factor per step (Kiefer 1953).
pub const INV_GOLDEN_RATIO: f64 = 0.618_033_988_749_894_9;

/// How [`golden_section_max`] places the interior points of each step.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Interior {
    /// The surviving interior point is carried into the next step and only the new one is
    /// evaluated (one evaluation per step; the textbook form).
    Carried,
    /// Both interior points are recomputed from the shrunk bracket and evaluated (two
    /// evaluations per step): every point is exactly at the golden fractions of its own
    /// bracket, not carried with the previous step's rounding.
    Recomputed,
}

/// Golden-section search for a local maximum of `f` on [a, b]: `steps` steps, each
/// shrinking the bracket by [`INV_GOLDEN_RATIO`] toward the larger of the two interior
/// values (toward b on ties). `visit(x, f(x))` sees both interior points of every step,
/// in the order left, right (a carried point is seen again in the next step); the caller
/// keeps whatever it tracks (the maximum, its location). Returns nothing itself, so that
/// callers that only need the largest value seen and callers that need its location use
/// one loop.
///
/// Always inlined, into its caller's SIMD path ([`crate::simd`]); callers in a SIMD copy
/// mark their closures `#[inline(always)]`, since a closure left out of line is compiled
/// for the baseline (and `mul_add` becomes a call of `fma`).
#[inline(always)]
pub fn golden_section_max(
    mut a: f64,
    mut b: f64,
    steps: usize,
    interior: Interior,
    mut f: impl FnMut(f64) -> f64,
    mut visit: impl FnMut(f64, f64),
) {
    let r = INV_GOLDEN_RATIO;
    let (mut m1, mut m2) = (b - r * (b - a), a + r * (b - a));
    let (mut f1, mut f2) = (f(m1), f(m2));
    for step in 0..steps {
        visit(m1, f1);
        visit(m2, f2);
        if step + 1 == steps {
            break;
        }
        let left = f1 > f2;
        if left {
            b = m2;
        } else {
            a = m1;
        }
        match interior {
            Interior::Carried if left => {
                (m2, f2) = (m1, f1);
                m1 = b - r * (b - a);
                f1 = f(m1);
            }
            Interior::Carried => {
                (m1, f1) = (m2, f2);
                m2 = a + r * (b - a);
                f2 = f(m2);
            }
            Interior::Recomputed => {
                (m1, m2) = (b - r * (b - a), a + r * (b - a));
                (f1, f2) = (f(m1), f(m2));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ratio_is_the_inverse_golden_ratio() {
        let phi = (1.0 + 5f64.sqrt()) / 2.0;
        assert!((INV_GOLDEN_RATIO - 1.0 / phi).abs() <= f64::EPSILON);
        // The defining property: r² = 1 − r.
        let r = INV_GOLDEN_RATIO;
        assert!((r * r - (1.0 - r)).abs() <= 2.0 * f64::EPSILON);
    }

    #[test]
    fn both_forms_find_the_maximum_of_a_parabola() {
        for interior in [Interior::Carried, Interior::Recomputed] {
            let mut best = (f64::NEG_INFINITY, 0.0);
            let mut evals = 0;
            golden_section_max(
                -1.0,
                2.0,
                60,
                interior,
                |x| {
                    evals += 1;
                    -(x - 0.3) * (x - 0.3)
                },
                |x, v| {
                    if v > best.0 {
                        best = (v, x);
                    }
                },
            );
            assert!((best.1 - 0.3).abs() < 1e-8, "{interior:?}: {best:?}");
            let expect = match interior {
                Interior::Carried => 2 + 59,
                Interior::Recomputed => 2 * 60,
            };
            assert_eq!(evals, expect, "{interior:?}");
        }
    }
}
