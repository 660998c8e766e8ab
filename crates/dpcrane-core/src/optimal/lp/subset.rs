//! One subset program of the row generation: the selected rows written through the
//! solver seam ([`crate::optimal::backend`]) — the crossing equalities, the quantity rows
//! (scaled when the plain ones fail), the corridor rows and the coefficient box, in that
//! order — and the answer read back as coefficients, usage and dual values.

use crate::error::Result;
use crate::optimal::backend::{Accept, LinearProgram, LpBackend, LpStatus, RowKind};
use crate::quantity::PerQuantity;

use super::rows::{PointRows, RowMask};
use super::*;

/// The program of one subset solve: T, the point rows, which of them are in it, and the
/// caller's extra rows ([`ExtraRows`]).
#[derive(Clone, Copy)]
pub(super) struct Subset<'a> {
    pub t: f64,
    pub rows: &'a [PointRows],
    pub mask: &'a [bool],
    pub extra: Option<&'a ExtraRows>,
}

impl LpSetup {
    /// One solve of the rows selected by `mask` (through the solver seam,
    /// [`super::backend`]).
    pub(super) fn solve_subset<B: LpBackend>(
        &self,
        backend: &mut B,
        warm: &mut B::Warm,
        subset: &Subset<'_>,
        scaled: bool,
    ) -> Result<LpOutcome> {
        let Subset {
            t,
            rows,
            mask,
            extra,
        } = *subset;
        let nf = self.nfree;
        let ucol = nf;
        let mut lp = LinearProgram::new(nf + 1 + extra.map_or(0, |e| e.columns));
        let mut refs: Vec<Option<DualRow>> = Vec::new();
        // Factor each row was multiplied by (duals of the original rows are z / factor).
        let mut row_scale: Vec<f64> = Vec::new();
        // The unknowns are the normalized coefficients ξ_j = (c_j − xi)/(xd − xi) (ξ = 0 at
        // the start, 1 at the target), so that every row is of order one whatever the
        // position and length of the travel. Equalities first (zero cone):
        // Σ_free B_j ξ_j = ξ(x) − Σ_fixed B_j ξ_j. A crossing row in ξ is the row in metres
        // divided by xd − xi, so the dual value of the row in metres is z/(xd − xi).
        for (k, cr) in self.crossings.iter().enumerate() {
            refs.push(Some(DualRow::Crossing(k)));
            row_scale.push(1.0 / self.span);
            let bj = self.basis.jets::<1>(cr.tau);
            let mut rhs = (cr.x - self.start) / self.span;
            for r in 0..bj.len {
                let j = bj.first + r;
                let v = bj.jets[r].0[0];
                match (self.fixed_xi[j], self.column[j]) {
                    (Some(c), _) => rhs -= v * c,
                    (None, Some(col)) => lp.push_entry(col, v),
                    _ => {}
                }
            }
            lp.end_row(RowKind::Equality, rhs);
        }
        for (i, pr) in rows.iter().enumerate() {
            for q in LP_QUANTITIES {
                let mut offset = 0.0;
                for r in 0..pr.len {
                    if let Some(cv) = self.fixed_xi[pr.first + r] {
                        offset += pr.a[q][r] * cv;
                    }
                }
                // Upper:  a·z + off ≤ u  →  a·z − u + slack = −off
                // Lower: −a·z − off ≤ u  → −a·z − u + slack = off
                // The rows are left in usage units, u with coefficient 1: clarabel's
                // residual tolerance (1e-8) then bounds the violation of q/L ≤ u itself.
                // Dividing a row by its largest coefficient (which grows like n⁶ with the
                // number n of coefficients, through X⁽⁶⁾ in the trolley acceleration)
                // shrinks u's coefficient alike and lets clarabel violate q/L ≤ u by
                // 1e-8 × that coefficient: the recomputed u* would lie far above the LP's
                // u, and T* would grow with the number of coefficients. Only
                // when clarabel cannot finish the rows as they are (`scaled`) are they
                // divided, as the fallback for rows near the singularity.
                let scale = if scaled {
                    let big = (0..pr.len)
                        .filter(|&r| self.column[pr.first + r].is_some())
                        .fold(0.0f64, |m, r| m.max(pr.a[q][r].abs()));
                    1.0 / big.max(1.0)
                } else {
                    1.0
                };
                for side in Side::BOTH {
                    let row_key = QuantityRow { quantity: q, side };
                    if !RowMask::on(mask, i, Row::Quantity(row_key)) {
                        continue;
                    }
                    let sign = side.sign();
                    for r in 0..pr.len {
                        if let Some(col) = self.column[pr.first + r] {
                            lp.push_entry(col, scale * sign * pr.a[q][r]);
                        }
                    }
                    lp.push_entry(ucol, -scale);
                    lp.end_row(RowKind::Inequality, -scale * sign * offset);
                    row_scale.push(scale);
                    refs.push(Some(DualRow::Quantity {
                        tau: self.points[i].tau,
                        row: row_key,
                        crossing: self.points[i].crossing,
                    }));
                }
            }
            let p = &self.points[i];
            for side in Side::BOTH {
                let Some(bound) = p.bound(side) else { continue };
                if !RowMask::on(mask, i, Row::Corridor(side)) {
                    continue;
                }
                let sign = side.sign();
                // sign·ξ ≤ sign·ξ(bound) (ξ grows in the direction of travel; only where a
                // free coefficient acts: near the ends X is fixed and at its bound, and a
                // zero row with a rounding-level negative right-hand side would make the
                // program infeasible).
                if !(0..p.basis.len).any(|r| self.column[p.basis.first + r].is_some()) {
                    continue;
                }
                let mut fixed_part = 0.0;
                for r in 0..p.basis.len {
                    let j = p.basis.first + r;
                    let v = p.basis.jets[r].0[0];
                    match (self.fixed_xi[j], self.column[j]) {
                        (Some(cv), _) => fixed_part += v * cv,
                        (None, Some(col)) => lp.push_entry(col, sign * v),
                        _ => {}
                    }
                }
                lp.end_row(
                    RowKind::Inequality,
                    sign * (self.xi_bound(bound) - fixed_part),
                );
                refs.push(None);
                row_scale.push(1.0);
            }
        }
        // Box rows on the free coefficients (see `solve`): ξ ∈ [−10, 11], or the convex
        // hull bounds 0 / 1 ([`LpSetup::with_hull`]).
        let box_lo = if self.hull[0] { 0.0 } else { BOX_LOWER };
        let box_hi = if self.hull[1] { 1.0 } else { BOX_UPPER };
        for col in 0..nf {
            lp.push_bound(col, true, box_hi);
            lp.push_bound(col, false, -box_lo);
            refs.push(None);
            refs.push(None);
            row_scale.extend([1.0, 1.0]);
        }
        // The caller's rows (robust planning): fixed coefficients to the right-hand side.
        let mut push_extra = |lp: &mut LinearProgram, row: &ExtraRow, kind: RowKind| {
            let mut rhs = row.rhs;
            for (j, &a) in row.basis.iter().enumerate() {
                if a == 0.0 {
                    continue;
                }
                match (self.fixed_xi[j], self.column[j]) {
                    (Some(c), _) => rhs -= a * c,
                    (None, Some(col)) => lp.push_entry(col, a),
                    _ => {}
                }
            }
            if row.usage != 0.0 {
                lp.push_entry(ucol, row.usage);
            }
            for &(k, a) in &row.aux {
                lp.push_entry(ucol + 1 + k, a);
            }
            lp.end_row(kind, rhs);
            refs.push(None);
            row_scale.push(1.0);
        };
        if let Some(e) = extra {
            for row in &e.rows {
                push_extra(&mut lp, row, RowKind::Inequality);
            }
            for cone in &e.cones {
                let dim = cone.rows.len();
                for (index, row) in cone.rows.iter().enumerate() {
                    push_extra(&mut lp, row, RowKind::SecondOrderCone { index, dim });
                }
            }
        }
        lp.set_objective(ucol, 1.0);
        let answer = backend.solve(&lp, Accept::SolutionOrInfeasibility, warm)?;
        match answer.status {
            LpStatus::Solved => {}
            LpStatus::Infeasible => return Ok(LpOutcome::Infeasible),
            LpStatus::Failed(how) => {
                // Name the quantities whose rows are extreme: the largest |coefficient| of
                // each quantity's rows (q/L_q per unit of ξ, before the row scaling).
                let mut scale = PerQuantity::<f64>::default();
                for (i, pr) in rows.iter().enumerate() {
                    for q in LP_QUANTITIES {
                        let present = Side::BOTH.into_iter().any(|side| {
                            RowMask::on(mask, i, Row::Quantity(QuantityRow { quantity: q, side }))
                        });
                        if present {
                            for r in 0..pr.len {
                                scale[q] = scale[q].max(pr.a[q][r].abs());
                            }
                        }
                    }
                }
                let scales = LP_QUANTITIES
                    .iter()
                    .map(|&q| format!("{}={:.3e}", q.name(), scale[q]))
                    .collect::<Vec<_>>()
                    .join(", ");
                return Ok(LpOutcome::Failed(format!(
                    "{how} at T = {t} s ({} rows, {} columns; largest row coefficient of each quantity, usage per unit of the travel: {scales})",
                    lp.rows(),
                    nf + 1
                )));
            }
        }
        let duals: Vec<(DualRow, f64)> = refs
            .iter()
            .zip(&answer.duals)
            .zip(&row_scale)
            .filter_map(|((r, &zv), &sc)| r.map(|r| (r, zv * sc)))
            .filter(|&(_, zv)| zv.abs() > DUAL_CUTOFF)
            .collect();
        let z = &answer.x;
        let coefficients: Vec<f64> = (0..self.basis.len())
            .map(|j| match (self.fixed_xi[j], self.column[j]) {
                (Some(c), _) => self.span * c,
                (None, Some(col)) => self.span * z[col],
                _ => 0.0,
            })
            .collect();
        Ok(LpOutcome::Solved(LpSolution {
            transport_time: t,
            usage: z[ucol],
            coefficients,
            iterations: answer.iterations,
            binding: Vec::new(),
            duals,
        }))
    }
}
