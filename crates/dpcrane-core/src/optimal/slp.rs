//! One step of the co-optimizer's sequential linear programming ([`super::coopt`]): the
//! rows of the program linearized at an iterate, their screening, and the clarabel solve.
//!
//! The unknowns are the steps δξ of the free x2 coefficients (travel units), δb of the
//! free y2 coefficients (m), the peak usage u and one elastic slack s ≥ 0 shared by every
//! hard row. The program is
//!
//! minimize u + μ s  subject to  σ (r₀ + a·δ) ≤ u          (usage rows, σ = ±1)
//!                                g₀ + a·δ ≤ s              (hard rows)
//!                                |δξ_j| ≤ Δx, |δb_j| ≤ Δy  (trust region)
//!
//! **Screening.** Every feasible (δ, u) has u ≥ ℓ = max over the usage rows of
//! (σ r₀ − Σ|a_j|Δ_j), and a row whose largest value within the trust region,
//! σ r₀ + Σ|a_j|Δ_j, is below ℓ cannot bind; likewise a hard row with g₀ + Σ|a_j|Δ_j < 0
//! cannot. Such rows are left out: the program solved is the same.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{DefaultSolver, IPSolver, NonnegativeConeT, SolverStatus, SupportedConeT};

use super::lp::settings;

/// One linearized row: value at the iterate, gradient (column, coefficient) over the
/// step columns.
#[derive(Debug, Clone, Default)]
pub(super) struct LinRow {
    /// r₀ (usage rows: the signed usage; hard rows: the constraint value g₀, ≤ 0 met).
    pub value: f64,
    /// Gradient entries over the step columns.
    pub grad: Vec<(usize, f64)>,
}

impl LinRow {
    /// Σ |a_j| Δ_j: the largest change of the row within the trust region.
    fn reach(&self, radius: &[f64]) -> f64 {
        self.grad.iter().map(|&(j, a)| a.abs() * radius[j]).sum()
    }
}

/// The linearized program at one iterate.
#[derive(Debug, Clone, Default)]
pub(super) struct Program {
    /// Usage rows |r| ≤ u, both sides (r signed).
    pub usage: Vec<LinRow>,
    /// Hard rows g ≤ 0, made elastic by the shared slack.
    pub hard: Vec<LinRow>,
}

/// The LP's answer: the step, and its predicted u and s.
#[derive(Debug, Clone)]
pub(super) struct StepSolution {
    pub step: Vec<f64>,
    pub usage: f64,
    pub slack: f64,
}

/// Solves the program for the trust-region radius of each step column (`radius`) with
/// penalty `mu` on the slack. `None` when clarabel stops without a solution.
pub(super) fn solve(prog: &Program, radius: &[f64], mu: f64) -> Option<StepSolution> {
    let n = radius.len();
    let (ucol, scol) = (n, n + 1);
    // Screening (module docs).
    let floor = prog
        .usage
        .iter()
        .map(|r| r.value.abs() - r.reach(radius))
        .fold(0.0f64, f64::max);
    let mut cols: Vec<Vec<(usize, f64)>> = vec![Vec::new(); n + 2];
    let mut b: Vec<f64> = Vec::new();
    let mut row = 0usize;
    for r in &prog.usage {
        let reach = r.reach(radius);
        for sign in [1.0, -1.0] {
            if sign * r.value + reach < floor {
                continue;
            }
            // σ a·δ − u ≤ −σ r₀.
            for &(j, a) in &r.grad {
                cols[j].push((row, sign * a));
            }
            cols[ucol].push((row, -1.0));
            b.push(-sign * r.value);
            row += 1;
        }
    }
    for r in &prog.hard {
        if r.value + r.reach(radius) < 0.0 {
            continue;
        }
        // a·δ − s ≤ −g₀.
        for &(j, a) in &r.grad {
            cols[j].push((row, a));
        }
        cols[scol].push((row, -1.0));
        b.push(-r.value);
        row += 1;
    }
    // Trust region, u ≥ 0, s ≥ 0.
    for (j, &rad) in radius.iter().enumerate() {
        cols[j].push((row, 1.0));
        cols[j].push((row + 1, -1.0));
        b.extend([rad, rad]);
        row += 2;
    }
    cols[ucol].push((row, -1.0));
    cols[scol].push((row + 1, -1.0));
    b.extend([0.0, 0.0]);
    row += 2;
    let mut colptr = Vec::with_capacity(n + 3);
    let (mut rowval, mut nzval) = (Vec::new(), Vec::new());
    colptr.push(0);
    for col in &mut cols {
        col.sort_by_key(|e| e.0);
        for &(r, v) in col.iter() {
            rowval.push(r);
            nzval.push(v);
        }
        colptr.push(rowval.len());
    }
    let a = CscMatrix::new(row, n + 2, colptr, rowval, nzval);
    let p = CscMatrix::<f64>::zeros((n + 2, n + 2));
    let mut c = vec![0.0; n + 2];
    c[ucol] = 1.0;
    c[scol] = mu;
    let cones: [SupportedConeT<f64>; 1] = [NonnegativeConeT(row)];
    for robust in [false, true] {
        let mut solver = DefaultSolver::new(&p, &c, &a, &b, &cones, settings(robust)).ok()?;
        solver.solve();
        if matches!(
            solver.solution.status,
            SolverStatus::Solved | SolverStatus::AlmostSolved
        ) {
            let x = &solver.solution.x;
            return Some(StepSolution {
                step: x[..n].to_vec(),
                usage: x[ucol],
                slack: x[scol].max(0.0),
            });
        }
    }
    None
}

#[cfg(test)]
mod tests {
    use super::*;

    /// min max(|1 + δ|, |0.5 − 2δ|) over |δ| ≤ 1 is at 1 + δ = 0.5 − 2δ... with the
    /// signs: |1 + δ| = |0.5 − 2δ| at δ = −1/6 (both 5/6); a hard row δ ≥ −0.1 (as
    /// −0.1 − δ ≤ 0) moves it to δ = −0.1 (u = 0.9) when μ is large, and is given up
    /// for a small μ.
    #[test]
    fn minimax_step_with_an_elastic_row() {
        let usage = vec![
            LinRow {
                value: 1.0,
                grad: vec![(0, 1.0)],
            },
            LinRow {
                value: 0.5,
                grad: vec![(0, -2.0)],
            },
        ];
        let free = Program {
            usage: usage.clone(),
            hard: Vec::new(),
        };
        let s = solve(&free, &[1.0], 10.0).unwrap();
        assert!((s.step[0] + 1.0 / 6.0).abs() < 1e-6 && (s.usage - 5.0 / 6.0).abs() < 1e-6);
        let hard = Program {
            usage,
            hard: vec![LinRow {
                value: -0.1,
                grad: vec![(0, -1.0)],
            }],
        };
        let s = solve(&hard, &[1.0], 10.0).unwrap();
        assert!((s.step[0] + 0.1).abs() < 1e-6 && (s.usage - 0.9).abs() < 1e-6);
        assert!(s.slack < 1e-7);
        let s = solve(&hard, &[1.0], 0.1).unwrap();
        assert!((s.step[0] + 1.0 / 6.0).abs() < 1e-6, "{s:?}");
        // A trust region of 0.05 stops the step there.
        let s = solve(&hard, &[0.05], 10.0).unwrap();
        assert!((s.step[0] + 0.05).abs() < 1e-6 && (s.usage - 0.95).abs() < 1e-6);
    }
}
