//! The trigonometry of the swing angles, shared by the crane models: a [`sin_cos`] exact
//! to rounding with short polynomials for small angles, the terms of one stage's
//! equations (`Trig`: sin and cos of θ1, θ2 and θ1 − θ2) and their lane form for the
//! vectorized kernels. A single pendulum uses the θ1 half (its θ in both slots).

/// sin and cos; exact to rounding, with short polynomials for the small swing angles of a
/// crane and libm beyond: for |θ| ≤ 0.05 rad (2.9°) the series to θ⁹ and θ⁸ (truncation
/// below 3e-20 relative), for |θ| ≤ 0.2 rad to θ¹³ and θ¹⁴ (below 1e-23). The polynomials
/// in θ² are evaluated by Horner's rule with fused multiply-adds (one rounding per term).
#[inline(always)]
pub fn sin_cos(t: f64) -> (f64, f64) {
    let a = t.abs();
    if a <= 0.05 {
        sin_cos_small(t)
    } else if a <= 0.2 {
        let t2 = t * t;
        let s = t2.mul_add(1.0 / 6227020800.0, -1.0 / 39916800.0);
        let s = s.mul_add(t2, 1.0 / 362880.0);
        let s = s.mul_add(t2, -1.0 / 5040.0);
        let s = s.mul_add(t2, 1.0 / 120.0);
        let s = s.mul_add(t2, -1.0 / 6.0);
        let s = s.mul_add(t2, 1.0);
        let c = t2.mul_add(-1.0 / 87178291200.0, 1.0 / 479001600.0);
        let c = c.mul_add(t2, -1.0 / 3628800.0);
        let c = c.mul_add(t2, 1.0 / 40320.0);
        let c = c.mul_add(t2, -1.0 / 720.0);
        let c = c.mul_add(t2, 1.0 / 24.0);
        let c = c.mul_add(t2, -0.5);
        let c = c.mul_add(t2, 1.0);
        (t * s, c)
    } else {
        t.sin_cos()
    }
}

/// The first tier of [`sin_cos`] (|t| ≤ 0.05), branch-free.
#[inline(always)]
fn sin_cos_small(t: f64) -> (f64, f64) {
    let t2 = t * t;
    let s = t2.mul_add(1.0 / 362880.0, -1.0 / 5040.0);
    let s = s.mul_add(t2, 1.0 / 120.0);
    let s = s.mul_add(t2, -1.0 / 6.0);
    let s = s.mul_add(t2, 1.0);
    let c = t2.mul_add(1.0 / 40320.0, -1.0 / 720.0);
    let c = c.mul_add(t2, 1.0 / 24.0);
    let c = c.mul_add(t2, -0.5);
    let c = c.mul_add(t2, 1.0);
    (t * s, c)
}

/// Trigonometric terms shared by the equations: sin and cos of θ1, θ2 and δ = θ1 − θ2.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Trig {
    pub(crate) s1: f64,
    pub(crate) c1: f64,
    pub(crate) s2: f64,
    pub(crate) c2: f64,
    pub(crate) sd: f64,
    pub(crate) cd: f64,
}

#[inline(always)]
pub(crate) fn trig(th1: f64, th2: f64) -> Trig {
    if th1.abs() <= 0.05 && th2.abs() <= 0.05 {
        // The first tier of `sin_cos` for both angles on two vector lanes (the same
        // operations, so the same values, in half the instructions).
        let t = [th1, th2];
        let mut s = [0.0; 2];
        let mut c = [0.0; 2];
        for l in 0..2 {
            (s[l], c[l]) = sin_cos_small(t[l]);
        }
        return Trig::of(s[0], c[0], s[1], c[1]);
    }
    let (s1, c1) = sin_cos(th1);
    let (s2, c2) = sin_cos(th2);
    Trig::of(s1, c1, s2, c2)
}

impl Trig {
    /// With sin(θ1−θ2), cos(θ1−θ2) by the difference identities (no further trig calls).
    #[inline(always)]
    pub(crate) fn of(s1: f64, c1: f64, s2: f64, c2: f64) -> Self {
        Self {
            s1,
            c1,
            s2,
            c2,
            sd: s1.mul_add(c2, -(c1 * s2)),
            cd: c1.mul_add(c2, s1 * s2),
        }
    }
}

/// [`trig`] at `L` pairs of angles at once (lane l: the same values as `trig(th1[l],
/// th2[l])`, bit for bit): branch-free polynomial lanes when every angle is within the
/// first tier of [`sin_cos`], lane by lane otherwise.
#[inline(always)]
pub(crate) fn trig_lanes<const L: usize>(th1: &[f64; L], th2: &[f64; L]) -> [Trig; L] {
    let small = th1.iter().chain(th2).all(|t| t.abs() <= 0.05);
    let mut out = [Trig::of(0.0, 1.0, 0.0, 1.0); L];
    if small {
        for l in 0..L {
            let (s1, c1) = sin_cos_small(th1[l]);
            let (s2, c2) = sin_cos_small(th2[l]);
            out[l] = Trig::of(s1, c1, s2, c2);
        }
    } else {
        for l in 0..L {
            out[l] = trig(th1[l], th2[l]);
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_sin_cos_is_exact() {
        // Both polynomial tiers (|t| ≤ 0.05, ≤ 0.2) and the libm branch beyond.
        for i in -400..=400 {
            let t = i as f64 * 0.0006;
            let (s, c) = sin_cos(t);
            assert!(
                (s - t.sin()).abs() <= 2.0 * f64::EPSILON * t.abs().max(1e-300),
                "t={t}"
            );
            assert!((c - t.cos()).abs() <= 2.0 * f64::EPSILON, "t={t}");
        }
    }

    #[test]
    fn fast_sin_cos_is_exact_on_a_dense_grid_and_at_the_tier_edges() {
        let check = |t: f64| {
            let (s, c) = sin_cos(t);
            assert!(
                (s - t.sin()).abs() <= 2.0 * f64::EPSILON * t.abs().max(1e-300),
                "sin t={t:e}: {s:e} vs {:e}",
                t.sin()
            );
            assert!(
                (c - t.cos()).abs() <= 2.0 * f64::EPSILON,
                "cos t={t:e}: {c:e} vs {:e}",
                t.cos()
            );
        };
        for i in -250_000..=250_000 {
            check(i as f64 * 1e-6);
        }
        for edge in [0.05f64, 0.2] {
            let mut t = edge;
            for _ in 0..64 {
                check(t);
                check(-t);
                t = f64::from_bits(t.to_bits() - 1);
            }
            let mut t = edge;
            for _ in 0..64 {
                t = f64::from_bits(t.to_bits() + 1);
                check(t);
                check(-t);
            }
        }
        for t in [0.0, -0.0, 1e-300, 5e-324, 1e-8, 0.7, -1.3, 3.0] {
            check(t);
        }
    }
}
