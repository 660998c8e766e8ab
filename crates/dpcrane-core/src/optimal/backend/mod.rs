//! The solver seam: the linear program the optimal planners solve, as a value
//! ([`LinearProgram`]), and the one trait a solver implements to solve it
//! ([`LpBackend`]).
//!
//! Both planners write their programs here — the fixed-hoist LP of one transport time
//! ([`super::lp::LpSetup::solve`]) and the co-optimizer's step LP (`slp.rs`) — and read
//! the answer ([`LpAnswer`]) back: status, primal solution, one dual value per row (the
//! active set is the rows of nonzero dual). Nothing else of a solver reaches them.
//!
//! **The program.** Minimize c·x + ½ Σ q_j x_j² over `columns` unknowns (q ≥ 0 diagonal,
//! zero unless set: a linear program, or a proximal one whose optimum is unique) subject to
//! rows a·x = b or a·x ≤ b, and blocks of rows whose slacks b − a·x lie in a
//! second-order cone ([`RowKind::SecondOrderCone`]), kept in the order they are pushed (the order is part of the program: an
//! interior-point solver's answer depends on it in its last bits). Column bounds are rows
//! too, pushed where the planner wants them and marked ([`RowKind::Bound`]), so a
//! solver with native bounds can take them as such and one without (clarabel) solves
//! the rows as they are.
//!
//! **Adding a solver.** One file in this folder implementing [`LpBackend`] for a
//! new type (see [`ClarabelBackend`]): map [`LinearProgram`] to the solver's input, its
//! status to [`LpStatus`], its duals to the sign convention of [`LpAnswer::duals`];
//! [`LpBackend::Warm`] is what it carries from one solve to the next of a row-exchange
//! loop (a basis, an active set; `()` for a solver that starts cold). The planners use
//! [`DefaultBackend`].

mod clarabel;

pub use clarabel::ClarabelBackend;

use crate::error::Result;

/// The backend the planners use.
pub type DefaultBackend = ClarabelBackend;

/// What a row of a [`LinearProgram`] says.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RowKind {
    /// a·x = b.
    Equality,
    /// a·x ≤ b.
    Inequality,
    /// A bound of one column written as a row: x ≤ b (`upper`) or −x ≤ b, i.e.
    /// x ≥ −b (its one coefficient is +1 or −1).
    Bound {
        /// The bounded column.
        column: usize,
        /// An upper bound (+x ≤ b) or a lower one (−x ≤ b).
        upper: bool,
    },
    /// Row `index` of a second-order cone of `dim` consecutive rows: with s_k = b_k − a_k·x
    /// for each, s_0 ≥ ‖(s_1, …, s_{dim−1})‖ (a block is written row 0 first; `dim` ≥ 2).
    SecondOrderCone {
        /// Position of the row in its cone, 0 for the bound s_0.
        index: usize,
        /// Rows of the cone.
        dim: usize,
    },
}

/// A linear program: minimize c·x subject to its rows, in push order (module docs).
/// Rows are stored by row (compressed sparse rows, entries in push order).
#[derive(Debug, Clone, Default)]
pub struct LinearProgram {
    columns: usize,
    objective: Vec<f64>,
    /// The diagonal q of the quadratic term ½ Σ q_j x_j² (all 0: a linear program).
    quadratic: Vec<f64>,
    /// Start of each row's entries in `entries`, and one past the last.
    row_start: Vec<usize>,
    /// (column, coefficient) of every row, row after row.
    entries: Vec<(usize, f64)>,
    rhs: Vec<f64>,
    kinds: Vec<RowKind>,
}

impl LinearProgram {
    /// A program of `columns` unknowns with objective 0 and no rows.
    pub fn new(columns: usize) -> Self {
        LinearProgram {
            columns,
            objective: vec![0.0; columns],
            quadratic: vec![0.0; columns],
            row_start: vec![0],
            ..Default::default()
        }
    }

    /// Sets the objective coefficient of `column`.
    pub fn set_objective(&mut self, column: usize, c: f64) {
        self.objective[column] = c;
    }

    /// Sets the quadratic coefficient q ≥ 0 of `column` (the term ½ q x²).
    pub fn set_quadratic(&mut self, column: usize, q: f64) {
        self.quadratic[column] = q;
    }

    /// Appends the entry (`column`, `value`) to the row being written (the one the next
    /// [`LinearProgram::end_row`] closes). Entries of a row may come in any column order;
    /// an explicit zero is kept.
    pub fn push_entry(&mut self, column: usize, value: f64) {
        self.entries.push((column, value));
    }

    /// Closes the row being written: its entries are those pushed since the last row,
    /// its right-hand side `rhs`.
    pub fn end_row(&mut self, kind: RowKind, rhs: f64) {
        self.rhs.push(rhs);
        self.kinds.push(kind);
        self.row_start.push(self.entries.len());
    }

    /// Appends the bound row ±x_column ≤ `rhs` (+ for `upper`; [`RowKind::Bound`]).
    pub fn push_bound(&mut self, column: usize, upper: bool, rhs: f64) {
        self.push_entry(column, if upper { 1.0 } else { -1.0 });
        self.end_row(RowKind::Bound { column, upper }, rhs);
    }

    /// Number of columns.
    pub fn columns(&self) -> usize {
        self.columns
    }

    /// Number of rows.
    pub fn rows(&self) -> usize {
        self.rhs.len()
    }

    /// The objective c.
    pub fn objective(&self) -> &[f64] {
        &self.objective
    }

    /// The diagonal of the quadratic term (module docs).
    pub fn quadratic(&self) -> &[f64] {
        &self.quadratic
    }

    /// The (column, coefficient) entries of row `r`, in push order.
    pub fn row(&self, r: usize) -> &[(usize, f64)] {
        &self.entries[self.row_start[r]..self.row_start[r + 1]]
    }

    /// The right-hand sides b.
    pub fn rhs(&self) -> &[f64] {
        &self.rhs
    }

    /// The kind of every row.
    pub fn kinds(&self) -> &[RowKind] {
        &self.kinds
    }
}

/// Which outcomes of a solve the caller takes as its answer; on any other a backend may
/// try again with more robust (slower) settings before it reports.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Accept {
    /// Only a solution.
    Solution,
    /// A solution or a certificate of primal infeasibility.
    SolutionOrInfeasibility,
}

/// How a solve ended.
#[derive(Debug, Clone, PartialEq)]
pub enum LpStatus {
    /// Solved (to the solver's tolerances, or nearly).
    Solved,
    /// The rows cannot be met (a certificate, or nearly).
    Infeasible,
    /// Neither: the solver stopped without an answer; the text says how ("clarabel
    /// stopped with status MaxIterations").
    Failed(String),
}

/// A backend's answer.
#[derive(Debug, Clone)]
pub struct LpAnswer {
    /// How the solve ended; `x` and `duals` mean something only when `Solved`.
    pub status: LpStatus,
    /// The primal solution, one value per column.
    pub x: Vec<f64>,
    /// One dual value per row in clarabel's convention (Ax + s = b, s in the cone, z in
    /// its dual: z ≥ 0 on a ≤ row, free on an equality): the active set is the rows of
    /// nonzero dual.
    pub duals: Vec<f64>,
    /// Iterations of the solve that answered.
    pub iterations: u32,
}

/// A solver of [`LinearProgram`]s (module docs).
pub trait LpBackend {
    /// What one solve hands to the next solve of the same row-exchange loop (a basis, an
    /// active set); `()` for a solver that starts cold.
    type Warm: Default;

    /// Solves `lp`. An outcome outside `accept` may be retried with more robust
    /// settings; the answer is the last attempt's. `Err` only when the solver refuses
    /// the program itself (its setup fails).
    fn solve(
        &mut self,
        lp: &LinearProgram,
        accept: Accept,
        warm: &mut Self::Warm,
    ) -> Result<LpAnswer>;
}

#[cfg(test)]
mod tests {
    use super::*;

    /// min −x − y s.t. x + y = 1 (equality), x ≤ 0.7, y ≤ 0.6 and x, y ≥ 0 as bound
    /// rows: any point of the segment is optimal at −1; with x ≤ 0.2, y ≤ 0.3 the
    /// equality cannot hold (infeasible, accepted as an answer).
    fn program(ux: f64, uy: f64) -> LinearProgram {
        let mut lp = LinearProgram::new(2);
        lp.set_objective(0, -1.0);
        lp.set_objective(1, -1.0);
        lp.push_entry(0, 1.0);
        lp.push_entry(1, 1.0);
        lp.end_row(RowKind::Equality, 1.0);
        lp.push_bound(0, true, ux);
        lp.push_bound(1, true, uy);
        lp.push_bound(0, false, 0.0);
        lp.push_bound(1, false, 0.0);
        lp
    }

    /// A second-order cone between inequality runs: min t + y s.t. ‖(x − 3, 4)‖ ≤ t,
    /// x ≤ 1 and y ≥ 2 (rows before and after the cone): x = 1, t = ‖(−2, 4)‖ = √20.
    #[test]
    fn a_second_order_cone_block_is_solved_with_the_rows_around_it() {
        let mut lp = LinearProgram::new(3);
        lp.set_objective(0, 1.0);
        lp.set_objective(2, 1.0);
        lp.push_bound(1, true, 1.0);
        // s_0 = t, s_1 = x − 3 (= −3 − (−x)), s_2 = 4.
        let dim = 3;
        lp.push_entry(0, -1.0);
        lp.end_row(RowKind::SecondOrderCone { index: 0, dim }, 0.0);
        lp.push_entry(1, -1.0);
        lp.end_row(RowKind::SecondOrderCone { index: 1, dim }, -3.0);
        lp.end_row(RowKind::SecondOrderCone { index: 2, dim }, 4.0);
        lp.push_bound(2, false, -2.0);
        let a = DefaultBackend::default()
            .solve(&lp, Accept::Solution, &mut ())
            .unwrap();
        assert_eq!(a.status, LpStatus::Solved);
        assert!((a.x[0] - 20f64.sqrt()).abs() < 1e-7, "{:?}", a.x);
        assert!(
            (a.x[1] - 1.0).abs() < 1e-7 && (a.x[2] - 2.0).abs() < 1e-7,
            "{:?}",
            a.x
        );
        assert_eq!(a.duals.len(), 5);
    }

    #[test]
    fn a_program_reads_back_as_written() {
        let lp = program(0.7, 0.6);
        assert_eq!((lp.columns(), lp.rows()), (2, 5));
        assert_eq!(lp.row(0), &[(0, 1.0), (1, 1.0)]);
        assert_eq!(lp.row(3), &[(0, -1.0)]);
        assert_eq!(lp.rhs(), &[1.0, 0.7, 0.6, 0.0, 0.0]);
        assert_eq!(
            lp.kinds()[2],
            RowKind::Bound {
                column: 1,
                upper: true
            }
        );
    }

    #[test]
    fn clarabel_solves_and_certifies_through_the_seam() {
        let mut b = DefaultBackend::default();
        let a = b
            .solve(&program(0.7, 0.6), Accept::SolutionOrInfeasibility, &mut ())
            .unwrap();
        assert_eq!(a.status, LpStatus::Solved);
        assert!((a.x[0] + a.x[1] - 1.0).abs() < 1e-7, "{:?}", a.x);
        assert!(a.x[0] <= 0.7 + 1e-7 && a.x[1] <= 0.6 + 1e-7);
        assert_eq!(a.duals.len(), 5);
        // The equality row holds the objective down: its dual is nonzero.
        assert!(a.duals[0].abs() > 1e-3, "{:?}", a.duals);
        let a = b
            .solve(&program(0.2, 0.3), Accept::SolutionOrInfeasibility, &mut ())
            .unwrap();
        assert_eq!(a.status, LpStatus::Infeasible);
        // Not accepted: tried again with the robust settings, still infeasible.
        let a = b
            .solve(&program(0.2, 0.3), Accept::Solution, &mut ())
            .unwrap();
        assert_eq!(a.status, LpStatus::Infeasible);
    }

    /// The proximal term picks one point of a degenerate face: on the segment
    /// x + y = 1 (every point optimal for the linear objective) ½ q (x² + y²) is least at
    /// x = y = ½, whatever the weight; and each perturbation of the data moves the
    /// answer continuously (a tilt of the objective by ε moves it by ε/(2q)). The answer
    /// along the face is as precise as the solver's tolerance (~1e-8) over q (with
    /// q = 0.001 it is 1.2e-5 off).
    #[test]
    fn a_proximal_term_makes_a_degenerate_optimum_unique() {
        let mut b = DefaultBackend::default();
        for q in [0.1, 1.0] {
            let mut lp = program(0.7, 0.6);
            lp.set_quadratic(0, q);
            lp.set_quadratic(1, q);
            assert_eq!(lp.quadratic(), &[q, q]);
            let a = b.solve(&lp, Accept::Solution, &mut ()).unwrap();
            assert_eq!(a.status, LpStatus::Solved);
            assert!((a.x[0] - 0.5).abs() < 1e-6, "q {q}: {:?}", a.x);
            assert!((a.x[1] - 0.5).abs() < 1e-6, "q {q}: {:?}", a.x);
            // min −(1 + ε) x − y + ½ q (x² + y²) on the segment: x = ½ + ε/(2q).
            let eps = 1e-5 * q;
            lp.set_objective(0, -1.0 - eps);
            let a = b.solve(&lp, Accept::Solution, &mut ()).unwrap();
            let want = 0.5 + eps / (2.0 * q);
            assert!((a.x[0] - want).abs() < 1e-6, "q {q}: {:?} vs {want}", a.x);
        }
        // Without the term the same program leaves the choice to the solver: only the
        // segment is certain (the test above), and no quadratic entry is passed.
        assert!(program(0.7, 0.6).quadratic().iter().all(|&v| v == 0.0));
    }

    /// A second backend plugs into the planners' LP with no other change: one that
    /// counts the solves and hands them to clarabel gives the LP's answer bit for bit.
    #[test]
    fn a_backend_is_one_impl() {
        struct Counting(ClarabelBackend, usize);
        impl LpBackend for Counting {
            type Warm = ();
            fn solve(
                &mut self,
                lp: &LinearProgram,
                accept: Accept,
                w: &mut (),
            ) -> Result<LpAnswer> {
                self.1 += 1;
                self.0.solve(lp, accept, w)
            }
        }
        use crate::basis::bspline::BSplineBasis;
        use crate::constraints::LimitSet;
        use crate::hoist::HoistProfile;
        use crate::optimal::lp::{LpOutcome, LpSetup, MapConstants};
        let s = crate::scenario::Scenario::paper();
        let c = &s.crane;
        let taus: Vec<f64> = (0..=60).map(|i| i as f64 / 60.0).collect();
        let setup = LpSetup::new(
            BSplineBasis::uniform(9, 30).unwrap(),
            &taus,
            &[],
            &HoistProfile::constant(2.6),
            0.0,
            2.0,
            Vec::new(),
            |_| (None, None),
            MapConstants::new(c.hook_mass, c.payload_mass, c.sling_length, c.gravity),
            LimitSet::from_scenario(&s),
        );
        let mut counting = Counting(ClarabelBackend::default(), 0);
        let (a, na) = setup.solve_with(&mut counting, 6.0, None).unwrap();
        let (b, nb) = setup.solve(6.0, None).unwrap();
        assert_eq!(na, nb);
        assert!(
            counting.1 >= na && na >= 1,
            "{} calls, {na} solves",
            counting.1
        );
        let (LpOutcome::Solved(a), LpOutcome::Solved(b)) = (a, b) else {
            panic!("not solved");
        };
        assert_eq!(a.usage.to_bits(), b.usage.to_bits());
        assert_eq!(a.coefficients, b.coefficients);
    }
}
