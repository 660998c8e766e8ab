//! The flatness-map kernel: swing angles and trolley motion from the Taylor coefficients
//! of the flat outputs, at `L` points at once.
//!
//! With d = Y″ − G (G = g, or gT² in normalized time, see [`crate::constraints`]) the maps
//! θ2 = X″/d (22), θ1 = θ2 − c θ2″/d (21) with c = m1 l2/(m1 + m2), and x = X − l1 θ1 −
//! l2 θ2 (11), l1 = Y − l2 (12), are evaluated as truncated Taylor series: ρ = 1/d as a
//! series (orders 0…4), ρ_k = −ρ₀ Σ_{i=1}^{k} d_i ρ_{k−i}; then θ2 = X″·ρ and θ2″·ρ are
//! plain Cauchy products, whose terms are independent (short dependency chains, fused
//! multiply-adds). With the jerk inputs (`JerkLanes`: X″ and Y″ to order 5, X and l1
//! coefficient 3) the series run one order further (ρ to 5, θ2 to 5, θ1 to 3) and give x's
//! coefficient 3, the trolley jerk x⁽³⁾ = 6 x₃; without them that order is not formed. [`crate::flatness::crane_state`] forms the same maps by jet arithmetic
//! and is the oracle the tests compare this kernel with.
//!
//! **Lanes.** Every input and output is an array of `L` lanes and every operation is
//! elementwise: `L = 1` is the scalar case (probes, refinement), `L = 8` the dense check
//! and the plan's reference sampler, where the loops compile to vector FMAs. Each lane
//! runs the same IEEE operations in the same order, so the scalar and the lane results
//! are the same bits. The functions are always inlined: they run in their caller's SIMD
//! path ([`crate::simd`]).
//!
//! **Quantity order.** The kernel's constrained outputs are in the order
//! [θ2, θ̇2, θ1, θ̇1, ẋ, ẍ, x⁽³⁾]; [`KERNEL_QUANTITIES`] maps that order to [`Quantity`], and
//! nothing outside this module and the dense check's lane buffers uses it. The first
//! [`NQ_BASE`] need X and Y to Taylor order 6; the last ([`NQ`] in all) order 7. Callers
//! choose how many they take (`NK` of `signed`, `magnitudes`) as a const parameter,
//! so a check without a jerk limit compiles without the jerk's order.

use crate::quantity::Quantity;

/// The number of x2-dependent constrained quantities the kernel evaluates.
pub const NQ: usize = 7;

/// The number of them that need X and Y to Taylor order 6 only (all but the jerk).
pub const NQ_BASE: usize = 6;

/// The [`Quantity`] of each of the kernel's constrained outputs (`magnitudes`), in
/// the kernel's order.
pub const KERNEL_QUANTITIES: [Quantity; NQ] = [
    Quantity::PayloadSwing,
    Quantity::PayloadSwingRate,
    Quantity::HookSwing,
    Quantity::HookSwingRate,
    Quantity::TrolleyVelocity,
    Quantity::TrolleyAcceleration,
    Quantity::TrolleyJerk,
];

/// `DD_FACTORS[k]` = (k+1)(k+2): Taylor coefficient k of f″ is (k+1)(k+2) f_{k+2}.
pub(crate) const DD_FACTORS: [f64; 6] = [2.0, 6.0, 12.0, 20.0, 30.0, 42.0];

/// c = m1 l2/(m1 + m2): the hook's share in θ1 = θ2 − c θ2″/(ÿ2 − g) (21).
#[inline(always)]
pub fn hook_ratio(hook_mass: f64, payload_mass: f64, sling_length: f64) -> f64 {
    hook_mass * sling_length / (hook_mass + payload_mass)
}

/// The physical constants the maps need.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct MapConstants {
    /// c = m1 l2 / (m1 + m2), m ([`hook_ratio`]).
    pub hook_ratio: f64,
    /// l2, m.
    pub sling_length: f64,
    /// g, m/s².
    pub gravity: f64,
}

impl MapConstants {
    /// The constants of a crane with hook mass m1, payload mass m2, sling length l2 and
    /// gravity g.
    pub fn new(hook_mass: f64, payload_mass: f64, sling_length: f64, gravity: f64) -> Self {
        Self {
            hook_ratio: hook_ratio(hook_mass, payload_mass, sling_length),
            sling_length,
            gravity,
        }
    }
}

/// The kernel's inputs at `L` points, borrowed (e.g. from the dense check's columns):
/// Taylor coefficients 0…4 of X″ and Y″, coefficients 1, 2 of X (X′ and X″/2), and
/// coefficients 0…2 of l1 = Y − l2.
#[derive(Debug, Clone, Copy)]
pub(crate) struct InputLanes<'a, const L: usize> {
    pub xdd: [&'a [f64; L]; 5],
    pub ydd: [&'a [f64; L]; 5],
    pub x12: [&'a [f64; L]; 2],
    pub l1: [&'a [f64; L]; 3],
    /// The inputs of the trolley jerk; `None` when it is not evaluated.
    pub jerk: Option<JerkLanes<'a, L>>,
}

/// The kernel's extra inputs for the trolley jerk at `L` points, borrowed: Taylor
/// coefficient 5 of X″ and Y″, coefficient 3 of X and of l1 (= Y₃).
#[derive(Debug, Clone, Copy)]
pub(crate) struct JerkLanes<'a, const L: usize> {
    pub xdd5: &'a [f64; L],
    pub ydd5: &'a [f64; L],
    pub x3: &'a [f64; L],
    pub l13: &'a [f64; L],
}

/// [`JerkLanes`], owned.
#[derive(Debug, Clone, Copy)]
pub(crate) struct JerkInputs<const L: usize> {
    pub xdd5: [f64; L],
    pub ydd5: [f64; L],
    pub x3: [f64; L],
    pub l13: [f64; L],
}

/// The kernel's inputs at `L` points, owned; T-independent in normalized time.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Inputs<const L: usize> {
    pub xdd: [[f64; L]; 5],
    pub ydd: [[f64; L]; 5],
    pub x12: [[f64; L]; 2],
    pub l1: [[f64; L]; 3],
    pub jerk: Option<JerkInputs<L>>,
}

impl<const L: usize> Inputs<L> {
    /// From lane-major Taylor coefficients 0…6 of X and Y (`x[n][l]`: coefficient n at
    /// lane l).
    #[inline(always)]
    pub fn from_lanes(x: &[[f64; L]; 7], y: &[[f64; L]; 7], l2: f64) -> Self {
        let mut xdd = [[0.0; L]; 5];
        let mut ydd = [[0.0; L]; 5];
        for k in 0..5 {
            let f = DD_FACTORS[k];
            for l in 0..L {
                xdd[k][l] = f * x[k + 2][l];
                ydd[k][l] = f * y[k + 2][l];
            }
        }
        let mut l1 = [[0.0; L]; 3];
        for l in 0..L {
            l1[0][l] = y[0][l] - l2;
            l1[1][l] = y[1][l];
            l1[2][l] = y[2][l];
        }
        Self {
            xdd,
            ydd,
            x12: [x[1], x[2]],
            l1,
            jerk: None,
        }
    }

    /// [`Inputs::from_lanes`] with the jerk inputs, from Taylor coefficients 0…7.
    #[inline(always)]
    pub fn from_lanes_with_jerk(x: &[[f64; L]; 8], y: &[[f64; L]; 8], l2: f64) -> Self {
        let first =
            |v: &[[f64; L]; 8]| -> [[f64; L]; 7] { [v[0], v[1], v[2], v[3], v[4], v[5], v[6]] };
        let mut out = Self::from_lanes(&first(x), &first(y), l2);
        let f = DD_FACTORS[5];
        let mut jerk = JerkInputs {
            xdd5: [0.0; L],
            ydd5: [0.0; L],
            x3: x[3],
            l13: y[3],
        };
        for l in 0..L {
            jerk.xdd5[l] = f * x[7][l];
            jerk.ydd5[l] = f * y[7][l];
        }
        out.jerk = Some(jerk);
        out
    }

    /// The inputs as the kernel borrows them.
    #[inline(always)]
    pub fn lanes(&self) -> InputLanes<'_, L> {
        let [x0, x1, x2, x3, x4] = &self.xdd;
        let [y0, y1, y2, y3, y4] = &self.ydd;
        let [xa, xb] = &self.x12;
        let [la, lb, lc] = &self.l1;
        let jerk = self.jerk.as_ref().map(|j| JerkLanes {
            xdd5: &j.xdd5,
            ydd5: &j.ydd5,
            x3: &j.x3,
            l13: &j.l13,
        });
        InputLanes {
            xdd: [x0, x1, x2, x3, x4],
            ydd: [y0, y1, y2, y3, y4],
            x12: [xa, xb],
            l1: [la, lb, lc],
            jerk,
        }
    }
}

impl Inputs<1> {
    /// From the Taylor coefficients 0…6 of X and Y at one point.
    #[inline(always)]
    pub fn from_coefficients(x: &[f64; 7], y: &[f64; 7], l2: f64) -> Self {
        Self::from_lanes(&x.map(|v| [v]), &y.map(|v| [v]), l2)
    }

    /// From the Taylor coefficients 0…7 of X and Y at one point, with the jerk inputs.
    #[inline(always)]
    pub fn from_coefficients_with_jerk(x: &[f64; 8], y: &[f64; 8], l2: f64) -> Self {
        Self::from_lanes_with_jerk(&x.map(|v| [v]), &y.map(|v| [v]), l2)
    }
}

/// The maps at `L` points: Taylor coefficients of θ2, θ1 (orders 0…2) and x (orders
/// 1, 2; order 3 when the jerk inputs were given).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Maps<const L: usize> {
    pub theta2: [[f64; L]; 3],
    pub theta1: [[f64; L]; 3],
    pub x: [[f64; L]; 2],
    pub x3: Option<[f64; L]>,
}

/// The maps (21), (22), (11) at `L` points with gravity `big_g` (G = gT² in normalized
/// time), hook ratio `c` and sling length `l2`.
#[inline(always)]
pub(crate) fn maps<const L: usize>(
    inputs: InputLanes<'_, L>,
    big_g: f64,
    c: f64,
    l2: f64,
) -> Maps<L> {
    // Lane-wise map: a plain indexed loop over a fixed-size array (vectorizes;
    // `std::array::from_fn` does not).
    macro_rules! vmap {
        (|$l:ident| $e:expr) => {{
            let mut o = [0.0f64; L];
            for $l in 0..L {
                o[$l] = $e;
            }
            o
        }};
    }
    let [x0, x1, x2, x3, x4] = inputs.xdd;
    let [y0, y1, y2, y3, y4] = inputs.ydd;
    let [xa, xb] = inputs.x12;
    let [la, lb, lc] = inputs.l1;
    // ρ = 1/(Y″ − G) as a series.
    let r = vmap!(|l| 1.0 / (y0[l] - big_g));
    let p1 = vmap!(|l| -r[l] * (y1[l] * r[l]));
    let p2 = vmap!(|l| -r[l] * y1[l].mul_add(p1[l], y2[l] * r[l]));
    let p3 = vmap!(|l| -r[l] * y1[l].mul_add(p2[l], y2[l].mul_add(p1[l], y3[l] * r[l])));
    let p4 = vmap!(|l| -r[l]
        * y1[l].mul_add(
            p3[l],
            y2[l].mul_add(p2[l], y3[l].mul_add(p1[l], y4[l] * r[l]))
        ));
    // θ2 = X″ ρ (22).
    let t20 = vmap!(|l| x0[l] * r[l]);
    let t21 = vmap!(|l| x0[l].mul_add(p1[l], x1[l] * r[l]));
    let t22 = vmap!(|l| x0[l].mul_add(p2[l], x1[l].mul_add(p1[l], x2[l] * r[l])));
    let t23 = vmap!(|l| x0[l].mul_add(
        p3[l],
        x1[l].mul_add(p2[l], x2[l].mul_add(p1[l], x3[l] * r[l]))
    ));
    let t24 = vmap!(|l| x0[l].mul_add(
        p4[l],
        x1[l].mul_add(
            p3[l],
            x2[l].mul_add(p2[l], x3[l].mul_add(p1[l], x4[l] * r[l]))
        )
    ));
    // u = θ2″ ρ, with θ2″'s coefficients 0…2 = DD_FACTORS[0..3] · (t22, t23, t24).
    let [f0, f1, f2, ..] = DD_FACTORS;
    let u0 = vmap!(|l| f0 * t22[l] * r[l]);
    let u1 = vmap!(|l| (f0 * t22[l]).mul_add(p1[l], f1 * t23[l] * r[l]));
    let u2 =
        vmap!(|l| (f0 * t22[l]).mul_add(p2[l], (f1 * t23[l]).mul_add(p1[l], f2 * t24[l] * r[l])));
    // θ1 = θ2 − c u (21).
    let t10 = vmap!(|l| (-c).mul_add(u0[l], t20[l]));
    let t11 = vmap!(|l| (-c).mul_add(u1[l], t21[l]));
    let t12 = vmap!(|l| (-c).mul_add(u2[l], t22[l]));
    // x = X − l1 θ1 − l2 θ2 (11); only orders 1, 2 are constrained.
    let v1 = vmap!(|l| (-l2).mul_add(t21[l], xa[l] - la[l].mul_add(t11[l], lb[l] * t10[l])));
    let v2 = vmap!(|l| (-l2).mul_add(
        t22[l],
        xb[l] - la[l].mul_add(t12[l], lb[l].mul_add(t11[l], lc[l] * t10[l]))
    ));
    // One order more for the jerk: ρ₅, θ2₅, u₃ = (θ2″ρ)₃, θ1₃ and x₃ (11).
    let x3 = match inputs.jerk {
        Some(j) => {
            let (x5, y5) = (j.xdd5, j.ydd5);
            let p5 = vmap!(|l| -r[l]
                * y1[l].mul_add(
                    p4[l],
                    y2[l].mul_add(
                        p3[l],
                        y3[l].mul_add(p2[l], y4[l].mul_add(p1[l], y5[l] * r[l]))
                    )
                ));
            let t25 = vmap!(|l| x0[l].mul_add(
                p5[l],
                x1[l].mul_add(
                    p4[l],
                    x2[l].mul_add(
                        p3[l],
                        x3[l].mul_add(p2[l], x4[l].mul_add(p1[l], x5[l] * r[l]))
                    )
                )
            ));
            let f3 = DD_FACTORS[3];
            let u3 = vmap!(|l| (f0 * t22[l]).mul_add(
                p3[l],
                (f1 * t23[l]).mul_add(p2[l], (f2 * t24[l]).mul_add(p1[l], f3 * t25[l] * r[l]))
            ));
            let t13 = vmap!(|l| (-c).mul_add(u3[l], t23[l]));
            let (xc, ld) = (j.x3, j.l13);
            Some(vmap!(|l| (-l2).mul_add(
                t23[l],
                xc[l]
                    - la[l].mul_add(
                        t13[l],
                        lb[l].mul_add(t12[l], lc[l].mul_add(t11[l], ld[l] * t10[l]))
                    )
            )))
        }
        None => None,
    };
    Maps {
        theta2: [t20, t21, t22],
        theta1: [t10, t11, t12],
        x: [v1, v2],
        x3,
    }
}

/// The first `NK` (≤ [`NQ`]) constrained quantities of [`maps`], signed, in the kernel's
/// order ([`KERNEL_QUANTITIES`]): θ2, θ2′, θ1, θ1′, x′, x″, x‴ with x″ = 2·(Taylor
/// coefficient 2) and x‴ = 6·(Taylor coefficient 3), in the units of the maps' time
/// variable. The jerk is 0 when the maps were formed without its inputs.
#[inline(always)]
pub(crate) fn signed<const L: usize, const NK: usize>(m: &Maps<L>) -> [[f64; L]; NK] {
    let mut o = [[0.0f64; L]; NK];
    for l in 0..L {
        o[0][l] = m.theta2[0][l];
        o[1][l] = m.theta2[1][l];
        o[2][l] = m.theta1[0][l];
        o[3][l] = m.theta1[1][l];
        o[4][l] = m.x[0][l];
        o[5][l] = 2.0 * m.x[1][l];
    }
    if NK > NQ_BASE {
        if let Some(x3) = &m.x3 {
            for l in 0..L {
                o[NQ_BASE][l] = 6.0 * x3[l];
            }
        }
    }
    o
}

/// The magnitudes of [`signed`]: what the limits bound.
#[inline(always)]
pub(crate) fn magnitudes<const L: usize, const NK: usize>(m: &Maps<L>) -> [[f64; L]; NK] {
    let mut o = signed::<L, NK>(m);
    for row in o.iter_mut() {
        for v in row.iter_mut() {
            *v = v.abs();
        }
    }
    o
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Deterministic, irregular inputs at 8 lanes (a fixed LCG; no randomness source),
    /// with the jerk inputs.
    fn inputs8() -> Inputs<8> {
        let mut s = 0x2545_f491_4f6c_dd1du64;
        let mut next = || {
            s = s.wrapping_mul(6_364_136_223_846_793_005).wrapping_add(1);
            (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        let mut x = [[0.0; 8]; 8];
        let mut y = [[0.0; 8]; 8];
        for n in 0..8 {
            for l in 0..8 {
                x[n][l] = next();
                y[n][l] = next() + if n == 0 { 2.0 } else { 0.0 };
            }
        }
        Inputs::from_lanes_with_jerk(&x, &y, 0.4)
    }

    #[test]
    fn lanes_equal_the_scalar_kernel_bit_for_bit() {
        let inp = inputs8();
        let (g, c, l2) = (9.8 * 9.3 * 9.3, 0.33, 0.4);
        let m8 = maps(inp.lanes(), g, c, l2);
        let q8 = magnitudes::<8, NQ>(&m8);
        // Without the jerk inputs the other outputs are the same bits.
        let base = Inputs { jerk: None, ..inp };
        let q8_base = magnitudes::<8, NQ_BASE>(&maps(base.lanes(), g, c, l2));
        for k in 0..NQ_BASE {
            assert_eq!(q8_base[k].map(f64::to_bits), q8[k].map(f64::to_bits));
        }
        let jerk = inp.jerk.expect("inputs8 has the jerk inputs");
        for l in 0..8 {
            let pick = |a: &[[f64; 8]; 5]| a.map(|v| [v[l]]);
            let one = Inputs::<1> {
                xdd: pick(&inp.xdd),
                ydd: pick(&inp.ydd),
                x12: inp.x12.map(|v| [v[l]]),
                l1: inp.l1.map(|v| [v[l]]),
                jerk: Some(JerkInputs {
                    xdd5: [jerk.xdd5[l]],
                    ydd5: [jerk.ydd5[l]],
                    x3: [jerk.x3[l]],
                    l13: [jerk.l13[l]],
                }),
            };
            let m1 = maps(one.lanes(), g, c, l2);
            let q1 = magnitudes::<1, NQ>(&m1);
            for k in 0..3 {
                assert_eq!(m1.theta2[k][0].to_bits(), m8.theta2[k][l].to_bits());
                assert_eq!(m1.theta1[k][0].to_bits(), m8.theta1[k][l].to_bits());
            }
            for k in 0..NQ {
                assert_eq!(
                    q1[k][0].to_bits(),
                    q8[k][l].to_bits(),
                    "lane {l} output {k}"
                );
            }
        }
    }

    #[test]
    fn kernel_quantities_are_the_x2_dependent_paper_limits_and_the_jerk() {
        let mut k: [Quantity; NQ_BASE] = KERNEL_QUANTITIES[..NQ_BASE].try_into().unwrap();
        k.sort();
        assert_eq!(k, Quantity::PAPER);
        assert_eq!(KERNEL_QUANTITIES[NQ_BASE], Quantity::TrolleyJerk);
        for (k, f) in DD_FACTORS.iter().enumerate() {
            assert_eq!(*f, ((k + 1) * (k + 2)) as f64);
        }
    }
}
