//! The dense check of a grid at one transport time: every kernel quantity at every grid
//! point, lane-wise ([`Grid::check`], multiversioned), then the refinement of the
//! sampled peaks by exact evaluations.

use crate::kernel::{NQ, NQ_BASE};
use crate::simd::multiversion;

use super::columns::{Columns, LANES};
use super::{Check, Grid, SINGULAR_MARGIN};

/// Chunks of LANES points per block maximum.
const BLOCK_CHUNKS: usize = 64 / LANES;
/// Blocks whose sampled maximum is within this fraction of the global one are refined.
const REFINE_BAND: f64 = 1e-3;

thread_local! {
    /// Per-thread scratch for the sampled quantities of one check (reused, no allocation
    /// per check after the first).
    static SCRATCH: std::cell::RefCell<Scratch> = const { std::cell::RefCell::new(Scratch { values: Vec::new(), chunk_max: Vec::new() }) };
}

/// Reusable buffers of one check: every sampled value, and the maximum of each block.
struct Scratch {
    values: Vec<f64>,
    chunk_max: Vec<f64>,
}

/// Pass 1 of [`Grid::check`]: the first `NK` kernel quantities at every grid point into
/// `scratch.values`, and the maximum of each block of BLOCK_CHUNKS·LANES points into
/// `scratch.chunk_max`. Inlined into the check's SIMD copies ([`crate::simd`]):
/// elementwise IEEE operations and maxima, so every path gives the same bits.
#[inline(always)]
fn sampled_pass<const NK: usize>(
    cols: &Columns,
    big_g: f64,
    c: f64,
    l2: f64,
    padded: usize,
    scratch: &mut Scratch,
) {
    let nchunks = padded / LANES;
    let nblocks = nchunks.div_ceil(BLOCK_CHUNKS);
    for b in 0..nblocks {
        let mut acc = [[0.0f64; LANES]; NK];
        for ch in b * BLOCK_CHUNKS..((b + 1) * BLOCK_CHUNKS).min(nchunks) {
            let base = ch * LANES;
            let q = cols.lane_quantities::<NK>(base, big_g, c, l2);
            for k in 0..NK {
                scratch.values[k * padded + base..k * padded + base + LANES].copy_from_slice(&q[k]);
                for l in 0..LANES {
                    acc[k][l] = if q[k][l] > acc[k][l] {
                        q[k][l]
                    } else {
                        acc[k][l]
                    };
                }
            }
        }
        for k in 0..NK {
            scratch.chunk_max[k * nblocks + b] =
                acc[k]
                    .iter()
                    .fold(0.0f64, |a, &x| if x > a { x } else { a });
        }
    }
}

impl Grid {
    /// One dense feasibility check at transport time `t` (> 0).
    pub fn check(&self, t: f64) -> Check {
        crate::cancel::count_check();
        // The thread's scratch is borrowed here, outside the SIMD copies: the closure of
        // `LocalKey::with` would not be inlined into them. Without a jerk limit the check
        // is compiled for the first NQ_BASE quantities only.
        SCRATCH.with(|cell| {
            if self.checks_jerk() {
                grid_check::<NQ>(self, t, &mut cell.borrow_mut())
            } else {
                grid_check::<NQ_BASE>(self, t, &mut cell.borrow_mut())
            }
        })
    }

    /// The body of [`Grid::check`] for the first `NK` kernel quantities, inlined into its
    /// SIMD copies.
    #[inline(always)]
    fn check_inline<const NK: usize>(&self, t: f64, scratch: &mut Scratch) -> Check {
        let big_g = self.g * t * t;
        let peak_fraction = self.hoist_peak_taus();
        if self.max_ydd.0 >= big_g * (1.0 - SINGULAR_MARGIN) {
            return Check {
                transport_time: t,
                usage: self.usage_from(&[f64::INFINITY; NQ], t),
                peak_fraction,
                singular_at: Some(self.max_ydd.1),
                refinements: 0,
            };
        }
        let padded = self.taus.len();
        let n = self.n;
        let cols = &self.cols;
        {
            // Blocks of BLOCK_CHUNKS·LANES points share one maximum per quantity.
            let nchunks = padded / LANES;
            let nblocks = nchunks.div_ceil(BLOCK_CHUNKS);
            scratch.values.resize(NK * padded, 0.0);
            scratch.chunk_max.resize(NK * nblocks, 0.0);
            // Pass 1: every quantity at every grid point (vectorized over lanes), and the
            // maximum of each block (vertical lane maxima, one horizontal reduction).
            sampled_pass::<NK>(cols, big_g, self.c, self.l2, padded, scratch);
            // Pass 2: sampled maxima (padding repeats the last point, so it changes nothing).
            let mut peaks = [0.0f64; NQ];
            let mut peak_tau = [0.0f64; NQ];
            for k in 0..NK {
                peaks[k] = scratch.chunk_max[k * nblocks..(k + 1) * nblocks]
                    .iter()
                    .fold(0.0f64, |a, &x| if x > a { x } else { a });
            }
            // Pass 3: refine every sampled local maximum within REFINE_BAND of the peak at
            // the vertex of the parabola through it and its neighbours.
            let mut refinements = 0;
            let sampled = peaks;
            for k in 0..NK {
                let v = &scratch.values[k * padded..k * padded + n];
                let thr = sampled[k] * (1.0 - REFINE_BAND);
                for b in 0..nblocks {
                    if scratch.chunk_max[k * nblocks + b] < thr {
                        continue;
                    }
                    for j in b * BLOCK_CHUNKS * LANES..((b + 1) * BLOCK_CHUNKS * LANES).min(n) {
                        if v[j] < thr {
                            continue;
                        }
                        if v[j] == sampled[k] && peak_tau[k] == 0.0 {
                            peak_tau[k] = self.taus[j];
                        }
                        if j == 0 || j + 1 >= n || v[j] < v[j - 1] || v[j] < v[j + 1] {
                            continue;
                        }
                        let (fa, fb, fc) = (v[j - 1], v[j], v[j + 1]);
                        let den = fa - 2.0 * fb + fc;
                        if den >= 0.0 {
                            continue;
                        }
                        let off = (0.5 * (fa - fc) / den).clamp(-1.0, 1.0);
                        let tau = if off < 0.0 {
                            self.taus[j] + off * (self.taus[j] - self.taus[j - 1])
                        } else {
                            self.taus[j] + off * (self.taus[j + 1] - self.taus[j])
                        };
                        let val = self.exact_quantities::<NK>(tau, self.right_side[j], big_g)[k];
                        refinements += 1;
                        if val > peaks[k] {
                            peaks[k] = val;
                            peak_tau[k] = tau;
                        }
                    }
                }
            }
            self.finish_check(t, peaks, peak_tau, peak_fraction, refinements)
        }
    }
}

multiversion! {
    fn grid_check<const NK: usize>(grid: &Grid, t: f64, scratch: &mut Scratch) -> Check {
        grid.check_inline::<NK>(t, scratch)
    }
}
