//! The clarabel adapter of the solver seam ([`super::LpBackend`]): a [`LinearProgram`]
//! as clarabel's conic form (A in compressed sparse columns, P the diagonal quadratic term, a zero cone for each
//! run of equality rows, a nonnegative cone for each run of inequalities and a
//! second-order cone for each cone block, in row order),
//! solved by its interior-point method, first with quick settings and, when the outcome
//! is not one the caller accepts, again with robust ones.

use clarabel::algebra::CscMatrix;
use clarabel::solver::{
    DefaultSettings, DefaultSettingsBuilder, DefaultSolver, IPSolver, NonnegativeConeT,
    SecondOrderConeT, SolverStatus, SupportedConeT, ZeroConeT,
};

use super::{Accept, LinearProgram, LpAnswer, LpBackend, LpStatus, RowKind};
use crate::error::{Error, Result};

/// Clarabel settings: default tolerances (1e-8), quiet. The first attempt skips the
/// iterative refinement of the KKT solves (it doubles the solve time and changes no
/// result on well-conditioned programs; every solution is re-checked row by row anyway);
/// a solve that stops without an accepted outcome is repeated with refinement on
/// (`robust = true`) and more iterations.
pub fn settings(robust: bool) -> DefaultSettings<f64> {
    DefaultSettingsBuilder::default()
        .verbose(false)
        .max_iter(if robust { 300 } else { 100 })
        .iterative_refinement_enable(robust)
        .build()
        .expect("static clarabel settings are valid")
}

/// Clarabel behind [`LpBackend`]: each solve tries its settings in turn until the outcome
/// is accepted (`settings(false)`, then `settings(true)` by default).
#[derive(Debug, Clone)]
pub struct ClarabelBackend {
    attempts: Vec<DefaultSettings<f64>>,
}

impl Default for ClarabelBackend {
    fn default() -> Self {
        ClarabelBackend {
            attempts: vec![settings(false), settings(true)],
        }
    }
}

impl ClarabelBackend {
    /// A backend that tries `attempts` in turn (e.g. one set of tight tolerances for a
    /// reference solve).
    pub fn with_attempts(attempts: Vec<DefaultSettings<f64>>) -> Self {
        ClarabelBackend { attempts }
    }
}

/// The cones of the rows: one per run of equal kind (equality rows: zero cone;
/// inequalities and bounds: nonnegative cone) and one per second-order cone block, in
/// row order.
fn cones(kinds: &[RowKind]) -> Vec<SupportedConeT<f64>> {
    let mut out: Vec<SupportedConeT<f64>> = Vec::new();
    let mut k = 0;
    let soc = |r: &RowKind| matches!(r, RowKind::SecondOrderCone { .. });
    while k < kinds.len() {
        if let RowKind::SecondOrderCone { dim, .. } = kinds[k] {
            debug_assert!(
                (0..dim).all(|i| kinds[k + i] == RowKind::SecondOrderCone { index: i, dim }),
                "a cone block is written whole, row 0 first"
            );
            out.push(SecondOrderConeT(dim));
            k += dim;
            continue;
        }
        let eq = kinds[k] == RowKind::Equality;
        let run = kinds[k..]
            .iter()
            .take_while(|&r| !soc(r) && (*r == RowKind::Equality) == eq)
            .count();
        out.push(if eq {
            ZeroConeT(run)
        } else {
            NonnegativeConeT(run)
        });
        k += run;
    }
    if out.is_empty() {
        out.push(NonnegativeConeT(0));
    }
    out
}

/// A in compressed sparse columns: each column's entries in row order (and, within a
/// row, in push order).
fn csc(lp: &LinearProgram) -> CscMatrix<f64> {
    let (m, n) = (lp.rows(), lp.columns());
    let mut colptr = vec![0usize; n + 1];
    for r in 0..m {
        for &(j, _) in lp.row(r) {
            colptr[j + 1] += 1;
        }
    }
    for j in 0..n {
        colptr[j + 1] += colptr[j];
    }
    let nnz = colptr[n];
    let mut next = colptr.clone();
    let mut rowval = vec![0usize; nnz];
    let mut nzval = vec![0.0f64; nnz];
    for r in 0..m {
        for &(j, v) in lp.row(r) {
            rowval[next[j]] = r;
            nzval[next[j]] = v;
            next[j] += 1;
        }
    }
    CscMatrix::new(m, n, colptr, rowval, nzval)
}

/// The diagonal matrix P of the quadratic term, its zero entries left out (P = 0 for a
/// linear program, the same matrix clarabel was given before the term existed).
fn diagonal(q: &[f64]) -> CscMatrix<f64> {
    let n = q.len();
    let mut colptr = Vec::with_capacity(n + 1);
    let (mut rowval, mut nzval) = (Vec::new(), Vec::new());
    colptr.push(0);
    for (j, &v) in q.iter().enumerate() {
        if v != 0.0 {
            rowval.push(j);
            nzval.push(v);
        }
        colptr.push(rowval.len());
    }
    CscMatrix::new(n, n, colptr, rowval, nzval)
}

impl LpBackend for ClarabelBackend {
    type Warm = ();

    fn solve(&mut self, lp: &LinearProgram, accept: Accept, _warm: &mut ()) -> Result<LpAnswer> {
        let a = csc(lp);
        let p = diagonal(lp.quadratic());
        let cones = cones(lp.kinds());
        let accepted = |st: SolverStatus| match st {
            SolverStatus::Solved | SolverStatus::AlmostSolved => true,
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                accept == Accept::SolutionOrInfeasibility
            }
            _ => false,
        };
        let mut last = None;
        for s in &self.attempts {
            let mut solver =
                DefaultSolver::new(&p, lp.objective(), &a, lp.rhs(), &cones, s.clone())
                    .map_err(|e| Error::Solver(format!("clarabel setup: {e}")))?;
            solver.solve();
            let done = accepted(solver.solution.status);
            last = Some(solver);
            if done {
                break;
            }
        }
        let Some(solver) = last else {
            return Err(Error::Solver("clarabel: no settings to solve with".into()));
        };
        let sol = solver.solution;
        let status = match sol.status {
            SolverStatus::Solved | SolverStatus::AlmostSolved => LpStatus::Solved,
            SolverStatus::PrimalInfeasible | SolverStatus::AlmostPrimalInfeasible => {
                LpStatus::Infeasible
            }
            other => LpStatus::Failed(format!("clarabel stopped with status {other:?}")),
        };
        Ok(LpAnswer {
            status,
            x: sol.x,
            duals: sol.z,
            iterations: sol.iterations,
        })
    }
}
