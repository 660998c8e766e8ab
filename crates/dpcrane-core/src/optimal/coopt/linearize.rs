//! The step LP of one SLP iterate: every usage and hard row linearized at a shape and T
//! (the maps' exact Y-derivatives, the moving crossings, the convex-hull rows), with the
//! derivative in ln T of the usage rows for a time step.

use super::*;

impl Setup<'_> {
    /// Gradient entries of a curve's Taylor coefficient k at grid point i over the free
    /// columns starting at `offset`, times `scale`.
    pub(super) fn grad_entries(
        jets: &BasisJets<8>,
        (n, fixed): (usize, usize),
        offset: usize,
        k: usize,
        scale: f64,
        out: &mut Vec<(usize, f64)>,
    ) {
        for r in 0..jets.len {
            let j = jets.first + r;
            if j >= fixed && j < n - fixed {
                let v = jets.jets[r].0[k] * scale;
                if v != 0.0 {
                    out.push((offset + j - fixed, v));
                }
            }
        }
    }

    /// Accumulates `w · (basis row of Taylor order k)` of grid point i into a dense
    /// gradient of the free columns.
    pub(super) fn add_dense(
        dense: &mut [f64],
        jets: &BasisJets<8>,
        (n, fixed): (usize, usize),
        offset: usize,
        coef: &[f64],
    ) {
        for r in 0..jets.len {
            let j = jets.first + r;
            if j >= fixed && j < n - fixed {
                let b = &jets.jets[r].0;
                let v: f64 = (0..8).map(|k| coef[k] * b[k]).sum();
                dense[offset + j - fixed] += v;
            }
        }
    }

    /// The program linearized at a shape and T; with `time_column`, the usage rows carry
    /// their derivative in ln T in the column after the shape's.
    pub(super) fn linearize(&self, sh: &Shape, t: f64, time_column: bool) -> Program {
        let AtT {
            big_g,
            lim,
            hoist,
            jerk,
            c,
            l2,
        } = self.at(t);
        let (nx, ny) = ((self.xb.len(), FIXED_PER_END), (self.yb.len(), self.yfix));
        let yoff = self.nxf;
        let ncols = self.nxf + self.nyf;
        let mut prog = Program::default();
        let mut dense = vec![0.0; ncols];
        for i in 0..self.taus.len() {
            let (xj, yj) = (&self.xjets[i], &self.yjets[i]);
            let xt = Self::taylor(xj, &sh.xi);
            let yt = Self::taylor(yj, &sh.y);
            let x8: [f64; 8] = std::array::from_fn(|k| xt[k] * self.span);
            let x = first7(&x8);
            let y = Jet(first7(&yt));
            let q = signed_quantities(&x, &y, big_g, c, l2);
            let m = quantity_map(&y, big_g, c, l2);
            let dy = y_derivatives(&x, &y, big_g, c, l2);
            let dg = if time_column {
                g_derivatives(&x, &y, big_g, c, l2)
            } else {
                [0.0; 6]
            };
            if let Some(l) = jerk {
                // The trolley jerk x‴ (11) one Taylor order higher.
                let (v, djx, djy, djg) = jerk_derivatives(&x8, &Jet(yt), big_g, c, l2);
                dense.iter_mut().for_each(|v| *v = 0.0);
                let cx: [f64; 8] = std::array::from_fn(|k| self.span * djx[k] / l);
                Self::add_dense(&mut dense, xj, nx, 0, &cx);
                let cy: [f64; 8] = std::array::from_fn(|k| djy[k] / l);
                Self::add_dense(&mut dense, yj, ny, yoff, &cy);
                let mut grad = nonzero(&dense);
                // d/d ln T at fixed τ: 2G ∂/∂G, and the limit's T³.
                if time_column {
                    grad.push((ncols, (2.0 * big_g * djg - 3.0 * v) / l));
                }
                prog.usage.push(LinRow {
                    one_sided: false,
                    group: LP_QUANTITIES.len() + 4,
                    value: v / l,
                    grad,
                });
            }
            for (qi, qq) in LP_QUANTITIES.into_iter().enumerate() {
                let l = lim[qq];
                dense.iter_mut().for_each(|v| *v = 0.0);
                // ∂q/∂ξ-Taylor k = D · M[q][k − 1] (k = 1…6), over the basis.
                let mut cx = [0.0; 8];
                for k in 1..7 {
                    cx[k] = self.span * m[qi][k - 1] / l;
                }
                Self::add_dense(&mut dense, xj, nx, 0, &cx);
                let cy: [f64; 8] = std::array::from_fn(|k| if k < 7 { dy[qi][k] / l } else { 0.0 });
                Self::add_dense(&mut dense, yj, ny, yoff, &cy);
                let mut grad = nonzero(&dense);
                // d/d ln T at fixed τ: 2G ∂q/∂G, and the limit's T^k.
                let k = qq.spec().time_power as f64;
                if time_column {
                    grad.push((ncols, (2.0 * big_g * dg[qi] - k * q[qi]) / l));
                }
                prog.usage.push(LinRow {
                    one_sided: false,
                    group: qi,
                    value: q[qi] / l,
                    grad,
                });
            }
            for (h, &(k, f, l)) in hoist.iter().enumerate() {
                let mut g = Vec::new();
                Self::grad_entries(yj, ny, yoff, k, f / l, &mut g);
                // The limit's Tᵏ.
                if time_column {
                    g.push((ncols, -(k as f64) * f * yt[k] / l));
                }
                prog.usage.push(LinRow {
                    one_sided: false,
                    group: LP_QUANTITIES.len() + h,
                    value: f * yt[k] / l,
                    grad: g,
                });
            }
            // Hard rows: −ξ′ ≤ 0, y_min − Y ≤ 0, Y − li ≤ 0, (2Y₂ − G/2)/G ≤ 0.
            let mut g = Vec::new();
            Self::grad_entries(xj, nx, 0, 1, -1.0, &mut g);
            prog.hard.push(LinRow {
                one_sided: false,
                group: 0,
                value: -xt[1],
                grad: g,
            });
            let mut g = Vec::new();
            Self::grad_entries(yj, ny, yoff, 0, -1.0, &mut g);
            prog.hard.push(LinRow {
                one_sided: false,
                group: 1,
                value: self.y_min - yt[0],
                grad: g,
            });
            // Taut rope: Y″ ≤ G/2 as the one-sided usage Y″/(G/2) ≤ u, so that the time
            // rescale and the LP treat it as the limit it is (it scales as T⁻²).
            let mut g = Vec::new();
            Self::grad_entries(yj, ny, yoff, 2, 4.0 / big_g, &mut g);
            if time_column {
                g.push((ncols, -8.0 * yt[2] / big_g));
            }
            prog.usage.push(LinRow {
                one_sided: true,
                group: LP_QUANTITIES.len() + 3,
                value: 4.0 * yt[2] / big_g,
                grad: g,
            });
        }
        // Convex-hull rows: y2_j ≤ li and 0 ≤ ξ_j ≤ 1 for every free coefficient keep
        // y2 ≤ li and x2 between start and target at every τ (a B-spline lies in the
        // convex hull of its coefficients), not only at the LP points.
        for j in 0..self.nyf {
            prog.hard.push(LinRow {
                one_sided: false,
                group: 2,
                value: sh.y[self.yfix + j] - self.problem.depth,
                grad: vec![(yoff + j, 1.0)],
            });
        }
        for j in 0..self.nxf {
            let v = sh.xi[FIXED_PER_END + j];
            for (value, a) in [(v - 1.0, 1.0), (-v, -1.0)] {
                prog.hard.push(LinRow {
                    one_sided: false,
                    group: 5,
                    value,
                    grad: vec![(j, a)],
                });
            }
        }
        // Clearance rows: at each crossing (moving with the step, implicit function
        // theorem) and at the grid points between a span's edges.
        let xc = self.xcurve(sh);
        let yc = self.ycurve(sh);
        for (te, tx, level) in self.crossings(&xc) {
            let target = level - CLEARANCE_BAND;
            for tau in [te, tx] {
                let (xjt, yjt) = (self.xb.jets::<8>(tau), self.yb.jets::<8>(tau));
                let xt = Self::taylor(&xjt, &sh.xi);
                let yt = Self::taylor(&yjt, &sh.y);
                let mut g = Vec::new();
                Self::grad_entries(&yjt, ny, yoff, 0, 1.0, &mut g);
                // δτ = −δξ(τ)/ξ′(τ); Y changes by Y′ δτ. Where ξ waits (ξ′ ≈ 0) the
                // crossing is not a function of the step: the grid rows hold Y there.
                if xt[1] > 1e-6 {
                    Self::grad_entries(&xjt, nx, 0, 0, -yt[1] / xt[1], &mut g);
                }
                prog.hard.push(LinRow {
                    one_sided: false,
                    group: 4 + prog.hard.len(),
                    value: yt[0] - target,
                    grad: g,
                });
            }
            for (i, &tau) in self.taus.iter().enumerate() {
                if tau > te && tau < tx {
                    let mut g = Vec::new();
                    Self::grad_entries(&self.yjets[i], ny, yoff, 0, 1.0, &mut g);
                    prog.hard.push(LinRow {
                        one_sided: false,
                        group: 4,
                        value: yc.value(tau) - (level - INTERIOR_MARGIN),
                        grad: g,
                    });
                }
            }
        }
        prog
    }
}

/// Taylor coefficients 0…6 of 0…7.
pub(super) fn first7(v: &[f64; 8]) -> [f64; 7] {
    std::array::from_fn(|k| v[k])
}

/// The nonzero entries of a dense gradient.
pub(super) fn nonzero(dense: &[f64]) -> Vec<(usize, f64)> {
    dense
        .iter()
        .enumerate()
        .filter(|(_, v)| **v != 0.0)
        .map(|(j, v)| (j, *v))
        .collect()
}
