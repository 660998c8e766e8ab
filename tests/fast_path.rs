//! The fast planner keeps its answer: T* from the production path (4001-point grid,
//! vectorized τ-domain kernel, parabolic peak refinement, probes at the previous peaks,
//! bisection or ITP) against a slow, dense reference on the paper scenario and on 100
//! seeded random valid scenarios.
//!
//! **The reference.** Bisection on T (the paper's Algorithm 1, written out here, not the
//! core's search loop) over the same `[search.lower, search.upper]` with the same
//! `search.tolerance`, where every feasibility decision is
//! `Grid::check_reference(T).max() <= 1` on a dense grid: the full time-domain flatness
//! map (`flatness::crane_state`) at every point and golden-section refinement of every
//! local maximum. 100,000 points for the paper scenario, 20,000 for the random ones (to
//! keep the test affordable). A T at or below the grid's singular time (ÿ2 ≥ g somewhere)
//! counts as infeasible, as does a non-finite usage.
//!
//! **What is asserted, and why it is the right bound.** Let T_f be the fast threshold
//! (smallest T the fast check calls feasible) and T_r the reference one. Both searches
//! keep the invariant "lo infeasible, hi feasible, stop at hi − lo ≤ δ" and return hi, so
//! under monotone feasibility T*_fast ∈ [T_f, T_f + δ) and T*_ref ∈ [T_r, T_r + δ), hence
//!
//!   |T*_fast − T*_ref| ≤ δ + ε_grid,   ε_grid = |T_f − T_r|,
//!
//! where ε_grid is the fast grid's own discretization measured in time. It is not assumed
//! but measured per scenario and algorithm: the reference is asked about both ends of
//! the fast planner's final bracket (lo = `infeasible_below`, hi = T*). If it calls hi
//! feasible and lo infeasible, T_r lies in the same bracket (lo, hi] as T_f and ε_grid is
//! taken as 0 (the bound is then δ, and the bracket agreement is itself a proof that
//! |T*_ref − T*_fast| ≤ δ for any search with that invariant). Otherwise T_r is located
//! by reference bisection to δ/1024 and ε_grid is its distance from the fast bracket.
//! Separately, ε_grid must stay below [`EPS_GRID_MAX`], and the fast check's usage at T*
//! must agree with the reference's to [`USAGE_GAP_MAX`] (relative): the discretization
//! error of the 4001-point grid with refinement, stated here instead of absorbed into a
//! looser δ. The only other slack is [`ROUNDING`] for floating-point subtraction. A third
//! test runs the same comparison with a deliberately coarse fast grid, so the ε_grid
//! measurement (which the real grid never triggers) is itself exercised.
//!
//! Measured (seed below): bisection gives the reference's T* bit for bit in all 101
//! scenarios; ITP stops elsewhere in the final bracket, at most 7.6e-5 s from it (< δ);
//! the reference never disagrees with a fast bracket end (ε_grid = 0), and the largest
//! usage gap at T* (5.5e-8) implies a threshold shift of 1.2e-8 s.
//!
//! Runtime: ~10 s in release on this 2-core machine (the two tests run in parallel;
//! ~45 s while a sweep occupies both cores); run with
//! `cargo test --release --test fast_path -- --nocapture` to see the measured numbers.
//! Unoptimized (debug) builds are ~150× slower here (a 100,000-point reference check
//! takes ~5 s instead of ~30 ms), so there the tests are `#[ignore]`d with that reason;
//! `cargo test --test fast_path -- --ignored` still runs them.

use dpcrane_core::constraints::{Grid, GridSpec};
use dpcrane_core::dynamics::Params;
use dpcrane_core::plan::flat_profile_polynomial;
use dpcrane_core::scenario::{Obstacle, Search, SearchAlgorithm};
use dpcrane_core::{Scenario, Usage};

/// Reference grid of the paper scenario.
const PAPER_REFERENCE_POINTS: usize = 100_000;
/// Reference grid of the random scenarios. Its own discretization is negligible: in the
/// scenario with the largest fast-vs-reference gap, the 20,000-point reference agrees
/// with a 400,000-point one to 3e-13 in usage.
const RANDOM_REFERENCE_POINTS: usize = 20_000;
/// Number of accepted random scenarios.
const RANDOM_SCENARIOS: usize = 100;
/// Seed of the scenario generator.
const SEED: u64 = 0x00d1_ce5e_ed00_0006;
/// Largest allowed threshold shift between the fast grid and the reference, s, measured
/// (ε_grid) or implied by the usage gap at T* through the reference's local slope. The
/// fast check refines each sampled peak at the parabola vertex with an exact evaluation,
/// an error of O(h³…h⁴) for a smooth peak (h = 1/4000), and peaks at hoist breakpoints are
/// grid points (both sides). Measured over the 101 scenarios: ε_grid = 0 in every run,
/// implied ≤ 1.3e-8 s; the bound keeps 1e-6 s = δ/100.
const EPS_GRID_MAX: f64 = 1e-6;
/// Largest allowed relative gap between the fast and the reference usage at T*, for the
/// peak and for every constraint. Measured: peak ≤ 1.2e-8, any constraint ≤ 5.6e-8 (the
/// hook swing rate of a scenario with short hoist moves, where the 4001-point grid is
/// coarsest relative to the peak width; the same scenario gives 4.6e-11 on a
/// 20,000-point fast grid, i.e. order ≈ 3.4 in h). A usage gap of 1e-6 moves T by about
/// 1e-6 · T* / k, k ≥ 1 the log-slope of the usage in T: ≤ 2e-5 s = δ/5 for T* ≤ 20 s.
const USAGE_GAP_MAX: f64 = 1e-6;
/// Floating-point slack on |T*_fast − T*_ref| (a few ulps of T ≈ 10 s).
const ROUNDING: f64 = 1e-12;

/// SplitMix64 (Steele, Lea, Flood 2014): a tiny, seedable, dependency-free generator.
struct SplitMix64(u64);

impl SplitMix64 {
    fn next_u64(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    }

    /// Uniform in [a, b).
    fn uniform(&mut self, a: f64, b: f64) -> f64 {
        let u = (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64;
        a + (b - a) * u
    }

    /// True with probability p.
    fn chance(&mut self, p: f64) -> bool {
        self.uniform(0.0, 1.0) < p
    }

    fn pick<T: Copy>(&mut self, items: &[T]) -> T {
        items[(self.next_u64() % items.len() as u64) as usize]
    }
}

/// A random scenario over sensible ranges (not necessarily valid or feasible).
fn random_scenario(rng: &mut SplitMix64) -> Scenario {
    let mut s = Scenario::paper();
    let c = &mut s.crane;
    c.trolley_mass = rng.uniform(5.0, 50.0);
    c.hook_mass = rng.uniform(0.5, 20.0);
    c.payload_mass = rng.uniform(0.2, 20.0);
    c.sling_length = rng.uniform(0.1, 1.0);
    c.gravity = rng.uniform(9.78, 9.83);
    let l2 = c.sling_length;

    let t = &mut s.task;
    t.start = rng.uniform(-2.0, 2.0);
    let distance = rng.uniform(0.3, 4.0) * if rng.chance(0.3) { -1.0 } else { 1.0 };
    t.target = t.start + distance;
    t.depth = l2 + rng.uniform(0.6, 5.0);
    t.obstacle_position = None;
    t.obstacle_top = None;
    let (lo, hi) = (t.start.min(t.target), t.start.max(t.target));
    let kind = rng.uniform(0.0, 1.0);
    if kind < 0.5 {
        // The paper's form: a zero-width wall at xb with top lb.
        t.obstacle_position = Some(t.start + distance * rng.uniform(0.1, 0.9));
        t.obstacle_top = Some(l2 + 0.1 + rng.uniform(0.1, 0.98) * (t.depth - l2 - 0.1));
    } else if kind < 0.8 {
        // One to three boxes, with payload size and clearance.
        t.payload_half_height = rng.uniform(0.0, 0.1);
        t.clearance = rng.uniform(0.0, 0.05);
        let k = 1 + (rng.next_u64() % 3) as usize;
        let margin = 0.05 * (hi - lo);
        let mut edges: Vec<f64> = (0..2 * k)
            .map(|_| rng.uniform(lo + margin, hi - margin))
            .collect();
        edges.sort_by(f64::total_cmp);
        let depth = t.depth;
        let floor = l2 + t.payload_half_height + t.clearance + 0.1;
        s.obstacles = edges
            .chunks(2)
            .map(|e| Obstacle {
                left: e[0],
                right: e[1],
                top: rng.uniform(floor, depth + 0.2),
            })
            .collect();
    }
    // else: no obstacle (constant hoist profile).

    let l = &mut s.limits;
    l.trolley_velocity = rng.uniform(0.3, 2.0);
    l.trolley_acceleration = rng.uniform(0.2, 2.0);
    l.hook_swing_deg = rng.uniform(0.5, 6.0);
    l.payload_swing_deg = rng.uniform(0.5, 6.0);
    l.hook_swing_rate_deg = rng.uniform(2.0, 20.0);
    l.payload_swing_rate_deg = rng.uniform(2.0, 20.0);
    l.hoist_velocity = rng.chance(0.3).then(|| rng.uniform(0.2, 2.0));
    l.hoist_acceleration = rng.chance(0.3).then(|| rng.uniform(0.2, 2.0));
    l.min_rope_length = rng.chance(0.2).then(|| rng.uniform(0.05, 0.5));
    s.planner.hoist_order = rng.pick(&[3, 5, 7, 7, 7, 9, 15]);
    s
}

/// The slow, dense reference feasibility test of one scenario.
struct DenseReference {
    grid: Grid,
    params: Params,
    checks: std::cell::Cell<usize>,
}

impl DenseReference {
    fn new(s: &Scenario, points: usize) -> Self {
        let mut dense = s.clone();
        dense.search.grid_points = points;
        Self {
            grid: Grid::new(
                flat_profile_polynomial(&dense),
                &GridSpec::from_scenario(&dense),
            ),
            params: Params::from(&s.crane),
            checks: std::cell::Cell::new(0),
        }
    }

    /// Usage at T by the reference check; `None` where the maps are singular (at or
    /// below the grid's singular time, the fast check's rule) or a usage is NaN.
    fn usage(&self, t: f64) -> Option<Usage> {
        self.checks.set(self.checks.get() + 1);
        if t <= self.grid.singular_time() * (1.0 + 1e-9) {
            return None;
        }
        let u = self.grid.check_reference(t, &self.params);
        let finite_or_inf = u.iter().all(|(_, v)| !v.is_nan());
        finite_or_inf.then_some(u)
    }

    /// Peak usage at T (+∞ where singular).
    fn peak(&self, t: f64) -> f64 {
        self.usage(t).map_or(f64::INFINITY, |u| u.max())
    }

    fn feasible(&self, t: f64) -> bool {
        self.peak(t) <= 1.0
    }

    /// Algorithm 1 with reference decisions: `Some(T*)`, or `None` if `upper` is
    /// infeasible.
    fn bisection(&self, search: &Search) -> Option<f64> {
        if !self.feasible(search.upper) {
            return None;
        }
        let (mut lo, mut hi) = (search.lower, search.upper);
        while hi - lo > search.tolerance {
            let t = 0.5 * (lo + hi);
            if self.feasible(t) {
                hi = t;
            } else {
                lo = t;
            }
        }
        Some(hi)
    }

    /// A bracket (infeasible, feasible] of the reference threshold, `width` wide, from an
    /// infeasible `lo` and a feasible `hi`.
    fn threshold(&self, mut lo: f64, mut hi: f64, width: f64) -> (f64, f64) {
        while hi - lo > width {
            let t = 0.5 * (lo + hi);
            if self.feasible(t) {
                hi = t;
            } else {
                lo = t;
            }
        }
        (lo, hi)
    }

    /// ε_grid of one fast result, given the reference peaks at its bracket ends: 0 when
    /// the reference agrees with both ends (lo infeasible, hi feasible), else the
    /// distance from the bracket to the reference threshold, located to δ/1024 and
    /// rounded up (the far end of the threshold's bracket is used).
    fn grid_shift(
        &self,
        (lo, peak_lo): (f64, f64),
        (hi, peak_hi): (f64, f64),
        search: &Search,
    ) -> f64 {
        let tol = search.tolerance;
        let width = tol / 1024.0;
        if peak_hi > 1.0 {
            // The fast check called an infeasible T feasible: the threshold is above hi.
            let mut step = tol;
            let mut below = hi;
            let mut above = (hi + step).min(search.upper);
            while !self.feasible(above) {
                assert!(above < search.upper, "reference: upper infeasible");
                below = above;
                step *= 2.0;
                above = (hi + step).min(search.upper);
            }
            return self.threshold(below, above, width).1 - hi;
        }
        if lo > search.lower && peak_lo <= 1.0 {
            // The fast check called a feasible T infeasible: the threshold is below lo.
            let mut step = tol;
            let mut above = lo;
            let mut below = (lo - step).max(search.lower);
            while below > search.lower && self.feasible(below) {
                above = below;
                step *= 2.0;
                below = (lo - step).max(search.lower);
            }
            return lo - self.threshold(below, above, width).0;
        }
        0.0
    }
}

/// One fast-vs-reference comparison.
#[derive(Debug, Clone)]
struct Outcome {
    /// Scenario, algorithm, active constraint and where its peak is (for the worst case).
    label: String,
    fast: f64,
    reference: f64,
    /// Measured threshold shift (0 when the reference agrees with the fast bracket), s.
    eps_grid: f64,
    /// Threshold shift implied by the usage gap at T* and the reference slope, s.
    eps_implied: f64,
    /// Relative gap of the peak usage at T*, (reference − fast) / reference.
    usage_gap: f64,
    /// The largest relative gap over all constraints at T*.
    worst_kind_gap: f64,
    checks: usize,
}

/// Plans `s` with `algorithm` on the fast path, compares with the reference T* and
/// asserts |T*_fast − T*_ref| ≤ δ + ε_grid (ε_grid measured); [`assert_grid_accuracy`]
/// then bounds ε_grid and the usage gaps.
fn compare(
    label: &str,
    s: &Scenario,
    algorithm: SearchAlgorithm,
    reference: &DenseReference,
    t_ref: f64,
) -> Outcome {
    let mut s = s.clone();
    s.search.algorithm = algorithm;
    let p = dpcrane_core::plan(&s).unwrap_or_else(|e| panic!("{label} {algorithm:?}: {e}"));
    let tol = s.search.tolerance;
    let (lo, hi) = (p.infeasible_below, p.transport_time);
    assert!(
        hi - lo <= tol && p.usage.max() <= 1.0,
        "{label} {algorithm:?}: bracket ({lo}, {hi}], usage {}",
        p.usage.max()
    );
    let fast_peak = p.usage.max();
    let u_hi = reference
        .usage(hi)
        .unwrap_or_else(|| panic!("{label} {algorithm:?}: the reference finds T* = {hi} singular"));
    let peak_hi = u_hi.max();
    let peak_lo = reference.peak(lo);
    let eps_grid = reference.grid_shift((lo, peak_lo), (hi, peak_hi), &s.search);
    // The premise of the bound, locally: the reference peak usage falls with T.
    let slope = (peak_lo - peak_hi) / (hi - lo);
    assert!(
        slope > 0.0,
        "{label} {algorithm:?}: reference peak usage {peak_lo} at lo = {lo} is not above {peak_hi} at hi = {hi}"
    );
    // The fast grid's discretization, measured at T*: relative gap of every usage, and
    // the threshold shift it implies through the local slope of the reference's peak.
    let usage_gap = (peak_hi - fast_peak) / peak_hi;
    let mut worst_kind_gap = 0.0f64;
    for (k, v) in u_hi.iter() {
        let f = p.usage.get(k);
        let gap = if v == f {
            0.0
        } else {
            (v - f) / v.abs().max(f.abs())
        };
        if gap.abs() > worst_kind_gap.abs() {
            worst_kind_gap = gap;
        }
    }
    let eps_implied = (peak_hi - fast_peak).max(0.0) / slope;
    let diff = (hi - t_ref).abs();
    assert!(
        diff <= tol + eps_grid + ROUNDING,
        "{label} {algorithm:?}: T*_fast = {hi}, T*_ref = {t_ref}: |diff| = {diff:e} > δ + ε_grid = {tol:e} + {eps_grid:e}"
    );
    let active = p.usage.active();
    let label = format!(
        "{label} {algorithm:?} (T*_fast = {hi}, T*_ref = {t_ref}, hoist order {}, breakpoints {:.6?}, active {active} at τ = {:.6})",
        s.planner.hoist_order,
        flat_profile_polynomial(&s).y2.breakpoints(),
        fast_peak_fraction(&s, hi, active)
    );
    Outcome {
        label,
        fast: hi,
        reference: t_ref,
        eps_grid,
        eps_implied,
        usage_gap,
        worst_kind_gap,
        checks: p.feasibility_checks,
    }
}

/// The fast grid's own discretization stays small: the threshold shift (measured and
/// implied) below [`EPS_GRID_MAX`], every usage gap at T* below [`USAGE_GAP_MAX`].
fn assert_grid_accuracy(o: &Outcome) {
    assert!(
        o.eps_grid.max(o.eps_implied) <= EPS_GRID_MAX,
        "{}: the fast grid shifts the threshold by {:e} s (implied by the usage gap: {:e} s), more than {EPS_GRID_MAX:e}",
        o.label,
        o.eps_grid,
        o.eps_implied
    );
    assert!(
        o.usage_gap.abs().max(o.worst_kind_gap.abs()) <= USAGE_GAP_MAX,
        "{}: relative usage gap at T*: peak {:e}, worst constraint {:e}; more than {USAGE_GAP_MAX:e}",
        o.label,
        o.usage_gap,
        o.worst_kind_gap
    );
}

/// τ of the fast check's peak of `kind` at T (for messages).
fn fast_peak_fraction(s: &Scenario, t: f64, kind: dpcrane_core::ConstraintKind) -> f64 {
    let grid = Grid::new(flat_profile_polynomial(s), &GridSpec::from_scenario(s));
    grid.check(t).peak_fraction[kind]
}

/// Prints max |T*_fast − T*_ref|, identical results, max ε_grid (measured and implied),
/// the largest usage gaps and where the largest one is.
fn summarize(name: &str, outcomes: &[Outcome]) {
    let max = |f: &dyn Fn(&Outcome) -> f64| outcomes.iter().map(f).fold(0.0, f64::max);
    let max_diff = max(&|o| (o.fast - o.reference).abs());
    let max_eps = max(&|o| o.eps_grid);
    let max_implied = max(&|o| o.eps_implied);
    let max_gap = max(&|o| o.usage_gap.abs());
    let max_kind_gap = max(&|o| o.worst_kind_gap.abs());
    let exact = outcomes.iter().filter(|o| o.fast == o.reference).count();
    let checks: usize = outcomes.iter().map(|o| o.checks).sum();
    println!(
        "{name}: {} runs, max |T*_fast − T*_ref| = {max_diff:.3e} s (δ = {:.0e}), identical T* in {exact}; \
         ε_grid: measured max {max_eps:.3e} s, implied by the usage gap max {max_implied:.3e} s; \
         max relative usage gap at T*: peak {max_gap:.3e}, any constraint {max_kind_gap:.3e}; mean checks {:.1}",
        outcomes.len(),
        Scenario::paper().search.tolerance,
        checks as f64 / outcomes.len().max(1) as f64
    );
    if let Some(worst) = outcomes
        .iter()
        .max_by(|a, b| a.usage_gap.abs().total_cmp(&b.usage_gap.abs()))
    {
        println!(
            "{name}: largest peak usage gap {:.3e} (implied ε_grid {:.3e} s) in {}",
            worst.usage_gap, worst.eps_implied, worst.label
        );
    }
}

#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "slow unoptimized (~150x); run with --release, or pass --ignored"
)]
fn paper_scenario_fast_t_star_matches_dense_reference() {
    let s = Scenario::paper();
    let reference = DenseReference::new(&s, PAPER_REFERENCE_POINTS);
    let t_ref = reference
        .bisection(&s.search)
        .expect("the paper scenario is feasible at upper");
    let mut outcomes = Vec::new();
    for algorithm in [SearchAlgorithm::Bisection, SearchAlgorithm::Itp] {
        let o = compare("paper", &s, algorithm, &reference, t_ref);
        assert_grid_accuracy(&o);
        println!(
            "paper {algorithm:?}: T*_fast = {:.9} s, T*_ref = {:.9} s ({} points), ε_grid = {:.3e} s (implied {:.3e} s), usage gap {:.3e}, {} checks",
            o.fast, o.reference, PAPER_REFERENCE_POINTS, o.eps_grid, o.eps_implied, o.usage_gap, o.checks
        );
        outcomes.push(o);
    }
    summarize("paper", &outcomes);
    println!("paper: {} reference checks", reference.checks.get());
}

#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "slow unoptimized (~150x); run with --release, or pass --ignored"
)]
fn random_scenarios_fast_t_star_matches_dense_reference() {
    let wanted = RANDOM_SCENARIOS;
    let mut rng = SplitMix64(SEED);
    let (mut invalid, mut infeasible, mut drawn) = (0usize, 0usize, 0usize);
    let mut per_algorithm: [Vec<Outcome>; 2] = [Vec::new(), Vec::new()];
    let mut accepted = 0;
    let mut reference_checks = 0;
    while accepted < wanted {
        drawn += 1;
        assert!(drawn < 50 * wanted, "too many rejected draws: {drawn}");
        let s = random_scenario(&mut rng);
        if s.validate().is_err() {
            invalid += 1;
            continue;
        }
        match dpcrane_core::plan(&s) {
            Err(e) if e.is_infeasible() => {
                infeasible += 1;
                continue;
            }
            Err(e) => panic!("draw {drawn}: unexpected error {e}"),
            Ok(_) => {}
        }
        let label = format!("draw {drawn}");
        let reference = DenseReference::new(&s, RANDOM_REFERENCE_POINTS);
        let t_ref = reference.bisection(&s.search).unwrap_or_else(|| {
            panic!("{label}: the fast path calls upper feasible, the reference does not: {s:?}")
        });
        for (k, algorithm) in [SearchAlgorithm::Bisection, SearchAlgorithm::Itp]
            .into_iter()
            .enumerate()
        {
            let o = compare(&label, &s, algorithm, &reference, t_ref);
            assert_grid_accuracy(&o);
            per_algorithm[k].push(o);
        }
        reference_checks += reference.checks.get();
        accepted += 1;
    }
    println!(
        "random: {accepted} accepted of {drawn} drawn ({invalid} invalid, {infeasible} infeasible at upper), \
         T* in [{:.3}, {:.3}] s, reference {RANDOM_REFERENCE_POINTS} points, {reference_checks} reference checks",
        per_algorithm[0].iter().map(|o| o.reference).fold(f64::INFINITY, f64::min),
        per_algorithm[0].iter().map(|o| o.reference).fold(0.0, f64::max),
    );
    summarize("random bisection", &per_algorithm[0]);
    summarize("random itp", &per_algorithm[1]);
}

/// The coarsest grid accepted (`search::MIN_GRID_POINTS`, 101 points) shows no grid
/// shift: the check polishes every peak it finds to the true local peak, so T* is the
/// reference's within δ and the usage at T* is the reference's to rounding. (Before the
/// polish, a 21-point grid shifted the threshold by ≈ 2.3e-4 s, and 101 points returned a
/// T* at which the 4001-point check was infeasible.)
#[test]
#[cfg_attr(
    debug_assertions,
    ignore = "slow unoptimized (~150x); run with --release, or pass --ignored"
)]
fn coarsest_grid_shows_no_grid_shift() {
    let mut s = Scenario::paper();
    let reference = DenseReference::new(&s, RANDOM_REFERENCE_POINTS);
    let t_ref = reference.bisection(&s.search).expect("feasible at upper");
    s.search.grid_points = dpcrane_core::search::MIN_GRID_POINTS;
    for algorithm in [SearchAlgorithm::Bisection, SearchAlgorithm::Itp] {
        let o = compare("coarsest paper", &s, algorithm, &reference, t_ref);
        println!(
            "coarsest paper {algorithm:?}: T*_fast = {:.9} s, T*_ref = {:.9} s, ε_grid = {:.3e} s (implied {:.3e} s), usage gap {:.3e}",
            o.fast, o.reference, o.eps_grid, o.eps_implied, o.usage_gap
        );
        assert!(o.eps_grid <= s.search.tolerance, "{o:?}");
        assert!(
            o.usage_gap.abs() <= 1e-9 && o.worst_kind_gap.abs() <= 1e-9,
            "{o:?}"
        );
    }
}

/// The production bisection ([`search::bisection_verified`]: probes as the midpoint oracle,
/// one dense verification of the final `hi`, corrections on failure) returns exactly what
/// Algorithm 1 with a dense check at every midpoint returns: the same T*, the same
/// infeasible end, the same step count and the same usage at T*, bit for bit, on the
/// paper scenario, on coarse and fine grids, and on 300 seeded random scenarios (plus
/// the fraction of dense checks it needed, printed).
#[test]
fn verified_bisection_equals_dense_bisection() {
    use dpcrane_core::search;
    let mut rng = SplitMix64(SEED ^ 0x5eed);
    let mut scenarios = vec![Scenario::paper()];
    for points in [21, 101, 16001] {
        let mut s = Scenario::paper();
        s.search.grid_points = points;
        scenarios.push(s);
    }
    while scenarios.len() < 304 {
        let mut s = random_scenario(&mut rng);
        if rng.chance(0.3) {
            s.search.grid_points = rng.pick(&[21, 101, 1001]);
        }
        if s.validate().is_ok() {
            scenarios.push(s);
        }
    }
    let (mut compared, mut infeasible, mut worst, mut stricter) = (0usize, 0, 0, 0);
    let (mut dense_verified, mut dense_plain, mut corrections) = (0usize, 0usize, 0usize);
    for (i, s) in scenarios.iter().enumerate() {
        let grid = Grid::new(flat_profile_polynomial(s), &GridSpec::from_scenario(s));
        let fast = search::bisection_verified(&grid, &s.search);
        let plain =
            search::minimal_time_with(|t| search::dense_check(&grid, t, &s.search), &s.search);
        match (fast, plain) {
            (Ok(f), Ok(p)) if f.transport_time != p.transport_time => {
                // Allowed only where the probes saw more than the dense grid: an exact
                // value above a limit at a T the grid calls feasible. Then the verified
                // T* is the larger one and the plain one is truly infeasible.
                assert!(f.transport_time > p.transport_time, "scenario {i}");
                let mut fine = s.clone();
                fine.search.grid_points = RANDOM_REFERENCE_POINTS;
                let reference = Grid::new(
                    flat_profile_polynomial(&fine),
                    &GridSpec::from_scenario(&fine),
                )
                .check_reference(p.transport_time, &Params::from(&s.crane));
                assert!(
                    reference.max() > 1.0,
                    "scenario {i}: plain T* {} verified {}: reference usage {}",
                    p.transport_time,
                    f.transport_time,
                    reference.max()
                );
                println!(
                    "scenario {i} ({} points): plain T* {} has reference usage {}, verified T* {}",
                    s.search.grid_points,
                    p.transport_time,
                    reference.max(),
                    f.transport_time
                );
                stricter += 1;
            }
            (Ok(f), Ok(p)) => {
                assert_eq!(f.infeasible_below, p.infeasible_below, "scenario {i}");
                assert_eq!(f.checks, p.checks, "scenario {i}");
                assert_eq!(f.at_optimum, p.at_optimum, "scenario {i}");
                // Each correction turns one step of the final path into a dense
                // "infeasible"; with the check at upper and the final verification that
                // is at most one more dense check than the plain search's.
                assert!(
                    f.dense_checks <= p.dense_checks + 1,
                    "scenario {i}: {} vs {}",
                    f.dense_checks,
                    p.dense_checks
                );
                worst = worst.max(f.dense_checks);
                dense_verified += f.dense_checks;
                dense_plain += p.dense_checks;
                // Each failed verification costs one dense check beyond the two needed.
                corrections += f.dense_checks.saturating_sub(2);
                compared += 1;
            }
            (Err(f), Err(p)) => {
                assert_eq!(f.to_string(), p.to_string(), "scenario {i}");
                infeasible += 1;
            }
            (f, p) => panic!("scenario {i}: verified {f:?} vs plain {p:?}"),
        }
    }
    println!(
        "verified bisection: {compared} plans identical ({infeasible} infeasible identical); \
         dense checks {dense_verified} vs {dense_plain} ({:.2} vs {:.2} per plan), \
         {corrections} corrections, at most {worst} in one plan; {stricter} stricter (coarse grids)",
        dense_verified as f64 / compared as f64,
        dense_plain as f64 / compared as f64,
    );
    assert!(compared >= 200, "{compared}");
}
