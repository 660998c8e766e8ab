//! The grid's kernel inputs as structure-of-arrays columns (one vector per Taylor
//! coefficient, padded to whole SIMD lanes), and the same kernel at one point (probes,
//! refinements): the T-independent half of every check.

use crate::jet::Jet;
use crate::kernel::{self, InputLanes, Inputs, JerkLanes, DD_FACTORS, NQ, NQ_BASE};

use super::FlatProfile;

/// Grid points per SIMD step of the kernel.
pub(super) const LANES: usize = 8;

/// Per grid point, the τ-quantities the kernel needs (structure of arrays, padded to a
/// multiple of [`LANES`]).
#[derive(Debug, Clone, Default)]
pub(super) struct Columns {
    /// X″ Taylor coefficients 0…4.
    pub(super) xdd: [Vec<f64>; 5],
    /// Y″ Taylor coefficients 0…4.
    pub(super) ydd: [Vec<f64>; 5],
    /// X′ and X″/2 (Taylor coefficients 1, 2 of X).
    pub(super) x12: [Vec<f64>; 2],
    /// l1 Taylor coefficients 0…2 (Y − l2, Y′, Y″/2).
    pub(super) l1: [Vec<f64>; 3],
    /// The trolley jerk's inputs ([`JerkLanes`]): X″ and Y″ coefficient 5, X and l1
    /// coefficient 3; empty when the grid has no jerk limit.
    pub(super) jerk: [Vec<f64>; 4],
}

impl Columns {
    /// Empty columns with room for `n` points, in `self`'s allocations.
    pub(super) fn cleared(mut self, n: usize) -> Self {
        let Self {
            xdd,
            ydd,
            x12,
            l1,
            jerk,
        } = &mut self;
        for v in xdd.iter_mut().chain(ydd).chain(x12).chain(l1).chain(jerk) {
            v.clear();
            v.reserve(n);
        }
        self
    }

    /// Appends the Y columns of LANES points from lane-major τ-jets of Y (coefficients
    /// 0…6).
    #[inline(always)]
    pub(super) fn push_y_lanes(&mut self, y: &[[f64; LANES]; 7], l2: f64) {
        for k in 0..5 {
            let f = DD_FACTORS[k];
            self.ydd[k].extend(y[k + 2].iter().map(|v| f * v));
        }
        self.l1[0].extend(y[0].iter().map(|v| v - l2));
        self.l1[1].extend_from_slice(&y[1]);
        self.l1[2].extend_from_slice(&y[2]);
    }

    /// Appends the X columns of uniform-table rows `rows` of the unit smoothstep
    /// (coefficients 0…6) scaled by `distance`, rounded exactly as
    /// [`Columns::push_x_point`] on the scaled jet.
    #[inline(always)]
    pub(super) fn push_x_scaled(
        &mut self,
        table: &[Vec<f64>; 7],
        rows: std::ops::Range<usize>,
        distance: f64,
    ) {
        for k in 0..5 {
            let f = DD_FACTORS[k];
            self.xdd[k].extend(
                table[k + 2][rows.clone()]
                    .iter()
                    .map(|s| f * (s * distance)),
            );
        }
        for m in 0..2 {
            self.x12[m].extend(table[m + 1][rows.clone()].iter().map(|s| s * distance));
        }
    }

    /// Appends the jerk columns of one point from the τ-jets of X and Y (coefficients
    /// 0…7).
    #[inline(always)]
    pub(super) fn push_jerk_point(&mut self, x: &Jet<8>, y: &Jet<8>) {
        let f = DD_FACTORS[5];
        self.jerk[0].push(f * x.0[7]);
        self.jerk[1].push(f * y.0[7]);
        self.jerk[2].push(x.0[3]);
        self.jerk[3].push(y.0[3]);
    }

    /// Appends the X columns of one point from the τ-jet of X.
    #[inline(always)]
    pub(super) fn push_x_point(&mut self, x: &Jet<7>) {
        for k in 0..5 {
            let f = DD_FACTORS[k];
            self.xdd[k].push(f * x.0[k + 2]);
        }
        self.x12[0].push(x.0[1]);
        self.x12[1].push(x.0[2]);
    }

    /// The first `NK` quantities at the [`LANES`] points from `base` (a multiple of LANES
    /// within the padded length), in the kernel's order ([`KERNEL_QUANTITIES`](crate::kernel::KERNEL_QUANTITIES)): one
    /// bounds check per column, then the map kernel lane-wise (vector FMAs). `NK` =
    /// [`NQ`] needs the jerk columns.
    #[inline(always)]
    pub(super) fn lane_quantities<const NK: usize>(
        &self,
        base: usize,
        big_g: f64,
        c: f64,
        l2: f64,
    ) -> [[f64; LANES]; NK] {
        #[inline(always)]
        fn lane(v: &[f64], base: usize) -> &[f64; LANES] {
            <&[f64; LANES]>::try_from(&v[base..base + LANES])
                .expect("columns are padded to whole lanes")
        }
        // Spelled out, not `array::map` with a closure: closures are not inlined into the
        // SIMD copies reliably (see `crate::simd`).
        let (x, y) = (&self.xdd, &self.ydd);
        let inputs = InputLanes {
            xdd: [
                lane(&x[0], base),
                lane(&x[1], base),
                lane(&x[2], base),
                lane(&x[3], base),
                lane(&x[4], base),
            ],
            ydd: [
                lane(&y[0], base),
                lane(&y[1], base),
                lane(&y[2], base),
                lane(&y[3], base),
                lane(&y[4], base),
            ],
            x12: [lane(&self.x12[0], base), lane(&self.x12[1], base)],
            l1: [
                lane(&self.l1[0], base),
                lane(&self.l1[1], base),
                lane(&self.l1[2], base),
            ],
            jerk: if NK > NQ_BASE {
                Some(JerkLanes {
                    xdd5: lane(&self.jerk[0], base),
                    ydd5: lane(&self.jerk[1], base),
                    x3: lane(&self.jerk[2], base),
                    l13: lane(&self.jerk[3], base),
                })
            } else {
                None
            },
        };
        kernel::magnitudes::<LANES, NK>(&kernel::maps(inputs, big_g, c, l2))
    }
}

/// The kernel's inputs at one point, from the τ-jets of X and Y.
pub(super) type PointInputs = Inputs<1>;

/// The kernel's quantities at one point in the kernel's order, from its inputs (the jerk
/// 0 when the inputs have none).
#[inline(always)]
pub(super) fn point_quantities(p: &PointInputs, big_g: f64, c: f64, l2: f64) -> [f64; NQ] {
    kernel::magnitudes::<1, NQ>(&kernel::maps(p.lanes(), big_g, c, l2)).map(|[v]| v)
}

/// The kernel's inputs at τ from the τ-jets of X and Y.
#[inline(always)]
fn point_inputs(x: &Jet<7>, y: &Jet<7>, l2: f64) -> PointInputs {
    Inputs::from_coefficients(&x.0, &y.0, l2)
}

/// The kernel's inputs at τ on `profile`'s piece `right`, with the jerk inputs when
/// `jerk` (X and Y to Taylor order 7).
#[inline(always)]
pub(super) fn profile_inputs(
    profile: &FlatProfile,
    tau: f64,
    right: bool,
    l2: f64,
    jerk: bool,
) -> PointInputs {
    if jerk {
        let (x, y) = profile.jets_inline::<8>(tau, right);
        Inputs::from_coefficients_with_jerk(&x.0, &y.0, l2)
    } else {
        let (x, y) = profile.jets_inline::<7>(tau, right);
        point_inputs(&x, &y, l2)
    }
}
