//! The linearized swing of one crane model along a planned rope, forced by the planned
//! trolley: a linear time-varying system whose state is linear in the B-spline
//! coefficients of x2, integrated once per basis function.
//!
//! With the trolley and the rope prescribed (the `prescribed` controller: x(t), l1(t) as
//! planned), rows 3–4 of the equations of motion (1)–(4) linearized in the angles read
//!
//! ```text
//! θ̈2 = (g − l̈1)(θ1 − θ2) (m1 + m2)/(m1 l2)
//! θ̈1 = (−ẍ − 2 l̇1 θ̇1 − g θ1 − ρ θ̈2)/l1,          ρ = m2 l2/(m1 + m2)
//! ```
//!
//! (`model::double`'s closed form with fl = (m1 + m2)(l̈1 − g) to first order). In
//! τ = t/T with G = gT² and ′ = d/dτ the same equations hold with g → G, the time
//! derivatives → τ-derivatives. The planned l1 = Y − l2 (the planning model's sling)
//! is the same rope for every model; the trolley acceleration x″ is the planning model's
//! map (11) of X = xi + (xd − xi) Σ_j ξ_j B_j, linear in ξ, so the model's state at
//! every τ is Σ_j ξ_j s_j(τ) with s_j the response to basis function j alone (from rest).
//! For the planning model itself the response is the flat map's θ1, θ2 (21)–(22) and the
//! state at τ = 1 is zero (the unit tests check both).
//!
//! RK4 with [`STEPS`] uniform steps in τ: at most 0.1 rad of the fastest mode per step
//! on the paper's crane at T ≤ 7 s (relative error ~1e-5 at τ = 1).

use crate::basis::bspline::BSplineBasis;
use crate::hoist::HoistProfile;
use crate::jet::Jet;
use crate::optimal::lp::{quantity_map, signed, MapConstants};
use crate::quantity::Quantity;

/// RK4 steps over τ ∈ [0, 1].
pub(super) const STEPS: usize = 480;

/// The response is kept at every `NODE_EVERY`-th step (the swing rows of the models sit
/// at these nodes: 121 of them).
pub(super) const NODE_EVERY: usize = 4;

/// Nodes kept: τ = k NODE_EVERY / STEPS, k = 0 … NODES − 1.
pub(super) const NODES: usize = STEPS / NODE_EVERY + 1;

/// One crane model: the values robust planning varies.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Model {
    /// Sling length l2, m.
    pub sling_length: f64,
    /// Hook mass m1, kg.
    pub hook_mass: f64,
    /// Payload mass m2, kg.
    pub payload_mass: f64,
}

/// The planned rope and the planned trolley acceleration of every basis function at the
/// half steps τ = k/(2 STEPS), k = 0 … 2 STEPS, for one T.
pub(super) struct Forcing {
    /// l1, l1′, l1″ (τ units) at each half step.
    rope: Vec<[f64; 3]>,
    /// x″ (τ units, m per unit of ξ_j) of basis function j at half step k: `acc[k n + j]`.
    acc: Vec<f64>,
    /// Basis functions.
    n: usize,
    /// G = gT².
    big_g: f64,
}

impl Forcing {
    /// The forcing of the plan with hoist profile `y2` (payload depth Y(τ) of the
    /// planning model `nominal`), travel `span` = xd − xi, at transport time `t`.
    pub(super) fn new(
        basis: &BSplineBasis,
        y2: &HoistProfile,
        nominal: &MapConstants,
        span: f64,
        t: f64,
    ) -> Self {
        let n = basis.len();
        let big_g = nominal.gravity * t * t;
        let half = 2 * STEPS + 1;
        let mut rope = Vec::with_capacity(half);
        let mut acc = vec![0.0; half * n];
        for k in 0..half {
            let tau = k as f64 / (2 * STEPS) as f64;
            let y: Jet<7> = y2.jet_side(tau, true);
            rope.push([y.0[0] - nominal.sling_length, y.0[1], 2.0 * y.0[2]]);
            let m = quantity_map(&y, big_g, nominal.hook_ratio, nominal.sling_length);
            let ma = signed(&m, Quantity::TrolleyAcceleration);
            let bj = basis.jets::<7>(tau);
            for r in 0..bj.len {
                let b = &bj.jets[r].0;
                let mut s = 0.0;
                for kk in 1..=6 {
                    s += ma[kk - 1] * b[kk];
                }
                acc[k * n + bj.first + r] = span * s;
            }
        }
        Self {
            rope,
            acc,
            n,
            big_g,
        }
    }

    /// l1 at τ = 1 (the rope of the residual swing), m.
    pub(super) fn final_rope(&self) -> f64 {
        self.rope[2 * STEPS][0]
    }
}

/// The state (θ1, θ1′, θ2, θ2′; τ units) of one model per basis function at every node.
pub(super) struct Response {
    /// `s[(node · 4 + state) · n + j]`.
    s: Vec<f64>,
    n: usize,
}

impl Response {
    /// State `state` (0: θ1, 1: θ1′, 2: θ2, 3: θ2′) at node `node`, per basis function.
    pub(super) fn at(&self, node: usize, state: usize) -> &[f64] {
        let k = (node * 4 + state) * self.n;
        &self.s[k..k + self.n]
    }

    /// State `state` at τ = 1, per basis function.
    pub(super) fn terminal(&self, state: usize) -> &[f64] {
        self.at(NODES - 1, state)
    }

    /// Σ_j ξ_j of `row`.
    pub(super) fn dot(row: &[f64], xi: &[f64]) -> f64 {
        row.iter().zip(xi).map(|(a, b)| a * b).sum()
    }
}

/// The response of `model` to the forcing, every basis function from rest.
pub(super) fn respond(f: &Forcing, model: &Model) -> Response {
    let n = f.n;
    let m12 = model.hook_mass + model.payload_mass;
    let kk = m12 / (model.hook_mass * model.sling_length);
    let rho = model.payload_mass * model.sling_length / m12;
    let big_g = f.big_g;
    let h = 1.0 / STEPS as f64;
    // y = [θ1, θ1′, θ2, θ2′] per basis function.
    let mut y = vec![[0.0f64; 4]; n];
    let mut out = vec![0.0; NODES * 4 * n];
    let deriv = |s: &[f64; 4], k: usize, j: usize| -> [f64; 4] {
        let [l1, l1p, l1pp] = f.rope[k];
        let a2 = (big_g - l1pp) * kk * (s[0] - s[2]);
        let a1 = (-f.acc[k * n + j] - 2.0 * l1p * s[1] - big_g * s[0] - rho * a2) / l1;
        [s[1], a1, s[3], a2]
    };
    let store = |out: &mut Vec<f64>, y: &[[f64; 4]], node: usize| {
        for st in 0..4 {
            let base = (node * 4 + st) * n;
            for j in 0..n {
                out[base + j] = y[j][st];
            }
        }
    };
    // A basis function's response is exactly 0 before its support begins (from rest,
    // unforced): its integration starts at the step whose first stage sees its forcing.
    let first: Vec<usize> = (0..n)
        .map(|j| {
            (0..=2 * STEPS)
                .find(|&k| f.acc[k * n + j] != 0.0)
                .map_or(STEPS, |k| k.saturating_sub(1) / 2)
        })
        .collect();
    store(&mut out, &y, 0);
    for step in 0..STEPS {
        let k = 2 * step;
        for (j, yj) in y.iter_mut().enumerate() {
            if step < first[j] {
                continue;
            }
            let d1 = deriv(yj, k, j);
            let y2 = add(yj, &d1, 0.5 * h);
            let d2 = deriv(&y2, k + 1, j);
            let y3 = add(yj, &d2, 0.5 * h);
            let d3 = deriv(&y3, k + 1, j);
            let y4 = add(yj, &d3, h);
            let d4 = deriv(&y4, k + 2, j);
            for i in 0..4 {
                yj[i] += h / 6.0 * (d1[i] + 2.0 * d2[i] + 2.0 * d3[i] + d4[i]);
            }
        }
        if (step + 1) % NODE_EVERY == 0 {
            store(&mut out, &y, (step + 1) / NODE_EVERY);
        }
    }
    Response { s: out, n }
}

#[inline(always)]
fn add(y: &[f64; 4], d: &[f64; 4], h: f64) -> [f64; 4] {
    [
        y[0] + h * d[0],
        y[1] + h * d[1],
        y[2] + h * d[2],
        y[3] + h * d[3],
    ]
}
