//! Clamped B-spline curves in normalized time τ ∈ [0, 1] with exact derivatives.
//!
//! X(τ) = Σ_{j=0}^{n−1} c_j B_{j,p}(τ), with the Cox–de Boor recursion
//!
//! B_{j,0}(τ) = [t_j ≤ τ < t_{j+1}],
//! B_{j,p}(τ) = (τ − t_j)/(t_{j+p} − t_j) B_{j,p−1}(τ) + (t_{j+p+1} − τ)/(t_{j+p+1} − t_{j+1}) B_{j+1,p−1}(τ),
//!
//! on the clamped knot vector t_0 = … = t_p = 0 < t_{p+1} < … < t_{n−1} < t_n = … = t_{n+p} = 1
//! (uniform interior knots by default). The basis is a partition of unity, each B_{j,p}
//! is nonzero on at most p+1 knot spans, and with simple interior knots X is C^{p−1}.
//! Clamping gives X(0) = c_0, X(1) = c_{n−1}, and the k-th derivative at τ = 0 (τ = 1)
//! depends only on c_0…c_k (c_{n−1−k}…c_{n−1}); in particular X⁽¹⁾ = … = X⁽ᵐ⁾ = 0 at τ = 0
//! exactly when c_0 = c_1 = … = c_m (m ≤ p), which is how the optimal planner imposes
//! the rest conditions (33).
//!
//! Derivatives of the basis functions come from the derivative recursion of Piegl &
//! Tiller, *The NURBS Book*, algorithm A2.3 (d/dτ B_{j,p} = p [B_{j,p−1}/(t_{j+p} − t_j) −
//! B_{j+1,p−1}/(t_{j+p+1} − t_{j+1})]), exact to rounding for every order; orders above p
//! are zero. Outside [0, 1] the curve is held constant (c_0 before, c_{n−1} after), like
//! [`crate::basis::Smoothstep`].

use crate::error::{Error, Result, Violation};
use crate::jet::Jet;

/// Largest supported degree p.
pub const MAX_DEGREE: usize = 15;

/// A clamped B-spline basis on [0, 1]: degree and knot vector.
#[derive(Debug, Clone, PartialEq)]
pub struct BSplineBasis {
    degree: usize,
    /// n + p + 1 knots, clamped (p+1 zeros, p+1 ones), nondecreasing.
    knots: Vec<f64>,
    /// Number of basis functions n.
    count: usize,
}

/// Taylor coefficients (derivative k divided by k!) of the nonzero basis functions at one
/// τ: `jets[i]` belongs to basis function `first + i`, for `i < len`.
#[derive(Debug, Clone, Copy)]
pub struct BasisJets<const N: usize> {
    /// Index of the first nonzero basis function.
    pub first: usize,
    /// Number of entries used (p + 1 inside [0, 1], 1 outside).
    pub len: usize,
    /// The jets; entries at `len` and above are zero.
    pub jets: [Jet<N>; MAX_DEGREE + 1],
}

/// Values and derivatives of the nonzero basis functions at one τ:
/// `values[k][i]` = d^k B_{first+i} / dτ^k.
#[derive(Debug, Clone, PartialEq)]
pub struct BasisRows {
    /// Index of the first nonzero basis function.
    pub first: usize,
    /// `values[k][i]` for derivative order k = 0…order and i = 0…p.
    pub values: Vec<Vec<f64>>,
}

fn invalid(field: &str, value: f64, rule: &str) -> Error {
    Error::Invalid(vec![Violation::number(field, value, rule)])
}

impl BSplineBasis {
    /// The clamped basis of degree `degree` with `count` functions and uniform interior
    /// knots (count − degree knot spans of width 1/(count − degree)).
    pub fn uniform(degree: usize, count: usize) -> Result<Self> {
        if !(1..=MAX_DEGREE).contains(&degree) {
            return Err(invalid(
                "degree",
                degree as f64,
                "B-spline degree must be in 1..=15",
            ));
        }
        if count < degree + 1 {
            return Err(invalid(
                "count",
                count as f64,
                "a B-spline basis needs at least degree + 1 functions",
            ));
        }
        let spans = count - degree;
        let mut knots = vec![0.0; degree + 1];
        for i in 1..spans {
            knots.push(i as f64 / spans as f64);
        }
        knots.extend(std::iter::repeat_n(1.0, degree + 1));
        Ok(Self {
            degree,
            knots,
            count,
        })
    }

    /// A clamped basis from an explicit knot vector (p+1 zeros first, p+1 ones last,
    /// nondecreasing, interior knots in (0, 1)).
    pub fn with_knots(degree: usize, knots: Vec<f64>) -> Result<Self> {
        if !(1..=MAX_DEGREE).contains(&degree) {
            return Err(invalid(
                "degree",
                degree as f64,
                "B-spline degree must be in 1..=15",
            ));
        }
        let m = knots.len();
        if m < 2 * degree + 2 {
            return Err(invalid(
                "knots",
                m as f64,
                "a clamped knot vector needs at least 2·(degree + 1) knots",
            ));
        }
        let clamped = knots[..=degree].iter().all(|&k| k == 0.0)
            && knots[m - degree - 1..].iter().all(|&k| k == 1.0);
        let sorted = knots.windows(2).all(|w| w[0] <= w[1]);
        let interior_ok = knots[degree + 1..m - degree - 1]
            .iter()
            .all(|&k| k > 0.0 && k < 1.0);
        if !(clamped && sorted && interior_ok) {
            return Err(invalid(
                "knots",
                m as f64,
                "knots must be clamped (degree+1 zeros, degree+1 ones), nondecreasing, interior in (0, 1)",
            ));
        }
        Ok(Self {
            degree,
            count: m - degree - 1,
            knots,
        })
    }

    /// Degree p.
    pub fn degree(&self) -> usize {
        self.degree
    }

    /// Number of basis functions n.
    pub fn len(&self) -> usize {
        self.count
    }

    /// Always false (a basis has at least p + 1 ≥ 2 functions).
    pub fn is_empty(&self) -> bool {
        self.count == 0
    }

    /// The knot vector.
    pub fn knots(&self) -> &[f64] {
        &self.knots
    }

    /// Greville abscissae (t_{j+1} + … + t_{j+p}) / p: where basis function j "sits".
    pub fn greville(&self) -> Vec<f64> {
        let p = self.degree;
        (0..self.count)
            .map(|j| self.knots[j + 1..=j + p].iter().sum::<f64>() / p as f64)
            .collect()
    }

    /// Knot span index i with t_i ≤ τ < t_{i+1}, p ≤ i ≤ n − 1 (τ = 1 → n − 1).
    #[inline]
    pub fn span(&self, tau: f64) -> usize {
        let p = self.degree;
        let n = self.count;
        if tau >= self.knots[n] {
            return n - 1;
        }
        if tau <= self.knots[p] {
            return p;
        }
        // Binary search in [p, n): largest i with knots[i] <= tau.
        let (mut lo, mut hi) = (p, n);
        while hi - lo > 1 {
            let mid = (lo + hi) / 2;
            if self.knots[mid] <= tau {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        lo
    }

    /// Derivatives 0…`nd` (nd ≤ p) of the p+1 nonzero basis functions at τ ∈ [0, 1]
    /// in span `i` (algorithm A2.3): `out[k][r]` = d^k B_{i−p+r}/dτ^k.
    #[inline]
    fn ders(&self, i: usize, tau: f64, nd: usize, out: &mut [[f64; MAX_DEGREE + 1]]) {
        const M: usize = MAX_DEGREE + 1;
        let p = self.degree;
        let u = &self.knots;
        let mut ndu = [[0.0f64; M]; M];
        let mut left = [0.0f64; M];
        let mut right = [0.0f64; M];
        ndu[0][0] = 1.0;
        for j in 1..=p {
            left[j] = tau - u[i + 1 - j];
            right[j] = u[i + j] - tau;
            let mut saved = 0.0;
            for r in 0..j {
                ndu[j][r] = right[r + 1] + left[j - r];
                let temp = ndu[r][j - 1] / ndu[j][r];
                ndu[r][j] = saved + right[r + 1] * temp;
                saved = left[j - r] * temp;
            }
            ndu[j][j] = saved;
        }
        for j in 0..=p {
            out[0][j] = ndu[j][p];
        }
        let mut a = [[0.0f64; M]; 2];
        for r in 0..=p {
            let (mut s1, mut s2) = (0usize, 1usize);
            a[0][0] = 1.0;
            for k in 1..=nd {
                let mut d = 0.0;
                let rk = r as isize - k as isize;
                let pk = p - k;
                if rk >= 0 {
                    let rk = rk as usize;
                    a[s2][0] = a[s1][0] / ndu[pk + 1][rk];
                    d = a[s2][0] * ndu[rk][pk];
                }
                let j1: usize = if rk >= -1 { 1 } else { (-rk) as usize };
                let j2: usize = if r as isize - 1 <= pk as isize {
                    k - 1
                } else {
                    p - r
                };
                for j in j1..=j2 {
                    let idx = (rk + j as isize) as usize;
                    a[s2][j] = (a[s1][j] - a[s1][j - 1]) / ndu[pk + 1][idx];
                    d += a[s2][j] * ndu[idx][pk];
                }
                if r <= pk {
                    a[s2][k] = -a[s1][k - 1] / ndu[pk + 1][r];
                    d += a[s2][k] * ndu[r][pk];
                }
                out[k][r] = d;
                std::mem::swap(&mut s1, &mut s2);
            }
        }
        let mut f = p as f64;
        for k in 1..=nd {
            for j in 0..=p {
                out[k][j] *= f;
            }
            f *= (p - k) as f64;
        }
    }

    /// Taylor jets (orders 0…N−1) of the nonzero basis functions at τ. Outside [0, 1] the
    /// basis is held: only the first (τ < 0) or last (τ > 1) function is nonzero, = 1.
    #[inline]
    pub fn jets<const N: usize>(&self, tau: f64) -> BasisJets<N> {
        let mut out = BasisJets {
            first: 0,
            len: 1,
            jets: [Jet([0.0; N]); MAX_DEGREE + 1],
        };
        if !(0.0..=1.0).contains(&tau) {
            out.first = if tau > 1.0 { self.count - 1 } else { 0 };
            out.jets[0] = Jet::constant(1.0);
            return out;
        }
        let p = self.degree;
        let i = self.span(tau);
        let nd = N.saturating_sub(1).min(p);
        let mut d = [[0.0f64; MAX_DEGREE + 1]; MAX_DEGREE + 1];
        self.ders(i, tau, nd, &mut d);
        out.first = i - p;
        out.len = p + 1;
        let mut fact = 1.0;
        for k in 0..=nd {
            if k > 1 {
                fact *= k as f64;
            }
            for r in 0..=p {
                out.jets[r].0[k] = d[k][r] / fact;
            }
        }
        out
    }

    /// Values and derivatives 0…`order` of the nonzero basis functions at τ (the rows the
    /// optimal planner's LP is built from). Orders above p are zero rows.
    pub fn rows(&self, tau: f64, order: usize) -> BasisRows {
        let p = self.degree;
        if !(0.0..=1.0).contains(&tau) {
            let mut values = vec![vec![0.0; 1]; order + 1];
            values[0][0] = 1.0;
            return BasisRows {
                first: if tau > 1.0 { self.count - 1 } else { 0 },
                values,
            };
        }
        let i = self.span(tau);
        let nd = order.min(p);
        let mut d = [[0.0f64; MAX_DEGREE + 1]; MAX_DEGREE + 1];
        self.ders(i, tau, nd, &mut d);
        let values = (0..=order)
            .map(|k| {
                if k <= nd {
                    d[k][..=p].to_vec()
                } else {
                    vec![0.0; p + 1]
                }
            })
            .collect();
        BasisRows {
            first: i - p,
            values,
        }
    }
}

/// A clamped B-spline curve X(τ) = Σ c_j B_j(τ) on [0, 1], held constant outside.
#[derive(Debug, Clone, PartialEq)]
pub struct BSplineCurve {
    basis: BSplineBasis,
    coeffs: Vec<f64>,
    /// Per knot span i (index i − p): the Taylor coefficients X⁽ᵏ⁾(t_i)/k!, k = 0…p, of
    /// the span's polynomial at its left knot (zero for empty spans).
    pieces: Vec<[f64; MAX_DEGREE + 1]>,
}

impl BSplineCurve {
    /// A curve from a basis and its n coefficients (control values).
    pub fn new(basis: BSplineBasis, coeffs: Vec<f64>) -> Result<Self> {
        if coeffs.len() != basis.len() {
            return Err(invalid(
                "coefficients",
                coeffs.len() as f64,
                &format!("must have one entry per basis function ({})", basis.len()),
            ));
        }
        if let Some(c) = coeffs.iter().find(|c| !c.is_finite()) {
            return Err(invalid("coefficients", *c, "must be finite"));
        }
        let p = basis.degree;
        let n = basis.count;
        let mut pieces = vec![[0.0; MAX_DEGREE + 1]; n - p];
        let mut d = [[0.0f64; MAX_DEGREE + 1]; MAX_DEGREE + 1];
        for i in p..n {
            let t = basis.knots[i];
            if basis.knots[i + 1] <= t {
                continue;
            }
            // A span whose p + 1 coefficients are equal is that constant (partition of
            // unity): exactly, also on a narrow span, where the basis derivatives
            // ~ (p/width)^k would leave rounding noise in the Taylor coefficients (a plan
            // held at rest, `optimal::coopt::held`).
            let c0 = coeffs[i - p];
            if coeffs[i - p..=i].iter().all(|&c| c == c0) {
                pieces[i - p][0] = c0;
                continue;
            }
            basis.ders(i, t, p, &mut d);
            let mut fact = 1.0;
            for k in 0..=p {
                if k > 1 {
                    fact *= k as f64;
                }
                let mut v = 0.0;
                for r in 0..=p {
                    v += coeffs[i - p + r] * d[k][r];
                }
                pieces[i - p][k] = v / fact;
            }
        }
        Ok(Self {
            basis,
            coeffs,
            pieces,
        })
    }

    /// The basis.
    pub fn basis(&self) -> &BSplineBasis {
        &self.basis
    }

    /// The coefficients c_0…c_{n−1}.
    pub fn coefficients(&self) -> &[f64] {
        &self.coeffs
    }

    /// Degree p.
    pub fn degree(&self) -> usize {
        self.basis.degree
    }

    /// Taylor jet (τ-derivatives 0…N−1 divided by k!) at τ; constant outside [0, 1]
    /// (at τ = 0 and τ = 1 the one-sided derivatives from inside). Evaluated from the
    /// span's polynomial (Taylor shift from its left knot, exact to rounding).
    #[inline]
    pub fn jet<const N: usize>(&self, tau: f64) -> Jet<N> {
        if tau < 0.0 || tau.is_nan() {
            return Jet::constant(self.coeffs[0]);
        }
        if tau > 1.0 {
            return Jet::constant(self.coeffs[self.coeffs.len() - 1]);
        }
        let i = self.basis.span(tau);
        let p = self.basis.degree;
        let h = tau - self.basis.knots[i];
        crate::basis::smoothstep::taylor_shift::<N>(&self.pieces[i - p][..=p], h)
    }

    /// Taylor jet from the basis functions directly (Σ c_j B_j jets); the same values as
    /// [`BSplineCurve::jet`] up to rounding, kept as a cross-check.
    pub fn jet_from_basis<const N: usize>(&self, tau: f64) -> Jet<N> {
        if tau < 0.0 {
            return Jet::constant(self.coeffs[0]);
        }
        if tau > 1.0 {
            return Jet::constant(self.coeffs[self.coeffs.len() - 1]);
        }
        let b = self.basis.jets::<N>(tau);
        let mut out = [0.0; N];
        for r in 0..b.len {
            let c = self.coeffs[b.first + r];
            for k in 0..N {
                out[k] += c * b.jets[r].0[k];
            }
        }
        Jet(out)
    }

    /// Value X(τ).
    pub fn value(&self, tau: f64) -> f64 {
        self.jet::<1>(tau).0[0]
    }

    /// The first τ ∈ [0, 1] at which X reaches `x`, to machine precision; works for
    /// non-monotone curves (a tangential touch counts as reaching).
    ///
    /// When X never reaches `x`: 0 if `x` lies behind the start (on the other side of
    /// X(0) than X(1)), else 1 — for a monotone curve the same clamping as
    /// [`crate::basis::Smoothstep::inverse`].
    pub fn crossing(&self, x: f64) -> f64 {
        let f = |t: f64| self.value(t) - x;
        let f0 = f(0.0);
        if f0 == 0.0 {
            return 0.0;
        }
        let s0 = f0.signum();
        let x0 = self.coeffs[0];
        let x1 = self.coeffs[self.coeffs.len() - 1];
        // Scan 8 sub-intervals per knot span; inside each, also look for a local minimum
        // of s0·f (a touch without sign change at the samples).
        let spans = self.basis.count - self.basis.degree;
        let m = 8 * spans.max(1);
        let g = |t: f64| s0 * f(t);
        let dg = |t: f64| s0 * self.jet::<2>(t).0[1];
        let mut a = 0.0;
        for i in 1..=m {
            let b = i as f64 / m as f64;
            let gb = g(b);
            if gb <= 0.0 {
                return bracketed_root(&f, a, b);
            }
            // g > 0 at both ends: a minimum inside needs g′(a) < 0 < g′(b).
            if dg(a) < 0.0 && dg(b) > 0.0 {
                let (mut lo, mut hi) = (a, b);
                for _ in 0..100 {
                    let mid = 0.5 * (lo + hi);
                    if dg(mid) < 0.0 {
                        lo = mid;
                    } else {
                        hi = mid;
                    }
                    if hi - lo <= 4.0 * f64::EPSILON {
                        break;
                    }
                }
                let tm = 0.5 * (lo + hi);
                if g(tm) <= 0.0 {
                    return bracketed_root(&f, a, tm);
                }
            }
            a = b;
        }
        let behind = (x - x0) * (x1 - x0) < 0.0;
        if behind {
            0.0
        } else {
            1.0
        }
    }
}

/// The crossing inside [a, b], where f(a) has the start's sign and f(b) is zero or of
/// the other sign: bisection to machine precision (about 60 steps), returning the end at
/// which the level is reached.
fn bracketed_root(f: &impl Fn(f64) -> f64, a: f64, b: f64) -> f64 {
    let s0 = f(a).signum();
    let (mut lo, mut hi) = (a, b);
    for _ in 0..200 {
        let mid = 0.5 * (lo + hi);
        if mid <= lo || mid >= hi {
            break;
        }
        if s0 * f(mid) > 0.0 {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    hi
}

#[cfg(test)]
mod tests {
    use super::*;

    fn curve(p: usize, n: usize) -> BSplineCurve {
        let b = BSplineBasis::uniform(p, n).unwrap();
        // A wiggly, non-monotone set of coefficients.
        let c = (0..n)
            .map(|j| (j as f64 * 0.7).sin() + 0.1 * j as f64)
            .collect();
        BSplineCurve::new(b, c).unwrap()
    }

    #[test]
    fn partition_of_unity_and_derivatives_sum_to_zero() {
        for &(p, n) in &[(3, 7), (9, 30), (11, 40), (15, 16)] {
            let b = BSplineBasis::uniform(p, n).unwrap();
            for i in 0..=200 {
                let t = i as f64 / 200.0;
                let j = b.jets::<6>(t);
                let mut s = [0.0; 6];
                for r in 0..j.len {
                    assert!(j.jets[r].0[0] >= -1e-15, "p={p} t={t}");
                    for k in 0..6 {
                        s[k] += j.jets[r].0[k];
                    }
                }
                assert!((s[0] - 1.0).abs() < 1e-13, "p={p} t={t}: {}", s[0]);
                for (k, v) in s.iter().enumerate().skip(1) {
                    // Derivative sums vanish; the individual terms scale like spansᵏ.
                    let scale = ((n - p) as f64).powi(k as i32) * 10f64.powi(k as i32);
                    assert!(v.abs() < 1e-11 * scale, "p={p} t={t} k={k}: {v}");
                }
            }
        }
    }

    #[test]
    fn derivatives_match_finite_differences() {
        let c = curve(9, 30);
        let h = 1e-6;
        for &t in &[0.013, 0.2, 0.37, 0.5, 0.61, 0.9, 0.987] {
            let j = c.jet::<10>(t).derivatives();
            let jp = c.jet::<10>(t + h).derivatives();
            let jm = c.jet::<10>(t - h).derivatives();
            for n in 0..9 {
                let fd = (jp[n] - jm[n]) / (2.0 * h);
                let d = j[n + 1];
                let scale = 1.0 + jp[n].abs().max(jm[n].abs()) + d.abs();
                assert!(
                    (fd - d).abs() <= 1e-6 * scale + 1e-15 * jp[n].abs() / h,
                    "n={n} t={t}: {fd} vs {d}"
                );
            }
            // Order p is piecewise constant; order p+1 and above vanish.
            assert_eq!(c.jet::<12>(t).0[10], 0.0);
            assert_eq!(c.jet::<12>(t).0[11], 0.0);
        }
    }

    /// Scale of the k-th derivative of a basis function: p!/(p−k)! · spansᵏ.
    fn deriv_scale(p: usize, n: usize, k: usize) -> f64 {
        let falling: f64 = (0..k.min(p)).map(|j| (p - j) as f64).product();
        falling * ((n - p) as f64).powi(k as i32)
    }

    #[test]
    fn piecewise_polynomial_jets_match_basis_sums() {
        for &(p, n) in &[(3, 7), (9, 40), (11, 40), (15, 20)] {
            let c = curve(p, n);
            for i in 0..=400 {
                let t = i as f64 / 400.0;
                let a = c.jet::<8>(t).derivatives();
                let b = c.jet_from_basis::<8>(t).derivatives();
                for k in 0..8 {
                    let tol = 1e-12 * deriv_scale(p, n, k) * 10.0;
                    assert!(
                        (a[k] - b[k]).abs() <= tol,
                        "p={p} t={t} k={k}: {} vs {}",
                        a[k],
                        b[k]
                    );
                }
            }
        }
    }

    #[test]
    fn rows_agree_with_jets() {
        let b = BSplineBasis::uniform(9, 25).unwrap();
        for &t in &[0.0, 0.3, 0.77, 1.0] {
            let r = b.rows(t, 7);
            let j = b.jets::<8>(t);
            assert_eq!(r.first, j.first);
            for k in 0..8 {
                for i in 0..=9 {
                    let d = j.jets[i].derivative_value(k);
                    assert!((r.values[k][i] - d).abs() <= 1e-9 * (1.0 + d.abs()));
                }
            }
        }
    }

    #[test]
    fn clamped_end_conditions() {
        let p = 9;
        let n = 30;
        let b = BSplineBasis::uniform(p, n).unwrap();
        let mut c: Vec<f64> = (0..n).map(|j| (j as f64).cos()).collect();
        let cu = BSplineCurve::new(b.clone(), c.clone()).unwrap();
        assert!((cu.value(0.0) - c[0]).abs() < 1e-15);
        assert!((cu.value(1.0) - c[n - 1]).abs() < 1e-15);
        // First derivative at the ends: p (c1 − c0) / t_{p+1}.
        let h = b.knots()[p + 1];
        let d0 = cu.jet::<2>(0.0).0[1];
        assert!((d0 - p as f64 * (c[1] - c[0]) / h).abs() < 1e-10);
        let d1 = cu.jet::<2>(1.0).0[1];
        assert!((d1 - p as f64 * (c[n - 1] - c[n - 2]) / h).abs() < 1e-10);
        // Equal first/last 8 coefficients ⇒ derivatives 1…7 vanish at both ends.
        for j in 0..8 {
            c[j] = 0.25;
            c[n - 1 - j] = 1.75;
        }
        let cu = BSplineCurve::new(b, c).unwrap();
        for (t, v) in [(0.0, 0.25), (1.0, 1.75)] {
            let j = cu.jet::<10>(t).derivatives();
            assert!((j[0] - v).abs() < 1e-14);
            for (k, d) in j.iter().enumerate().take(8).skip(1) {
                // Exactly zero up to the cancellation of terms of size deriv_scale.
                assert!(d.abs() < 1e-13 * deriv_scale(p, n, k), "k={k} at {t}: {d}");
            }
            assert!(j[8].abs() > 1.0, "order 8 is free");
        }
        // Held constant outside.
        assert_eq!(cu.jet::<3>(-0.5).0, [0.25, 0.0, 0.0]);
        assert_eq!(cu.jet::<3>(1.5).0, [1.75, 0.0, 0.0]);
    }

    #[test]
    fn crossing_finds_first_level_for_non_monotone_curves() {
        let c = curve(9, 30);
        for &x in &[0.3, 0.8, 1.2, 2.0] {
            let t = c.crossing(x);
            assert!(
                (c.value(t) - x).abs() < 1e-12,
                "x={x}: X({t}) = {}",
                c.value(t)
            );
            // No earlier sample reaches x.
            let x0 = c.value(0.0);
            for i in 0..1000 {
                let s = t * i as f64 / 1000.0;
                assert!((c.value(s) - x) * (x0 - x) > 0.0, "x={x} s={s}");
            }
        }
        // Monotone curve, levels outside the range.
        let b = BSplineBasis::uniform(9, 20).unwrap();
        let m = BSplineCurve::new(b, (0..20).map(|j| j as f64).collect()).unwrap();
        assert_eq!(m.crossing(-1.0), 0.0);
        assert_eq!(m.crossing(25.0), 1.0);
        let t = m.crossing(9.5);
        assert!((t - 0.5).abs() < 1e-12, "{t}");
    }

    #[test]
    fn crossing_detects_a_tangential_touch() {
        // x = 1 is touched tangentially by a bump between samples; a later real crossing
        // at a higher level must not hide it.
        let b = BSplineBasis::uniform(3, 4).unwrap(); // one span: a cubic Bézier
        let c = BSplineCurve::new(b, vec![0.0, 3.0, -1.0, 2.0]).unwrap();
        // Find the local max of this cubic and use it as the level.
        let mut best = (0.0, f64::NEG_INFINITY);
        for i in 0..=100_000 {
            let t = i as f64 / 100_000.0 * 0.6;
            let v = c.value(t);
            if v > best.1 {
                best = (t, v);
            }
        }
        let level = best.1 - 1e-12;
        let t = c.crossing(level);
        assert!(t < 0.6 && (t - best.0).abs() < 1e-3, "{t} vs {}", best.0);
    }

    #[test]
    fn bad_inputs_are_rejected() {
        assert!(BSplineBasis::uniform(0, 5).is_err());
        assert!(BSplineBasis::uniform(16, 40).is_err());
        assert!(BSplineBasis::uniform(9, 9).is_err());
        let b = BSplineBasis::uniform(3, 6).unwrap();
        assert!(BSplineCurve::new(b.clone(), vec![0.0; 5]).is_err());
        assert!(BSplineCurve::new(b, vec![f64::NAN; 6]).is_err());
        assert!(BSplineBasis::with_knots(2, vec![0.0, 0.0, 0.0, 0.5, 1.0, 1.0, 1.0]).is_ok());
        assert!(BSplineBasis::with_knots(2, vec![0.0, 0.0, 0.1, 0.5, 1.0, 1.0, 1.0]).is_err());
    }
}
