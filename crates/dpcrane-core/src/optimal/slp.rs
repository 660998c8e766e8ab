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
//! ([`Objective::Usage`]), or, with one step column δ_t the step of ln T
//! ([`Objective::Column`]), minimize δ_t + μ s subject to the same rows and u ≤ 1: the
//! shortest T whose linearized usage stays within the limits.
//!
//! Both objectives take the caller's diagonal proximal term ½ Σ q_j δ_j² (`proximal`;
//! empty: none), which makes the optimum unique ([`super::coopt`], "Unique steps").
//!
//! **Screening.** Every feasible (δ, u) has u ≥ ℓ = max over the usage rows of
//! (σ r₀ − Σ|a_j|Δ_j), and a row whose largest value within the trust region,
//! σ r₀ + Σ|a_j|Δ_j, is below ℓ cannot bind; likewise a hard row with g₀ + Σ|a_j|Δ_j < 0
//! cannot. Such rows are left out: the program solved is the same.
//!
//! **Row exchange.** Of the rows left, the first subset program takes those at the local
//! maxima (and their neighbours) of each group's values along τ: the rows of one
//! quantity or one hard-row kind, in grid order. After each solve every other row is
//! evaluated at the step; the violated ones join, until none is (the optimum of the
//! subset program is then that of the whole program). The loop is the planners' one
//! (`row_exchange.rs`) under this program's rules; the program goes to the solver through
//! the seam of `backend/`.

use std::ops::ControlFlow;

use super::backend::{Accept, DefaultBackend, LinearProgram, LpBackend, LpStatus, RowKind};
use super::row_exchange::{exchange, End, Groups, Rules};

/// One linearized row: value at the iterate, gradient (column, coefficient) over the
/// step columns.
#[derive(Debug, Clone, Default)]
pub(super) struct LinRow {
    /// r₀ (usage rows: the signed usage; hard rows: the constraint value g₀, ≤ 0 met).
    pub value: f64,
    /// Gradient entries over the step columns.
    pub grad: Vec<(usize, f64)>,
    /// The row's group (a quantity, or a kind of hard row): rows of one group are pushed
    /// in τ order, so neighbours in a group are neighbours in τ.
    pub group: usize,
    /// A usage row that bounds r ≤ u only (not −r ≤ u).
    pub one_sided: bool,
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

/// A row violated by more than this (usage units, or hard-row units) at a subset
/// optimum joins the next subset program.
pub const EXCHANGE_TOLERANCE: f64 = 1e-9;

/// Rounds of row exchange at most; the last round's subset is solved with every row that
/// passed the screening.
pub const MAX_EXCHANGE_ROUNDS: usize = 20;

/// Rows within this of binding at a solve's optimum (usage or hard-row units) seed the
/// next solve. (1e-4 makes each LP about 13 % cheaper, callgrind, but changes the LP
/// answers in their last digits, and the SLP path with them: the vh = 1 case then takes
/// 305 LPs instead of 125.)
pub const HINT_BAND: f64 = 1e-3;

/// The first subset program takes the usage rows at local peaks within this fraction of
/// the largest usage.
pub const INITIAL_BAND: f64 = 0.9;

/// What the step LP minimizes (module docs).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum Objective {
    /// The peak usage u (+ μ s).
    Usage,
    /// The step of this column (+ μ s), with u ≤ 1.
    Column(usize),
}

/// One inequality of the step LP: a usage row with its sign, or a hard row.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) enum RowRef {
    Usage(usize, f64),
    Hard(usize),
}

/// The exchange groups of the screened rows ([`super::row_exchange`]): the rows of one group
/// id in push order.
fn groups(rows: &[(RowRef, usize, f64)]) -> Groups {
    let mut by_group: std::collections::BTreeMap<usize, Vec<usize>> = Default::default();
    for (i, r) in rows.iter().enumerate() {
        by_group.entry(r.1).or_default().push(i);
    }
    let mut g = Groups::new();
    for idx in by_group.into_values() {
        g.push(idx);
    }
    g
}

/// The exchange rules of the step LP ([`super::row_exchange`]): the peaks join with their
/// neighbours, a violated row off the peaks sweeps every violated row in, and the last of
/// [`MAX_EXCHANGE_ROUNDS`] solves takes every row that passed the screening.
const EXCHANGE_RULES: Rules = Rules {
    neighbours: true,
    sweep: true,
    full_after: MAX_EXCHANGE_ROUNDS - 1,
};

/// Solves the program for the trust-region radius of each step column (`radius`) with
/// penalty `mu` on the slack, the objective `objective` and the proximal term
/// ½ Σ `proximal`_j δ_j² (empty: none). `None` when clarabel stops without a solution.
/// The screening and the row exchange hold for the proximal program as for the LP: the
/// feasible set is the same, and a subset optimum that meets every row is the optimum.
///
/// `hint` holds the rows near-binding at the previous solve (they join the first subset)
/// and receives this solve's: those within [`HINT_BAND`] of binding.
pub(super) fn solve(
    prog: &Program,
    radius: &[f64],
    proximal: &[f64],
    mu: f64,
    hint: &mut Vec<RowRef>,
    objective: Objective,
) -> Option<StepSolution> {
    // Screening (module docs).
    let floor = prog
        .usage
        .iter()
        .map(|r| {
            let v = if r.one_sided { r.value } else { r.value.abs() };
            v - r.reach(radius)
        })
        .fold(0.0f64, f64::max);
    // (row, group, value: the signed usage or the hard-row value)
    let mut rows: Vec<(RowRef, usize, f64)> = Vec::new();
    for (i, r) in prog.usage.iter().enumerate() {
        let reach = r.reach(radius);
        for sign in [1.0, -1.0] {
            if sign < 0.0 && r.one_sided {
                continue;
            }
            if sign * r.value + reach >= floor {
                rows.push((
                    RowRef::Usage(i, sign),
                    2 * r.group + (sign < 0.0) as usize,
                    sign * r.value,
                ));
            }
        }
    }
    let offset = 1 + 2 * prog.usage.iter().map(|r| r.group).max().unwrap_or(0);
    for (i, r) in prog.hard.iter().enumerate() {
        if r.value + r.reach(radius) >= 0.0 {
            rows.push((RowRef::Hard(i), offset + r.group, r.value));
        }
    }
    let groups = groups(&rows);
    // The first subset: local peaks near the top (usage rows within 10 % of the largest
    // usage, hard rows within 1e-3 of their bound or violated).
    let top = rows
        .iter()
        .filter(|r| matches!(r.0, RowRef::Usage(..)))
        .map(|r| r.2)
        .fold(0.0f64, f64::max);
    let values: Vec<f64> = rows.iter().map(|r| r.2).collect();
    let mut active = vec![false; rows.len()];
    groups.peaks(&values, true, &mut active);
    for (r, a) in rows.iter().zip(active.iter_mut()) {
        *a = *a
            && match r.0 {
                RowRef::Usage(..) => r.2 >= INITIAL_BAND * top,
                RowRef::Hard(_) => r.2 >= -1e-3,
            };
        if hint.contains(&r.0) {
            *a = true;
        }
    }
    let solve = |active: &[bool]| {
        let subset: Vec<RowRef> = rows
            .iter()
            .zip(active)
            .filter(|(_, &a)| a)
            .map(|(r, _)| r.0)
            .collect();
        match solve_subset(prog, &subset, radius, proximal, mu, objective) {
            Some(sol) => ControlFlow::Continue(sol),
            None => ControlFlow::Break(()),
        }
    };
    // Excess of every row at the subset optimum (violated above EXCHANGE_TOLERANCE).
    let evaluate = |sol: &StepSolution, excess: &mut [f64], tol: &mut [f64]| {
        for ((r, e), t) in rows.iter().zip(excess.iter_mut()).zip(tol.iter_mut()) {
            *e = excess_at(prog, r.0, sol);
            *t = EXCHANGE_TOLERANCE;
        }
    };
    match exchange(&groups, &mut active, EXCHANGE_RULES, solve, evaluate).0 {
        End::Solved { solution, excess } => {
            hint.clear();
            hint.extend(
                rows.iter()
                    .zip(&excess)
                    .filter(|(_, &e)| e >= -HINT_BAND)
                    .map(|(r, _)| r.0),
            );
            Some(solution)
        }
        End::Stopped(()) => None,
    }
}

/// The excess of one row at a step solution: σ (r₀ + a·δ) − u of a usage row,
/// g₀ + a·δ − s of a hard row (> 0: violated).
fn excess_at(prog: &Program, row: RowRef, sol: &StepSolution) -> f64 {
    match row {
        RowRef::Usage(i, sign) => {
            let row = &prog.usage[i];
            sign * (row.value + dot(row, &sol.step)) - sol.usage
        }
        RowRef::Hard(i) => {
            let row = &prog.hard[i];
            row.value + dot(row, &sol.step) - sol.slack
        }
    }
}

fn dot(row: &LinRow, step: &[f64]) -> f64 {
    row.grad.iter().map(|&(j, a)| a * step[j]).sum()
}

/// The step LP over the rows `subset` (module docs), solved by the default backend
/// (clarabel's quick settings first, then its robust ones when those stop without a
/// solution).
fn solve_subset(
    prog: &Program,
    subset: &[RowRef],
    radius: &[f64],
    proximal: &[f64],
    mu: f64,
    objective: Objective,
) -> Option<StepSolution> {
    solve_subset_with(
        &mut DefaultBackend::default(),
        prog,
        subset,
        radius,
        proximal,
        mu,
        objective,
    )
}

/// The step LP over the rows `subset`, solved by `backend`.
fn solve_subset_with<B: LpBackend>(
    backend: &mut B,
    prog: &Program,
    subset: &[RowRef],
    radius: &[f64],
    proximal: &[f64],
    mu: f64,
    objective: Objective,
) -> Option<StepSolution> {
    let n = radius.len();
    let (ucol, scol) = (n, n + 1);
    let mut lp = LinearProgram::new(n + 2);
    for r in subset {
        match *r {
            RowRef::Usage(i, sign) => {
                // σ a·δ − u ≤ −σ r₀.
                let lr = &prog.usage[i];
                for &(j, a) in &lr.grad {
                    lp.push_entry(j, sign * a);
                }
                lp.push_entry(ucol, -1.0);
                lp.end_row(RowKind::Inequality, -sign * lr.value);
            }
            RowRef::Hard(i) => {
                // a·δ − s ≤ −g₀.
                let lr = &prog.hard[i];
                for &(j, a) in &lr.grad {
                    lp.push_entry(j, a);
                }
                lp.push_entry(scol, -1.0);
                lp.end_row(RowKind::Inequality, -lr.value);
            }
        }
    }
    // Trust region, u ≥ 0, s ≥ 0.
    for (j, &rad) in radius.iter().enumerate() {
        lp.push_bound(j, true, rad);
        lp.push_bound(j, false, rad);
    }
    lp.push_bound(ucol, false, 0.0);
    lp.push_bound(scol, false, 0.0);
    if let Objective::Column(_) = objective {
        // u ≤ 1.
        lp.push_bound(ucol, true, 1.0);
    }
    match objective {
        Objective::Usage => lp.set_objective(ucol, 1.0),
        Objective::Column(j) => lp.set_objective(j, 1.0),
    }
    lp.set_objective(scol, mu);
    for (j, &q) in proximal.iter().enumerate() {
        lp.set_quadratic(j, q);
    }
    let mut warm = B::Warm::default();
    let answer = backend.solve(&lp, Accept::Solution, &mut warm).ok()?;
    if answer.status != LpStatus::Solved {
        return None;
    }
    let x = &answer.x;
    Some(StepSolution {
        step: x[..n].to_vec(),
        usage: x[ucol],
        slack: x[scol].max(0.0),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optimal::backend::ClarabelBackend;
    use crate::random::Stream;
    use clarabel::solver::DefaultSettingsBuilder;

    /// A random step program shaped like the co-optimizer's: two blocks of 29 step
    /// columns (x2, y2 coefficients), rows on a τ grid whose gradients have local support
    /// (12 x2 and 10 y2 columns, as B-splines of degree 11 and 9), values smooth in τ
    /// with peaks near the top, usage groups two-sided and one-sided, hard rows near 0.
    fn random_program(seed: u64) -> (Program, Vec<f64>) {
        const BLOCK: usize = 29;
        const POINTS: usize = 120;
        let mut rng = Stream::new(seed, 0);
        let mut usage = Vec::new();
        let mut hard = Vec::new();
        for group in 0..6 {
            let (freq, phase) = (rng.uniform_in(1.0, 4.0), rng.uniform_in(0.0, 6.3));
            let (amp, level) = (rng.uniform_in(0.2, 0.5), rng.uniform_in(0.3, 0.6));
            // Gradient profiles, smooth in τ: a_j(τ) = c_j · (1 + 0.5 sin(...)).
            let cx: Vec<f64> = (0..12).map(|_| rng.uniform_in(-1.0, 1.0)).collect();
            let cy: Vec<f64> = (0..10).map(|_| rng.uniform_in(-1.0, 1.0)).collect();
            for k in 0..POINTS {
                let tau = k as f64 / (POINTS - 1) as f64;
                let wave = (freq * std::f64::consts::PI * tau + phase).sin();
                let x0 = ((tau * (BLOCK - 12) as f64) as usize).min(BLOCK - 12);
                let y0 = ((tau * (BLOCK - 10) as f64) as usize).min(BLOCK - 10);
                let bend = 1.0 + 0.5 * (7.0 * tau + group as f64).sin();
                let grad: Vec<(usize, f64)> = cx
                    .iter()
                    .enumerate()
                    .map(|(i, c)| (x0 + i, c * bend))
                    .chain(
                        cy.iter()
                            .enumerate()
                            .map(|(i, c)| (BLOCK + y0 + i, c * bend)),
                    )
                    .collect();
                if group < 4 {
                    usage.push(LinRow {
                        value: level + amp * wave,
                        grad,
                        group,
                        one_sided: group == 3,
                    });
                } else {
                    hard.push(LinRow {
                        value: 0.02 * wave - 0.015,
                        grad,
                        group: group - 4,
                        one_sided: false,
                    });
                }
            }
        }
        let radius = (0..2 * BLOCK)
            .map(|j| rng.uniform_in(0.01, 0.05) * if j < BLOCK { 1.0 } else { 2.0 })
            .collect();
        (Program { usage, hard }, radius)
    }

    /// Every row of the program (no screening, no row exchange).
    fn every_row(prog: &Program) -> Vec<RowRef> {
        let mut rows = Vec::new();
        for (i, r) in prog.usage.iter().enumerate() {
            rows.push(RowRef::Usage(i, 1.0));
            if !r.one_sided {
                rows.push(RowRef::Usage(i, -1.0));
            }
        }
        rows.extend((0..prog.hard.len()).map(RowRef::Hard));
        rows
    }

    /// The step LP as solved in the SLP (screening, row exchange,
    /// seeded by the previous solve's rows) reaches the optimum of clarabel at 1e-11
    /// tolerances over every row, to 1e-7 in the objective u + μ s, and its step meets
    /// every row and the trust region.
    #[test]
    fn step_solve_matches_a_tight_solve_over_every_row() {
        let tight = || {
            DefaultSettingsBuilder::default()
                .verbose(false)
                .max_iter(200)
                .tol_gap_abs(1e-11)
                .tol_gap_rel(1e-11)
                .tol_feas(1e-11)
                .build()
                .unwrap()
        };
        let mu = 100.0;
        for seed in 0..4 {
            let (prog, radius) = random_program(seed);
            let mut hint = Vec::new();
            // Two solves, the second seeded by the first's rows and on a perturbed
            // program (the next SLP iterate), as in the co-optimizer.
            for round in 0..2 {
                let mut prog = prog.clone();
                if round == 1 {
                    for r in prog.usage.iter_mut().chain(prog.hard.iter_mut()) {
                        r.value += 0.003 * (r.value * 37.0).sin();
                    }
                }
                let sol =
                    solve(&prog, &radius, &[], mu, &mut hint, Objective::Usage).expect("solved");
                let reference = solve_subset_with(
                    &mut ClarabelBackend::with_attempts(vec![tight()]),
                    &prog,
                    &every_row(&prog),
                    &radius,
                    &[],
                    mu,
                    Objective::Usage,
                )
                .expect("reference solved");
                let (obj, ref_obj) = (
                    sol.usage + mu * sol.slack,
                    reference.usage + mu * reference.slack,
                );
                assert!(
                    (obj - ref_obj).abs() <= 1e-7,
                    "seed {seed} round {round}: {obj} vs {ref_obj}"
                );
                for (j, (&d, &r)) in sol.step.iter().zip(&radius).enumerate() {
                    assert!(d.abs() <= r * (1.0 + 1e-7), "column {j}: {d} beyond {r}");
                }
                for row in every_row(&prog) {
                    let excess = excess_at(&prog, row, &sol);
                    assert!(
                        excess <= 1e-7,
                        "seed {seed} round {round}: {row:?} by {excess}"
                    );
                }
                // The programs bind: the peak usage is cut and more than one row binds.
                assert!(hint.len() > 1, "seed {seed}: {} rows bind", hint.len());
            }
        }
    }

    /// min max(|1 + δ|, |0.5 − 2δ|) over |δ| ≤ 1 is at δ = −1/6 (both 5/6); a hard
    /// row δ ≥ −0.1 (as −0.1 − δ ≤ 0) moves it to δ = −0.1 (u = 0.9) when μ is large,
    /// and is given up for a small μ; a trust region of 0.05 stops the step there.
    #[test]
    fn minimax_step_with_an_elastic_row() {
        let usage = vec![
            LinRow {
                value: 1.0,
                grad: vec![(0, 1.0)],
                group: 0,
                one_sided: false,
            },
            LinRow {
                value: 0.5,
                grad: vec![(0, -2.0)],
                group: 1,
                one_sided: false,
            },
        ];
        let free = Program {
            usage: usage.clone(),
            hard: Vec::new(),
        };
        let s = solve(&free, &[1.0], &[], 10.0, &mut Vec::new(), Objective::Usage).unwrap();
        assert!((s.step[0] + 1.0 / 6.0).abs() < 1e-6 && (s.usage - 5.0 / 6.0).abs() < 1e-6);
        let hard = Program {
            usage,
            hard: vec![LinRow {
                value: -0.1,
                grad: vec![(0, -1.0)],
                group: 0,
                one_sided: false,
            }],
        };
        let s = solve(&hard, &[1.0], &[], 10.0, &mut Vec::new(), Objective::Usage).unwrap();
        assert!((s.step[0] + 0.1).abs() < 1e-6 && (s.usage - 0.9).abs() < 1e-6);
        assert!(s.slack < 1e-7);
        let s = solve(&hard, &[1.0], &[], 0.1, &mut Vec::new(), Objective::Usage).unwrap();
        assert!((s.step[0] + 1.0 / 6.0).abs() < 1e-6, "{s:?}");
        // A trust region of 0.05 stops the step there.
        let s = solve(&hard, &[0.05], &[], 10.0, &mut Vec::new(), Objective::Usage).unwrap();
        assert!((s.step[0] + 0.05).abs() < 1e-6 && (s.usage - 0.95).abs() < 1e-6);
    }

    /// The time objective: min δ_t s.t. |1 + δ_x − 2δ_t| ≤ 1 and |0.8 − δ_x − δ_t| ≤ 1
    /// (columns δ_x, δ_t) gives δ_x ≤ 2δ_t and δ_x ≥ −0.2 − δ_t, so δ_t = −1/15 with
    /// δ_x = −2/15; a radius of 0.05 on δ_t stops it there.
    #[test]
    fn the_time_objective_takes_the_shortest_step_the_rows_allow() {
        let prog = Program {
            usage: vec![
                LinRow {
                    value: 1.0,
                    grad: vec![(0, 1.0), (1, -2.0)],
                    group: 0,
                    one_sided: false,
                },
                LinRow {
                    value: 0.8,
                    grad: vec![(0, -1.0), (1, -1.0)],
                    group: 1,
                    one_sided: false,
                },
            ],
            hard: Vec::new(),
        };
        let s = solve(
            &prog,
            &[1.0, 1.0],
            &[],
            10.0,
            &mut Vec::new(),
            Objective::Column(1),
        )
        .unwrap();
        assert!((s.step[1] + 1.0 / 15.0).abs() < 1e-6, "{s:?}");
        assert!((s.step[0] + 2.0 / 15.0).abs() < 1e-6, "{s:?}");
        assert!(s.usage <= 1.0 + 1e-7);
        let s = solve(
            &prog,
            &[1.0, 0.05],
            &[],
            10.0,
            &mut Vec::new(),
            Objective::Column(1),
        )
        .unwrap();
        assert!((s.step[1] + 0.05).abs() < 1e-6, "{s:?}");
    }
}
