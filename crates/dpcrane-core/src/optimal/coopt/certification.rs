//! The hand-off to certification: the exact clearance and corridor of a shape, the
//! smallest T at which the dense check passes, and the refinement of the LP grid by the
//! dense check's peaks.

use super::*;

impl Setup<'_> {
    /// τ of the dense grid's points where y2 is below li or x2 past start or target (and
    /// their neighbours): rows the LP grid misses between its points.
    pub(super) fn corridor_peaks(&self, sh: &Shape) -> Vec<f64> {
        let (xc, yc) = (self.xcurve(sh), self.ycurve(sh));
        let n = self.dense_points();
        let tol = 1e-9 / self.span.abs();
        let excess = |tau: f64| {
            let v = xc.value(tau);
            (yc.value(tau) - self.problem.depth)
                .max(-tol - v)
                .max(v - 1.0 - tol)
        };
        let e: Vec<f64> = (0..n).map(|i| excess(i as f64 / (n - 1) as f64)).collect();
        // Every dense point of an excursion and one on each side: a bump between LP
        // points moves when one point is added, not when the LP sees all of it.
        (1..n - 1)
            .filter(|&i| e[i - 1] > 0.0 || e[i] > 0.0 || e[i + 1] > 0.0)
            .map(|i| i as f64 / (n - 1) as f64)
            .collect()
    }

    /// The shape's clearance and corridor hold exactly (T-independent): each crossing
    /// solved exactly with Y there ≤ level, Y ≤ level over each span's interior (dense
    /// grid, local maxima refined), and on the dense grid x2 between start and target,
    /// short of each edge before its crossing and past it after, y2 ≤ li.
    pub(super) fn shape_certified(&self, sh: &Shape, dense: usize) -> bool {
        let xc = self.xcurve(sh);
        let yc = self.ycurve(sh);
        // The payload stays between start and target (the corridor's 1e-9 m), each edge
        // is crossed once (before its crossing x2 is short of the edge, after it past),
        // and the rope is no longer than at rest (y2 ≤ li).
        let tol = 1e-9 / self.span.abs();
        let edges: Vec<(f64, f64, f64, f64)> = self
            .problem
            .spans
            .iter()
            .zip(self.crossings(&xc))
            .map(|(sp, (te, tx, _))| {
                let e = (sp.entry - self.problem.start) / self.span;
                let x = (sp.exit - self.problem.start) / self.span;
                (te, e, tx, x)
            })
            .collect();
        for i in 0..dense {
            let tau = i as f64 / (dense - 1) as f64;
            let v = xc.value(tau);
            if !(-tol..=1.0 + tol).contains(&v) || yc.value(tau) > self.problem.depth + 1e-9 {
                return false;
            }
            for &(te, e, tx, x) in &edges {
                if (tau < te && v > e) || (tau > tx && v < x) {
                    return false;
                }
            }
        }
        for (te, tx, level) in self.crossings(&xc) {
            let mut worst = yc.value(te).max(yc.value(tx));
            if tx > te {
                let n = ((tx - te) * dense as f64).ceil() as usize + 2;
                let h = (tx - te) / n as f64;
                for i in 0..=n {
                    let tau = te + h * i as f64;
                    worst = worst.max(yc.value(tau));
                    golden_section_max(
                        (tau - h).max(te),
                        (tau + h).min(tx),
                        40,
                        Interior::Carried,
                        |u| yc.value(u),
                        |_, v| worst = worst.max(v),
                    );
                }
            }
            if worst > level {
                return false;
            }
        }
        true
    }

    /// Adds LP points at `taus` (those not already on the grid); whether any was added.
    pub(super) fn add_points(&mut self, taus: &[f64]) -> bool {
        let mut added = false;
        for &tau in taus {
            if !(0.0..=1.0).contains(&tau) {
                continue;
            }
            let at = self.taus.partition_point(|&t| t < tau);
            if self.taus.get(at) == Some(&tau) {
                continue;
            }
            self.taus.insert(at, tau);
            self.xjets.insert(at, self.xb.jets::<8>(tau));
            self.yjets.insert(at, self.yb.jets::<8>(tau));
            added = true;
        }
        added
    }

    /// One refinement of the LP grid at a shape and T: the dense check's peak of every
    /// quantity more than [`REFINE_BAND`] above `level` (the LP grid's usage: 1 after a
    /// time rescale) joins the LP grid, and so do the corridor's excursions; smaller
    /// excesses are left to the certification. Whether points were added (none when the
    /// maps are singular at T).
    pub(super) fn refine(&mut self, sh: &Shape, t: f64, level: f64) -> bool {
        let check = self.dense_grid(sh).check(t);
        let mut peaks: Vec<f64> = check
            .usage
            .iter()
            .filter(|&(q, u)| {
                // A minimum (the rope length) does not scale with T: any excess needs its
                // row.
                u > level * (1.0 + REFINE_BAND) || (q.spec().bound == Bound::Minimum && u > 1.0)
            })
            .map(|(q, _)| check.peak_fraction[q])
            .collect();
        peaks.extend(self.corridor_peaks(sh));
        check.singular_at.is_none() && self.add_points(&peaks)
    }

    /// The dense check's grid of a shape: `certification_factor` times the LP grid's
    /// uniform points (never fewer than `search.grid_points`).
    pub(super) fn dense_grid(&self, sh: &Shape) -> Grid {
        let spec = self.problem.grid;
        Grid::new(
            self.profile(sh),
            &spec.with_points(self.dense_points().max(spec.grid_points)),
        )
    }

    pub(super) fn dense_points(&self) -> usize {
        let o = &self.o.optimal;
        (o.hoist_grid_points - 1) * o.certification_factor + 1
    }

    /// The smallest T (to `tol` relative) at which the shape passes the dense check, from
    /// a guess; `None` if the shape itself is not certified or no T up to `upper` passes.
    pub(super) fn certified_time(&self, sh: &Shape, guess: f64, upper: f64) -> Option<(f64, Grid)> {
        if crate::cancel::requested(crate::cancel::Loop::Certification) {
            return None;
        }
        if !self.shape_certified(sh, self.dense_points()) {
            return None;
        }
        let grid = self.dense_grid(sh);
        let ok = |t: f64| grid.check(t).feasible();
        let (mut lo, mut hi) = (guess, guess);
        if ok(guess) {
            while lo > 1e-3 {
                if crate::cancel::requested(crate::cancel::Loop::Certification) {
                    return None;
                }
                lo *= 0.98;
                if !ok(lo) {
                    break;
                }
                hi = lo;
            }
        } else {
            loop {
                if crate::cancel::requested(crate::cancel::Loop::Certification) {
                    return None;
                }
                hi *= 1.02;
                if hi > upper {
                    return None;
                }
                if ok(hi) {
                    break;
                }
                lo = hi;
            }
        }
        while hi - lo > 1e-7 * hi {
            if crate::cancel::requested(crate::cancel::Loop::Certification) {
                return None;
            }
            let mid = 0.5 * (lo + hi);
            if ok(mid) {
                hi = mid;
            } else {
                lo = mid;
            }
        }
        Some((hi, grid))
    }
}
