//! The row generation of [`LpSetup::solve`]: the first subset (the evenly spaced seed
//! points, or a hint's rows and the peaks of its coefficients), the exchange loop of
//! `optimal/row_exchange.rs` under this program's rules (the peaks of each quantity row
//! along the grid, every violated corridor row), and the binding rows for the next solve.

use std::ops::ControlFlow;

use crate::error::Result;
use crate::optimal::backend::{DefaultBackend, LpBackend};
use crate::optimal::row_exchange::{exchange, End, Groups, Rules};
use crate::quantity::PerQuantity;

use super::rows::{peak_value, RowMask};
use super::subset::Subset;
use super::*;

impl LpSetup {
    /// Solves the LP at transport time `t` by row generation (an exchange method): a
    /// subset of the rows — the `hint` rows (e.g. the near-binding rows of the previous
    /// optimum, [`LpSolution::binding`]) at the nearest grid point and its two
    /// neighbours, plus the rows at the local peaks (within [`PRESEED_BAND`] of the top)
    /// of the hint's coefficients evaluated at this T; or without a hint all rows at
    /// [`SEED_POINTS`] evenly spaced points — is solved, every row is evaluated at the
    /// solution, the row at each local maximum of each violated quantity is added, and
    /// this repeats until no row is violated: then the subset optimum is the optimum of
    /// the full program. The program also bounds each free coefficient to
    /// [min(xi, xd) − 10 d, max(xi, xd) + 10 d] (d = |xd − xi|), so every subset program
    /// is bounded; the bound only binds far from feasibility (high-degree B-splines can
    /// hide large alternating coefficients behind a small x2). Returns the outcome and the
    /// number of clarabel solves.
    pub fn solve(&self, t: f64, hint: Option<&Hint>) -> Result<(LpOutcome, usize)> {
        self.solve_with(&mut DefaultBackend::default(), t, hint)
    }

    /// [`LpSetup::solve`] with the subset programs solved by `backend`.
    pub fn solve_with<B: LpBackend>(
        &self,
        backend: &mut B,
        t: f64,
        hint: Option<&Hint>,
    ) -> Result<(LpOutcome, usize)> {
        self.solve_inner(backend, t, hint, None)
    }

    /// [`LpSetup::solve`] with `extra` rows and columns in every subset program
    /// ([`ExtraRows`]). The reported usage is that of the quantity rows (the caller
    /// evaluates its own rows at the coefficients).
    pub fn solve_extended(
        &self,
        t: f64,
        hint: Option<&Hint>,
        extra: &ExtraRows,
    ) -> Result<(LpOutcome, usize)> {
        self.solve_inner(&mut DefaultBackend::default(), t, hint, Some(extra))
    }

    fn solve_inner<B: LpBackend>(
        &self,
        backend: &mut B,
        t: f64,
        hint: Option<&Hint>,
        extra: Option<&ExtraRows>,
    ) -> Result<(LpOutcome, usize)> {
        let mut warm = B::Warm::default();
        let big_g = self.consts.gravity * t * t;
        if t.is_nan() || t <= 0.0 || big_g <= self.max_ydd * (1.0 + SINGULAR_MARGIN) {
            return Ok((LpOutcome::Singular, 0));
        }
        let rows = self.point_rows(t);
        let np = self.points.len();
        let mut mask = RowMask::new(np);
        let seeds = if hint.is_some_and(|h| !h.rows.is_empty()) {
            0
        } else {
            SEED_POINTS
        };
        for i in (0..seeds).map(|k| k * (np - 1) / (seeds - 1)) {
            for row in QuantityRow::ALL {
                mask.set(i, Row::Quantity(row), true);
            }
            for side in Side::BOTH {
                mask.set(i, Row::Corridor(side), self.has_bound(i, side));
            }
        }
        if let Some(c) = hint
            .map(|h| h.coefficients.as_slice())
            .filter(|c| c.len() == self.basis.len())
        {
            // The hint's coefficients at this T: rows at their local peaks near the top.
            let v = Self::values(&rows, &self.normalized(c));
            let top = peak_value(&v);
            for row in QuantityRow::ALL {
                let (q, sign) = (row.quantity, row.side.sign());
                {
                    let w = |i: usize| sign * v[i][q];
                    for i in 0..np {
                        let wi = w(i);
                        let left = if i > 0 { w(i - 1) } else { f64::NEG_INFINITY };
                        let right = if i + 1 < np {
                            w(i + 1)
                        } else {
                            f64::NEG_INFINITY
                        };
                        if wi >= (1.0 - PRESEED_BAND) * top && wi >= left && wi >= right {
                            mask.set(i, Row::Quantity(row), true);
                        }
                    }
                }
            }
        }
        for key in hint.map_or(&[][..], |h| h.rows.as_slice()) {
            let i = self.nearest_point(key.tau);
            match key.row {
                Row::Quantity(_) => {
                    for j in i.saturating_sub(1)..=(i + 1).min(np - 1) {
                        mask.set(j, key.row, true);
                    }
                }
                Row::Corridor(side) => mask.set(i, key.row, self.has_bound(i, side)),
            }
        }
        // Rows in usage units first; only if clarabel cannot finish those (rows of 1e13
        // near the singularity ÿ2 → g) again with each row divided by its largest
        // coefficient, which clarabel solves but only loosely (see `solve_subset`); the
        // usage is recomputed from the coefficients either way.
        let solve = |mask: &[bool]| {
            let subset = Subset {
                t,
                rows: &rows,
                mask,
                extra,
            };
            let out = match self.solve_subset(backend, &mut warm, &subset, false) {
                Ok(LpOutcome::Failed(_)) => self.solve_subset(backend, &mut warm, &subset, true),
                out => out,
            };
            match out {
                Ok(LpOutcome::Solved(sol)) => ControlFlow::Continue(sol),
                out => ControlFlow::Break(out),
            }
        };
        // Every row's excess at a subset optimum: q/L − u of the quantity rows (violated
        // above VIOLATION_ABSOLUTE + VIOLATION_RELATIVE · u), the corridor excess (above
        // CORRIDOR_VIOLATION). The values and ξ of the last one give the binding rows.
        let mut last: (Vec<PerQuantity<f64>>, Vec<f64>) = (Vec::new(), Vec::new());
        let evaluate = |sol: &LpSolution, excess: &mut [f64], tol: &mut [f64]| {
            let xi = self.normalized(&sol.coefficients);
            let v = Self::values(&rows, &xi);
            let u_lp = sol.usage;
            let tq = VIOLATION_ABSOLUTE + VIOLATION_RELATIVE * u_lp;
            for i in 0..np {
                for row in QuantityRow::ALL {
                    let k = RowMask::index(i, Row::Quantity(row));
                    excess[k] = row.side.sign() * v[i][row.quantity] - u_lp;
                    tol[k] = tq;
                }
                let ce = self.corridor_excess(i, &xi);
                for side in Side::BOTH {
                    let k = RowMask::index(i, Row::Corridor(side));
                    excess[k] = ce[side.index()];
                    tol[k] = CORRIDOR_VIOLATION;
                }
            }
            last = (v, xi);
        };
        let (end, solves) = exchange(
            &Self::groups(np),
            &mut mask.0,
            EXCHANGE_RULES,
            solve,
            evaluate,
        );
        let mut sol = match end {
            End::Solved { solution, .. } => solution,
            End::Stopped(out) => return Ok((out?, solves)),
        };
        let (v, xi) = last;
        let u_lp = sol.usage;
        let mut binding = Vec::new();
        for (i, vi) in v.iter().enumerate() {
            let tau = self.points[i].tau;
            for q in LP_QUANTITIES {
                let side = if vi[q] < 0.0 {
                    Side::Lower
                } else {
                    Side::Upper
                };
                let row = Row::Quantity(QuantityRow { quantity: q, side });
                if mask.get(i, row) && vi[q].abs() >= (1.0 - HINT_BAND) * u_lp {
                    binding.push(RowKey { tau, row });
                }
            }
            let ce = self.corridor_excess(i, &xi);
            for side in Side::BOTH {
                let row = Row::Corridor(side);
                if mask.get(i, row) && ce[side.index()] > -CORRIDOR_BINDING {
                    binding.push(RowKey { tau, row });
                }
            }
        }
        sol.binding = binding;
        sol.usage = peak_value(&v);
        Ok((LpOutcome::Solved(sol), solves))
    }

    /// The exchange groups of `np` points (see [`super::row_exchange`]): each quantity row
    /// along the grid, and each corridor row alone (every violated corridor row joins,
    /// not only the peaks).
    pub(super) fn groups(np: usize) -> Groups {
        let mut g = Groups::new();
        for row in QuantityRow::ALL {
            g.push((0..np).map(|i| RowMask::index(i, Row::Quantity(row))));
        }
        for i in 0..np {
            for side in Side::BOTH {
                g.push([RowMask::index(i, Row::Corridor(side))]);
            }
        }
        g
    }
}

/// The exchange rules of the LP ([`super::row_exchange`]): only the peaks of each quantity
/// row join, no sweep of the rows off the peaks, the full program after
/// [`MAX_GENERATION_ROUNDS`] solves that added rows.
const EXCHANGE_RULES: Rules = Rules {
    neighbours: false,
    sweep: false,
    full_after: MAX_GENERATION_ROUNDS,
};
