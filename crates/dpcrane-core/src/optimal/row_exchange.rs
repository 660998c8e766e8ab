//! The row-exchange loop of both optimal planners: the fixed-hoist LP's row generation
//! ([`super::lp::LpSetup::solve`]) and the co-optimizer's step LP (`slp.rs`).
//!
//! A program with many rows of which few bind is solved on subsets: solve the subset of
//! active rows, evaluate every row at its optimum, let the violated rows at the local
//! maxima of their group join, repeat until none joins — the subset optimum is then the
//! optimum of the whole program. A *group* is a sequence of rows that are neighbours in
//! τ (one quantity and sign along the grid, one kind of hard row): a violation along τ
//! is a bump, and its top is the row that cuts it.
//!
//! The loop is one function ([`exchange`]); what differs between the two programs is
//! data, its [`Rules`], and stays as it was (results bit for bit):
//!
//! - `neighbours`: the step LP also lets in the rows next to each peak (its rows are
//!   screened, so a group's neighbours need not be adjacent grid points, and its
//!   iterates move little: a peak's flank binds at the next optimum); the fixed-hoist LP
//!   only the peak (its groups are whole grids).
//! - `sweep`: when no row at a peak joins but some violated row is still out (its
//!   neighbour holds the peak and is active), the step LP lets in every violated row; the
//!   fixed-hoist LP stops there (its usage is recomputed from the coefficients on the
//!   whole grid, so the answer stays honest).
//! - `full_after`: after this many solves that added rows every row joins, and one
//!   more solve ends the loop (12 for the fixed-hoist LP, 19 for the step LP).
//!
//! The tolerance of each row (when it counts as violated) and the seeding of the first
//! subset (the hints) are the callers': the fixed-hoist LP seeds from the rows that were
//! near-binding at a nearby T, found again by their τ (its grid may differ), and from
//! the peaks of the previous coefficients; the step LP from the indices of the rows
//! near-binding at the previous iterate (its rows keep their order from one iterate to
//! the next).

use std::ops::ControlFlow;

/// The rows of a program in groups (module docs): each group's rows, in τ order.
#[derive(Debug, Clone, Default)]
pub struct Groups {
    /// Start of each group in `members`, and one past the last.
    start: Vec<usize>,
    /// The rows of every group, group after group.
    members: Vec<usize>,
}

impl Groups {
    /// No group.
    pub fn new() -> Self {
        Groups {
            start: vec![0],
            members: Vec::new(),
        }
    }

    /// Appends a group of these rows (in τ order).
    pub fn push(&mut self, rows: impl IntoIterator<Item = usize>) {
        self.members.extend(rows);
        self.start.push(self.members.len());
    }

    /// Marks in `take` (one flag per row, set to true, never cleared) the rows at the local
    /// maxima of `values` within each group: v_k ≥ v_{k−1} and v_k ≥ v_{k+1} (a group's
    /// ends compare with one side only); with `neighbours` also the rows next to each.
    pub fn peaks(&self, values: &[f64], neighbours: bool, take: &mut [bool]) {
        for g in 0..self.start.len() - 1 {
            let idx = &self.members[self.start[g]..self.start[g + 1]];
            let v = |k: usize| values[idx[k]];
            for k in 0..idx.len() {
                let left = k == 0 || v(k) >= v(k - 1);
                let right = k + 1 == idx.len() || v(k) >= v(k + 1);
                if left && right {
                    if neighbours {
                        for &r in &idx[k.saturating_sub(1)..(k + 2).min(idx.len())] {
                            take[r] = true;
                        }
                    } else {
                        take[idx[k]] = true;
                    }
                }
            }
        }
    }
}

/// What differs between the exchange loops of the two programs (module docs).
#[derive(Debug, Clone, Copy)]
pub struct Rules {
    /// The rows next to each peak join with it.
    pub neighbours: bool,
    /// When no violated row at a peak is out but another violated row is, every
    /// violated row joins.
    pub sweep: bool,
    /// After this many solves that added rows, every row joins.
    pub full_after: usize,
}

/// How [`exchange`] ended.
#[derive(Debug)]
pub enum End<S, E> {
    /// No row joined: `solution` is the optimum of the whole program; `excess` the
    /// rows' excesses at it.
    Solved {
        /// The last subset optimum.
        solution: S,
        /// Every row's excess there ([`exchange`]'s `evaluate`).
        excess: Vec<f64>,
    },
    /// `solve` stopped the loop.
    Stopped(E),
}

/// The exchange loop (module docs) over the rows `0..active.len()`: `active` holds the
/// first subset and ends with the last. `solve` solves the subset of the active rows
/// (or stops the loop: `Break`); `evaluate` writes every row's excess at a subset optimum
/// and the tolerance above which it counts as violated. Returns how it ended and the
/// number of solves.
pub fn exchange<S, E>(
    groups: &Groups,
    active: &mut [bool],
    rules: Rules,
    mut solve: impl FnMut(&[bool]) -> ControlFlow<E, S>,
    mut evaluate: impl FnMut(&S, &mut [f64], &mut [f64]),
) -> (End<S, E>, usize) {
    let n = active.len();
    let mut excess = vec![0.0; n];
    let mut tolerance = vec![0.0; n];
    let mut peaks = vec![false; n];
    let mut solves = 0;
    loop {
        let solution = match solve(active) {
            ControlFlow::Continue(s) => s,
            ControlFlow::Break(e) => return (End::Stopped(e), solves + 1),
        };
        solves += 1;
        evaluate(&solution, &mut excess, &mut tolerance);
        peaks.iter_mut().for_each(|p| *p = false);
        groups.peaks(&excess, rules.neighbours, &mut peaks);
        let mut added = false;
        for r in 0..n {
            if !active[r] && peaks[r] && excess[r] > tolerance[r] {
                active[r] = true;
                added = true;
            }
        }
        if !added && rules.sweep && (0..n).any(|r| !active[r] && excess[r] > tolerance[r]) {
            for r in 0..n {
                if excess[r] > tolerance[r] {
                    active[r] = true;
                    added = true;
                }
            }
        }
        if !added {
            return (End::Solved { solution, excess }, solves);
        }
        if solves >= rules.full_after {
            active.iter_mut().for_each(|a| *a = true);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Peaks are the rows not below either neighbour in their group (the ends compare
    /// with one side); with `neighbours` the rows next to them join.
    #[test]
    fn peaks_are_local_maxima_within_each_group() {
        let mut g = Groups::new();
        g.push([0, 1, 2, 3, 4]);
        g.push([5]);
        g.push([7, 6]);
        let v = [1.0, 3.0, 2.0, 2.0, 5.0, -1.0, 0.5, 0.4];
        let mut take = vec![false; 8];
        g.peaks(&v, false, &mut take);
        assert_eq!(
            take,
            [false, true, false, false, true, true, true, false],
            "1 and 4 in the first group, the lone 5, and 6 (last of its group, above 7)"
        );
        let mut take = vec![false; 8];
        g.peaks(&v, true, &mut take);
        assert_eq!(take, [true, true, true, true, true, true, true, true]);
    }

    /// A mock program of one group of rows 0..6 whose excess at a subset optimum falls
    /// with the number of active rows: the exchange lets in the violated peak each
    /// round, stops when none is left, and a tight round limit forces every row in.
    #[test]
    fn exchange_adds_violated_peaks_until_none_and_obeys_the_rules() {
        let mut g = Groups::new();
        g.push(0..6);
        // Excess of row r: the bump 1 − |r − 2|/4, minus 0.3 per active row.
        let run = |rules: Rules| {
            let mut active = vec![false; 6];
            let (end, solves) = exchange::<usize, ()>(
                &g,
                &mut active,
                rules,
                |a| ControlFlow::Continue(a.iter().filter(|&&x| x).count()),
                |&n, e, tol| {
                    for (r, (e, t)) in e.iter_mut().zip(tol.iter_mut()).enumerate() {
                        *e = 1.0 - (r as f64 - 2.0).abs() / 4.0 - 0.3 * n as f64;
                        *t = 0.0;
                    }
                },
            );
            (end, solves, active)
        };
        let plain = Rules {
            neighbours: false,
            sweep: false,
            full_after: 100,
        };
        // Round 1: row 2 (the peak) joins; round 2: row 2 is active, the peak is
        // taken, nothing else at a peak: without a sweep the loop ends.
        let (end, solves, active) = run(plain);
        assert!(matches!(end, End::Solved { solution: 1, .. }));
        assert_eq!(solves, 2);
        assert_eq!(active, [false, false, true, false, false, false]);
        // With the sweep the rows still violated in round 2 (excess 0.2, 0.45, 0.7, 0.45,
        // 0.2, −0.05) join there; in round 3 none is.
        let (_, solves, active) = run(Rules {
            sweep: true,
            ..plain
        });
        assert_eq!(solves, 3);
        assert_eq!(active, [true, true, true, true, true, false]);
        // With neighbours rows 1 and 3 join with the peak at once.
        let (_, solves, active) = run(Rules {
            neighbours: true,
            ..plain
        });
        assert_eq!(solves, 2);
        assert_eq!(active, [false, true, true, true, false, false]);
        // After one solve that added rows, every row joins.
        let (_, solves, active) = run(Rules {
            full_after: 1,
            ..plain
        });
        assert_eq!(solves, 2);
        assert!(active.iter().all(|&a| a));
        // A stopped solve ends the loop and counts.
        let mut active = vec![false; 6];
        let (end, solves) = exchange::<usize, &str>(
            &g,
            &mut active,
            plain,
            |_| ControlFlow::Break("no"),
            |_, _, _| {},
        );
        assert!(matches!(end, End::Stopped("no")));
        assert_eq!(solves, 1);
    }
}
