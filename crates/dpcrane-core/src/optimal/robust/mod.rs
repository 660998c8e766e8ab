//! Robust time-optimal plans (`[planner.robust]`): the shortest T whose plan leaves at
//! most ε of residual swing on every crane model of a range of sling lengths, hook and
//! payload masses, keeps the swing limits on them and clears the obstacles with the
//! longest sling.
//!
//! 1. **Obstacles.** The payload of a sling Δ longer than the planned one hangs Δ lower,
//!    so the problem is planned with every obstacle level raised by Δ = max sling −
//!    `crane.sling_length` ([`Problem::with_spans_raised`]).
//! 2. **The hoist.** The optimal planner's plan of that problem gives the hoist profile
//!    Y(τ) and the τ-intervals in which the payload is below each obstacle's level; both
//!    are kept (the hoist is not co-optimized for robustness). With the fixed hoist that
//!    is the fixed-hoist plan; with the co-optimized hoist both the fixed-hoist and the
//!    co-optimized plan's hoists are tried and the shorter robust plan is kept. Where the payload is below a level, x2 stays on the
//!    near side of that obstacle before its crossing and on the far side after it (the
//!    corridor rows of [`LpSetup`]).
//! 3. **The program.** At a T, the fixed-hoist LP over the x2 coefficients (the limits
//!    of the planning crane on the LP grid, `optimal::lp`, and its trolley jerk when
//!    limited) gains, for every model of the
//!    design set, the rows of its residual swing amplitude ≤ ε u (`residual.rs`, from
//!    the linearized swing along the planned rope, `ltv.rs`) and the rows of its swing
//!    limits at the nodes where they bind (added as they are found violated, like the
//!    LP's own row generation). T* = the shortest T with u* ≤ 1, by false position to
//!    `search.tolerance` (or T = `planner.duration`).
//! 4. **Certification.** The plan at T* is checked densely on the planning crane
//!    ([`crate::constraints::Grid::check`]); a limit above 1 there gets its LP limit
//!    scaled down by the excess, and T* is searched again.
//! 5. **Verification.** The plan is prescribed to the nonlinear model of every model of
//!    the verification grid (`verify.rs`, `verification_models` points per range). Where
//!    the nonlinear residual exceeds ε although the linearized one of a design model
//!    keeps it, the bound of the rows is scaled by their ratio (the linearization's
//!    error); a model outside the design set whose residual or swing exceeds its bound
//!    joins the design set (the worst [`ADD_PER_ROUND`] of them). This repeats up to
//!    [`MAX_ROUNDS`] times; a plan that never verifies is an [`Error::Solver`] naming
//!    the worst model.
//!
//! The design set starts as the `models`-point grid of every range (corners included).

mod ltv;
mod residual;
#[cfg(test)]
mod tests;
mod verify;

pub(crate) use ltv::Model;

use crate::basis::bspline::BSplineBasis;
use crate::constraints::{FlatProfile, Grid, X2Profile};
use crate::error::{Error, Result};
use crate::hoist::HoistProfile;
use crate::model::Params;
use crate::plan::{Plan, RobustModel, RobustReport};
use crate::problem::{PlanOptions, Problem};
use crate::quantity::{PerQuantity, Quantity};
use crate::scenario::RobustOptions;
use crate::scenario::{HoistMode, Method};

use super::lp::{ExtraRow, ExtraRows, Hint, LpOutcome, LpSetup, LpSolution, LP_QUANTITIES};
use super::sensitivity::jerk_derivatives;
use crate::jet::Jet;
use ltv::{respond, Forcing, Response, NODES};
use residual::{ModalRows, Modes};

/// Rounds of verification and correction at most.
pub const MAX_ROUNDS: usize = 6;

/// Models added to the design set per round at most.
pub const ADD_PER_ROUND: usize = 6;

/// Rounds of the dense certification (limit scaling) per T search at most.
pub const MAX_CERTIFICATION_ROUNDS: usize = 4;

/// Factor by which T grows while no feasible T is known.
const GROWTH: f64 = 1.2;

/// Trials of the false-position search on T at most (it stops at `search.tolerance`).
const MAX_SEARCH_STEPS: usize = 60;

/// Factor by which T grows from the last T* in a search after a correction.
const RESEARCH_GROWTH: f64 = 1.01;

/// The ranges and bounds of robust planning.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Config {
    /// Sling length range [lo, hi], m (lo = hi: the crane's value only).
    pub sling_length: [f64; 2],
    /// Hook mass range, kg.
    pub hook_mass: [f64; 2],
    /// Payload mass range, kg.
    pub payload_mass: [f64; 2],
    /// ε: the bound on the residual swing amplitude of both angles, rad.
    pub residual: f64,
    /// Design grid points per range.
    pub models: usize,
    /// Verification grid points per range.
    pub verification_models: usize,
}

impl Config {
    /// The ranges of `[planner.robust]` (a range not given: the crane's own value).
    pub fn from_options(r: &RobustOptions, params: &Params) -> Self {
        let own = |range: Option<[f64; 2]>, v: f64| range.unwrap_or([v, v]);
        Self {
            sling_length: own(r.sling_length, params.l2),
            hook_mass: own(r.hook_mass, params.m1),
            payload_mass: own(r.payload_mass, params.m2),
            residual: r.residual_swing_deg.to_radians(),
            models: r.models,
            verification_models: r.verification_models,
        }
    }

    /// The grid of `k` points per range (one point for a range of one value).
    pub fn grid(&self, k: usize) -> Vec<Model> {
        let axis = |r: [f64; 2]| -> Vec<f64> {
            if r[1] > r[0] && k >= 2 {
                (0..k)
                    .map(|i| r[0] + (r[1] - r[0]) * i as f64 / (k - 1) as f64)
                    .collect()
            } else {
                vec![r[0]]
            }
        };
        let mut out = Vec::new();
        for &l2 in &axis(self.sling_length) {
            for &m1 in &axis(self.hook_mass) {
                for &m2 in &axis(self.payload_mass) {
                    out.push(Model {
                        sling_length: l2,
                        hook_mass: m1,
                        payload_mass: m2,
                    });
                }
            }
        }
        out
    }
}

/// The robust plan and what its verification measured.
#[derive(Debug, Clone)]
pub(crate) struct Outcome {
    /// The plan.
    pub plan: Plan,
    /// The worst nonlinear residual over the verification grid, degrees, and its model.
    pub residual_deg: f64,
    pub worst: Model,
    /// Models in the final design set.
    pub design_models: usize,
    /// Models of the verification grid.
    pub verification_models: usize,
    /// The bound of the final program's residual rows, degrees.
    pub bound_deg: f64,
}

/// A swing row of one design model: its state (θ1, θ1′, θ2, θ2′), node and side.
#[derive(Debug, Clone, Copy, PartialEq)]
struct SwingKey {
    model: usize,
    state: usize,
    node: usize,
    sign: f64,
}

/// The LP quantity of each state of the linearized swing.
const STATE_QUANTITY: [Quantity; 4] = [
    Quantity::HookSwing,
    Quantity::HookSwingRate,
    Quantity::PayloadSwing,
    Quantity::PayloadSwingRate,
];

/// The robust planner on one problem: the program's fixed parts and what its rounds
/// have learnt.
struct Robust<'a> {
    p: &'a Problem<'a>,
    o: &'a PlanOptions,
    basis: BSplineBasis,
    y2: HoistProfile,
    taus: Vec<f64>,
    corridor: Vec<(f64, Option<f64>, Option<f64>)>,
    design: Vec<Model>,
    keys: Vec<SwingKey>,
    /// The bound of the residual rows, rad.
    bound: f64,
    /// Per-quantity limit factors of the planning crane's rows (certification).
    targets: PerQuantity<f64>,
    /// Per-state factors of the design models' swing rows (verification).
    swing_targets: [f64; 4],
    solves: usize,
    hint: Option<Hint>,
    /// T* of the last search of this program.
    last_t: Option<f64>,
}

/// The hoist a robust program keeps: Y(τ), and the τ of the entry and exit crossing of
/// every obstacle span (x2 stays on the span's near side before its entry and on its far
/// side after its exit while the payload is below the span's level).
#[derive(Debug, Clone)]
pub(super) struct Hoisting {
    pub y2: HoistProfile,
    pub crossings: Vec<(f64, f64)>,
}

impl Hoisting {
    /// The hoist and crossings of a plan.
    fn of_plan(plan: &Plan) -> Self {
        let t = plan.transport_time;
        Self {
            y2: plan.profile.y2.clone(),
            crossings: plan
                .crossings
                .iter()
                .map(|c| (c.entry_time / t, c.exit_time / t))
                .collect(),
        }
    }
}

/// One solved program at a T.
struct Solved {
    t: f64,
    usage: f64,
    solution: LpSolution,
}

/// The plan of `p` for options `o` under `[planner.robust]` `r`, with its report: the
/// robust plan (module docs) for the optimal method; for the polynomial method (no
/// freedom) its own plan, verified on the grid (design set 0, the bound ε).
pub(crate) fn plan_with_report(
    p: &Problem<'_>,
    o: &PlanOptions,
    r: &RobustOptions,
) -> Result<Plan> {
    let cfg = Config::from_options(r, &p.params);
    let report = |residual_deg: f64,
                  worst: Model,
                  design_models: usize,
                  verification_models: usize,
                  bound_deg: f64| RobustReport {
        residual_deg,
        worst: RobustModel {
            sling_length: worst.sling_length,
            hook_mass: worst.hook_mass,
            payload_mass: worst.payload_mass,
        },
        design_models,
        verification_models,
        bound_deg,
    };
    match o.method {
        Method::Optimal => {
            let out = plan(p, o, &cfg)?;
            let robust = report(
                out.residual_deg,
                out.worst,
                out.design_models,
                out.verification_models,
                out.bound_deg,
            );
            Ok(Plan {
                robust: Some(robust),
                ..out.plan
            })
        }
        Method::Polynomial => {
            let plan = crate::plan::plan_polynomial_on(p, o, &mut None)?;
            let models = cfg.grid(cfg.verification_models);
            let worst = verify::verify(p, &plan, &models)?
                .into_iter()
                .max_by(|a, b| a.residual_deg.total_cmp(&b.residual_deg))
                .expect("the verification grid has a model");
            let robust = report(
                worst.residual_deg,
                worst.model,
                0,
                models.len(),
                r.residual_swing_deg,
            );
            Ok(Plan {
                robust: Some(robust),
                ..plan
            })
        }
    }
}

/// Plans robustly (module docs). With the co-optimized hoist both hoists are tried — the
/// co-optimizer's nominal hoist and the fixed one — and the shorter plan is kept: the
/// co-optimizer's hoist is made for the nominal T, and more freedom must never give a
/// longer plan.
pub(crate) fn plan(p: &Problem<'_>, o: &PlanOptions, cfg: &Config) -> Result<Outcome> {
    let fixed = plan_with_hoist(p, &o.with_hoist(HoistMode::Fixed), cfg);
    if o.optimal.hoist == HoistMode::Fixed {
        return fixed;
    }
    let optimized = plan_with_hoist(p, o, cfg);
    match (fixed, optimized) {
        (Err(Error::Cancelled), _) | (_, Err(Error::Cancelled)) => Err(Error::Cancelled),
        (Ok(a), Ok(b)) => {
            let solves = a.plan.solves + b.plan.solves;
            let mut best = if b.plan.transport_time < a.plan.transport_time {
                b
            } else {
                a
            };
            (best.plan.solves, best.plan.feasibility_checks) = (solves, solves);
            Ok(best)
        }
        (Ok(a), Err(_)) => Ok(a),
        (Err(_), Ok(b)) => Ok(b),
        (Err(e), Err(_)) => Err(e),
    }
}

/// [`plan`] with the hoist of `o` (fixed or co-optimized) for the nominal plan.
fn plan_with_hoist(p: &Problem<'_>, o: &PlanOptions, cfg: &Config) -> Result<Outcome> {
    let verification = cfg.grid(cfg.verification_models);
    let eps_deg = cfg.residual.to_degrees();
    let mut lift = (cfg.sling_length[1] - p.params.l2).max(0.0);
    let mut learnt: Option<(Vec<Model>, f64)> = None;
    let mut last_error = String::new();
    let mut rounds = 0;
    let mut spent = 0;
    'lift: for _ in 0..=MAX_LIFTS {
        let lifted = p.with_spans_raised(lift);
        let nominal = super::plan_optimal_on(&lifted, &o.with_duration(None))?;
        let mut r = Robust::new(&lifted, o, cfg, &Hoisting::of_plan(&nominal))?;
        // Every solve of the plan counts: the nominal plans' and the earlier lifts'.
        r.solves = spent + nominal.solves;
        if let Some((design, bound)) = learnt.take() {
            (r.design, r.bound) = (design, bound);
        }
        while rounds < MAX_ROUNDS {
            rounds += 1;
            let plan = r.search(nominal.transport_time)?;
            let verdicts = verify::verify(p, &plan, &verification)?;
            let worst = verdicts
                .iter()
                .max_by(|a, b| a.residual_deg.total_cmp(&b.residual_deg))
                .copied()
                .expect("the verification grid has a model");
            let failing: Vec<&verify::Verdict> = verdicts
                .iter()
                .filter(|v| {
                    v.residual_deg > eps_deg
                        || v.swing
                            .iter()
                            .any(|&u| u > 1.0 + super::coopt::NONLINEAR_TOLERANCE)
                        || v.clearance.is_some_and(|c| c < -CLEARANCE_TOLERANCE)
                })
                .collect();
            if failing.is_empty() {
                return Ok(Outcome {
                    residual_deg: worst.residual_deg,
                    worst: worst.model,
                    design_models: r.design.len(),
                    verification_models: verification.len(),
                    bound_deg: r.bound.to_degrees(),
                    plan,
                });
            }
            last_error = format!(
                "worst residual swing {:.4} deg (bound {eps_deg} deg) at sling_length = {} m, hook_mass = {} kg, payload_mass = {} kg; {} of {} models outside a bound",
                worst.residual_deg,
                worst.model.sling_length,
                worst.model.hook_mass,
                worst.model.payload_mass,
                failing.len(),
                verification.len()
            );
            let clearance = failing
                .iter()
                .filter_map(|v| v.clearance)
                .fold(0.0f64, f64::min);
            r.correct(&plan, &failing, eps_deg)?;
            if clearance < -CLEARANCE_TOLERANCE {
                // The payload of some model dips below an obstacle's top (its swing moves
                // it along x): plan the hoist higher by the deficit.
                lift += -clearance * (1.0 + LIFT_MARGIN) + LIFT_MARGIN * 1e-2;
                learnt = Some((r.design, r.bound));
                spent = r.solves;
                continue 'lift;
            }
        }
        break;
    }
    Err(Error::Solver(format!(
        "robust plan not verified after {MAX_ROUNDS} rounds: {last_error}"
    )))
}

/// Times the hoist is planned higher at most, for a model whose payload dips below an
/// obstacle's top.
pub const MAX_LIFTS: usize = 3;

/// A clearance deficit d lifts the hoist by d (1 + this) + this/100 m.
const LIFT_MARGIN: f64 = 0.2;

/// A verification clearance above −this (m) counts as clear (the simulation's rounding).
pub const CLEARANCE_TOLERANCE: f64 = 1e-9;

impl<'a> Robust<'a> {
    fn new(
        p: &'a Problem<'a>,
        o: &'a PlanOptions,
        cfg: &Config,
        hoisting: &Hoisting,
    ) -> Result<Self> {
        let opts = &o.optimal;
        let basis = BSplineBasis::uniform(opts.degree, opts.coefficients)?;
        let y2 = hoisting.y2.clone();
        let dir = if p.target >= p.start { 1.0 } else { -1.0 };
        // Each span's level, the τ of its entry and exit crossing, and its edges.
        let spans: Vec<(f64, f64, f64, f64, f64)> = p
            .spans
            .iter()
            .zip(&hoisting.crossings)
            .map(|(sp, &(ta, tb))| (sp.level, ta, tb, dir * sp.entry, dir * sp.exit))
            .collect();
        let corridor_at = |tau: f64| {
            let y = y2.jet_side::<1>(tau, true).0[0];
            let mut upper = dir * p.target;
            let mut lower = dir * p.start;
            let mut active = false;
            for &(level, ta, tb, ea, eb) in &spans {
                if y > level + LEVEL_TOLERANCE {
                    if tau <= ta {
                        upper = upper.min(ea);
                        active = true;
                    } else if tau >= tb {
                        lower = lower.max(eb);
                        active = true;
                    }
                }
            }
            (upper, lower, active)
        };
        // The uniform LP grid, and four times denser where a span's corridor binds (x2
        // waits at an obstacle's edge while the hoist moves).
        let m = opts.lp_grid_points;
        let fine = 4 * (m - 1);
        let mut taus: Vec<f64> = (0..m).map(|i| i as f64 / (m - 1) as f64).collect();
        for i in 0..=fine {
            let tau = i as f64 / fine as f64;
            if corridor_at(tau).2 && i % 4 != 0 {
                taus.push(tau);
            }
        }
        taus.sort_by(f64::total_cmp);
        let corridor = taus
            .iter()
            .map(|&tau| {
                let (u, l, _) = corridor_at(tau);
                (tau, Some(u), Some(l))
            })
            .collect();
        let eps = cfg.residual;
        Ok(Self {
            p,
            o,
            basis,
            y2,
            taus,
            corridor,
            design: cfg.grid(cfg.models),
            keys: Vec::new(),
            bound: eps,
            targets: PerQuantity([1.0; Quantity::COUNT]),
            swing_targets: [1.0; 4],
            solves: 0,
            hint: None,
            last_t: None,
        })
    }

    /// The LP of the planning crane (limits scaled by the targets).
    fn setup(&self) -> LpSetup {
        let corridor = |tau: f64| {
            self.corridor
                .iter()
                .find(|(t, _, _)| (t - tau).abs() <= super::lp::SAME_TAU)
                .map_or((None, None), |&(_, u, l)| (u, l))
        };
        LpSetup::new(
            self.basis.clone(),
            &self.taus,
            &[],
            &self.y2,
            self.p.start,
            self.p.target,
            Vec::new(),
            corridor,
            self.p.consts(),
            self.p.limits,
        )
        .with_targets(self.targets)
    }

    /// The robust plan: T searched (or `planner.duration`), certified densely on the
    /// planning crane.
    fn search(&mut self, t0: f64) -> Result<Plan> {
        for _ in 0..MAX_CERTIFICATION_ROUNDS {
            let setup = self.setup();
            let solved = match self.o.duration {
                Some(d) => self.at_duration(&setup, d)?,
                None => self.shortest(&setup, t0)?,
            };
            let plan = self.plan_of(&solved)?;
            // Dense certification of the planning crane's limits.
            let mut excess = false;
            for q in LP_QUANTITIES.into_iter().chain([Quantity::TrolleyJerk]) {
                if let Some(u) = plan.usage.try_get(q) {
                    if u > 1.0 + super::CERT_TOLERANCE {
                        self.targets[q] /= u * (1.0 + CERTIFICATION_MARGIN);
                        excess = true;
                    }
                }
            }
            if !excess {
                if plan.usage.max() > 1.0 + super::CERT_TOLERANCE {
                    return Err(Error::Solver(format!(
                        "robust plan at T = {} s breaks a limit the robust program does not see: {}",
                        solved.t,
                        plan.usage.summary()
                    )));
                }
                return Ok(plan);
            }
        }
        Err(Error::Solver(format!(
            "robust plan not certified on the planning crane after {MAX_CERTIFICATION_ROUNDS} rounds of scaling its limits"
        )))
    }

    /// The program at T = `planner.duration` = `d`, refused when it breaks a limit (its
    /// usage) or the residual bound (a solver failure naming the program's usage: the
    /// bound is no limit of the plan's usage table).
    fn at_duration(&mut self, setup: &LpSetup, d: f64) -> Result<Solved> {
        let bound_deg = self.bound.to_degrees();
        let refused = |u: f64| {
            Error::Solver(format!(
                "no robust plan at planner.duration = {d} s: the program's smallest peak usage there is {u:.6} (limits of the planning crane, the residual bound {bound_deg} deg and the swing limits of the design models); a longer duration may plan"
            ))
        };
        let Some(solved) = self.solve(setup, d)? else {
            return Err(refused(f64::INFINITY));
        };
        if solved.usage <= 1.0 {
            return Ok(solved);
        }
        let plan = self.plan_of(&solved)?;
        if plan.usage.max() > 1.0 + super::CERT_TOLERANCE {
            return Err(Error::Infeasible {
                reason: crate::error::InfeasibleReason::Duration {
                    duration: d,
                    at_fraction: None,
                },
                usage: Box::new(plan.usage),
            });
        }
        Err(refused(solved.usage))
    }

    /// The shortest feasible T ≥ `t0` (false position to `search.tolerance`). After a first
    /// search the program only gains rows and tightens its bounds (models join, the bound
    /// and the limit targets fall), so T* cannot fall: the search starts at the last T*
    /// and grows by [`RESEARCH_GROWTH`].
    fn shortest(&mut self, setup: &LpSetup, t0: f64) -> Result<Solved> {
        let upper = self.o.search.upper;
        let (t0, growth) = match self.last_t {
            Some(t) => (t.max(t0), RESEARCH_GROWTH),
            None => (t0, GROWTH),
        };
        // u(T) − 1 of an infeasible T (None: the program failed there).
        let excess = |s: &Option<Solved>| s.as_ref().map(|s| s.usage - 1.0);
        let first = match self.solve(setup, t0)? {
            Some(s) if s.usage <= 1.0 => {
                self.last_t = Some(s.t);
                return Ok(s);
            }
            other => other,
        };
        let mut lo = t0;
        let mut f_lo = excess(&first);
        let mut hi = t0;
        let mut best = loop {
            hi = (hi * growth).min(upper);
            match self.solve(setup, hi)? {
                Some(s) if s.usage <= 1.0 => break s,
                other => {
                    if hi >= upper {
                        return Err(Error::Solver(format!(
                            "no robust plan for any T up to search.upper = {upper} s"
                        )));
                    }
                    lo = hi;
                    f_lo = excess(&other);
                }
            }
        };
        // The Illinois variant of false position on u(T) − 1 (the program's usage falls
        // with T), each trial kept a quarter tolerance inside the bracket; bisection where
        // the lower end's usage is unknown.
        let tol = self.o.search.tolerance;
        let mut f_hi = best.usage - 1.0;
        let mut kept: Option<bool> = None;
        for _ in 0..MAX_SEARCH_STEPS {
            if hi - lo <= tol {
                break;
            }
            crate::cancel::check(crate::cancel::Loop::TimeSearch)?;
            let guess = match f_lo {
                Some(fl) if fl > 0.0 && f_hi <= 0.0 => (lo * f_hi - hi * fl) / (f_hi - fl),
                _ => 0.5 * (lo + hi),
            };
            let mid = if guess.is_finite() {
                guess.clamp(lo + 0.25 * tol, hi - 0.25 * tol)
            } else {
                0.5 * (lo + hi)
            };
            match self.solve(setup, mid)? {
                Some(s) if s.usage <= 1.0 => {
                    hi = mid;
                    f_hi = s.usage - 1.0;
                    best = s;
                    if kept == Some(true) {
                        f_lo = f_lo.map(|f| 0.5 * f);
                    }
                    kept = Some(true);
                }
                other => {
                    lo = mid;
                    f_lo = excess(&other);
                    if kept == Some(false) {
                        f_hi *= 0.5;
                    }
                    kept = Some(false);
                }
            }
        }
        self.last_t = Some(best.t);
        Ok(best)
    }

    /// The robust program at T with the swing rows found violated added until none is:
    /// `None` if it is infeasible, singular or fails.
    fn solve(&mut self, setup: &LpSetup, t: f64) -> Result<Option<Solved>> {
        let forcing = Forcing::new(
            &self.basis,
            &self.y2,
            &self.p.consts(),
            setup_span(self.p),
            t,
        );
        let modes_rope = forcing.final_rope();
        let g = self.p.consts().gravity;
        let responses: Vec<Response> = self.design.iter().map(|m| respond(&forcing, m)).collect();
        let modal: Vec<ModalRows> = self
            .design
            .iter()
            .zip(&responses)
            .map(|(m, r)| ModalRows::new(r, Modes::new(m, modes_rope, g), t))
            .collect();
        let jerk = self.jerk_rows(t);
        loop {
            let extra = self.rows(&responses, &modal, &jerk, t);
            let (out, solves) = setup.solve_extended(t, self.hint.as_ref(), &extra)?;
            self.solves += solves;
            let LpOutcome::Solved(sol) = out else {
                return Ok(None);
            };
            let xi: Vec<f64> = normalized(self.p, &sol.coefficients);
            let residual = modal
                .iter()
                .flat_map(|m| m.amplitudes(&xi))
                .fold(0.0f64, f64::max)
                / self.bound;
            // The swing of every design model at every node; the peak of each violated
            // (model, state, side) becomes a row.
            let lim = self.swing_limits(t);
            let u_lp = sol.usage.max(residual);
            let mut swing = 0.0f64;
            let mut added = false;
            for (k, r) in responses.iter().enumerate() {
                for (state, &l) in lim.iter().enumerate() {
                    let mut peak = (0.0f64, 0usize, 1.0f64);
                    for node in 0..NODES {
                        let v = Response::dot(r.at(node, state), &xi) / l;
                        if v.abs() > peak.0 {
                            peak = (v.abs(), node, v.signum());
                        }
                    }
                    swing = swing.max(peak.0);
                    let key = SwingKey {
                        model: k,
                        state,
                        node: peak.1,
                        sign: peak.2,
                    };
                    if peak.0 > u_lp * (1.0 + SWING_VIOLATION) && !self.keys.contains(&key) {
                        self.keys.push(key);
                        added = true;
                    }
                }
            }
            self.hint = Some(Hint {
                rows: sol.binding.clone(),
                coefficients: sol.coefficients.clone(),
            });
            if !added {
                return Ok(Some(Solved {
                    t,
                    usage: sol.usage.max(residual).max(swing),
                    solution: sol,
                }));
            }
        }
    }

    /// The design models' swing limits at T in τ units (θ, θ′ = T θ̇), scaled by the
    /// swing targets.
    fn swing_limits(&self, t: f64) -> [f64; 4] {
        std::array::from_fn(|s| {
            super::lp::tau_limit(&self.p.limits, STATE_QUANTITY[s], t) * self.swing_targets[s]
        })
    }

    /// The trolley jerk x‴ (τ units) per unit ξ_j of every basis function at each LP τ
    /// at T (eq (11) one Taylor order higher, exact: x is linear in X given Y), scaled to
    /// usage (divided by the limit jmax T³ times its target); `None` without a trolley
    /// jerk limit. The fixed-hoist LP has no jerk rows (it slows a plan to the jerk
    /// limit afterwards, which would move a robust plan's residual).
    fn jerk_rows(&self, t: f64) -> Option<Vec<Vec<f64>>> {
        let q = Quantity::TrolleyJerk;
        if !self.p.limits_quantity(q) {
            return None;
        }
        let c = self.p.consts();
        let big_g = c.gravity * t * t;
        let scale =
            setup_span(self.p) / (super::lp::tau_limit(&self.p.limits, q, t) * self.targets[q]);
        let n = self.basis.len();
        Some(
            self.taus
                .iter()
                .map(|&tau| {
                    let y: Jet<8> = self.y2.jet_side(tau, true);
                    let (_, dx, _, _) =
                        jerk_derivatives(&[0.0; 8], &y, big_g, c.hook_ratio, c.sling_length);
                    let bj = self.basis.jets::<8>(tau);
                    let mut row = vec![0.0; n];
                    for r in 0..bj.len {
                        let b = &bj.jets[r].0;
                        row[bj.first + r] = scale * (1..8).map(|k| dx[k] * b[k]).sum::<f64>();
                    }
                    row
                })
                .collect(),
        )
    }

    /// The extra rows of the program at T: every design model's residual rows, the swing
    /// rows of the keys and the trolley jerk rows (both signs).
    fn rows(
        &self,
        responses: &[Response],
        modal: &[ModalRows],
        jerk: &Option<Vec<Vec<f64>>>,
        t: f64,
    ) -> ExtraRows {
        let mut extra = ExtraRows {
            columns: 2 * modal.len(),
            ..ExtraRows::default()
        };
        for (k, m) in modal.iter().enumerate() {
            m.push_rows(self.bound, 2 * k, &mut extra);
        }
        let rows = &mut extra.rows;
        for row in jerk.iter().flatten() {
            for sign in [1.0, -1.0] {
                rows.push(ExtraRow {
                    basis: row.iter().map(|a| sign * a).collect(),
                    usage: -1.0,
                    aux: Vec::new(),
                    rhs: 0.0,
                });
            }
        }
        let lim = self.swing_limits(t);
        for key in &self.keys {
            let r = responses[key.model].at(key.node, key.state);
            let scale = key.sign / lim[key.state];
            rows.push(ExtraRow {
                basis: r.iter().map(|a| a * scale).collect(),
                usage: -1.0,
                aux: Vec::new(),
                rhs: 0.0,
            });
        }
        extra
    }

    /// The plan of a solved program.
    fn plan_of(&self, s: &Solved) -> Result<Plan> {
        let profile = FlatProfile {
            x2: X2Profile::Spline {
                start: self.p.start,
                curve: s.solution.curve(&self.basis)?,
            },
            y2: self.y2.clone(),
        };
        let check = Grid::new(profile.clone(), &self.p.grid).check(s.t);
        let crossings = self.p.crossings_of(&profile.x2, s.t);
        Ok(Plan {
            method: Method::Optimal,
            transport_time: s.t,
            obstacle_time: crossings.first().map(|c| c.entry_time),
            crossings,
            usage: check.usage,
            active_constraint: check.usage.active(),
            feasibility_checks: self.solves,
            solves: self.solves,
            start_method: None,
            infeasible_below: 0.0,
            bracket_contains_optimum: false,
            profile,
            params: self.p.params,
            robust: None,
        })
    }

    /// Corrects the program after a failed verification (module docs, step 5).
    fn correct(&mut self, plan: &Plan, failing: &[&verify::Verdict], eps_deg: f64) -> Result<()> {
        let t = plan.transport_time;
        let setup_span = setup_span(self.p);
        let forcing = Forcing::new(&self.basis, &self.y2, &self.p.consts(), setup_span, t);
        let X2Profile::Spline { curve, .. } = &plan.profile.x2 else {
            unreachable!("robust plans are splines")
        };
        let xi = normalized(self.p, curve.coefficients());
        let g = self.p.consts().gravity;
        let mut scale = 1.0f64;
        let mut candidates: Vec<(f64, Model)> = Vec::new();
        for v in failing {
            let r = respond(&forcing, &v.model);
            let linear = ModalRows::new(&r, Modes::new(&v.model, forcing.final_rope(), g), t)
                .amplitudes(&xi)
                .into_iter()
                .fold(0.0f64, f64::max)
                .to_degrees();
            let design = self.design.contains(&v.model);
            if v.residual_deg > eps_deg && linear <= self.bound.to_degrees() * (1.0 + 1e-3) {
                // The linearization's error: the bound that would have mapped this model's
                // linear residual onto ε (linear · ε / nonlinear), as a factor on the bound.
                let wanted = linear * eps_deg / v.residual_deg;
                scale = scale.min(wanted / self.bound.to_degrees() * (1.0 - 1e-3));
            }
            if design {
                for (s, &u) in v.swing.iter().enumerate() {
                    if u > 1.0 + super::coopt::NONLINEAR_TOLERANCE {
                        self.swing_targets[s] /= u;
                    }
                }
            } else {
                let excess =
                    (v.residual_deg / eps_deg).max(v.swing.iter().fold(0.0f64, |m, &u| m.max(u)));
                candidates.push((excess, v.model));
            }
        }
        self.bound *= scale;
        candidates.sort_by(|a, b| b.0.total_cmp(&a.0));
        for (_, m) in candidates.into_iter().take(ADD_PER_ROUND) {
            self.design.push(m);
        }
        self.hint = None;
        Ok(())
    }
}

/// A limit the dense check finds exceeded by e is scaled by 1/(e (1 + this)) in the
/// LP: the dense peak between LP grid points moves with T, and without the margin the
/// bisection lands on a new excess of the same size (~1e-5).
const CERTIFICATION_MARGIN: f64 = 1e-4;

/// A hoist level is exceeded (the payload is below it) by more than this, m.
const LEVEL_TOLERANCE: f64 = 1e-9;

/// A design model's swing row above u · (1 + this) is violated.
const SWING_VIOLATION: f64 = 1e-6;

/// xd − xi, m.
fn setup_span(p: &Problem<'_>) -> f64 {
    p.target - p.start
}

/// ξ_j of coefficients relative to the start (the LP's normalization; the fixed ones
/// are exactly 0 and 1 already up to rounding).
fn normalized(p: &Problem<'_>, c: &[f64]) -> Vec<f64> {
    let span = setup_span(p);
    c.iter().map(|cj| cj / span).collect()
}
