//! The SLP's steps ([`Setup::optimize`]): usage steps and time steps in their trust
//! regions, the merit tests, the second-order correction of the clearance, and the time
//! rescale of a shape to the T at which its peak usage is 1.

use super::*;

impl Setup<'_> {
    /// Sequential linear programming from (`sh`, `t`) for the shortest T, with two kinds of
    /// step (module docs):
    ///
    /// - a **time step** ([`Objective::Column`]): the LP minimizes the step of ln T (its
    ///   column holds every usage row's derivative in ln T at fixed τ) with the
    ///   linearized usage ≤ 1; the trial shape is time-rescaled exactly from the predicted
    ///   T ([`Setup::rescaled`]) and judged by m = ln T + μ (largest hard-row violation);
    /// - a **usage step** ([`Objective::Usage`]) at the iterate's T: the LP minimizes the
    ///   peak usage, judged by m = u + μ (largest violation) at that T, and an accepted
    ///   shape is then time-rescaled.
    ///
    /// Time steps converge fast where T and the shape trade smoothly; where u(T) is not
    /// monotone the exact rescale of a trial can jump to a far root, and a rejected time
    /// step hands over to usage steps until one is accepted. Ends when a usage step
    /// predicts less than [`STEP_TOLERANCE`] of relative decrease. `radius` holds the
    /// trust regions (Δx, Δy, Δ ln T) of the time steps and (Δx, Δy) of the usage steps,
    /// carried between calls.
    ///
    /// With [`TimeMode::Fixed`] T stays `t`: usage steps only, without the rescale, so
    /// the steps lower the peak usage at `t`.
    pub(super) fn optimize(
        &mut self,
        mut sh: Shape,
        mut t: f64,
        radius: &mut Radii,
        mode: TimeMode,
    ) -> (Shape, f64) {
        let rescale = mode == TimeMode::Shortest;
        let mut cur = self.eval(&sh, t);
        if rescale && cur.violation <= VIOLATION_TOLERANCE {
            (t, cur) = self.rescaled(&sh, t);
        }
        // The time steps' merit (a rescale that found no root leaves u ≠ 1: its excess
        // counts like a violation).
        let time_merit =
            |ev: &Eval, t: f64| t.ln() + PENALTY * (ev.violation + ev.usage.ln().max(0.0));
        let lam = self.nxf + self.nyf;
        let mut time_step = rescale && radius.tail;
        let mut rejected = 0usize;
        for _ in 0..MAX_SLP_STEPS {
            if self.solves >= MAX_SOLVES || crate::cancel::requested(crate::cancel::Loop::Slp) {
                break;
            }
            let prog = self.linearize(&sh, t, time_step);
            let r = if time_step {
                radius.time
            } else {
                [radius.usage[0], radius.usage[1], 0.0]
            };
            let rad: Vec<f64> = (0..lam + time_step as usize)
                .map(|j| {
                    if j < self.nxf {
                        r[0]
                    } else if j < lam {
                        r[1]
                    } else {
                        r[2]
                    }
                })
                .collect();
            let prox = proximal_weights(&rad, radius, time_step);
            self.solves += 1;
            let objective = if time_step {
                Objective::Column(lam)
            } else {
                Objective::Usage
            };
            // Each kind of step seeds its LP from the rows near-binding at its last one.
            let hint = if time_step {
                &mut self.time_hint
            } else {
                &mut self.hint
            };
            let Some(sol) = slp::solve(&prog, &rad, &prox, PENALTY, hint, objective) else {
                if time_step {
                    radius.time.iter_mut().for_each(|r| *r *= 0.3);
                    time_step = false;
                } else {
                    radius.usage.iter_mut().for_each(|r| *r *= 0.3);
                }
                continue;
            };
            let at_edge = sol.step.iter().zip(&rad).any(|(d, r)| d.abs() >= 0.99 * r);
            if time_step {
                let m0 = time_merit(&cur, t);
                let predicted = m0 - (t.ln() + sol.step[lam] + PENALTY * sol.slack);
                radius.predicted[1] = predicted.max(MIN_PREDICTED);
                if predicted <= STEP_TOLERANCE {
                    time_step = false;
                    continue;
                }
                let trial = self.restored(self.moved(&sh, &sol.step));
                if !trial.is_finite() {
                    radius.time.iter_mut().for_each(|r| *r *= 0.3);
                    time_step = false;
                    continue;
                }
                let (tt, ev) = self.rescaled(&trial, t * sol.step[lam].exp());
                let ratio = (m0 - time_merit(&ev, tt)) / predicted;
                if (tt / t).ln() - sol.step[lam] > FAR_ROOT {
                    // u(T) of the trial is not monotone near T: the rescale's root is
                    // not the LP's; time steps are left for good.
                    radius.no_time = true;
                }
                if ratio >= 0.1 {
                    (sh, t, cur) = (trial, tt, ev);
                    accepted(&mut radius.time, ratio, at_edge);
                } else {
                    radius.time.iter_mut().for_each(|r| *r *= 0.3);
                    time_step = false;
                    rejected += 1;
                    if rejected >= MAX_TIME_REJECTIONS || radius.no_time {
                        radius.tail = false;
                    }
                }
            } else {
                let m0 = cur.merit();
                let predicted = m0 - (sol.usage + PENALTY * sol.slack);
                radius.predicted[0] = predicted.max(MIN_PREDICTED);
                if predicted <= STEP_TOLERANCE * m0 {
                    break;
                }
                if rescale
                    && predicted <= TAIL * m0
                    && rejected < MAX_TIME_REJECTIONS
                    && !radius.no_time
                {
                    radius.tail = true;
                }
                let trial = self.restored(self.moved(&sh, &sol.step));
                if !trial.is_finite() {
                    radius.usage.iter_mut().for_each(|r| *r *= 0.3);
                    continue;
                }
                let ev = self.eval(&trial, t);
                let ratio = (m0 - ev.merit()) / predicted;
                if ratio >= 0.1 {
                    sh = trial;
                    accepted(&mut radius.usage, ratio, at_edge);
                    if rescale && ev.violation <= VIOLATION_TOLERANCE {
                        (t, cur) = self.rescaled(&sh, t);
                    } else {
                        cur = ev;
                    }
                    time_step = radius.tail;
                } else {
                    radius.usage.iter_mut().for_each(|r| *r *= 0.3);
                }
            }
            if radius.time.iter().chain(&radius.usage).all(|&r| r < 1e-9) {
                break;
            }
        }
        (sh, t)
    }

    /// The shape moved by a step of the free columns.
    pub(super) fn moved(&self, sh: &Shape, step: &[f64]) -> Shape {
        let mut out = sh.clone();
        for (j, d) in step[..self.nxf].iter().enumerate() {
            out.xi[FIXED_PER_END + j] += d;
        }
        for (j, d) in step[self.nxf..self.nxf + self.nyf].iter().enumerate() {
            out.y[self.yfix + j] += d;
        }
        out
    }

    /// Second-order correction of a trial shape: the linearized crossing overshoots by
    /// about ½ Y″ δτ² (Y peaks at the crossing), so where Y at an exactly solved
    /// crossing is above its target, the free y2 coefficients there are lowered by the
    /// smallest (least-squares) change that puts it on the target. Y is linear in them
    /// and the crossing does not depend on them, so one pass is exact for a wall.
    pub(super) fn restored(&self, mut sh: Shape) -> Shape {
        let xc = self.xcurve(&sh);
        let ny = self.yb.len();
        for (te, tx, level) in self.crossings(&xc) {
            let target = level - CLEARANCE_BAND;
            for tau in [te, tx] {
                let jets = self.yb.jets::<1>(tau);
                let v = Self::taylor_any(&jets, &sh.y) - target;
                if v <= 0.0 {
                    continue;
                }
                let free = |r: usize| {
                    let j = jets.first + r;
                    j >= self.yfix && j < ny - self.yfix
                };
                let norm: f64 = (0..jets.len)
                    .filter(|&r| free(r))
                    .map(|r| jets.jets[r].0[0].powi(2))
                    .sum();
                if norm <= 0.0 {
                    continue;
                }
                for r in (0..jets.len).filter(|&r| free(r)) {
                    sh.y[jets.first + r] -= v * jets.jets[r].0[0] / norm;
                }
            }
        }
        sh
    }

    /// The value of a curve from its basis jets of one order.
    pub(super) fn taylor_any(jets: &BasisJets<1>, coeffs: &[f64]) -> f64 {
        (0..jets.len)
            .map(|r| coeffs[jets.first + r] * jets.jets[r].0[0])
            .sum()
    }

    /// The shortest T from `t` at which a shape's LP-grid usage is 1 (Newton steps on
    /// log u against log T, the slope by a forward difference; the taut-rope row is one of
    /// the usages). The shape in τ is kept: a time rescale. Returns that T and the
    /// shape's [`Setup::eval`] there (its Taylor coefficients formed once).
    pub(super) fn rescaled(&self, sh: &Shape, t: f64) -> (f64, Eval) {
        let tay = self.taylors(sh);
        let t = self.rescaled_time(&tay, t);
        let ev = Eval {
            usage: self.usage_at(&tay, t),
            violation: self.violation(sh, &tay),
        };
        (t, ev)
    }

    /// The T of [`Setup::rescaled`] for a shape given by its [`Setup::taylors`].
    pub(super) fn rescaled_time(&self, tay: &[([f64; 8], [f64; 8])], t: f64) -> f64 {
        // log u, +∞ where the maps are singular (u grows without bound as T falls to
        // the singular T, and a shape is not time-scalable below it).
        let f = |t: f64| {
            let u = self.usage_at(tay, t);
            if u.is_finite() && u > 0.0 {
                u.ln()
            } else {
                f64::INFINITY
            }
        };
        // Bracket [lo, hi] with f(lo) > 0 ≥ f(hi), stepping by T·u^(1/2) (u ∝ T⁻²).
        let f0 = f(t);
        let (mut lo, mut hi, mut flo, mut fhi) = (t, t, f0, f0);
        let mut found = false;
        for _ in 0..RESCALE_STEPS {
            if fhi <= 0.0 {
                let next = lo * (0.5 * flo.min(0.0)).exp().min(0.99);
                let fnext = f(next);
                if fnext > 0.0 {
                    (lo, flo) = (next, fnext);
                    found = true;
                    break;
                }
                (lo, flo, hi, fhi) = (next, fnext, next, fnext);
            } else {
                let step = if flo.is_finite() {
                    (0.5 * flo).exp()
                } else {
                    1.1
                };
                let next = hi * step.clamp(1.01, 1.5);
                let fnext = f(next);
                if fnext <= 0.0 {
                    (hi, fhi) = (next, fnext);
                    found = true;
                    break;
                }
                (lo, flo, hi, fhi) = (next, fnext, next, fnext);
            }
        }
        if !found {
            return t;
        }
        // Regula falsi (Illinois) in log T, bisection where f is infinite.
        let (mut a, mut b) = (lo.ln(), hi.ln());
        let (mut fa, mut fb) = (flo, fhi);
        for _ in 0..4 * RESCALE_STEPS {
            if b - a <= 1e-12 || fb.abs() <= 1e-12 {
                break;
            }
            let m = if fa.is_finite() {
                (b - fb * (b - a) / (fb - fa)).clamp(a + 0.01 * (b - a), b - 0.01 * (b - a))
            } else {
                0.5 * (a + b)
            };
            let fm = f(m.exp());
            if fm > 0.0 {
                (a, fa) = (m, fm);
                fb *= 0.5;
            } else {
                (b, fb) = (m, fm);
                fa *= 0.5;
            }
        }
        b.exp()
    }
}

/// The diagonal of the step program's proximal term ½ ρ Σ (δ_j/Δ_j)² (module docs of
/// [`super`], "Unique steps"): with time steps ρ is [`PROXIMAL_FRACTION`] of the last
/// predicted decrease of the same kind of step, per column, so that the term costs at
/// most that fraction of it at the trust region's corner; an SLP of usage steps only (no
/// hoist limit bounds T) solves the plain LP (empty).
fn proximal_weights(rad: &[f64], radius: &Radii, time_step: bool) -> Vec<f64> {
    if radius.plain_lp {
        return Vec::new();
    }
    let rho = PROXIMAL_FRACTION * radius.predicted[time_step as usize] / rad.len() as f64;
    rad.iter().map(|r| rho / (r * r)).collect()
}

/// The trust region after an accepted step with this ratio of actual to predicted
/// decrease: doubled (at most 1) above 0.5 when the step reached it, halved below 0.25.
pub(super) fn accepted(radius: &mut [f64], ratio: f64, at_edge: bool) {
    if ratio > 0.5 && at_edge {
        radius.iter_mut().for_each(|r| *r = (*r * 2.0).min(1.0));
    } else if ratio < 0.25 {
        radius.iter_mut().for_each(|r| *r *= 0.5);
    }
}
