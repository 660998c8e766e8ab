//! Building a [`Grid`]: the uniform points merged with both sides of every hoist
//! breakpoint (and extra points of short hoist moves), the kernel's columns at them, the
//! cached smoothstep table of the uniform points, and the per-thread buffers a dropped
//! grid leaves for the next one.

use std::sync::{Arc, Mutex, OnceLock};

use crate::basis::Smoothstep;
use crate::quantity::PerQuantity;
use crate::simd::multiversion;

use super::columns::{Columns, LANES};
use super::{FlatProfile, Grid, GridSpec, X2Profile};

/// Hoist moves shorter than this many uniform grid intervals get this many points of their own.
pub(super) const MIN_MOVE_POINTS: usize = 64;

/// The allocations of a dropped [`Grid`], kept (one set per thread) for the next
/// [`Grid::new`]. A grid holds about half a megabyte; freeing it lets the allocator hand
/// the pages back to the OS (glibc trims the top of the heap), and a new grid in fresh
/// pages takes page faults on first touch: a third of a `plan`'s time in a loop of plans.
#[derive(Default)]
struct GridBuffers {
    taus: Vec<f64>,
    right_side: Vec<bool>,
    cols: Columns,
}

thread_local! {
    static GRID_BUFFERS: std::cell::RefCell<Option<GridBuffers>> =
        const { std::cell::RefCell::new(None) };
}

impl GridBuffers {
    /// The thread's kept buffers, or new ones.
    fn take() -> Self {
        GRID_BUFFERS
            .try_with(|b| b.try_borrow_mut().ok().and_then(|mut b| b.take()))
            .ok()
            .flatten()
            .unwrap_or_default()
    }
}

impl Drop for Grid {
    fn drop(&mut self) {
        let kept = GridBuffers {
            taus: std::mem::take(&mut self.taus),
            right_side: std::mem::take(&mut self.right_side),
            cols: std::mem::take(&mut self.cols),
        };
        // During thread teardown the slot may be gone: then the buffers are just freed.
        let _ = GRID_BUFFERS.try_with(|b| {
            if let Ok(mut b) = b.try_borrow_mut() {
                *b = Some(kept);
            }
        });
    }
}

multiversion! {
    /// Taylor coefficients 0…6 of the smoothstep of order 2k+1 on the uniform grid of n
    /// points, column-major (`[k][i]`).
    fn uniform_table(n: usize, k: usize) -> [Vec<f64>; 7] {
        let s = Smoothstep::new(k);
        let mut cols: [Vec<f64>; 7] = Default::default();
        for i in 0..n {
            let j = s.jet_inline::<7>(i as f64 / (n - 1) as f64);
            for (c, v) in cols.iter_mut().zip(j.0) {
                c.push(v);
            }
        }
        cols
    }
}

/// [`uniform_table`], cached: it is scenario-independent, so computed once per (n, k)
/// (at most 17 tables, none above 200,001 points).
fn uniform_cache(n: usize, k: usize) -> Arc<[Vec<f64>; 7]> {
    /// Grids above this size are computed, not cached (a 1e7-point table is 560 MB).
    const MAX_CACHED_POINTS: usize = 200_001;
    /// Tables kept (the oldest is dropped first): a sweep uses one (grid size, order)
    /// pair, a study of grid sizes a handful; 17 tables of the largest cached size are
    /// 190 MB.
    const MAX_CACHED_TABLES: usize = 17;
    if n > MAX_CACHED_POINTS {
        return Arc::new(uniform_table(n, k));
    }
    type Cache = Mutex<Vec<((usize, usize), Arc<[Vec<f64>; 7]>)>>;
    static CACHE: OnceLock<Cache> = OnceLock::new();
    let cache = CACHE.get_or_init(|| Mutex::new(Vec::new()));
    if let Ok(c) = cache.lock() {
        if let Some((_, v)) = c.iter().find(|(key, _)| *key == (n, k)) {
            return v.clone();
        }
    }
    let v = Arc::new(uniform_table(n, k));
    if let Ok(mut c) = cache.lock() {
        if c.len() >= MAX_CACHED_TABLES {
            c.remove(0);
        }
        c.push(((n, k), v.clone()));
    }
    v
}

impl Grid {
    /// Precomputes the grid of `spec.grid_points` uniform points in τ ∈ [0, 1] plus both
    /// sides of every hoist breakpoint.
    pub fn new(profile: FlatProfile, spec: &GridSpec) -> Self {
        grid_new(profile, spec)
    }

    /// The body of [`Grid::new`], inlined into its SIMD copies.
    #[inline(always)]
    fn new_inline(profile: FlatProfile, spec: &GridSpec) -> Self {
        let npts = spec.points();
        let l2 = spec.consts.sling_length;
        let breaks = profile.y2.breakpoints();
        // A hoist move spanning few uniform intervals (a short move on a coarse grid)
        // gets MIN_MOVE_POINTS interior points of its own, so its peaks are sampled.
        let mut extra: Vec<f64> = Vec::new();
        for (a, b) in profile.y2.move_spans() {
            if ((b - a) * (npts - 1) as f64) < MIN_MOVE_POINTS as f64 {
                extra.extend(
                    (1..=MIN_MOVE_POINTS)
                        .map(|i| a + (b - a) * i as f64 / (MIN_MOVE_POINTS + 1) as f64),
                );
            }
        }
        extra.sort_by(f64::total_cmp);
        let capacity = (npts + 2 * breaks.len() + extra.len()).div_ceil(LANES) * LANES;
        // Uniform points with both sides of every breakpoint (and the extra move points)
        // merged in, in τ order; a breakpoint on a uniform point contributes only its
        // left side. `runs` lists the stretches of consecutive uniform points:
        // (first grid index, first uniform index, length).
        let kept = GridBuffers::take();
        let (mut taus, mut right_side) = (kept.taus, kept.right_side);
        taus.clear();
        taus.reserve(capacity);
        right_side.clear();
        right_side.reserve(capacity);
        let mut runs: Vec<(usize, usize, usize)> =
            Vec::with_capacity(breaks.len() + extra.len() + 1);
        let (mut bi, mut ei) = (0, 0);
        let next_event = |bi: usize, ei: usize| -> f64 {
            breaks
                .get(bi)
                .copied()
                .unwrap_or(f64::INFINITY)
                .min(extra.get(ei).copied().unwrap_or(f64::INFINITY))
        };
        let mut event = next_event(bi, ei);
        let last = (npts - 1) as f64;
        // Extends `runs` by `len` uniform points from uniform index j at grid index i.
        let add_run =
            |runs: &mut Vec<(usize, usize, usize)>, i: usize, j: usize, len: usize| match runs
                .last_mut()
            {
                Some((i0, j0, l)) if *i0 + *l == i && *j0 + *l == j => *l += len,
                _ => runs.push((i, j, len)),
            };
        let mut j = 0;
        while j < npts {
            // The uniform points before the next event (τ_j < event), as one stretch.
            let mut stop = if event.is_finite() {
                ((event * last).ceil().max(0.0) as usize).clamp(j, npts)
            } else {
                npts
            };
            while stop > j && event <= (stop - 1) as f64 / last {
                stop -= 1;
            }
            while stop < npts && (stop as f64 / last) < event {
                stop += 1;
            }
            if stop > j {
                add_run(&mut runs, taus.len(), j, stop - j);
                taus.extend((j..stop).map(|i| i as f64 / last));
                right_side.resize(taus.len(), true);
                j = stop;
                if j == npts {
                    break;
                }
            }
            // Point j, with the events at or before it merged in first.
            let tau = j as f64 / last;
            loop {
                let nb = breaks.get(bi).copied().filter(|&b| b <= tau);
                let ne = extra.get(ei).copied().filter(|&e| e < tau);
                match (nb, ne) {
                    (Some(b), e) if e.is_none_or(|e| b <= e) => {
                        taus.push(b);
                        right_side.push(false);
                        if b < tau {
                            taus.push(b);
                            right_side.push(true);
                        }
                        bi += 1;
                    }
                    (_, Some(e)) => {
                        taus.push(e);
                        right_side.push(true);
                        ei += 1;
                    }
                    _ => break,
                }
            }
            event = next_event(bi, ei);
            add_run(&mut runs, taus.len(), j, 1);
            taus.push(tau);
            right_side.push(true);
            j += 1;
        }
        let total = taus.len();
        let padded = total.div_ceil(LANES) * LANES;
        taus.resize(padded, 1.0);
        right_side.resize(padded, true);
        let mut cols = kept.cols.cleared(padded);
        // y2: lane-wise jets of the hoist profile.
        for base in (0..padded).step_by(LANES) {
            let t: &[f64; LANES] = taus[base..base + LANES].try_into().expect("padded");
            let side: &[bool; LANES] = right_side[base..base + LANES].try_into().expect("padded");
            let y = profile.y2.jets_lanes_inline::<LANES>(t, side);
            cols.push_y_lanes(&y, l2);
        }
        // x2, in grid order: the uniform runs from the cached uniform table when x2 is the
        // smoothstep (it does not depend on the scenario), every other point from its jet.
        let cached = match &profile.x2 {
            X2Profile::Polynomial {
                basis, distance, ..
            } => Some((uniform_cache(npts, basis.k()), *distance)),
            _ => None,
        };
        let mut i = 0;
        if let Some((cache, distance)) = &cached {
            for &(i0, j0, len) in &runs {
                for &tau in &taus[i..i0] {
                    cols.push_x_point(&profile.x2.jet_inline::<7>(tau));
                }
                cols.push_x_scaled(cache, j0..j0 + len, *distance);
                i = i0 + len;
            }
        }
        for &tau in &taus[i..] {
            cols.push_x_point(&profile.x2.jet_inline::<7>(tau));
        }
        // The trolley jerk's columns (one Taylor order more), only for a jerk limit.
        let jerk = spec.limits.limits_jerk();
        if jerk {
            for (&tau, &right) in taus.iter().zip(&right_side) {
                let (x, y) = profile.jets_inline::<8>(tau, right);
                cols.push_jerk_point(&x, &y);
            }
        }
        let mut grid = Self {
            profile,
            taus,
            right_side,
            n: total,
            npts,
            cols,
            c: spec.consts.hook_ratio,
            l2,
            g: spec.consts.gravity,
            limits: spec.limits,
            max_ydd: (f64::NEG_INFINITY, 0.0),
            hoist_peaks: PerQuantity::default(),
            jerk,
        };
        grid.hoist_extrema();
        grid
    }
}

multiversion! {
    fn grid_new(profile: FlatProfile, spec: &GridSpec) -> Grid {
        Grid::new_inline(profile, spec)
    }
}
