//! The integrator: the classic RK4 step of a [`Drive`] with its admissibility and
//! divergence checks ([`Run::step`], the fast path, and `check_step`, the replay that
//! names the failure), and [`integrate_free`], RK4 on the unforced crane for physics tests.

use super::drive::{Drive, Env, Stage};
use super::gust::Gusts;
use super::metrics;
use super::series::{RowSink, STREAM_ROWS};
use super::state::SimModel;
use crate::error::{Error, Result};
use crate::model::double::Solver;
use crate::model::{Model, Params};
use crate::plan::{Reference, ReferenceBlock};

#[inline(always)]
pub(super) fn axpy<const S: usize>(z: &[f64; S], h: f64, k: &[f64; S]) -> [f64; S] {
    let mut o = [0.0; S];
    for i in 0..S {
        o[i] = h.mul_add(k[i], z[i]);
    }
    o
}

/// True iff every value is finite (v·0 is 0 for finite v and NaN otherwise; the sum of
/// the products is formed pairwise, a short chain).
#[inline(always)]
pub(super) fn all_finite<const N: usize>(v: &[f64; N]) -> bool {
    let mut p = [0.0; N];
    for i in 0..N {
        p[i] = v[i] * 0.0;
    }
    let mut n = N;
    while n > 1 {
        let h = n / 2;
        for i in 0..h {
            p[i] += p[n - 1 - i];
        }
        n -= h;
    }
    N == 0 || p[0] == 0.0
}

/// Stages 2–4 and the RK4 update from z with first stage `s1`; with the stages' flags
/// [`Stage::ok`] and whether each stage is [`Drive::admissible`] (unused by the fast path,
/// which lets the compiler drop it there).
#[inline(always)]
pub(super) fn rk4_rest<D: Drive<S>, const S: usize>(
    e: &Env<D::M, S>,
    z: &[f64; S],
    s1: &Stage<S>,
    rm: &Reference,
    re: &Reference,
    dt: f64,
) -> ([f64; S], bool, [bool; 3]) {
    // The weighted sum k1 + 2 k2 + 2 k3 + k4, accumulated stage by stage (only one
    // stage's derivative is live at a time).
    let s2 = D::stage(e, &axpy(z, 0.5 * dt, &s1.k), rm);
    let mut sum = [0.0; S];
    for i in 0..S {
        sum[i] = 2.0f64.mul_add(s2.k[i], s1.k[i]);
    }
    let s3 = D::stage(e, &axpy(z, 0.5 * dt, &s2.k), rm);
    for i in 0..S {
        sum[i] = 2.0f64.mul_add(s3.k[i], sum[i]);
    }
    let s4 = D::stage(e, &axpy(z, dt, &s3.k), re);
    let mut zn = [0.0; S];
    for i in 0..S {
        zn[i] = (dt / 6.0).mul_add(sum[i] + s4.k[i], z[i]);
    }
    D::pin(&mut zn, re);
    let adm = [D::admissible(&s2), D::admissible(&s3), D::admissible(&s4)];
    (zn, s2.ok & s3.ok & s4.ok, adm)
}

/// Why a stage failed, judged from the state it started from.
pub(super) fn divergence_reason(z: &[f64]) -> &'static str {
    if !z.iter().all(|v| v.is_finite()) {
        "non-finite state"
    } else if z[1] <= 0.0 {
        "rope length l1 <= 0"
    } else if z.iter().any(|v| v.abs() > 1e12) {
        "state grew beyond 1e12 (numerically unstable: gains too large for dt?)"
    } else {
        "non-finite accelerations (mass matrix singular or forces overflowed)"
    }
}

pub(super) fn diverged(time: f64, reason: &str) -> Error {
    Error::Diverged {
        time,
        reason: reason.to_string(),
    }
}

/// The checks of one step in their order (first stage, observables, later stages), for a
/// step whose fast path flagged a problem: the error it ends with, if any.
#[inline(never)]
pub(super) fn check_step<D: Drive<S>, const S: usize, const N: usize>(
    e: &Env<D::M, S>,
    z: &[f64; S],
    refs: (&ReferenceBlock<N>, usize),
    dt: f64,
    t: f64,
    last: bool,
) -> Result<()> {
    let (r0, rm, re) = (
        refs.0.get(refs.1),
        refs.0.get(refs.1 + 1),
        refs.0.get(refs.1 + 2),
    );
    let s1 = D::stage(e, z, &r0);
    if !D::admissible(&s1) {
        return Err(diverged(t, divergence_reason(z)));
    }
    let (q, qd) = D::observed(z, &r0);
    if !(q.iter().chain(qd.iter()).all(|v| v.is_finite())
        && s1.fx.is_finite()
        && s1.fl.is_finite()
        && s1.k.iter().all(|v| v.is_finite()))
    {
        return Err(diverged(t, "non-finite state"));
    }
    if q[1] <= 0.0 {
        return Err(diverged(t, "rope length l1 <= 0"));
    }
    if !last {
        let (_, _, adm) = rk4_rest::<D, S>(e, z, &s1, &rm, &re, dt);
        if adm.contains(&false) {
            return Err(diverged(t, divergence_reason(z)));
        }
    }
    Ok(())
}

/// The state of a run of model `M` (states of `S` values) between steps.
pub(super) struct Run<'s, M, const S: usize> {
    pub(super) sink: Option<RowSink<'s>>,
    pub(super) env: Env<M, S>,
    /// The plant's constant payload force (`wind_force`), N.
    pub(super) wind: f64,
    /// The gust record, when `gust_intensity` > 0.
    pub(super) gusts: Option<Gusts>,
    pub(super) dt: f64,
    pub(super) steps: usize,
    pub(super) z: [f64; S],
    pub(super) acc: metrics::Accumulator,
    pub(super) rows: Vec<[f64; 24]>,
    pub(super) record: usize,
    pub(super) next_record: usize,
}

impl<M: SimModel<S>, const S: usize> Run<'_, M, S> {
    /// Step n from t = n·dt with the references at t, t + dt/2, t + dt (entries i, i + 1,
    /// i + 2 of `blk`): observes the state at t and (unless n is the last step) advances z.
    ///
    /// The fast path computes the whole step and only then tests one combined flag
    /// (every stage admissible, the new state and the first stage's forces finite, the
    /// observed rope length > 0); when it fails, [`check_step`] replays the step with the
    /// individual checks in their order, so a divergence is reported at the same time
    /// with the same reason. A non-finite stage always shows in the new state (every
    /// stage enters the update with a nonzero weight), so nothing is missed.
    #[inline(always)]
    pub(super) fn step<D: Drive<S, M = M>, const N: usize>(
        &mut self,
        n: usize,
        blk: &ReferenceBlock<N>,
        i: usize,
    ) -> Result<()> {
        if n.is_multiple_of(crate::cancel::SIMULATION_POLL_STEPS) {
            crate::cancel::check(crate::cancel::Loop::Simulation)?;
        }
        assert!(i + 2 < N);
        let (r0, rm, re) = (&blk.get(i), &blk.get(i + 1), &blk.get(i + 2));
        let dt = self.dt;
        let t = n as f64 * dt;
        let last = n == self.steps;
        let z = self.z;
        if D::LOADED {
            // The payload force held over this step: the wind plus the gust g_n.
            self.env.loads.payload_force = match self.gusts.as_mut() {
                Some(g) => {
                    let f = self.wind + g.value();
                    g.advance();
                    f
                }
                None => self.wind,
            };
        }
        let s1 = D::stage(&self.env, &z, r0);
        let (q, qd) = D::observed(&z, r0);
        let pos = self.env.solver.payload(&s1.trig, &q);
        // The end of the rope l1 (both models: the single pendulum's is the payload).
        let hook = [q[0] + q[1] * s1.trig.s1, q[1] * s1.trig.c1];
        let (xdd, l1dd) = (s1.k[S / 2], s1.k[S / 2 + 1]);
        self.acc.observe(
            t, &q, &qd, xdd, l1dd, s1.fx, s1.fl, hook, pos[0], pos[1], r0,
        );
        if n == self.next_record {
            self.next_record = self.next_record.saturating_add(self.record);
            let deg = 180.0 / std::f64::consts::PI;
            self.rows.push([
                t,
                q[0],
                qd[0],
                xdd,
                q[1],
                qd[1],
                q[2] * deg,
                qd[2] * deg,
                q[3] * deg,
                qd[3] * deg,
                s1.fx,
                s1.fl,
                pos[0],
                pos[1],
                r0.x[0],
                r0.x[1],
                r0.l1[0],
                r0.l1[1],
                r0.theta1[0] * deg,
                r0.theta2[0] * deg,
                r0.payload[0],
                r0.payload[1],
                r0.force[0],
                r0.force[1],
            ]);
            if self.rows.len() == STREAM_ROWS {
                if let Some(sink) = self.sink.as_mut() {
                    sink(&self.rows);
                    self.rows.clear();
                }
            }
        }
        // Finite accelerations of every stage are implied by a finite new state.
        let first_ok = s1.ok & (q[1] > 0.0) & all_finite(&[s1.fx, s1.fl]);
        if last {
            if !(first_ok && all_finite(&q) && all_finite(&qd) && all_finite(&s1.k)) {
                check_step::<D, S, N>(&self.env, &z, (blk, i), dt, t, true)?;
            }
            return Ok(());
        }
        let (zn, ok, _) = rk4_rest::<D, S>(&self.env, &z, &s1, rm, re, dt);
        if !(first_ok & ok & all_finite(&zn)) {
            check_step::<D, S, N>(&self.env, &z, (blk, i), dt, t, false)?;
        }
        self.z = zn;
        Ok(())
    }
}

/// Free RK4 integration of the unforced crane (fx = fl = 0) for physics tests: returns
/// the state after `steps` steps of size `dt` from `z0`, or `None` if it diverged.
pub fn integrate_free(
    p: &Params,
    z0: [f64; 8],
    dt: f64,
    steps: usize,
    mut each: impl FnMut(&[f64; 8]),
) -> Option<[f64; 8]> {
    let solver = Solver::new(p);
    // The conditions of `dynamics::accelerations`: l1 > 0 and finite accelerations.
    let f = |z: &[f64; 8]| -> Option<[f64; 8]> {
        if z[1].is_nan() || z[1] <= 0.0 {
            return None;
        }
        let (q, qd) = <Solver as SimModel<8>>::coords(z);
        let t = Solver::trig(&q);
        let a = solver.accel(&t, &q, &qd, 0.0, 0.0);
        a.iter()
            .all(|v| v.is_finite())
            .then_some([z[4], z[5], z[6], z[7], a[0], a[1], a[2], a[3]])
    };
    let mut z = z0;
    for _ in 0..steps {
        let k1 = f(&z)?;
        let k2 = f(&axpy(&z, 0.5 * dt, &k1))?;
        let mut sum = [0.0; 8];
        for i in 0..8 {
            sum[i] = 2.0f64.mul_add(k2[i], k1[i]);
        }
        let k3 = f(&axpy(&z, 0.5 * dt, &k2))?;
        for i in 0..8 {
            sum[i] = 2.0f64.mul_add(k3[i], sum[i]);
        }
        let k4 = f(&axpy(&z, dt, &k3))?;
        for i in 0..8 {
            z[i] = (dt / 6.0).mul_add(sum[i] + k4[i], z[i]);
        }
        each(&z);
    }
    Some(z)
}
