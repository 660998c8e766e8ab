//! The single-pendulum drives of the step loop ([`crate::single`]): the 8-state layout
//! of the double pendulum with θ1 ≡ θ2 ≡ θ (both slots carry the same value and
//! derivative, so they stay equal bit for bit), so that the observation, the metrics and
//! the series are those of the double pendulum's loop. One drive per controller: `pd`,
//! `flatness_pd` (the feedforward of the single maps, [`crate::single::crane_state`]),
//! `prescribed`, `lqr` (gains of the single pendulum linearized about hanging,
//! [`super::lqr`]); [`super::simulate`] dispatches to them.

use std::marker::PhantomData;

use super::tracker::{self, ForceLaw};
use super::{forced_admissible, Drive, Env, Prescribed, Stage};
use super::{Controller, SimOptions};
use crate::dynamics::{self, Loads};
use crate::error::{format_rounded, format_value, Error, Result, Violation};
use crate::plan::{Plan, Reference};
use crate::scenario::Scenario;

/// The derivative of the 8-state z from the single pendulum's (ẋ, l̇, θ̇) and
/// accelerations (ẍ, l̈, θ̈).
#[inline(always)]
fn derivative(v: [f64; 3], a: [f64; 3]) -> [f64; 8] {
    [v[0], v[1], v[2], v[2], a[0], a[1], a[2], a[2]]
}

/// The force-driven stage of the single pendulum under (fx, fl) and `loads`.
#[inline(always)]
fn force_stage(e: &Env, z: &[f64; 8], (fx, fl): (f64, f64), loads: &Loads) -> Stage {
    let trig = dynamics::trig(z[2], z[2]);
    let v = [z[4], z[5], z[6]];
    let a = e.single.accelerations(&trig, z[1], &v, fx, fl, loads);
    Stage {
        k: derivative(v, a),
        fx,
        fl,
        trig,
        ok: z[1] > 0.0 && bounded(z),
    }
}

/// Whether the angles and rates of z are within 1e12 (rad, m/s, rad/s). The single
/// pendulum's accelerations are polynomial in the state with no division that could
/// overflow, so an unstable run stays finite far beyond any physical motion (a trolley
/// error of 4e199 m was reported as a result); beyond this bound it has diverged.
/// Positions are not bounded: the task may lie far from the origin.
#[inline(always)]
fn bounded(z: &[f64; 8]) -> bool {
    z[2..].iter().all(|v| v.abs() <= 1e12)
}

/// The forces of the law `L` drive the single pendulum.
pub(super) struct SingleForced<L>(PhantomData<L>);

impl<L: ForceLaw> Drive for SingleForced<L> {
    const FEEDFORWARD: bool = L::FEEDFORWARD;

    #[inline(always)]
    fn stage(e: &Env, z: &[f64; 8], r: &Reference) -> Stage {
        let f = tracker::forces::<L>(&e.gains, e.m12g, [z[0], z[1]], [z[4], z[5]], r);
        force_stage(e, z, f, &Loads::default())
    }

    #[inline(always)]
    fn stage_loaded(e: &Env, z: &[f64; 8], r: &Reference) -> Stage {
        let f = tracker::forces::<L>(&e.gains, e.m12g, [z[0], z[1]], [z[4], z[5]], r);
        force_stage(e, z, f, &e.loads)
    }

    #[inline(always)]
    fn admissible(s: &Stage) -> bool {
        forced_admissible(s)
    }
}

/// `lqr` on the single pendulum: the feedforward of the single maps minus K(l) e with
/// the single pendulum's gains ([`super::lqr::gain`]; the θ1 columns are 0).
pub(super) struct SingleLqr;

impl Drive for SingleLqr {
    const FEEDFORWARD: bool = true;

    fn prepare(e: &mut Env, plan: &Plan, control: &crate::scenario::Control) -> Result<()> {
        <super::lqr::Lqr as Drive>::prepare(e, plan, control)
    }

    #[inline(always)]
    fn stage(e: &Env, z: &[f64; 8], r: &Reference) -> Stage {
        force_stage(e, z, lqr_forces(e, z, r), &Loads::default())
    }

    #[inline(always)]
    fn stage_loaded(e: &Env, z: &[f64; 8], r: &Reference) -> Stage {
        force_stage(e, z, lqr_forces(e, z, r), &e.loads)
    }

    #[inline(always)]
    fn admissible(s: &Stage) -> bool {
        forced_admissible(s)
    }
}

/// The forces of the `lqr` law at state z on reference r.
#[inline(always)]
fn lqr_forces(e: &Env, z: &[f64; 8], r: &Reference) -> (f64, f64) {
    let q = [z[0], z[1], z[2], z[3]];
    let qd = [z[4], z[5], z[6], z[7]];
    super::lqr::forces(&e.lqr, &e.gains, q, qd, r)
}

/// `prescribed` on the single pendulum: x(t), l(t) follow the reference exactly and only
/// θ is integrated; the forces reported are the actuators' on that motion.
pub(super) struct SinglePrescribed;

impl SinglePrescribed {
    #[inline(always)]
    fn stage_with(e: &Env, z: &[f64; 8], r: &Reference, loads: &Loads) -> Stage {
        let trig = dynamics::trig(z[2], z[2]);
        let (l, ld) = (r.l1[0], r.l1[1]);
        let v = [r.x[1], ld, z[6]];
        let q = crate::single::Solver::generalized(&trig, l, &v, loads);
        let thdd = e.single.swing_acceleration(&trig, l, &v, r.x[2], q[2]);
        let a = [r.x[2], r.l1[2], thdd];
        let (fx, fl) = e.single.actuator_forces(&trig, l, &v, &a, loads);
        Stage {
            k: derivative(v, a),
            fx,
            fl,
            trig,
            ok: l > 0.0 && bounded(z),
        }
    }
}

impl Drive for SinglePrescribed {
    const FEEDFORWARD: bool = false;

    #[inline(always)]
    fn stage(e: &Env, z: &[f64; 8], r: &Reference) -> Stage {
        Self::stage_with(e, z, r, &Loads::default())
    }

    /// Damping and the payload force act on the swing (trolley and hoist are kinematic);
    /// the forces reported are the actuators' against them.
    #[inline(always)]
    fn stage_loaded(e: &Env, z: &[f64; 8], r: &Reference) -> Stage {
        Self::stage_with(e, z, r, &e.loads)
    }

    #[inline(always)]
    fn admissible(s: &Stage) -> bool {
        s.ok && s.k[6].is_finite()
    }

    #[inline(always)]
    fn observed(z: &[f64; 8], r: &Reference) -> ([f64; 4], [f64; 4]) {
        <Prescribed as Drive>::observed(z, r)
    }

    #[inline(always)]
    fn pin(zn: &mut [f64; 8], re: &Reference) {
        <Prescribed as Drive>::pin(zn, re)
    }
}

/// RK4's amplification factor R(z) = 1 + z + z²/2 + z³/6 + z⁴/24 of one step on the
/// linear mode ż = λ z, z = λ dt: the step is stable on that mode iff |R| ≤ 1.
fn rk4_amplification(z: nalgebra::Complex<f64>) -> f64 {
    let one = nalgebra::Complex::new(1.0, 0.0);
    (one + z * (one + z * (one / 2.0 + z * (one / 6.0 + z / 24.0)))).norm()
}

/// Refuses a step `dt` at which RK4 is unstable on the closed loop of a force-driven
/// controller on the single-pendulum plant, linearized about hanging (A − B K of
/// [`super::lqr::linearize_single`] with the plant's damping) at the plan's shortest and
/// longest rope, and at every rope length of the `lqr` schedule.
///
/// Why: the rope carries the payload only, so a hoist gain made for a heavier payload
/// (the paper's kd2 = 100 N·s/m, or `lqr`'s, on a few hundred grams) gives a pole
/// −kd2 / m2 beyond RK4's stability bound (|λ dt| ≈ 2.79 on the real axis), and the run
/// would otherwise blow up within a few steps as "non-finite accelerations". With a
/// force saturation (`control.max_trolley_force`, `max_hoist_force`) the loop is not
/// linear and nothing is refused. `prescribed` has no force loop.
pub(super) fn check_step(scenario: &Scenario, plan: &Plan, opts: &SimOptions) -> Result<()> {
    let k = &scenario.control;
    if opts.controller == Controller::Prescribed
        || k.max_trolley_force.is_some()
        || k.max_hoist_force.is_some()
    {
        return Ok(());
    }
    let (p, loads, _) = super::plant_of(scenario);
    let (lo, hi) = super::lqr::rope_range(plan);
    // Gains in the 8-state order (x, ẋ, l1, l̇1, θ1, θ̇1, θ2, θ̇2) at each rope length.
    let gains: Vec<(f64, [[f64; 8]; 2])> = if opts.controller == Controller::Lqr {
        let s = super::lqr::Schedule::for_plan(plan, k)?;
        s.lengths().into_iter().map(|l| (l, s.at(l))).collect()
    } else {
        let mut pd = [[0.0; 8]; 2];
        (pd[0][0], pd[0][1], pd[1][2], pd[1][3]) = (k.kp1, k.kd1, k.kp2, k.kd2);
        vec![(lo, pd), (hi, pd)]
    };
    let damping = [
        loads.trolley_damping,
        loads.hoist_damping,
        loads.swing_damping,
    ];
    let mut worst: Option<(f64, nalgebra::Complex<f64>)> = None;
    for (l, g) in gains {
        let (mut a, b) = super::lqr::linearize_single(&p, l);
        // M0⁻¹ from the linearization: its columns 0, 1 are B's rows of the accelerations,
        // its column 2 is A's θ column there over −m2 g l (Kg = diag(0, 0, m2 g l)).
        let inv = |i: usize, j: usize| match j {
            0 | 1 => b[(2 * i + 1, j)],
            _ => -a[(2 * i + 1, 4)] / (p.m2 * p.g * l),
        };
        let inv: [[f64; 3]; 3] = std::array::from_fn(|i| std::array::from_fn(|j| inv(i, j)));
        for (i, row) in inv.iter().enumerate() {
            for (j, d) in damping.iter().enumerate() {
                a[(2 * i + 1, 2 * j + 1)] -= row[j] * d;
            }
        }
        // θ1 ≡ θ2 = θ in the simulator: θ's gain is the sum of both angles' columns.
        let k6 = nalgebra::SMatrix::<f64, 2, 6>::from_fn(|r, c| match c {
            4 => g[r][4] + g[r][6],
            5 => g[r][5] + g[r][7],
            _ => g[r][c],
        });
        let closed = a - b * k6;
        if !closed.iter().all(|v| v.is_finite()) {
            continue;
        }
        let Some(schur) = nalgebra::Schur::try_new(closed, f64::EPSILON, 10_000) else {
            continue;
        };
        for lam in schur.complex_eigenvalues().iter() {
            let r = rk4_amplification(lam * opts.dt);
            if lam.re < 0.0 && r > 1.0 && worst.is_none_or(|(w, _)| r > w) {
                worst = Some((r, *lam));
            }
        }
    }
    let Some((_, lam)) = worst else {
        return Ok(());
    };
    // The longest stable step on that pole (|R| grows monotonically past the bound).
    let (mut ok, mut bad) = (0.0, opts.dt);
    for _ in 0..60 {
        let mid = 0.5 * (ok + bad);
        if rk4_amplification(lam * mid) <= 1.0 {
            ok = mid;
        } else {
            bad = mid;
        }
    }
    Err(Error::Invalid(vec![Violation::number(
        "dt",
        opts.dt,
        format!(
            "must be below {} s for controller {} on this single-pendulum crane: RK4 is unstable on its closed-loop pole {} 1/s (the gains and the plant's damping on a payload of plant mass {} kg); lower dt, or soften the gains or the damping",
            format_rounded(ok, 3),
            opts.controller.name(),
            format_rounded(lam.re, 3),
            format_value(p.m2)
        ),
    )]))
}
