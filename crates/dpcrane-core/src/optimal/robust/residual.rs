//! The residual swing of one model after the move, as rows of the LP.
//!
//! After T the trolley rests and the rope has its final length L, so the linearized
//! swing (`ltv.rs`) is θ̈ = −K θ with
//!
//! ```text
//! K = ⎡ (g + ρa)/L   −ρa/L ⎤     a = g (m1 + m2)/(m1 l2),  ρ = m2 l2/(m1 + m2),
//!     ⎣ −a            a    ⎦
//! ```
//!
//! whose eigenvalues ω_m² are real and positive (tr K > 0, det K = g a/L > 0). With
//! K v_m = ω_m² v_m and V = [v_1 v_2], the modal coordinates q = V⁻¹ θ(T), q̇ = V⁻¹ θ̇(T)
//! give θ(t) = Σ_m v_m (q_m cos ω_m t + (q̇_m/ω_m) sin ω_m t): mode m swings with the
//! amplitude r_m = ‖(q_m, q̇_m/ω_m)‖ and angle i at most Σ_m |V_im| r_m — the bound is
//! reached as the two incommensurate modes drift into phase. Both q_m and q̇_m/ω_m are
//! linear in ξ, so the program bounds r_m by a second-order cone: with an auxiliary
//! column r̂_m (r_m in units of ε),
//!
//! ‖(q_m, q̇_m/ω_m)‖ / ε ≤ r̂_m,   Σ_m |V_im| r̂_m ≤ u   (i = hook, payload),
//!
//! exact (clarabel solves the cones with the LP's rows). [`ModalRows::amplitudes`]
//! evaluates the same norms for a solution.

use crate::optimal::lp::{ExtraCone, ExtraRow, ExtraRows};

use super::ltv::{Model, Response};

/// The two modes of the resting crane with rope `rope` (m).
#[derive(Debug, Clone, Copy)]
pub(super) struct Modes {
    /// ω_m, rad/s.
    pub omega: [f64; 2],
    /// V: `v[i][m]` is angle i's component in mode m.
    pub v: [[f64; 2]; 2],
    /// V⁻¹.
    pub vinv: [[f64; 2]; 2],
}

impl Modes {
    pub(super) fn new(model: &Model, rope: f64, gravity: f64) -> Self {
        let m12 = model.hook_mass + model.payload_mass;
        let a = gravity * m12 / (model.hook_mass * model.sling_length);
        let rho = model.payload_mass * model.sling_length / m12;
        let k11 = (gravity + rho * a) / rope;
        let k22 = a;
        let tr = k11 + k22;
        let det = gravity * a / rope;
        let disc = (tr * tr - 4.0 * det).max(0.0).sqrt();
        let lambda = [0.5 * (tr - disc), 0.5 * (tr + disc)];
        // Row 2 of (K − λ) v = 0: −a v1 + (a − λ) v2 = 0, so v = (a − λ, a) (a > 0).
        let mut v = [[0.0; 2]; 2];
        for (m, &l) in lambda.iter().enumerate() {
            let (v1, v2) = (a - l, a);
            let norm = v1.hypot(v2);
            v[0][m] = v1 / norm;
            v[1][m] = v2 / norm;
        }
        let d = v[0][0] * v[1][1] - v[0][1] * v[1][0];
        let vinv = [[v[1][1] / d, -v[0][1] / d], [-v[1][0] / d, v[0][0] / d]];
        Self {
            omega: [lambda[0].sqrt(), lambda[1].sqrt()],
            v,
            vinv,
        }
    }
}

/// The modal rows of one model: q_m and q̇_m/ω_m per basis function (ξ units).
pub(super) struct ModalRows {
    pub modes: Modes,
    /// `q[m]`, `p[m]`: rows over the basis functions.
    pub q: [Vec<f64>; 2],
    pub p: [Vec<f64>; 2],
}

impl ModalRows {
    /// The rows of response `r` at τ = 1 for transport time `t`.
    pub(super) fn new(r: &Response, modes: Modes, t: f64) -> Self {
        let (th1, w1, th2, w2) = (r.terminal(0), r.terminal(1), r.terminal(2), r.terminal(3));
        let n = th1.len();
        let mut q = [vec![0.0; n], vec![0.0; n]];
        let mut p = [vec![0.0; n], vec![0.0; n]];
        for m in 0..2 {
            let [a, b] = modes.vinv[m];
            let w = modes.omega[m] * t;
            for j in 0..n {
                q[m][j] = a * th1[j] + b * th2[j];
                // θ̇ = θ′/T.
                p[m][j] = (a * w1[j] + b * w2[j]) / w;
            }
        }
        Self { modes, q, p }
    }

    /// The residual amplitudes (hook, payload), rad, of coefficients ξ (all basis
    /// functions).
    pub(super) fn amplitudes(&self, xi: &[f64]) -> [f64; 2] {
        let r = [0, 1].map(|m| Response::dot(&self.q[m], xi).hypot(Response::dot(&self.p[m], xi)));
        [0, 1].map(|i| self.modes.v[i][0].abs() * r[0] + self.modes.v[i][1].abs() * r[1])
    }

    /// The LP rows (module docs) with the auxiliary columns `aux` (two: r̂_1, r̂_2) and
    /// bound `eps` (rad), into `extra`.
    pub(super) fn push_rows(&self, eps: f64, aux: usize, extra: &mut ExtraRows) {
        let n = self.q[0].len();
        for m in 0..2 {
            // s_0 = r̂_m, s_1 = q_m/ε, s_2 = (q̇_m/ω_m)/ε: s = rhs − row, rhs 0.
            let head = ExtraRow {
                basis: vec![0.0; n],
                usage: 0.0,
                aux: vec![(aux + m, -1.0)],
                rhs: 0.0,
            };
            let tail = |v: &[f64]| ExtraRow {
                basis: v.iter().map(|a| -a / eps).collect(),
                usage: 0.0,
                aux: Vec::new(),
                rhs: 0.0,
            };
            extra.cones.push(ExtraCone {
                rows: vec![head, tail(&self.q[m]), tail(&self.p[m])],
            });
        }
        let rows = &mut extra.rows;
        for i in 0..2 {
            rows.push(ExtraRow {
                basis: vec![0.0; self.q[0].len()],
                usage: -1.0,
                aux: vec![
                    (aux, self.modes.v[i][0].abs()),
                    (aux + 1, self.modes.v[i][1].abs()),
                ],
                rhs: 0.0,
            });
        }
    }
}
