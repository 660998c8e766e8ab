//! Exact derivatives of the six LP quantities with respect to the Taylor coefficients of
//! Y, for the co-optimizer's linearization (`optimal::coopt`).
//!
//! At a fixed Y the quantities are linear in X ([`super::lp::quantity_map`]); in Y they
//! are rational, through ρ = 1/(Y″ − G) and l1 = Y − l2. The derivative with respect to
//! the Taylor coefficient d_k of Y at τ is the tangent of the jet maps of
//! [`crate::flatness::angle_and_trolley_jets`] in the direction e_k (the series with 1 at
//! order k), formed by jet arithmetic (series products, so it is exact to rounding):
//!
//! δden = (e_k)″,  δθ2 = −θ2 δden / den                                   (22)
//! δθ1 = δθ2 − c (δθ2″ − (θ2″/den) δden) / den                          (21)
//! δx = −(e_k θ1 + l1 δθ1) − l2 δθ2                                      (11)
//!
//! with den = Y″ − G; the quantities are then read off as in
//! [`super::lp::signed_quantities`] (x′, x″ = 2·x₂, θ1, θ1′, θ2, θ2′). The derivative
//! with respect to G = gT² is the same tangent with δden = −1 and no e_k term in δx
//! (Y does not move): the time rescale's and the LP's log T column
//! (d/d ln T = 2G ∂/∂G at fixed τ-quantities, [`g_derivatives`]).

use crate::flatness::angle_and_trolley_jets;
use crate::jet::Jet;

/// The six quantities (in [`super::lp::LP_QUANTITIES`] order) of the jets x (X's Taylor
/// coefficients) and θ1, θ2.
#[inline]
fn read(x: &Jet<7>, theta1: &Jet<7>, theta2: &Jet<7>) -> [f64; 6] {
    [
        x.0[1],
        2.0 * x.0[2],
        theta1.0[0],
        theta1.0[1],
        theta2.0[0],
        theta2.0[1],
    ]
}

/// The jets of the maps at one point that every tangent needs: θ2, θ1, den = Y″ − G,
/// θ2″ and l1 = Y − l2.
struct Base<const N: usize> {
    theta2: Jet<N>,
    theta1: Jet<N>,
    den: Jet<N>,
    theta2dd: Jet<N>,
    l1: Jet<N>,
}

impl<const N: usize> Base<N> {
    fn new(x: &Jet<N>, y: &Jet<N>, big_g: f64, c: f64, l2: f64) -> Self {
        let (theta2, theta1, _) = angle_and_trolley_jets(x, y, l2, c, big_g);
        Self {
            theta2,
            theta1,
            den: y.derivative().derivative() - big_g,
            theta2dd: theta2.derivative().derivative(),
            l1: *y - l2,
        }
    }

    /// The tangent (δx, δθ1, δθ2) of the maps for a change δY of Y (`dy`, `None`: Y
    /// fixed) that changes den by `dden` (module docs).
    fn tangent(&self, dy: Option<&Jet<N>>, dden: &Jet<N>, c: f64, l2: f64) -> [Jet<N>; 3] {
        let dtheta2 = -(self.theta2 * *dden / self.den);
        let dtheta2dd = dtheta2.derivative().derivative();
        let dtheta1 =
            dtheta2 - ((dtheta2dd - self.theta2dd / self.den * *dden) / self.den).scale(c);
        let dx = match dy {
            Some(e) => -(*e * self.theta1 + self.l1 * dtheta1) - dtheta2.scale(l2),
            None => -(self.l1 * dtheta1) - dtheta2.scale(l2),
        };
        [dx, dtheta1, dtheta2]
    }
}

/// The unit series e_k.
fn unit<const N: usize>(k: usize) -> Jet<N> {
    let mut e = [0.0; N];
    e[k] = 1.0;
    Jet(e)
}

/// `d[q][k]` = ∂q/∂Y_k: the derivative of quantity q (in [`super::lp::LP_QUANTITIES`]
/// order, τ units) with respect to the Taylor coefficient k (0…6) of Y at one point, for
/// the Taylor coefficients `x` of X and `y` of Y there, G = gT², hook ratio `c`, sling
/// length `l2`.
pub fn y_derivatives(x: &[f64; 7], y: &Jet<7>, big_g: f64, c: f64, l2: f64) -> [[f64; 7]; 6] {
    let base = Base::new(&Jet(*x), y, big_g, c, l2);
    let mut out = [[0.0; 7]; 6];
    for k in 0..7 {
        let e = unit::<7>(k);
        let [dx, dtheta1, dtheta2] = base.tangent(Some(&e), &e.derivative().derivative(), c, l2);
        for (row, v) in out.iter_mut().zip(read(&dx, &dtheta1, &dtheta2)) {
            row[k] = v;
        }
    }
    out
}

/// ∂q/∂G of the six quantities (in [`super::lp::LP_QUANTITIES`] order, τ units) at one
/// point, X and Y fixed (arguments as in [`y_derivatives`]).
pub fn g_derivatives(x: &[f64; 7], y: &Jet<7>, big_g: f64, c: f64, l2: f64) -> [f64; 6] {
    let base = Base::new(&Jet(*x), y, big_g, c, l2);
    let [dx, dtheta1, dtheta2] = base.tangent(None, &Jet::constant(-1.0), c, l2);
    read(&dx, &dtheta1, &dtheta2)
}

/// The trolley jerk in τ units, x‴ = 6·x₃ of (11), and its derivatives with respect to
/// the Taylor coefficients 0…7 of X and of Y at one point (Taylor coefficients 0…7 of
/// both given), and with respect to G: x is linear in X given Y, so ∂x‴/∂X_k is x‴ of the
/// unit series e_k; the Y- and G-derivatives are the tangents of [`y_derivatives`] and
/// [`g_derivatives`] one order higher.
pub fn jerk_derivatives(
    x: &[f64; 8],
    y: &Jet<8>,
    big_g: f64,
    c: f64,
    l2: f64,
) -> (f64, [f64; 8], [f64; 8], f64) {
    let jerk = |xs: &Jet<8>| 6.0 * angle_and_trolley_jets(xs, y, l2, c, big_g).2 .0[3];
    let xj = Jet(*x);
    let value = jerk(&xj);
    let mut dx = [0.0; 8];
    // x is linear in X, but the constant l2 θ-terms vanish with X: x‴(e_k) is the
    // coefficient of X_k (X_0 drops out of every derivative of order ≥ 1).
    for (k, d) in dx.iter_mut().enumerate().skip(1) {
        *d = jerk(&unit(k));
    }
    let base = Base::new(&xj, y, big_g, c, l2);
    let mut dy = [0.0; 8];
    for (k, d) in dy.iter_mut().enumerate() {
        let e = unit::<8>(k);
        *d = 6.0 * base.tangent(Some(&e), &e.derivative().derivative(), c, l2)[0].0[3];
    }
    let dg = 6.0 * base.tangent(None, &Jet::constant(-1.0), c, l2)[0].0[3];
    (value, dx, dy, dg)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optimal::lp::signed_quantities;

    /// An irregular test point: X coefficients 1… in [−1, 1) (X₀ = 0), Y coefficients in
    /// [−0.3, 0.3) about a 2 m depth, c, l2 and a scaled gravity G; the draws in the order
    /// x, y, c, G.
    #[allow(clippy::type_complexity)]
    fn random_point<const N: usize>(
        stream: &mut crate::random::Stream,
    ) -> ([f64; N], [f64; N], f64, f64, f64) {
        let mut x = [0.0; N];
        for v in x.iter_mut().skip(1) {
            *v = 2.0 * stream.uniform() - 1.0;
        }
        let mut y = [0.0; N];
        for v in y.iter_mut() {
            *v = 0.6 * stream.uniform() - 0.3;
        }
        y[0] += 2.0;
        let c = 0.1 + 0.3 * stream.uniform();
        let g = 9.81 * (4.0 + 40.0 * stream.uniform());
        (x, y, c, 0.4, g)
    }

    /// The jerk against the map kernel's (value) and central differences of it.
    #[test]
    fn jerk_derivatives_match_the_kernel_and_central_differences() {
        use crate::kernel::{maps, signed, Inputs, NQ};
        let kernel_jerk = |x: &[f64; 8], y: &[f64; 8], g: f64, c: f64, l2: f64| {
            let m = maps(
                Inputs::from_coefficients_with_jerk(x, y, l2).lanes(),
                g,
                c,
                l2,
            );
            signed::<1, NQ>(&m)[NQ - 1][0]
        };
        let mut stream = crate::random::Stream::new(21, 0);
        for _ in 0..200 {
            let (x, y, c, l2, g) = random_point::<8>(&mut stream);
            let (v, dx, dy, dg) = jerk_derivatives(&x, &Jet(y), g, c, l2);
            let k = kernel_jerk(&x, &y, g, c, l2);
            assert!(
                (v - k).abs() <= 1e-12 * (1.0 + k.abs()),
                "{v} vs kernel {k}"
            );
            for (which, d) in [(0, dx), (1, dy)] {
                for i in 0..8 {
                    let f = |h: f64| {
                        let (mut xx, mut yy) = (x, y);
                        if which == 0 {
                            xx[i] += h;
                        } else {
                            yy[i] += h;
                        }
                        kernel_jerk(&xx, &yy, g, c, l2)
                    };
                    let cd = |h: f64| (f(h) - f(-h)) / (2.0 * h);
                    let fd = (4.0 * cd(5e-4) - cd(1e-3)) / 3.0;
                    assert!(
                        (fd - d[i]).abs() <= 1e-7 * (1.0 + d[i].abs()),
                        "{which} {i}: {} vs {fd}",
                        d[i]
                    );
                }
            }
            let f = |h: f64| kernel_jerk(&x, &y, g + h, c, l2);
            let cd = |h: f64| (f(h) - f(-h)) / (2.0 * h);
            let fd = (4.0 * cd(5e-4 * g) - cd(1e-3 * g)) / 3.0;
            assert!(
                (fd - dg).abs() <= 1e-7 * dg.abs() + 1e-13,
                "G: {dg} vs {fd}"
            );
        }
    }

    /// ∂q/∂G against central differences of the map kernel in G (Richardson), at
    /// irregular points.
    #[test]
    fn g_derivatives_match_central_differences_of_the_kernel() {
        let mut stream = crate::random::Stream::new(22, 0);
        for _ in 0..200 {
            let (x, y, c, l2, g) = random_point::<7>(&mut stream);
            let d = g_derivatives(&x, &Jet(y), g, c, l2);
            let f = |h: f64| signed_quantities(&x, &Jet(y), g + h, c, l2);
            let cd = |h: f64| {
                let (a, b) = (f(h), f(-h));
                std::array::from_fn::<f64, 6, _>(|q| (a[q] - b[q]) / (2.0 * h))
            };
            let (d1, d2) = (cd(1e-3 * g), cd(5e-4 * g));
            for q in 0..6 {
                let fd = (4.0 * d2[q] - d1[q]) / 3.0;
                assert!(
                    (fd - d[q]).abs() <= 1e-7 * d[q].abs() + 1e-13,
                    "q={q}: exact {} vs fd {fd}",
                    d[q]
                );
            }
        }
    }

    /// Against central differences of the map kernel (`signed_quantities`, the LP's and
    /// the dense check's numbers), Richardson-extrapolated, at irregular points.
    #[test]
    fn y_derivatives_match_central_differences_of_the_kernel() {
        let mut stream = crate::random::Stream::new(20, 0);
        for _ in 0..200 {
            let (x, y, c, l2, g) = random_point::<7>(&mut stream);
            let d = y_derivatives(&x, &Jet(y), g, c, l2);
            for k in 0..7 {
                let f = |h: f64| {
                    let mut yy = y;
                    yy[k] += h;
                    signed_quantities(&x, &Jet(yy), g, c, l2)
                };
                let cd = |h: f64| {
                    let (a, b) = (f(h), f(-h));
                    std::array::from_fn::<f64, 6, _>(|q| (a[q] - b[q]) / (2.0 * h))
                };
                let (d1, d2) = (cd(1e-3), cd(5e-4));
                for q in 0..6 {
                    let fd = (4.0 * d2[q] - d1[q]) / 3.0;
                    let scale = 1.0 + d[q][k].abs();
                    assert!(
                        (fd - d[q][k]).abs() <= 1e-7 * scale,
                        "q={q} k={k}: exact {} vs fd {fd}",
                        d[q][k]
                    );
                }
            }
        }
    }
}
