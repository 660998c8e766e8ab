//! The step check of the force-driven controllers: before `pd`, `flatness_pd` or `lqr`
//! runs, the simulator refuses a step `dt` at which RK4 is unstable on the closed loop,
//! for either crane model, naming the field that puts a pole out of RK4's reach.

use nalgebra::Complex;

use super::lqr::Schedule;
use super::state::SimModel;
use super::{Controller, SimOptions};
use crate::dynamics::Loads;
use crate::error::{format_rounded, format_value, Error, Result, Violation};
use crate::model::FRICTION_VELOCITY;
use crate::plan::Plan;
use crate::scenario::{CraneModel, Scenario};

/// RK4's amplification factor R(z) = 1 + z + z²/2 + z³/6 + z⁴/24 of one step on the
/// linear mode ż = λ z, z = λ dt: the step is stable on that mode iff |R| ≤ 1.
fn rk4_amplification(z: Complex<f64>) -> f64 {
    let one = Complex::new(1.0, 0.0);
    (one + z * (one + z * (one / 2.0 + z * (one / 6.0 + z / 24.0)))).norm()
}

/// Whether the pole `lam` is stable or marginal (its real part ≤ 1e-9 of its size: an
/// undamped oscillation, such as a stiff gain without damping, which RK4 blows up too).
fn stable(lam: &Complex<f64>) -> bool {
    lam.re <= 1e-9 * lam.norm()
}

/// A pole for messages, 3 significant digits: `re` for a real pole, `re ± im·i` else.
fn format_pole(lam: Complex<f64>) -> String {
    if lam.im.abs() <= 1e-9 * lam.norm() {
        format_rounded(lam.re, 3)
    } else {
        format!(
            "{} ± {}i",
            format_rounded(lam.re, 3),
            format_rounded(lam.im.abs(), 3)
        )
    }
}

/// The fields of `[plant]` that damp the drives and joints near rest, in the order of
/// [`damping`]: the viscous damping, and the Coulomb friction, which the smooth model
/// linearizes about rest to a viscous damping Fc / v_s ([`FRICTION_VELOCITY`]).
const DAMPING_FIELDS: [&str; 5] = [
    "plant.trolley_damping",
    "plant.hoist_damping",
    "plant.swing_damping",
    "plant.trolley_friction",
    "plant.hoist_friction",
];

/// cx, cl, cs, Fx, Fl of `loads`.
fn damping(loads: &Loads) -> [f64; 5] {
    [
        loads.trolley_damping,
        loads.hoist_damping,
        loads.swing_damping,
        loads.trolley_friction,
        loads.hoist_friction,
    ]
}

/// `loads` linearized about rest: each drive's Coulomb friction as the viscous damping
/// Fc / v_s of its slope at v = 0, added to the drive's damping.
fn linearized(loads: &Loads) -> Loads {
    Loads {
        trolley_damping: loads.trolley_damping + loads.trolley_friction / FRICTION_VELOCITY,
        hoist_damping: loads.hoist_damping + loads.hoist_friction / FRICTION_VELOCITY,
        trolley_friction: 0.0,
        hoist_friction: 0.0,
        ..*loads
    }
}

/// Refuses a step `dt` at which RK4 is unstable on the closed loop of a force-driven
/// controller on model `M`, linearized about hanging (A − B K of
/// [`SimModel::closed_loop`], with the plant's damping and its Coulomb friction as the
/// damping Fc / v_s of the smooth model's slope at rest) at the plan's
/// shortest and longest rope, and at every rope length of the `lqr` schedule. The
/// message names `dt`, the largest stable step and what makes the step unstable: a
/// damping field of `[plant]` when the step is stable without it, else the gains on the
/// plant's masses. `schedule` is the run's `lqr` gain schedule (prepared by its drive;
/// unused for the other controllers).
///
/// Why: a pole beyond RK4's stability bound (|λ dt| ≈ 2.79 on the real axis) blows the
/// run up within a few steps as "non-finite accelerations" or "gains too large for dt?".
/// Such poles come from a hoist gain made for a heavier payload on a single pendulum's
/// rope (the paper's kd2 = 100 N·s/m, or `lqr`'s, on a few hundred grams: a pole near
/// −kd2 / m2), from a stiff gain without damping (`control.kp2 = 1e9`, `kd2 = 0`: an
/// undamped pole pair near ±i·(kp2 / (m1 + m2))^½), or from a large viscous damping
/// (`plant.trolley_damping = 1e5` on the paper's crane: a pole near −cx / (m + m1 + m2)
/// = −5000 1/s), or the Coulomb friction's slope at rest (`plant.trolley_friction = 1000`:
/// the damping 1e5 N·s/m). Only stable or marginal poles are judged: an unstable loop is not RK4's
/// doing. With a force saturation (`control.max_trolley_force`, `max_hoist_force`) the
/// loop is not linear and is not judged, except that a friction field which alone makes
/// the plant's own poles (gains 0) unstable at the step is refused: it acts whatever force
/// the saturated controller commands and, bounded, does not blow the run up (friction
/// 3000 N under a 1e4 N saturation ran at 1 ms and moved the trolley 30 times faster than
/// the friction allows); `prescribed` has no force loop.
pub(super) fn check_step<M: SimModel<S>, const S: usize>(
    scenario: &Scenario,
    plan: &Plan,
    opts: &SimOptions,
    schedule: &Schedule<S>,
) -> Result<()> {
    let k = &scenario.control;
    if opts.controller == Controller::Prescribed {
        return Ok(());
    }
    // With a force saturation the loop is not linear, but the plant's own drive poles
    // (its damping and the friction's slope at rest, gains 0) are there whatever the
    // controller commands: a bounded force does not make them less stiff.
    let saturated = k.max_trolley_force.is_some() || k.max_hoist_force.is_some();
    let model = scenario.crane.model;
    let (p, loads, _) = super::plant_of(scenario);
    let (lo, hi) = super::lqr::rope_range(plan);
    // Gains in the model's LQR order at each rope length.
    let gains: Vec<(f64, [[f64; S]; 2])> = if saturated {
        vec![(lo, [[0.0; S]; 2]), (hi, [[0.0; S]; 2])]
    } else if opts.controller == Controller::Lqr {
        let s = schedule;
        s.lengths().into_iter().map(|l| (l, s.at(l))).collect()
    } else {
        let mut pd = [[0.0; S]; 2];
        (pd[0][0], pd[0][1], pd[1][2], pd[1][3]) = (k.kp1, k.kd1, k.kp2, k.kd2);
        vec![(lo, pd), (hi, pd)]
    };
    // The stable pole with the largest amplification above 1, if any.
    let worst = |loads: &Loads| {
        let mut worst: Option<(f64, Complex<f64>)> = None;
        let loads = linearized(loads);
        for (l, g) in &gains {
            let closed = M::closed_loop(&p, *l, &loads, g);
            if !closed.iter().all(|v| v.is_finite()) {
                continue;
            }
            let Some(schur) = nalgebra::Schur::try_new(closed, f64::EPSILON, 10_000) else {
                continue;
            };
            for lam in schur.complex_eigenvalues().iter() {
                let r = rk4_amplification(lam * opts.dt);
                if stable(lam) && r > 1.0 && worst.is_none_or(|(w, _)| r > w) {
                    worst = Some((r, *lam));
                }
            }
        }
        worst.map(|(_, lam)| lam)
    };
    let Some(lam) = worst(&loads) else {
        return Ok(());
    };
    // The longest stable step on that pole: the radius ρ of RK4's stability boundary in
    // the pole's direction (below 3 in the left half plane; |R| grows monotonically past
    // it), over |λ|, so that any pole size gives a step with three digits.
    let (size, dir) = (lam.norm(), lam / lam.norm());
    let (mut inside, mut outside) = (0.0, (size * opts.dt).min(3.0));
    for _ in 0..60 {
        let mid = 0.5 * (inside + outside);
        if rk4_amplification(dir * mid) <= 1.0 {
            inside = mid;
        } else {
            outside = mid;
        }
    }
    let ok = inside / size;
    // The damping field without which the step is stable, if one is.
    let values = damping(&loads);
    let culprit = (0..DAMPING_FIELDS.len()).find(|&i| {
        let mut without = loads;
        match i {
            0 => without.trolley_damping = 0.0,
            1 => without.hoist_damping = 0.0,
            2 => without.swing_damping = 0.0,
            3 => without.trolley_friction = 0.0,
            _ => without.hoist_friction = 0.0,
        }
        values[i] != 0.0 && worst(&without).is_none()
    });
    if saturated && culprit.is_none_or(|i| i < 3) {
        // A saturated loop is not judged (its gains are not the force it applies), and a
        // stiff viscous damping blows the run up where it is caught as diverged; only a
        // friction field that alone makes the plant's own poles unstable at this step is
        // refused: its force is bounded (tanh), so the run stays finite and wrong.
        return Ok(());
    }
    let (crane, masses) = match model {
        CraneModel::Double => (
            "crane",
            format!(
                "plant masses {} kg (trolley), {} kg (hook), {} kg (payload)",
                format_rounded(p.m, 3),
                format_rounded(p.m1, 3),
                format_rounded(p.m2, 3)
            ),
        ),
        CraneModel::Single => (
            "single-pendulum crane",
            format!("a payload of plant mass {} kg", format_value(p.m2)),
        ),
    };
    let cause = match culprit {
        Some(i) => format!(
            "set by {} = {}; lower dt, or the {}",
            DAMPING_FIELDS[i],
            format_value(values[i]),
            if i < 3 { "damping" } else { "friction" }
        ),
        None => format!(
            "the gains and the plant's damping on {masses}; lower dt, or soften the gains or the damping"
        ),
    };
    Err(Error::Invalid(vec![Violation::number(
        "dt",
        opts.dt,
        format!(
            "must be below {} s for controller {} on this {crane}: RK4 is unstable on its closed-loop pole {} 1/s ({cause})",
            format_rounded(ok, 3),
            opts.controller.name(),
            format_pole(lam),
        ),
    )]))
}
