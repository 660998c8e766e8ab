//! The generic smoothstep of order 2k+1.
//!
//! s(τ) = τ^{k+1} Σ_{j=0}^{k} C(k+j, j) C(2k+1, k−j) (−τ)^j, τ ∈ [0, 1],
//!
//! is the unique polynomial of degree 2k+1 with s(0) = 0, s(1) = 1 and s⁽ⁿ⁾(0) = s⁽ⁿ⁾(1) = 0
//! for n = 1…k. For k = 7 its coefficients are the paper's α₈…α₁₅ (eq 43), for k = 3 its
//! β₄…β₇ (eq 45). Outside [0, 1] it is held constant (0 before, 1 after), which is what the
//! plan does before the start and after the arrival.
//!
//! Coefficients are formed in exact integer arithmetic and converted to f64 once.

use std::sync::{Arc, OnceLock};

use crate::jet::Jet;
use crate::simd::multiversion;

/// Largest supported k (order 2k+1 = 31): keeps every coefficient exact in i128 and f64.
pub const MAX_K: usize = 15;

/// Smoothstep polynomial of order 2k+1 with exact derivatives of any order.
///
/// The tables depend on k only, so they are built once per k and shared ([`Arc`]):
/// constructing or cloning a smoothstep allocates nothing after the first time.
#[derive(Debug, Clone, PartialEq)]
pub struct Smoothstep {
    k: usize,
    tables: Arc<Tables>,
}

#[derive(Debug, PartialEq)]
struct Tables {
    /// Coefficients a₀…a_{2k+1} of τ⁰…τ^{2k+1}.
    coeffs: Vec<f64>,
    /// Taylor-coefficient polynomials: `taylor[j][m] = a_{j+m} C(j+m, j)`, so that the
    /// j-th Taylor coefficient at τ is Σ_m taylor[j][m] τ^m (evaluated by Horner, with the
    /// chains of different j independent of each other).
    taylor: Vec<Vec<f64>>,
    /// The same table zero-padded to 16 × 16 for degree ≤ 15 (fixed-length, unrolled Horner).
    taylor16: Option<Box<[[f64; 16]; 16]>>,
}

/// [`Smoothstep::jet_lanes`] for degree D from the zero-padded table: chain j starts at
/// its leading coefficient `t[j][D − j]` and runs Horner down to `t[j][0]`, as the loop
/// over `taylor[j]` does.
#[inline(always)]
fn horner_lanes<const D: usize, const N: usize, const L: usize>(
    t: &[[f64; 16]; 16],
    tau: &[f64; L],
) -> [[f64; L]; N] {
    let mut out = [[0.0; L]; N];
    for (j, o) in out.iter_mut().enumerate().take(D + 1) {
        let row = &t[j];
        let mut acc = [row[D - j]; L];
        for m in (0..D - j).rev() {
            for l in 0..L {
                acc[l] = acc[l].mul_add(tau[l], row[m]);
            }
        }
        *o = acc;
    }
    out
}

impl Tables {
    fn new(k: usize) -> Self {
        let ints = integer_coefficients(k);
        let coeffs: Vec<f64> = ints.iter().map(|&c| c as f64).collect();
        let deg = ints.len() - 1;
        let taylor: Vec<Vec<f64>> = (0..=deg)
            .map(|j| {
                (0..=deg - j)
                    .map(|m| (ints[j + m] * binomial((j + m) as i128, j as i128)) as f64)
                    .collect()
            })
            .collect();
        let taylor16 = (deg < 16).then(|| {
            let mut t = Box::new([[0.0; 16]; 16]);
            for (j, row) in taylor.iter().enumerate() {
                t[j][..row.len()].copy_from_slice(row);
            }
            t
        });
        Self {
            coeffs,
            taylor,
            taylor16,
        }
    }
}

fn binomial(n: i128, r: i128) -> i128 {
    if r < 0 || r > n {
        return 0;
    }
    let mut acc: i128 = 1;
    for i in 0..r {
        acc = acc * (n - i) / (i + 1);
    }
    acc
}

/// Exact integer coefficients of the order-(2k+1) smoothstep, low degree first.
pub fn integer_coefficients(k: usize) -> Vec<i128> {
    let k = k as i128;
    let mut c = vec![0i128; (2 * k + 2) as usize];
    for j in 0..=k {
        let sign = if j % 2 == 0 { 1 } else { -1 };
        c[(k + 1 + j) as usize] = sign * binomial(k + j, j) * binomial(2 * k + 1, k - j);
    }
    c
}

impl Smoothstep {
    /// The smoothstep with `k` vanishing derivatives at each end (order 2k+1), 1 ≤ k ≤ 15.
    ///
    /// # Panics
    /// Never for k in 1…=[`MAX_K`]; other values are clamped into that range
    /// (scenario validation rejects them before they get here).
    pub fn new(k: usize) -> Self {
        static TABLES: OnceLock<Vec<Arc<Tables>>> = OnceLock::new();
        let k = k.clamp(1, MAX_K);
        let all = TABLES.get_or_init(|| (1..=MAX_K).map(|k| Arc::new(Tables::new(k))).collect());
        Self {
            k,
            tables: all[k - 1].clone(),
        }
    }

    /// The smoothstep of the given odd order 2k+1 (3 ≤ order ≤ 31).
    pub fn with_order(order: usize) -> Self {
        Self::new(order.saturating_sub(1) / 2)
    }

    /// k: the number of derivatives that vanish at both ends.
    pub fn k(&self) -> usize {
        self.k
    }

    /// The polynomial order 2k+1.
    pub fn order(&self) -> usize {
        2 * self.k + 1
    }

    /// Coefficients a₀…a_{2k+1}.
    pub fn coefficients(&self) -> &[f64] {
        &self.tables.coeffs
    }

    /// Taylor jet at `L` points in [0, 1] at once (no clamping): `out[j][l]` is Taylor
    /// coefficient j at `tau[l]`, by Horner on the Taylor-coefficient polynomials, lane-wise.
    /// For degrees up to 15 the chains have compile-time lengths (unrolled, interleaved);
    /// they perform the same operations as the loop below, so they give the same values.
    /// Runs in the process's SIMD path ([`crate::simd`]).
    #[inline]
    pub fn jet_lanes<const N: usize, const L: usize>(&self, tau: &[f64; L]) -> [[f64; L]; N] {
        jet_lanes_mv::<N, L>(self, tau)
    }

    /// [`Smoothstep::jet_lanes`] inlined into the caller's SIMD path.
    #[inline(always)]
    pub(crate) fn jet_lanes_inline<const N: usize, const L: usize>(
        &self,
        tau: &[f64; L],
    ) -> [[f64; L]; N] {
        if let Some(t) = &self.tables.taylor16 {
            match self.tables.coeffs.len() - 1 {
                3 => return horner_lanes::<3, N, L>(t, tau),
                5 => return horner_lanes::<5, N, L>(t, tau),
                7 => return horner_lanes::<7, N, L>(t, tau),
                9 => return horner_lanes::<9, N, L>(t, tau),
                11 => return horner_lanes::<11, N, L>(t, tau),
                13 => return horner_lanes::<13, N, L>(t, tau),
                15 => return horner_lanes::<15, N, L>(t, tau),
                _ => {}
            }
        }
        let mut out = [[0.0; L]; N];
        for (j, o) in out.iter_mut().enumerate() {
            let Some(p) = self.tables.taylor.get(j) else {
                break;
            };
            let mut acc = [p[p.len() - 1]; L];
            for &c in p[..p.len() - 1].iter().rev() {
                for l in 0..L {
                    acc[l] = acc[l].mul_add(tau[l], c);
                }
            }
            *o = acc;
        }
        out
    }

    /// Value s(τ) (held at 0 for τ < 0 and 1 for τ > 1).
    pub fn value(&self, tau: f64) -> f64 {
        self.jet::<1>(tau).0[0]
    }

    /// n-th derivative s⁽ⁿ⁾(τ) for any n (zero outside [0, 1] for n ≥ 1).
    pub fn derivative(&self, n: usize, tau: f64) -> f64 {
        if !(0.0..=1.0).contains(&tau) {
            return if n == 0 { self.value(tau) } else { 0.0 };
        }
        let deg = self.tables.coeffs.len() - 1;
        if n > deg {
            return 0.0;
        }
        // Horner on the n-th derivative's coefficients a_i i!/(i−n)!.
        let mut acc = 0.0;
        for i in (n..=deg).rev() {
            let mut f = 1.0;
            for j in 0..n {
                f *= (i - j) as f64;
            }
            acc = acc * tau + self.tables.coeffs[i] * f;
        }
        acc
    }

    /// Taylor jet (τ-derivatives 0…N−1 divided by k!) at τ, by the Taylor-shift Horner
    /// scheme; constant outside [0, 1].
    #[inline]
    pub fn jet<const N: usize>(&self, tau: f64) -> Jet<N> {
        if tau <= 0.0 {
            return Jet::constant(0.0);
        }
        if tau >= 1.0 {
            return Jet::constant(1.0);
        }
        self.jet_unclamped(tau)
    }

    /// [`Smoothstep::jet`] inlined into the caller's SIMD path.
    #[inline(always)]
    pub(crate) fn jet_inline<const N: usize>(&self, tau: f64) -> Jet<N> {
        if tau <= 0.0 {
            return Jet::constant(0.0);
        }
        if tau >= 1.0 {
            return Jet::constant(1.0);
        }
        self.jet_unclamped_inline(tau)
    }

    /// Jet at τ without the clamping to [0, 1], by Horner on the Taylor-coefficient
    /// polynomials (the N chains are independent, so they overlap in the pipeline). Runs
    /// in the process's SIMD path ([`crate::simd`]).
    #[inline]
    pub fn jet_unclamped<const N: usize>(&self, tau: f64) -> Jet<N> {
        jet_unclamped_mv::<N>(self, tau)
    }

    /// [`Smoothstep::jet_unclamped`] inlined into the caller's SIMD path.
    #[inline(always)]
    pub(crate) fn jet_unclamped_inline<const N: usize>(&self, tau: f64) -> Jet<N> {
        let mut out = [0.0; N];
        if let Some(t) = &self.tables.taylor16 {
            for (j, o) in out.iter_mut().enumerate().take(16) {
                let row = &t[j];
                let mut acc = row[15];
                for m in (0..15).rev() {
                    acc = acc.mul_add(tau, row[m]);
                }
                *o = acc;
            }
            return Jet(out);
        }
        for (j, o) in out.iter_mut().enumerate() {
            let Some(p) = self.tables.taylor.get(j) else {
                break;
            };
            let mut acc = p[p.len() - 1];
            for &c in p[..p.len() - 1].iter().rev() {
                acc = acc.mul_add(tau, c);
            }
            *o = acc;
        }
        Jet(out)
    }

    /// The τ ∈ [0, 1] with s(τ) = `level` (level clamped into [0, 1]); s is strictly
    /// increasing on (0, 1), so this is unique. Safeguarded Newton to machine precision.
    pub fn inverse(&self, level: f64) -> f64 {
        let level = level.clamp(0.0, 1.0);
        if level <= 0.0 {
            return 0.0;
        }
        if level >= 1.0 {
            return 1.0;
        }
        let (mut lo, mut hi) = (0.0_f64, 1.0_f64);
        let mut t = 0.5;
        for _ in 0..200 {
            let j = self.jet::<2>(t);
            let f = j.0[0] - level;
            if f > 0.0 {
                hi = t;
            } else {
                lo = t;
            }
            if f == 0.0 {
                break;
            }
            let newton = t - f / j.0[1];
            let next = if j.0[1] > 0.0 && newton > lo && newton < hi {
                newton
            } else {
                0.5 * (lo + hi)
            };
            let step = (next - t).abs();
            t = next;
            if hi - lo < 4.0 * f64::EPSILON || step <= 1e-16 * t {
                break;
            }
        }
        t
    }
}

multiversion! {
    fn jet_lanes_mv<const N: usize, const L: usize>(
        s: &Smoothstep,
        tau: &[f64; L],
    ) -> [[f64; L]; N] {
        s.jet_lanes_inline::<N, L>(tau)
    }
}

multiversion! {
    fn jet_unclamped_mv<const N: usize>(s: &Smoothstep, tau: f64) -> Jet<N> {
        s.jet_unclamped_inline::<N>(tau)
    }
}

/// Taylor coefficients at τ of the polynomial with coefficients `a` (low degree first).
#[inline(always)]
pub fn taylor_shift<const N: usize>(a: &[f64], tau: f64) -> Jet<N> {
    let deg = a.len() - 1;
    let mut b = [0.0f64; 32];
    b[..a.len()].copy_from_slice(a);
    let mut out = [0.0; N];
    for (k, o) in out.iter_mut().enumerate() {
        if k > deg {
            break;
        }
        let mut i = deg;
        while i > k {
            b[i - 1] += tau * b[i];
            i -= 1;
        }
        *o = b[k];
    }
    Jet(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn order_15_is_the_papers_alpha_eq43() {
        let c = integer_coefficients(7);
        assert_eq!(&c[..8], &[0; 8]);
        assert_eq!(
            &c[8..],
            &[6435, -40040, 108108, -163800, 150150, -83160, 25740, -3432]
        );
    }

    #[test]
    fn order_7_is_the_papers_beta_eq45() {
        let c = integer_coefficients(3);
        assert_eq!(c, vec![0, 0, 0, 0, 35, -84, 70, -20]);
    }

    #[test]
    fn boundary_derivatives_vanish_for_every_order() {
        for k in 1..=MAX_K {
            let s = Smoothstep::new(k);
            assert_eq!(s.order(), 2 * k + 1);
            // Exact integer checks: s(1) = Σ a_i = 1, s^(n)(1) = Σ a_i i!/(i-n)! = 0.
            let c = integer_coefficients(k);
            let sum: i128 = c.iter().sum();
            assert_eq!(sum, 1, "k={k}");
            for n in 1..=k {
                let mut d: i128 = 0;
                for (i, &a) in c.iter().enumerate() {
                    if i >= n {
                        let mut f: i128 = 1;
                        for j in 0..n {
                            f *= (i - j) as i128;
                        }
                        d += a * f;
                    }
                }
                assert_eq!(d, 0, "k={k} n={n} at 1");
                assert_eq!(c[n], 0, "k={k} n={n} at 0");
            }
            // derivative k+1 does not vanish at the ends (the construction is tight)
            assert!(s.derivative(k + 1, 0.0).abs() > 0.0);
            assert!(s.derivative(k + 1, 1.0).abs() > 0.0);
        }
    }

    #[test]
    fn jet_matches_horner_derivatives_and_finite_differences() {
        let s = Smoothstep::new(7);
        for &t in &[0.013, 0.3, 0.5, 0.77, 0.999] {
            let j = s.jet::<9>(t).derivatives();
            // Rounding bound of evaluating the monomial form on [0, 1]:
            // eps · Σ |a_i| i!/(i−n)! (the coefficients reach 1.6e5 and cancel).
            let bound = |n: usize| -> f64 {
                s.coefficients()
                    .iter()
                    .enumerate()
                    .filter(|(i, _)| *i >= n)
                    .map(|(i, a)| a.abs() * (0..n).map(|j| (i - j) as f64).product::<f64>())
                    .sum::<f64>()
                    * 64.0
                    * f64::EPSILON
            };
            for (n, &jn) in j.iter().enumerate() {
                let d = s.derivative(n, t);
                assert!((jn - d).abs() <= bound(n), "n={n} t={t}");
            }
            let h = 1e-5;
            for n in 0..6 {
                let fd = (s.derivative(n, t + h) - s.derivative(n, t - h)) / (2.0 * h);
                let d = s.derivative(n + 1, t);
                let scale = 1.0 + d.abs() + s.derivative(n, t).abs();
                let tol = 1e-6 * scale + bound(n) / h;
                assert!((fd - d).abs() <= tol, "n={n} t={t}: {fd} vs {d}");
            }
        }
    }

    /// The compile-time-degree lane chains and the scalar zero-padded chains perform the
    /// same operations after the padding's exact zeros: the same bits.
    #[test]
    fn fixed_degree_lane_jets_are_the_scalar_jets_bit_for_bit() {
        for k in 1..=7 {
            let s = Smoothstep::new(k);
            for i in 0..64 {
                let t: [f64; 8] = std::array::from_fn(|l| ((i * 8 + l) as f64 * 0.618_034).fract());
                let lanes = s.jet_lanes::<7, 8>(&t);
                for l in 0..8 {
                    let j = s.jet_unclamped::<7>(t[l]);
                    for n in 0..7 {
                        assert_eq!(
                            lanes[n][l].to_bits(),
                            j.0[n].to_bits(),
                            "k={k} τ={} n={n}",
                            t[l]
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn lane_jets_equal_scalar_jets() {
        for k in [3, 7] {
            let s = Smoothstep::new(k);
            let t = [0.01, 0.1, 0.2, 0.3, 0.5, 0.7, 0.9, 0.99];
            let lanes = s.jet_lanes::<7, 8>(&t);
            for l in 0..8 {
                let j = taylor_shift::<7>(s.coefficients(), t[l]);
                for n in 0..7 {
                    // Both are rounded evaluations of a cancelling sum: compare within the
                    // rounding bound eps · Σ_i |a_i| C(i, n).
                    let bound: f64 = s
                        .coefficients()
                        .iter()
                        .enumerate()
                        .filter(|(i, _)| *i >= n)
                        .map(|(i, a)| a.abs() * binomial(i as i128, n as i128) as f64)
                        .sum();
                    assert!(
                        (lanes[n][l] - j.0[n]).abs() <= 64.0 * f64::EPSILON * bound,
                        "k={k} n={n} l={l}"
                    );
                }
            }
        }
    }

    #[test]
    fn inverse_is_exact() {
        let s = Smoothstep::new(7);
        for &v in &[0.0, 1e-9, 0.1, 0.4, 0.5, 0.9, 1.0] {
            let t = s.inverse(v);
            // s itself is evaluated to ~1e-11 absolute (coefficients up to 1.6e5 cancel).
            assert!((s.value(t) - v).abs() < 1e-10, "v={v}");
        }
        assert_eq!(s.inverse(0.5), 0.5);
    }

    #[test]
    fn held_constant_outside() {
        let s = Smoothstep::new(3);
        assert_eq!(s.value(-1.0), 0.0);
        assert_eq!(s.value(2.0), 1.0);
        assert_eq!(s.derivative(1, 2.0), 0.0);
    }
}
