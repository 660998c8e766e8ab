//! The `lqr` tracking controller: the flatness feedforward plus state feedback with gains
//! from the crane linearized about the hanging equilibrium, scheduled on the rope length.
//!
//! With the LQR state e = z − z_r in the order (x, ẋ, l1, l̇1, θ1, θ̇1, θ2, θ̇2) (every
//! component measured, the angles included) and the plan's feedforward (fx_ff, fl_ff) of
//! eqs (1)–(2),
//!
//! ```text
//! (fx, fl) = (fx_ff, fl_ff) − K(l1) e,      K(l1) = R⁻¹ Bᵀ(l1) P(l1),
//! Aᵀ P + P A − P B R⁻¹ Bᵀ P + Q = 0         (the continuous algebraic Riccati equation)
//! ```
//!
//! clamped to the optional actuator limits as the other laws are.
//!
//! **Linearization** ([`linearize`]). About θ1 = θ2 = 0, q̇ = 0 at rope length l1, with
//! the hoist carrying the static load fl = −(m1 + m2) g (so q̈ = 0 there), eqs (1)–(4)
//! read M0 δq̈ + Kg δq = E δu with M0 = M(0, l1, 0, 0) the mass matrix of
//! [`crate::dynamics`], the gravity stiffness Kg = diag(0, 0, (m1 + m2) g l1, m2 l2 g)
//! (the θ-derivatives of the potential terms of rows 3–4) and E = (e1 e2) (fx enters row 1,
//! fl row 2). So A = ((0, I), (−M0⁻¹ Kg, 0)), B = (0; M0⁻¹ E) in blocks, interleaved into the
//! state order above. The velocity terms are quadratic and drop out.
//!
//! A single pendulum ([`crate::single`]) is linearized the same way in its own
//! coordinates (x, ẋ, l, l̇, θ, θ̇) ([`linearize_single`]), weighted by the trolley, rope
//! and payload-swing weights; the simulator's schedule holds its 2×6 gains
//! (`Schedule<6>`), and [`gain`] shows them in the 8-state order with zero θ1 columns.
//!
//! **Riccati solve** ([`care`]). The matrix sign function of the Hamiltonian
//! H = [[A, −G], [−Q, −Aᵀ]], G = B R⁻¹ Bᵀ, by Newton's iteration with determinant scaling
//! (Z ← (cZ + (cZ)⁻¹)/2, c = |det Z|^(−1/2n)); with W = sign(H), P solves the
//! overdetermined [W12; W22 + I] P = −[W11 + I; W21] (least squares). Kleinman–Newton
//! steps (one Lyapunov solve each) polish P when its relative residual exceeds 1e-11. P is
//! accepted only if it is symmetric positive definite (Cholesky) with a relative residual
//! ≤ 1e-9: then Q > 0 makes A − BK stable (P is a Lyapunov function).
//!
//! **Gain schedule** ([`Schedule`]). K on [`SCHEDULE_POINTS`] rope lengths evenly spaced
//! over the plan's rope range [min l1_r, max l1_r] (one point for a constant rope),
//! interpolated linearly in the measured l1 and held at the end values outside; computed
//! once per simulation or [`super::Tracker`], from the plan's crane (the model the
//! planner used, as the feedforward does). `Schedule<S>` holds the gains in the LQR order
//! of a model with `S` states; `Schedule` (= `Schedule<8>`) is the 8-state view of either
//! model.

use nalgebra::{DMatrix, SMatrix};

use std::marker::PhantomData;

use super::state::{for_model, ForModel, SimModel};
use super::{force_stage, forced_admissible, Drive, Env, Stage};
use crate::dynamics::{self, Loads, Params};
use crate::error::{format_rounded, Error, Result, Violation};
use crate::model::double;
use crate::plan::{Plan, Reference};
use crate::scenario::Control;

/// Rope lengths of the gain schedule across the plan's rope range.
pub const SCHEDULE_POINTS: usize = 17;

/// Reference samples over [0, T*] from which the rope range is taken (with both ends).
const RANGE_SAMPLES: usize = 256;

/// A (8×8) and B (8×2) of the crane linearized about the hanging equilibrium at rope
/// length `l1`, in the state order (x, ẋ, l1, l̇1, θ1, θ̇1, θ2, θ̇2) (module docs).
pub fn linearize(p: &Params, l1: f64) -> (SMatrix<f64, 8, 8>, SMatrix<f64, 8, 2>) {
    let (inv, stiff) = hanging(p, l1);
    let mut a = SMatrix::<f64, 8, 8>::zeros();
    let mut b = SMatrix::<f64, 8, 2>::zeros();
    first_order(4, |i, j| inv[(i, j)], |i, j| stiff[(i, j)], &mut a, &mut b);
    (a, b)
}

/// [`linearize`] with the viscous damping of `loads`: M0 δq̈ + C δq̇ + Kg δq = E δu with
/// C = −∂Q/∂q̇ of `Loads::generalized` (dynamics.rs): cx on x, cl on l1, and cs on the
/// joints, Qθ1 = cs (θ̇2 − 2 θ̇1), Qθ2 = −cs (θ̇2 − θ̇1). The payload force is constant
/// and drops out. Used by the step check (`simulate/stability.rs`), not by the gains.
pub fn linearize_damped(
    p: &Params,
    l1: f64,
    loads: &Loads,
) -> (SMatrix<f64, 8, 8>, SMatrix<f64, 8, 2>) {
    let (inv, _) = hanging(p, l1);
    let (mut a, b) = linearize(p, l1);
    let (cx, cl, cs) = (
        loads.trolley_damping,
        loads.hoist_damping,
        loads.swing_damping,
    );
    #[rustfmt::skip]
    let c = nalgebra::Matrix4::new(
        cx,  0.0, 0.0,        0.0,
        0.0, cl,  0.0,        0.0,
        0.0, 0.0, 2.0 * cs,   -cs,
        0.0, 0.0, -cs,        cs,
    );
    damp(4, inv * c, &mut a);
    (a, b)
}

/// M0⁻¹ and −M0⁻¹ Kg of the double pendulum hanging at rope length `l1` (module docs).
fn hanging(p: &Params, l1: f64) -> (nalgebra::Matrix4<f64>, nalgebra::Matrix4<f64>) {
    let (m0, _) = dynamics::mass_matrix_and_bias(p, &[0.0, l1, 0.0, 0.0], &[0.0; 4]);
    let m12 = p.m1 + p.m2;
    // The gravity stiffness: −∂f/∂q of rows 3–4 (−m12 g l1 sθ1, −m2 l2 g sθ2) at θ = 0.
    let kg = nalgebra::Matrix4::from_diagonal(&nalgebra::Vector4::new(
        0.0,
        0.0,
        m12 * p.g * l1,
        p.m2 * p.l2 * p.g,
    ));
    // M0 is symmetric positive definite for positive masses, lengths.
    let inv = m0
        .cholesky()
        .map(|c| c.inverse())
        .unwrap_or_else(|| m0.try_inverse().unwrap_or_else(nalgebra::Matrix4::zeros));
    let stiff = -(inv * kg);
    (inv, stiff)
}

/// Subtracts `inv_c` = M0⁻¹ C from the velocity columns of the acceleration rows of A
/// (the first-order form of [`first_order`] with `n` coordinates).
fn damp<const N: usize, const S: usize>(
    n: usize,
    inv_c: SMatrix<f64, N, N>,
    a: &mut SMatrix<f64, S, S>,
) {
    for i in 0..n {
        for j in 0..n {
            a[(2 * i + 1, 2 * j + 1)] -= inv_c[(i, j)];
        }
    }
}

/// Fills A and B of the first-order form of M0 δq̈ + Kg δq = E δu with `n` coordinates,
/// in the interleaved state order (q1, q̇1, q2, q̇2, …), from `inv` = M0⁻¹ and `stiff` =
/// −M0⁻¹ Kg; E = [e1 e2] (fx enters row 1, fl row 2), so B holds M0⁻¹'s first two
/// columns.
fn first_order<A, B>(
    n: usize,
    inv: impl Fn(usize, usize) -> f64,
    stiff: impl Fn(usize, usize) -> f64,
    a: &mut A,
    b: &mut B,
) where
    A: std::ops::IndexMut<(usize, usize), Output = f64>,
    B: std::ops::IndexMut<(usize, usize), Output = f64>,
{
    for i in 0..n {
        a[(2 * i, 2 * i + 1)] = 1.0;
        for j in 0..n {
            a[(2 * i + 1, 2 * j)] = stiff(i, j);
        }
        b[(2 * i + 1, 0)] = inv(i, 0);
        b[(2 * i + 1, 1)] = inv(i, 1);
    }
}

/// A (6×6) and B (6×2) of the single pendulum ([`crate::single`]) linearized about
/// hanging at rope length `l`, in the state order (x, ẋ, l, l̇, θ, θ̇): M0 δq̈ + Kg δq =
/// E δu with M0 = ((m + m2, 0, m2 l), (0, m2, 0), (m2 l, 0, m2 l²)), Kg = diag(0, 0,
/// m2 g l) and fx, fl entering rows 1, 2 (the hoist carries the static −m2 g).
pub fn linearize_single(p: &Params, l: f64) -> (SMatrix<f64, 6, 6>, SMatrix<f64, 6, 2>) {
    let (inv, stiff) = hanging_single(p, l);
    let mut a = SMatrix::<f64, 6, 6>::zeros();
    let mut b = SMatrix::<f64, 6, 2>::zeros();
    first_order(3, |i, j| inv[(i, j)], |i, j| stiff[(i, j)], &mut a, &mut b);
    (a, b)
}

/// [`linearize_single`] with the viscous damping of `loads`: C = diag(cx, cl, cs), the
/// −∂Q/∂q̇ of the single pendulum's loads (docs/single.md). Used by the step check
/// (`simulate/stability.rs`).
pub fn linearize_single_damped(
    p: &Params,
    l: f64,
    loads: &Loads,
) -> (SMatrix<f64, 6, 6>, SMatrix<f64, 6, 2>) {
    let (inv, _) = hanging_single(p, l);
    let (mut a, b) = linearize_single(p, l);
    let c = nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(
        loads.trolley_damping,
        loads.hoist_damping,
        loads.swing_damping,
    ));
    damp(3, inv * c, &mut a);
    (a, b)
}

/// M0⁻¹ and −M0⁻¹ Kg of the single pendulum hanging at rope length `l`
/// ([`linearize_single`]).
fn hanging_single(p: &Params, l: f64) -> (nalgebra::Matrix3<f64>, nalgebra::Matrix3<f64>) {
    let ml = p.m2 * l;
    #[rustfmt::skip]
    let m0 = nalgebra::Matrix3::new(
        p.m + p.m2, 0.0,  ml,
        0.0,        p.m2, 0.0,
        ml,         0.0,  ml * l,
    );
    let kg = nalgebra::Matrix3::from_diagonal(&nalgebra::Vector3::new(0.0, 0.0, ml * p.g));
    let inv = m0
        .cholesky()
        .map(|c| c.inverse())
        .unwrap_or_else(|| m0.try_inverse().unwrap_or_else(nalgebra::Matrix3::zeros));
    let stiff = -(inv * kg);
    (inv, stiff)
}

/// Why [`care`] found no accurate stabilizing solution.
#[derive(Debug, Clone, Copy, PartialEq, thiserror::Error)]
pub enum CareFailure {
    /// The sign iteration met a singular or non-finite matrix (an eigenvalue of H on the
    /// imaginary axis, or data beyond f64).
    #[error("a singular or non-finite Hamiltonian")]
    Singular,
    /// The solution is not symmetric positive definite or its residual stays large.
    #[error("a relative residual {}", format_rounded(*residual, 3))]
    Inaccurate {
        /// ‖AᵀP + PA − PGP + Q‖_F over the sum of the four terms' norms.
        residual: f64,
    },
}

/// The relative residual of the CARE for P: ‖AᵀP + PA − PGP + Q‖_F over the sum of the
/// terms' Frobenius norms.
pub fn care_residual(
    a: &DMatrix<f64>,
    g: &DMatrix<f64>,
    q: &DMatrix<f64>,
    p: &DMatrix<f64>,
) -> f64 {
    let atp = a.transpose() * p;
    let pa = p * a;
    let pgp = p * g * p;
    let res = &atp + &pa - &pgp + q;
    let scale = atp.norm() + pa.norm() + pgp.norm() + q.norm();
    if scale > 0.0 {
        res.norm() / scale
    } else {
        res.norm()
    }
}

/// The stabilizing solution P of Aᵀ P + P A − P B R⁻¹ Bᵀ P + Q = 0 (module docs), for
/// Q symmetric positive semidefinite and R symmetric positive definite.
pub fn care(
    a: &DMatrix<f64>,
    b: &DMatrix<f64>,
    q: &DMatrix<f64>,
    r: &DMatrix<f64>,
) -> std::result::Result<DMatrix<f64>, CareFailure> {
    let n = a.nrows();
    let rinv = r.clone().try_inverse().ok_or(CareFailure::Singular)?;
    let g = b * &rinv * b.transpose();
    let mut z = DMatrix::zeros(2 * n, 2 * n);
    z.view_mut((0, 0), (n, n)).copy_from(a);
    z.view_mut((0, n), (n, n)).copy_from(&(-&g));
    z.view_mut((n, 0), (n, n)).copy_from(&(-q));
    z.view_mut((n, n), (n, n)).copy_from(&(-a.transpose()));
    for _ in 0..100 {
        let lu = z.clone().lu();
        let u = lu.u();
        let log_det: f64 = (0..2 * n).map(|i| u[(i, i)].abs().ln()).sum();
        if !log_det.is_finite() {
            return Err(CareFailure::Singular);
        }
        let inv = lu.try_inverse().ok_or(CareFailure::Singular)?;
        let c = (-log_det / (2 * n) as f64).exp();
        let next = (&z * c + inv / c) * 0.5;
        let change = (&next - &z).norm();
        z = next;
        if change <= 1e-13 * z.norm() {
            break;
        }
    }
    // Only a finite W goes to the SVD (whose iteration count is unbounded).
    if !z.iter().all(|v| v.is_finite()) {
        return Err(CareFailure::Singular);
    }
    // [W12; W22 + I] P = −[W11 + I; W21].
    let mut lhs = DMatrix::zeros(2 * n, n);
    lhs.view_mut((0, 0), (n, n))
        .copy_from(&z.view((0, n), (n, n)));
    lhs.view_mut((n, 0), (n, n))
        .copy_from(&(z.view((n, n), (n, n)) + DMatrix::identity(n, n)));
    let mut rhs = DMatrix::zeros(2 * n, n);
    rhs.view_mut((0, 0), (n, n))
        .copy_from(&(-(z.view((0, 0), (n, n)) + DMatrix::identity(n, n))));
    rhs.view_mut((n, 0), (n, n))
        .copy_from(&(-z.view((n, 0), (n, n))));
    let p = lhs
        .svd(true, true)
        .solve(&rhs, 1e-14)
        .map_err(|_| CareFailure::Singular)?;
    let mut p = (&p + p.transpose()) * 0.5;
    let mut residual = care_residual(a, &g, q, &p);
    // Kleinman–Newton polish: K = R⁻¹BᵀP, then (A − BK)ᵀ X + X (A − BK) + Q + KᵀRK = 0.
    for _ in 0..3 {
        if residual <= 1e-11 || !residual.is_finite() {
            break;
        }
        let k = &rinv * b.transpose() * &p;
        let ac = a - b * &k;
        let c = q + k.transpose() * r * &k;
        let Some(x) = lyapunov(&ac, &c) else { break };
        let x = (&x + x.transpose()) * 0.5;
        let rx = care_residual(a, &g, q, &x);
        if rx.partial_cmp(&residual) != Some(std::cmp::Ordering::Less) {
            break;
        }
        (p, residual) = (x, rx);
    }
    let accurate = residual <= 1e-9;
    if !accurate || p.clone().cholesky().is_none() {
        return Err(CareFailure::Inaccurate { residual });
    }
    Ok(p)
}

/// X with Acᵀ X + X Ac + C = 0, by the Kronecker form (I ⊗ Acᵀ + Acᵀ ⊗ I) vec X = −vec C.
fn lyapunov(ac: &DMatrix<f64>, c: &DMatrix<f64>) -> Option<DMatrix<f64>> {
    let n = ac.nrows();
    let act = ac.transpose();
    let mut big = DMatrix::zeros(n * n, n * n);
    // Column-major vec: vec(Acᵀ X) = (I ⊗ Acᵀ) vec X, vec(X Ac) = (Acᵀ ⊗ I) vec X.
    for j in 0..n {
        for i in 0..n {
            let row = j * n + i;
            for k in 0..n {
                big[(row, j * n + k)] += act[(i, k)];
                big[(row, k * n + i)] += ac[(k, j)];
            }
        }
    }
    let rhs = DMatrix::from_column_slice(n * n, 1, (-c).as_slice());
    let x = big.lu().solve(&rhs)?;
    Some(DMatrix::from_column_slice(n, n, x.as_slice()))
}

/// The diagonals of Q (the state order) and R (fx, fl) of `k`.
fn weight_diagonals(k: &Control) -> ([f64; 8], [f64; 2]) {
    (
        [
            k.lqr_q_trolley,
            k.lqr_q_trolley_rate,
            k.lqr_q_rope,
            k.lqr_q_rope_rate,
            k.lqr_q_hook_swing,
            k.lqr_q_hook_swing_rate,
            k.lqr_q_payload_swing,
            k.lqr_q_payload_swing_rate,
        ],
        [k.lqr_r_trolley, k.lqr_r_hoist],
    )
}

/// The LQR weights of `k`: Q (8×8) and R (2×2), diagonal, in the state order.
pub fn weights(k: &Control) -> (DMatrix<f64>, DMatrix<f64>) {
    let (q, r) = weight_diagonals(k);
    (
        DMatrix::from_diagonal(&nalgebra::DVector::from_row_slice(&q)),
        DMatrix::from_diagonal(&nalgebra::DVector::from_row_slice(&r)),
    )
}

/// The LQR gain K (2×8, rows fx and fl, the state order) at rope length `l1`; a single
/// pendulum's six columns in their places of the 8-state order (θ1's are 0).
///
/// Errors ([`Error::Invalid`] of `control`): weights for which no accurate stabilizing
/// Riccati solution exists in f64 (ratios of the weights far beyond 1e12).
pub fn gain(p: &Params, l1: f64, k: &Control) -> Result<[[f64; 8]; 2]> {
    /// The gain of the model picked, spread over the 8-state order.
    struct Spread<'a> {
        p: &'a Params,
        l1: f64,
        k: &'a Control,
    }
    impl ForModel for Spread<'_> {
        type Out = Result<[[f64; 8]; 2]>;
        fn run<M: SimModel<S>, const S: usize>(self) -> Self::Out {
            let g = model_gain::<M, S>(self.p, self.l1, self.k)?;
            let mut out = [[0.0; 8]; 2];
            for (o, g) in out.iter_mut().zip(&g) {
                for (j, &col) in M::LQR_WEIGHTS.iter().enumerate() {
                    o[col] = g[j];
                }
            }
            Ok(out)
        }
    }
    for_model(p.model, Spread { p, l1, k })
}

/// The LQR gain K (2×S, the LQR order of model `M`) at rope length `l1` ([`gain`]).
fn model_gain<M: SimModel<S>, const S: usize>(
    p: &Params,
    l1: f64,
    k: &Control,
) -> Result<[[f64; S]; 2]> {
    let (q, r) = weights(k);
    let q = q
        .select_rows(&M::LQR_WEIGHTS)
        .select_columns(&M::LQR_WEIGHTS);
    let (ad, bd) = M::linearize(p, l1);
    let pm = care(&ad, &bd, &q, &r).map_err(|why| {
        let (qd, rd) = weight_diagonals(k);
        let shown = |v: &[f64]| {
            v.iter()
                .map(|&x| format_rounded(x, 3))
                .collect::<Vec<_>>()
                .join(", ")
        };
        Error::Invalid(vec![Violation {
            field: "control.lqr_*".into(),
            value: format!("Q = diag({}), R = diag({})", shown(&qd), shown(&rd)),
            rule: format!(
                "the LQR Riccati equation of the plan's crane at rope length {} m has no accurate solution in f64 ({why}): keep the weights' ratios within about 1e12",
                format_rounded(l1, 4)
            ),
        }])
    })?;
    let kk = r.try_inverse().unwrap_or_else(|| DMatrix::zeros(2, 2)) * bd.transpose() * pm;
    Ok(std::array::from_fn(|row| {
        std::array::from_fn(|j| kk[(row, j)])
    }))
}

/// The shortest and longest rope length of `plan` over [0, T*] (from `RANGE_SAMPLES`
/// reference samples with both ends): the range of the gain schedule.
pub fn rope_range(plan: &Plan) -> (f64, f64) {
    let step = plan.transport_time / RANGE_SAMPLES as f64;
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for r in plan.reference_table(step, RANGE_SAMPLES + 1) {
        lo = lo.min(r.l1[0]);
        hi = hi.max(r.l1[0]);
    }
    (lo, hi)
}

/// The gain schedule of one plan: K at [`SCHEDULE_POINTS`] rope lengths (module docs),
/// in the LQR order of a model with `S` states (`Schedule` = `Schedule<8>`: the 8-state
/// order of [`gain`], either model).
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Schedule<const S: usize = 8> {
    /// The shortest rope length of the grid, m.
    lo: f64,
    /// 1 / grid spacing, 1/m (0 for a one-point grid).
    inv_step: f64,
    /// K at lo + i / inv_step.
    gains: Vec<[[f64; S]; 2]>,
}

impl Schedule {
    /// The schedule of `plan` (its crane and rope range) with the weights of `k`.
    pub fn for_plan(plan: &Plan, k: &Control) -> Result<Self> {
        let (lo, hi) = rope_range(plan);
        Self::over(&plan.params, lo, hi, k)
    }

    /// The schedule over rope lengths [lo, hi] for crane `p`.
    pub fn over(p: &Params, lo: f64, hi: f64, k: &Control) -> Result<Self> {
        Self::build(lo, hi, |l| gain(p, l, k))
    }
}

impl<const S: usize> Schedule<S> {
    /// The schedule of `plan` in the LQR order of its model `M` ([`Schedule::for_plan`]).
    pub(crate) fn for_model<M: SimModel<S>>(plan: &Plan, k: &Control) -> Result<Self> {
        let (lo, hi) = rope_range(plan);
        Self::build(lo, hi, |l| model_gain::<M, S>(&plan.params, l, k))
    }

    /// The schedule over rope lengths [lo, hi] with the gains of `gain_at`.
    fn build(lo: f64, hi: f64, gain_at: impl Fn(f64) -> Result<[[f64; S]; 2]>) -> Result<Self> {
        let points = if hi - lo > 1e-9 * hi.abs() {
            SCHEDULE_POINTS
        } else {
            1
        };
        let step = if points > 1 {
            (hi - lo) / (points - 1) as f64
        } else {
            0.0
        };
        let gains = (0..points)
            .map(|i| gain_at(lo + i as f64 * step))
            .collect::<Result<Vec<_>>>()?;
        Ok(Self {
            lo,
            inv_step: if points > 1 { 1.0 / step } else { 0.0 },
            gains,
        })
    }

    /// The rope lengths of the grid, m.
    pub fn lengths(&self) -> Vec<f64> {
        let n = self.gains.len();
        (0..n)
            .map(|i| {
                if n > 1 {
                    self.lo + i as f64 / self.inv_step
                } else {
                    self.lo
                }
            })
            .collect()
    }

    /// K at rope length `l1`: linear in l1 between grid points, the end values outside.
    #[inline(always)]
    pub fn at(&self, l1: f64) -> [[f64; S]; 2] {
        let n = self.gains.len();
        if n < 2 {
            return self.gains.first().copied().unwrap_or([[0.0; S]; 2]);
        }
        let u = ((l1 - self.lo) * self.inv_step).clamp(0.0, (n - 1) as f64);
        // NaN l1 clamps to NaN; `as usize` makes it 0 and the forces come out NaN.
        let i = (u as usize).min(n - 2);
        let w = u - i as f64;
        let (g0, g1) = (&self.gains[i], &self.gains[i + 1]);
        std::array::from_fn(|r| std::array::from_fn(|c| w.mul_add(g1[r][c] - g0[r][c], g0[r][c])))
    }
}

/// The forces (fx, fl) of the `lqr` law at q = (x, l1, θ1, θ2), q̇ tracking `r` with the
/// schedule `s` and saturations of `k`.
#[inline(always)]
pub fn forces(s: &Schedule, k: &Control, q: [f64; 4], qd: [f64; 4], r: &Reference) -> (f64, f64) {
    let z = [q[0], q[1], q[2], q[3], qd[0], qd[1], qd[2], qd[3]];
    model_forces::<double::Solver, 8>(s, k, &z, r)
}

/// The forces (fx, fl) of the `lqr` law on the error `e` (the schedule's LQR order) at
/// rope length `l1`: the feedforward minus K(l1) e, clamped to the saturations of `k`.
#[inline(always)]
pub(crate) fn error_forces<const S: usize>(
    s: &Schedule<S>,
    k: &Control,
    e: &[f64; S],
    l1: f64,
    r: &Reference,
) -> (f64, f64) {
    let g = s.at(l1);
    let (mut fx, mut fl) = (r.force[0], r.force[1]);
    for i in 0..S {
        fx = (-g[0][i]).mul_add(e[i], fx);
        fl = (-g[1][i]).mul_add(e[i], fl);
    }
    if let Some(m) = k.max_trolley_force {
        fx = fx.clamp(-m, m);
    }
    if let Some(m) = k.max_hoist_force {
        fl = fl.clamp(-m, m);
    }
    (fx, fl)
}

/// The forces of the `lqr` law on model `M` at state z on reference r.
#[inline(always)]
pub(crate) fn model_forces<M: SimModel<S>, const S: usize>(
    s: &Schedule<S>,
    k: &Control,
    z: &[f64; S],
    r: &Reference,
) -> (f64, f64) {
    error_forces(s, k, &M::lqr_error(z, r), z[1], r)
}

/// The `lqr` controller in the simulator's step loop on model `M`: the forces of
/// [`model_forces`] drive it, admissible as every force law's (l1 > 0, finite
/// accelerations).
pub(super) struct Lqr<M>(PhantomData<M>);

impl<M: SimModel<S>, const S: usize> Drive<S> for Lqr<M> {
    type M = M;
    const FEEDFORWARD: bool = true;

    fn prepare(e: &mut Env<M, S>, plan: &Plan, control: &Control) -> Result<()> {
        e.lqr = Schedule::for_model::<M>(plan, control)?;
        Ok(())
    }

    #[inline(always)]
    fn stage(e: &Env<M, S>, z: &[f64; S], r: &Reference) -> Stage<S> {
        force_stage(e, z, model_forces::<M, S>(&e.lqr, &e.gains, z, r), false)
    }

    #[inline(always)]
    fn stage_loaded(e: &Env<M, S>, z: &[f64; S], r: &Reference) -> Stage<S> {
        force_stage(e, z, model_forces::<M, S>(&e.lqr, &e.gains, z, r), true)
    }

    #[inline(always)]
    fn admissible(s: &Stage<S>) -> bool {
        forced_admissible(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;

    fn paper_params() -> Params {
        Params::from(&Scenario::paper().crane)
    }

    /// The LQR state (x, ẋ, l1, l̇1, θ1, θ̇1, θ2, θ̇2) from q, q̇ and back.
    fn to_q(e: &[f64; 8]) -> ([f64; 4], [f64; 4]) {
        ([e[0], e[2], e[4], e[6]], [e[1], e[3], e[5], e[7]])
    }

    /// ż of the nonlinear model in the LQR state order.
    fn zdot(p: &Params, z: &[f64; 8], fx: f64, fl: f64) -> [f64; 8] {
        let (q, qd) = to_q(z);
        let a = dynamics::accelerations(p, &q, &qd, fx, fl).unwrap();
        [z[1], a[0], z[3], a[1], z[5], a[2], z[7], a[3]]
    }

    #[test]
    fn linearization_matches_finite_differences_of_the_dynamics() {
        for (p, l1) in [
            (paper_params(), 2.2),
            (paper_params(), 0.7),
            (
                Params {
                    model: crate::scenario::CraneModel::Double,
                    m: 3.0,
                    m1: 0.4,
                    m2: 7.0,
                    l2: 1.3,
                    g: 9.81,
                },
                4.0,
            ),
        ] {
            let (a, b) = linearize(&p, l1);
            let fl0 = -(p.m1 + p.m2) * p.g;
            let z0 = [0.3, 0.0, l1, 0.0, 0.0, 0.0, 0.0, 0.0];
            let f0 = zdot(&p, &z0, 0.0, fl0);
            assert!(f0.iter().all(|v| v.abs() < 1e-12), "equilibrium: {f0:?}");
            let h = 1e-6;
            let mut worst = 0.0f64;
            for j in 0..10 {
                let fd = |s: f64| {
                    let mut z = z0;
                    let (mut fx, mut fl) = (0.0, fl0);
                    match j {
                        0..=7 => z[j] += s,
                        8 => fx += s,
                        _ => fl += s,
                    }
                    zdot(&p, &z, fx, fl)
                };
                let (up, dn) = (fd(h), fd(-h));
                for i in 0..8 {
                    let num = (up[i] - dn[i]) / (2.0 * h);
                    let lin = if j < 8 { a[(i, j)] } else { b[(i, j - 8)] };
                    worst = worst.max((num - lin).abs() / (1.0 + lin.abs()));
                }
            }
            assert!(worst < 1e-7, "l1 {l1}: {worst}");
        }
    }

    fn dm(rows: usize, cols: usize, v: &[f64]) -> DMatrix<f64> {
        DMatrix::from_row_slice(rows, cols, v)
    }

    #[test]
    fn care_of_a_scalar_and_a_double_integrator_is_the_closed_form() {
        // ẋ = a x + b u: P = (a r + √(a² r² + b² q r)) / b², unstable a included.
        for (a, b, q, r) in [
            (2.0, 0.5, 3.0, 0.1),
            (-1.0, 4.0, 1e-3, 7.0),
            (0.0, 1.0, 1.0, 1.0),
        ] {
            let p = care(
                &dm(1, 1, &[a]),
                &dm(1, 1, &[b]),
                &dm(1, 1, &[q]),
                &dm(1, 1, &[r]),
            )
            .unwrap();
            let want = (a * r + (a * a * r * r + b * b * q * r).sqrt()) / (b * b);
            assert!(
                (p[(0, 0)] - want).abs() <= 1e-12 * want,
                "{} vs {want}",
                p[(0, 0)]
            );
        }
        // Non-finite data: a refusal, not a hang or a NaN gain.
        for bad in [f64::NAN, f64::INFINITY] {
            let one = dm(1, 1, &[1.0]);
            assert!(care(&dm(1, 1, &[bad]), &one, &one, &one).is_err());
            assert!(care(&one, &one, &dm(1, 1, &[bad]), &one).is_err());
        }
        // ẍ = b u with Q = diag(q1, q2): K = [√(q1/r), √((q2 + 2√(q1 r)/b)/r)].
        for (b, q1, q2, r) in [
            (1.0, 1.0, 1.0, 1.0),
            (1.0 / 6.0, 1e5, 1e3, 1e-3),
            (3.0, 0.2, 0.0, 50.0),
        ] {
            let (a, bm) = (dm(2, 2, &[0.0, 1.0, 0.0, 0.0]), dm(2, 1, &[0.0, b]));
            let p = care(&a, &bm, &dm(2, 2, &[q1, 0.0, 0.0, q2]), &dm(1, 1, &[r])).unwrap();
            let k = bm.transpose() * &p / r;
            let want = [
                (q1 / r).sqrt(),
                ((q2 + 2.0 * (q1 * r).sqrt() / b) / r).sqrt(),
            ];
            for i in 0..2 {
                assert!(
                    (k[(0, i)] - want[i]).abs() <= 1e-10 * want[i],
                    "{k} vs {want:?}"
                );
            }
        }
    }

    #[test]
    fn crane_riccati_solutions_are_accurate_stabilizing_and_decoupled() {
        let other = Params {
            model: crate::scenario::CraneModel::Double,
            m: 3.0,
            m1: 0.4,
            m2: 7.0,
            l2: 1.3,
            g: 9.81,
        };
        let heavy = Control {
            lqr_q_payload_swing: 1e7,
            lqr_r_hoist: 10.0,
            ..Control::default()
        };
        for (p, k) in [
            (paper_params(), Control::default()),
            (other, Control::default()),
            (paper_params(), heavy),
        ] {
            for l1 in [0.2, 0.4, 1.0, 2.2, 6.0] {
                let (a, b) = linearize(&p, l1);
                let (q, r) = weights(&k);
                let ad = DMatrix::from_column_slice(8, 8, a.as_slice());
                let bd = DMatrix::from_column_slice(8, 2, b.as_slice());
                let pm = care(&ad, &bd, &q, &r).unwrap();
                let g = &bd * r.clone().try_inverse().unwrap() * bd.transpose();
                let res = care_residual(&ad, &g, &q, &pm);
                assert!(res < 1e-12, "l1 {l1}: residual {res:e}");
                let asym = (&pm - pm.transpose()).norm() / pm.norm();
                assert!(asym < 1e-15, "{asym:e}");
                let eig = pm.clone().symmetric_eigenvalues();
                assert!(eig.min() > 0.0, "P eigenvalues {eig}");
                let kk = r.clone().try_inverse().unwrap() * bd.transpose() * &pm;
                let closed = &ad - &bd * &kk;
                let worst = closed
                    .complex_eigenvalues()
                    .iter()
                    .map(|z| z.re)
                    .fold(f64::NEG_INFINITY, f64::max);
                assert!(worst < 0.0, "l1 {l1}: closed-loop max Re λ = {worst}");
                // The hoist channel is a double integrator l̈1 = fl / (m1 + m2) at the
                // equilibrium, decoupled from the trolley and swing: its gains are the
                // closed form, and the cross gains vanish.
                let gk = gain(&p, l1, &k).unwrap();
                let m12 = p.m1 + p.m2;
                let (q1, q2, rh) = (k.lqr_q_rope, k.lqr_q_rope_rate, k.lqr_r_hoist);
                let want = [
                    (q1 / rh).sqrt(),
                    ((q2 + 2.0 * m12 * (q1 * rh).sqrt()) / rh).sqrt(),
                ];
                for (i, w) in [(2, want[0]), (3, want[1])] {
                    assert!((gk[1][i] - w).abs() <= 1e-9 * w, "{} vs {w}", gk[1][i]);
                }
                let scale = gk[0]
                    .iter()
                    .chain(&gk[1])
                    .map(|v| v.abs())
                    .fold(0.0, f64::max);
                for i in [0, 1, 4, 5, 6, 7] {
                    assert!(gk[1][i].abs() < 1e-12 * scale, "fl gain {i}: {}", gk[1][i]);
                }
                for i in [2, 3] {
                    assert!(gk[0][i].abs() < 1e-12 * scale, "fx gain {i}: {}", gk[0][i]);
                }
                // x does not enter the dynamics (A's x column is zero), so the (x, x)
                // entry of the CARE reads q_x = r_x K_xx² + r_l K_lx², and K_lx = 0.
                let kx = (k.lqr_q_trolley / k.lqr_r_trolley).sqrt();
                assert!((gk[0][0] - kx).abs() <= 1e-9 * kx, "{} vs {kx}", gk[0][0]);
            }
        }
    }

    #[test]
    fn the_schedule_interpolates_linearly_and_holds_its_ends() {
        let p = paper_params();
        let k = Control::default();
        let s = Schedule::over(&p, 0.4, 2.2, &k).unwrap();
        let l = s.lengths();
        assert_eq!(l.len(), SCHEDULE_POINTS);
        assert!((l[0] - 0.4).abs() < 1e-15 && (l[SCHEDULE_POINTS - 1] - 2.2).abs() < 1e-12);
        for (i, &li) in l.iter().enumerate() {
            let want = gain(&p, li, &k).unwrap();
            let got = s.at(li);
            for r in 0..2 {
                for c in 0..8 {
                    assert!(
                        (got[r][c] - want[r][c]).abs() <= 1e-9 * (1.0 + want[r][c].abs()),
                        "{i}"
                    );
                }
            }
        }
        // Midway between two points: the mean; outside: the end gains.
        let mid = s.at(0.5 * (l[3] + l[4]));
        let (a, b) = (s.at(l[3]), s.at(l[4]));
        for c in 0..8 {
            assert!((mid[0][c] - 0.5 * (a[0][c] + b[0][c])).abs() <= 1e-9 * (1.0 + a[0][c].abs()));
        }
        assert_eq!(s.at(0.1), s.at(0.4));
        assert_eq!(s.at(9.0), s.at(2.2));
        // Midway, the interpolated gain is within 0.5 % of the exact one (the row's
        // largest gain as scale): 17 points resolve the schedule.
        let mut worst = 0.0f64;
        for j in 0..100 {
            let li = 0.4 + 1.8 * (j as f64 + 0.5) / 100.0;
            let (got, want) = (s.at(li), gain(&p, li, &k).unwrap());
            for r in 0..2 {
                let scale = want[r].iter().map(|v| v.abs()).fold(0.0, f64::max);
                for c in 0..8 {
                    worst = worst.max((got[r][c] - want[r][c]).abs() / scale);
                }
            }
        }
        assert!(worst < 5e-3, "{worst:e}");
        // A constant rope: one point.
        let one = Schedule::over(&p, 1.3, 1.3, &k).unwrap();
        assert_eq!(one.lengths(), vec![1.3]);
        assert_eq!(one.at(0.2), gain(&p, 1.3, &k).unwrap());
    }

    #[test]
    fn weights_without_an_accurate_solution_are_named() {
        let plan = crate::plan(&Scenario::paper()).unwrap();
        let k = Control {
            lqr_q_trolley: 1e300,
            lqr_r_hoist: 1e-300,
            ..Control::default()
        };
        let e = Schedule::for_plan(&plan, &k).unwrap_err().to_string();
        assert!(e.contains("control.lqr_* = Q = diag(1e300,"), "{e}");
        assert!(e.contains("Riccati"), "{e}");
        assert!(e.len() < 400, "{} chars: {e}", e.len());
    }
}
