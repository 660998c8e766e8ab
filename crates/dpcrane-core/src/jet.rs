//! Truncated Taylor (jet) arithmetic: the only place where derivatives are formed.
//!
//! A [`Jet<N>`] holds the Taylor coefficients `c[k] = f⁽ᵏ⁾(t₀) / k!`, k = 0…N−1, of a
//! function at one point. Sums, products and quotients of jets are the jets of the sums,
//! products and quotients of the functions (Leibniz rule, truncated at order N−1), so a
//! formula written once in jets yields exact derivatives of every order it carries:
//!
//! (f·g)_k = Σ_{i=0}^{k} f_i g_{k−i},  (f/g)_k = (f_k − Σ_{i=1}^{k} g_i (f/g)_{k−i}) / g_0,
//! (f′)_k = (k+1) f_{k+1}.
//!
//! After [`Jet::derivative`] the top coefficient is unknown and set to zero: a jet that went
//! through `m` derivatives carries only its first `N − m` coefficients exactly. Callers
//! track that count (see [`crate::flatness`]).

use std::ops::{Add, Div, Mul, Neg, Sub};

/// Truncated Taylor series of order N−1 (N coefficients).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Jet<const N: usize>(pub [f64; N]);

impl<const N: usize> Jet<N> {
    /// The jet of a constant.
    #[inline(always)]
    pub fn constant(c: f64) -> Self {
        let mut a = [0.0; N];
        a[0] = c;
        Jet(a)
    }

    /// Builds a jet from derivatives `d[k] = f⁽ᵏ⁾` (divides by k!).
    #[inline(always)]
    pub fn from_derivatives(d: [f64; N]) -> Self {
        let mut a = d;
        let mut fact = 1.0;
        for (k, v) in a.iter_mut().enumerate() {
            if k > 1 {
                fact *= k as f64;
            }
            *v /= fact;
        }
        Jet(a)
    }

    /// The derivatives `f⁽ᵏ⁾ = k! c[k]`.
    #[inline(always)]
    pub fn derivatives(&self) -> [f64; N] {
        let mut a = self.0;
        let mut fact = 1.0;
        for (k, v) in a.iter_mut().enumerate() {
            if k > 1 {
                fact *= k as f64;
            }
            *v *= fact;
        }
        a
    }

    /// The k-th derivative `k! c[k]`.
    #[inline(always)]
    pub fn derivative_value(&self, k: usize) -> f64 {
        let mut fact = 1.0;
        for i in 2..=k {
            fact *= i as f64;
        }
        self.0[k] * fact
    }

    /// The value `c[0]`.
    #[inline(always)]
    pub fn value(&self) -> f64 {
        self.0[0]
    }

    /// The jet of the derivative; its top coefficient is unknown and set to zero.
    #[inline(always)]
    pub fn derivative(&self) -> Self {
        let mut a = [0.0; N];
        for k in 0..N - 1 {
            a[k] = (k + 1) as f64 * self.0[k + 1];
        }
        Jet(a)
    }

    /// Multiplies every coefficient by `s`.
    #[inline(always)]
    pub fn scale(&self, s: f64) -> Self {
        let mut a = self.0;
        for v in a.iter_mut() {
            *v *= s;
        }
        Jet(a)
    }

    /// Adds a constant to the value.
    #[inline(always)]
    pub fn add_constant(&self, c: f64) -> Self {
        let mut a = self.0;
        a[0] += c;
        Jet(a)
    }

    /// Rescales the time variable: if `self` is the jet of f(τ) and t = T τ, returns the jet
    /// of f as a function of t (coefficient k divided by Tᵏ).
    #[inline(always)]
    pub fn rescale_time(&self, period: f64) -> Self {
        let inv = 1.0 / period;
        let mut a = self.0;
        let mut p = 1.0;
        for v in a.iter_mut() {
            *v *= p;
            p *= inv;
        }
        Jet(a)
    }

    /// The first M coefficients (M ≤ N).
    #[inline(always)]
    pub fn truncate<const M: usize>(&self) -> Jet<M> {
        let mut a = [0.0; M];
        a.copy_from_slice(&self.0[..M]);
        Jet(a)
    }
}

impl<const N: usize> Jet<N> {
    /// The jet of √f (f₀ > 0): s₀ = √f₀, s_k = (f_k − Σ_{i=1}^{k−1} s_i s_{k−i}) / (2 s₀),
    /// from s² = f.
    #[inline(always)]
    pub fn sqrt(&self) -> Self {
        let mut s = [0.0; N];
        s[0] = self.0[0].sqrt();
        let inv = 0.5 / s[0];
        for k in 1..N {
            let mut r = self.0[k];
            for i in 1..k {
                r -= s[i] * s[k - i];
            }
            s[k] = r * inv;
        }
        Jet(s)
    }

    /// The jet of atan f: (atan f)′ = f′/(1 + f²), integrated term by term from
    /// atan f₀. The top coefficient of f′ is unknown ([`Jet::derivative`]), but the
    /// integral's coefficient k only takes the quotient's coefficient k − 1 ≤ N − 2, so
    /// every coefficient of the result is exact.
    #[inline(always)]
    pub fn atan(&self) -> Self {
        let q = self.derivative() / (*self * *self + 1.0);
        let mut a = [0.0; N];
        a[0] = self.0[0].atan();
        for k in 1..N {
            a[k] = q.0[k - 1] / k as f64;
        }
        Jet(a)
    }
}

impl<const N: usize> Add for Jet<N> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        let mut a = self.0;
        for k in 0..N {
            a[k] += o.0[k];
        }
        Jet(a)
    }
}

impl<const N: usize> Sub for Jet<N> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        let mut a = self.0;
        for k in 0..N {
            a[k] -= o.0[k];
        }
        Jet(a)
    }
}

impl<const N: usize> Neg for Jet<N> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        self.scale(-1.0)
    }
}

impl<const N: usize> Mul for Jet<N> {
    type Output = Self;
    /// Cauchy product truncated at order N−1 (Leibniz rule).
    #[inline(always)]
    fn mul(self, o: Self) -> Self {
        let mut a = [0.0; N];
        for k in 0..N {
            let mut s = 0.0;
            for i in 0..=k {
                s += self.0[i] * o.0[k - i];
            }
            a[k] = s;
        }
        Jet(a)
    }
}

impl<const N: usize> Div for Jet<N> {
    type Output = Self;
    /// Quotient by the recurrence q_k = (f_k − Σ_{i≥1} g_i q_{k−i}) / g_0.
    #[inline(always)]
    fn div(self, o: Self) -> Self {
        let inv = 1.0 / o.0[0];
        let mut q = [0.0; N];
        for k in 0..N {
            let mut s = self.0[k];
            for i in 1..=k {
                s -= o.0[i] * q[k - i];
            }
            q[k] = s * inv;
        }
        Jet(q)
    }
}

impl<const N: usize> Mul<f64> for Jet<N> {
    type Output = Self;
    #[inline(always)]
    fn mul(self, s: f64) -> Self {
        self.scale(s)
    }
}

impl<const N: usize> Sub<f64> for Jet<N> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, c: f64) -> Self {
        self.add_constant(-c)
    }
}

impl<const N: usize> Add<f64> for Jet<N> {
    type Output = Self;
    #[inline(always)]
    fn add(self, c: f64) -> Self {
        self.add_constant(c)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn poly_jet(coeffs: &[f64], t: f64) -> Jet<6> {
        // Jet of Σ a_i t^i at t by direct derivative formulas.
        let mut d = [0.0; 6];
        for (k, dk) in d.iter_mut().enumerate() {
            for (i, &a) in coeffs.iter().enumerate() {
                if i >= k {
                    let mut f = 1.0;
                    for j in 0..k {
                        f *= (i - j) as f64;
                    }
                    *dk += a * f * t.powi((i - k) as i32);
                }
            }
        }
        Jet::from_derivatives(d)
    }

    #[test]
    fn product_and_quotient_match_closed_forms() {
        // f = sin-free check: f = 1 + 2t + t^3, g = 3 - t + t^2 at t = 0.7
        let t = 0.7;
        let f = poly_jet(&[1.0, 2.0, 0.0, 1.0], t);
        let g = poly_jet(&[3.0, -1.0, 1.0], t);
        let fg = poly_jet(&[3.0, 5.0, -1.0, 5.0, -1.0, 1.0], t);
        let p = f * g;
        for k in 0..6 {
            assert!((p.0[k] - fg.0[k]).abs() < 1e-12, "k={k}");
        }
        let q = p / g;
        for k in 0..6 {
            assert!((q.0[k] - f.0[k]).abs() < 1e-12, "k={k}");
        }
    }

    #[test]
    fn quotient_matches_series_of_reciprocal() {
        // 1/(1 - t) at t0 = 0 has all Taylor coefficients 1.
        let one = Jet::<6>::constant(1.0);
        let g = Jet([1.0, -1.0, 0.0, 0.0, 0.0, 0.0]);
        let r = one / g;
        for k in 0..6 {
            assert!((r.0[k] - 1.0).abs() < 1e-15);
        }
    }

    #[test]
    fn derivative_shifts_coefficients() {
        let f = poly_jet(&[0.0, 0.0, 0.0, 0.0, 1.0], 0.5); // t^4
        let d = f.derivative(); // 4 t^3
        let expect = poly_jet(&[0.0, 0.0, 0.0, 4.0], 0.5);
        for k in 0..5 {
            assert!((d.0[k] - expect.0[k]).abs() < 1e-14);
        }
        assert_eq!(d.0[5], 0.0);
        let back = Jet::<6>::from_derivatives(f.derivatives());
        assert_eq!(back, f);
    }

    /// √f and atan f of a polynomial f against the closed forms' values and against
    /// central differences of the plain f64 functions (derivatives 1…3).
    #[test]
    fn sqrt_and_atan_match_f64_and_finite_differences() {
        let c = [1.3, -0.7, 0.4, 0.9, -0.2];
        let f = |t: f64| c.iter().rev().fold(0.0, |a, &ci| a * t + ci);
        for &t in &[0.1, 0.45, 0.8] {
            let j = poly_jet(&c, t);
            for (jet, g) in [
                (j.sqrt(), (|v: f64| v.sqrt()) as fn(f64) -> f64),
                (j.atan(), |v: f64| v.atan()),
            ] {
                let h = |t: f64| g(f(t));
                assert!((jet.value() - h(t)).abs() <= 1e-15, "value at {t}");
                let d = jet.derivatives();
                let e = 1e-3;
                // Central differences, once Richardson-extrapolated (error O(e⁴)).
                let d1 = |e: f64| (h(t + e) - h(t - e)) / (2.0 * e);
                let d2 = |e: f64| (h(t + e) - 2.0 * h(t) + h(t - e)) / (e * e);
                let d3 = |e: f64| {
                    (h(t + 2.0 * e) - 2.0 * h(t + e) + 2.0 * h(t - e) - h(t - 2.0 * e))
                        / (2.0 * e * e * e)
                };
                let rich = |d: &dyn Fn(f64) -> f64| (4.0 * d(e / 2.0) - d(e)) / 3.0;
                assert!((d[1] - rich(&d1)).abs() <= 1e-9, "1st at {t}");
                assert!((d[2] - rich(&d2)).abs() <= 1e-6, "2nd at {t}");
                assert!((d[3] - rich(&d3)).abs() <= 1e-4, "3rd at {t}");
            }
        }
        // Identities: √f·√f = f and tan(atan f) via atan's derivative 1/(1 + f²).
        let j = poly_jet(&c, 0.3);
        let sq = j.sqrt() * j.sqrt();
        for k in 0..6 {
            assert!(
                (sq.0[k] - j.0[k]).abs() <= 1e-14 * (1.0 + j.0[k].abs()),
                "k={k}"
            );
        }
        let back = j.atan().derivative() * (j * j + 1.0);
        let jd = j.derivative();
        for k in 0..5 {
            assert!((back.0[k] - jd.0[k]).abs() <= 1e-13, "k={k}");
        }
    }

    #[test]
    fn rescale_time_divides_by_powers() {
        let j = Jet([1.0, 1.0, 1.0, 1.0, 1.0, 1.0]).rescale_time(2.0);
        assert_eq!(j.0, [1.0, 0.5, 0.25, 0.125, 0.0625, 0.03125]);
    }
}
