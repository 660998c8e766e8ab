//! Constraints (30)–(32) (plus optional hoist limits), checked densely over [0, T].
//!
//! |ẋ| ≤ vmax, |ẍ| ≤ amax (30);  |θ1| ≤ θ1max, |θ̇1| ≤ ω1max (31);  |θ2| ≤ θ2max, |θ̇2| ≤ ω2max (32)
//!
//! **Why the grid is precomputed once per scenario.** In normalized time τ = t/T the flat
//! outputs X(τ) = x2(Tτ) and Y(τ) = y2(Tτ) do not depend on T (their shapes are fixed and
//! ts/T is constant). Writing d/dt = T⁻¹ d/dτ, the maps (21)–(22) become
//!
//! θ2 = X″ / (Y″ − gT²),  θ1 = θ2 − c θ2″/(Y″ − gT²),  x = X − (Y − l2) θ1 − l2 θ2,  c = m1 l2/(m1+m2),
//!
//! with ′ = d/dτ: the same jet formulas as [`crate::flatness`] with g replaced by G = gT².
//! Then θ̇ = θ′/T, ẋ = x′/T, ẍ = x″/T². So the τ-jets of X and Y on the grid are computed
//! once ([`Grid::new`]) and each feasibility check only runs the short jet recurrences
//! below for one value of G, eight grid points at a time (the loops vectorize).
//!
//! **Peaks between samples.** Each check keeps every sampled value; every sampled local
//! maximum within 0.1 % of the sampled peak is refined: the quantity is evaluated exactly (fresh basis jets) at the vertex of
//! the parabola through the sample and its two neighbours, and the larger value counts.
//! Piece boundaries of the hoist profile are grid points evaluated from both sides.

use std::sync::{Arc, Mutex, OnceLock};

use crate::basis::Smoothstep;
use crate::hoist::HoistProfile;
use crate::jet::Jet;
pub use crate::kernel::MapConstants;
use crate::kernel::{
    self, InputLanes, Inputs, JerkLanes, DD_FACTORS, KERNEL_QUANTITIES, NQ, NQ_BASE,
};
use crate::numeric::{golden_section_max, Interior};
use crate::quantity::{Bound, PerQuantity, Quantity};
pub use crate::quantity::{ConstraintKind, Usage};
use crate::scenario::Scenario;
use crate::simd::multiversion;

/// Limits in the units the kernel compares with (radians for angles), one per
/// [`Quantity`]; `None` where the scenario sets no limit.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct LimitSet {
    /// The limit of each quantity in kernel units.
    pub values: PerQuantity<Option<f64>>,
}

impl LimitSet {
    /// From a scenario's `limits` section, through the constraint table's unit rule.
    pub fn from_scenario(s: &Scenario) -> Self {
        Self {
            values: PerQuantity::from_fn(|q| s.limits.get(q).map(|v| q.spec().to_kernel_units(v))),
        }
    }

    /// The limit of `q` in kernel units, `None` when it is not set.
    pub fn get(&self, q: Quantity) -> Option<f64> {
        self.values[q]
    }

    /// The limit of a quantity every scenario limits ([`Quantity::PAPER`]); validation
    /// guarantees it is set.
    pub fn required(&self, q: Quantity) -> f64 {
        self.values[q].expect("the paper's six limits are required fields")
    }

    /// The usage at transport time `t` of τ-unit peaks (maxima; the minimum of a
    /// [`Bound::Minimum`] quantity): a τ-peak divided by Tᵏ
    /// ([`QuantitySpec::time_scale`](crate::quantity::QuantitySpec::time_scale)) is the
    /// peak at T; `None` where no limit is set.
    pub fn usage(&self, peaks: &PerQuantity<f64>, t: f64) -> Usage {
        let mut u = Usage::default();
        for q in Quantity::ALL {
            let spec = q.spec();
            let usage = self.get(q).map(|lim| {
                let peak = peaks[q] / spec.time_scale(t);
                match spec.bound {
                    Bound::Magnitude => peak / lim,
                    Bound::Minimum if peak > 0.0 => lim / peak,
                    Bound::Minimum => f64::INFINITY,
                }
            });
            u.set(q, usage);
        }
        u
    }

    /// Whether the trolley jerk is limited: then the kernel runs one Taylor order more
    /// (the grid keeps the columns of that order, the check evaluates [`NQ`] quantities
    /// instead of [`NQ_BASE`]).
    pub fn limits_jerk(&self) -> bool {
        self.values[Quantity::TrolleyJerk].is_some()
    }
}

/// What a [`Grid`] needs besides the flat profile: the grid size, the constants of the
/// maps and the limits.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct GridSpec {
    /// Uniform points in τ ∈ [0, 1] (`search.grid_points`; fewer than 3 count as 3).
    pub grid_points: usize,
    /// c, l2, g of the maps (21), (22), (11).
    pub consts: MapConstants,
    /// The limits in kernel units.
    pub limits: LimitSet,
}

impl GridSpec {
    /// The grid size, crane constants and limits of a scenario.
    pub fn from_scenario(s: &Scenario) -> Self {
        let c = &s.crane;
        Self {
            grid_points: s.search.grid_points,
            consts: MapConstants::new(c.hook_mass, c.payload_mass, c.sling_length, c.gravity),
            limits: LimitSet::from_scenario(s),
        }
    }

    /// The grid size used: at least 3 points.
    fn points(&self) -> usize {
        self.grid_points.max(3)
    }
}

/// The x2 profile in normalized time (the basis of the flat output x2).
#[derive(Debug, Clone, PartialEq)]
pub enum X2Profile {
    /// x2 = start + (target − start) s(τ) with the order-15 smoothstep (eq 41–43).
    Polynomial {
        /// xi, m.
        start: f64,
        /// xd − xi, m.
        distance: f64,
        /// The smoothstep (order 15 for the paper).
        basis: Smoothstep,
    },
    /// x2 = start + a clamped B-spline in τ (the optimal planner's free-form profile).
    /// The curve is x2 − xi, so that a short travel far from the origin keeps its digits.
    Spline {
        /// xi, m.
        start: f64,
        /// x2 − xi.
        curve: crate::basis::bspline::BSplineCurve,
    },
}

impl X2Profile {
    /// Jet of X(τ) (τ-derivatives).
    #[inline]
    pub fn jet<const N: usize>(&self, tau: f64) -> Jet<N> {
        match self {
            X2Profile::Polynomial {
                start,
                distance,
                basis,
            } => basis.jet::<N>(tau).scale(*distance).add_constant(*start),
            X2Profile::Spline { start, curve } => curve.jet::<N>(tau).add_constant(*start),
        }
    }

    /// [`X2Profile::jet`] inlined into the caller's SIMD path.
    #[inline(always)]
    pub(crate) fn jet_inline<const N: usize>(&self, tau: f64) -> Jet<N> {
        match self {
            X2Profile::Polynomial {
                start,
                distance,
                basis,
            } => basis
                .jet_inline::<N>(tau)
                .scale(*distance)
                .add_constant(*start),
            X2Profile::Spline { start, curve } => curve.jet::<N>(tau).add_constant(*start),
        }
    }

    /// τ at which X(τ) = x (first crossing).
    pub fn crossing(&self, x: f64) -> f64 {
        match self {
            X2Profile::Polynomial {
                start,
                distance,
                basis,
            } => basis.inverse((x - start) / distance),
            X2Profile::Spline { start, curve } => curve.crossing(x - start),
        }
    }
}

/// Flat outputs of one plan in normalized time: x2 profile and hoist profile.
#[derive(Debug, Clone, PartialEq)]
pub struct FlatProfile {
    /// X(τ).
    pub x2: X2Profile,
    /// Y(τ).
    pub y2: HoistProfile,
}

impl FlatProfile {
    /// τ-jets of X and Y at τ (`right` picks the piece at a hoist breakpoint).
    #[inline]
    pub fn jets<const N: usize>(&self, tau: f64, right: bool) -> (Jet<N>, Jet<N>) {
        (self.x2.jet::<N>(tau), self.y2.jet_side::<N>(tau, right))
    }

    /// [`FlatProfile::jets`] inlined into the caller's SIMD path.
    #[inline(always)]
    pub(crate) fn jets_inline<const N: usize>(&self, tau: f64, right: bool) -> (Jet<N>, Jet<N>) {
        (
            self.x2.jet_inline::<N>(tau),
            self.y2.jet_side_inline::<N>(tau, right),
        )
    }
}

const LANES: usize = 8;
/// Chunks of LANES points per block maximum.
const BLOCK_CHUNKS: usize = 64 / LANES;
/// Blocks whose sampled maximum is within this fraction of the global one are refined.
const REFINE_BAND: f64 = 1e-3;
/// The hoist quantities, which depend on y2 alone: their extrema are located once per
/// grid ([`Grid::new`]), in this order after max Y″ (the singularity).
const HOIST_QUANTITIES: [Quantity; 4] = [
    Quantity::HoistVelocity,
    Quantity::HoistAcceleration,
    Quantity::MinRopeLength,
    Quantity::HoistJerk,
];
/// Relative margin by which a T counts as singular before the maps' denominator
/// Y″ − gT² reaches 0 (G = gT² within this fraction of max Y″; T within it of
/// [`Grid::singular_time`] for the reference check). Closer to the singularity the
/// denominator keeps fewer than 7 of its 16 digits, and the swing |θ2| = |X″|/|Y″ − G| is
/// above 1e9 |X″|/G there, beyond any swing limit, so no feasible T is lost.
pub(crate) const SINGULAR_MARGIN: f64 = 1e-9;
/// Golden-section steps refining each hoist extremum over the two grid intervals around
/// its sampled location: the bracket shrinks by 0.618⁶⁰ ≈ 3e-13, to about one ulp of τ
/// on the default 4001-point grid, so the extremum's location is as exact as τ can be.
const HOIST_REFINE_STEPS: usize = 60;
/// Golden-section steps of the reference check around each sampled local maximum: the
/// bracket shrinks by 0.618⁴⁰ ≈ 4e-9, so the value found is below the peak by about
/// ½|q″|·(4e-9·2h)², far below rounding for every grid of at least 101 points.
const REFERENCE_REFINE_STEPS: usize = 40;
/// Hoist moves shorter than this many uniform grid intervals get this many points of their own.
const MIN_MOVE_POINTS: usize = 64;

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

/// Per grid point, the τ-quantities the kernel needs (structure of arrays, padded to a
/// multiple of [`LANES`]).
#[derive(Debug, Clone, Default)]
struct Columns {
    /// X″ Taylor coefficients 0…4.
    xdd: [Vec<f64>; 5],
    /// Y″ Taylor coefficients 0…4.
    ydd: [Vec<f64>; 5],
    /// X′ and X″/2 (Taylor coefficients 1, 2 of X).
    x12: [Vec<f64>; 2],
    /// l1 Taylor coefficients 0…2 (Y − l2, Y′, Y″/2).
    l1: [Vec<f64>; 3],
    /// The trolley jerk's inputs ([`JerkLanes`]): X″ and Y″ coefficient 5, X and l1
    /// coefficient 3; empty when the grid has no jerk limit.
    jerk: [Vec<f64>; 4],
}

impl Columns {
    /// Empty columns with room for `n` points, in `self`'s allocations.
    fn cleared(mut self, n: usize) -> Self {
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
    fn push_y_lanes(&mut self, y: &[[f64; LANES]; 7], l2: f64) {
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
    fn push_x_scaled(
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
    fn push_jerk_point(&mut self, x: &Jet<8>, y: &Jet<8>) {
        let f = DD_FACTORS[5];
        self.jerk[0].push(f * x.0[7]);
        self.jerk[1].push(f * y.0[7]);
        self.jerk[2].push(x.0[3]);
        self.jerk[3].push(y.0[3]);
    }

    /// Appends the X columns of one point from the τ-jet of X.
    #[inline(always)]
    fn push_x_point(&mut self, x: &Jet<7>) {
        for k in 0..5 {
            let f = DD_FACTORS[k];
            self.xdd[k].push(f * x.0[k + 2]);
        }
        self.x12[0].push(x.0[1]);
        self.x12[1].push(x.0[2]);
    }

    /// The first `NK` quantities at the [`LANES`] points from `base` (a multiple of LANES
    /// within the padded length), in the kernel's order ([`KERNEL_QUANTITIES`]): one
    /// bounds check per column, then the map kernel lane-wise (vector FMAs). `NK` =
    /// [`NQ`] needs the jerk columns.
    #[inline(always)]
    fn lane_quantities<const NK: usize>(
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
type PointInputs = Inputs<1>;

/// The kernel's quantities at one point in the kernel's order, from its inputs (the jerk
/// 0 when the inputs have none).
#[inline(always)]
fn point_quantities(p: &PointInputs, big_g: f64, c: f64, l2: f64) -> [f64; NQ] {
    kernel::magnitudes::<1, NQ>(&kernel::maps(p.lanes(), big_g, c, l2)).map(|[v]| v)
}

/// The magnitude of one of the kernel's quantities in a crane state of the jet oracle
/// ([`crate::flatness::crane_state`]), in SI units, read by name (so that the reference
/// check does not depend on [`KERNEL_QUANTITIES`]'s order, and the tests comparing it
/// with the kernel check that order).
#[inline(always)]
fn state_magnitude(q: Quantity, s: &crate::flatness::CraneState) -> f64 {
    match q {
        Quantity::TrolleyVelocity => s.x[1].abs(),
        Quantity::TrolleyAcceleration => s.x[2].abs(),
        Quantity::HookSwing => s.theta1[0].abs(),
        Quantity::HookSwingRate => s.theta1[1].abs(),
        Quantity::PayloadSwing => s.theta2[0].abs(),
        Quantity::PayloadSwingRate => s.theta2[1].abs(),
        // The hoist quantities are not the kernel's (they depend on y2 alone).
        Quantity::HoistVelocity => s.l1[1].abs(),
        Quantity::HoistAcceleration => s.l1[2].abs(),
        Quantity::MinRopeLength => s.l1[0],
        Quantity::TrolleyJerk => s.x[3].abs(),
        Quantity::HoistJerk => s.l1[3].abs(),
    }
}

/// [`state_magnitude`] of the kernel's quantities, in the kernel's order.
#[inline(always)]
fn state_magnitudes(s: &crate::flatness::CraneState) -> [f64; NQ] {
    let mut v = [0.0; NQ];
    for (v, q) in v.iter_mut().zip(KERNEL_QUANTITIES) {
        *v = state_magnitude(q, s);
    }
    v
}

/// The kernel's inputs at τ from the τ-jets of X and Y.
#[inline(always)]
fn point_inputs(x: &Jet<7>, y: &Jet<7>, l2: f64) -> PointInputs {
    Inputs::from_coefficients(&x.0, &y.0, l2)
}

/// The kernel's inputs at τ on `profile`'s piece `right`, with the jerk inputs when
/// `jerk` (X and Y to Taylor order 7).
#[inline(always)]
fn profile_inputs(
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

/// Points at which [`Grid::probe_set`] evaluates the constraint quantities exactly, with
/// their T-independent kernel inputs (built by [`Grid::add_probe`]).
#[derive(Debug, Clone, Default)]
pub struct ProbeSet {
    taus: Vec<f64>,
    inputs: Vec<PointInputs>,
}

impl ProbeSet {
    /// An empty set.
    pub fn new() -> Self {
        Self::default()
    }

    /// The probe points, τ.
    pub fn taus(&self) -> &[f64] {
        &self.taus
    }

    /// Number of probe points.
    pub fn len(&self) -> usize {
        self.taus.len()
    }

    /// No probe points.
    pub fn is_empty(&self) -> bool {
        self.taus.is_empty()
    }
}

/// Result of one dense check at one T.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Check {
    /// Transport time checked, s.
    pub transport_time: f64,
    /// Peak usage of each limit.
    pub usage: Usage,
    /// τ of each peak.
    pub peak_fraction: PerQuantity<f64>,
    /// `Some(τ)` where ÿ2 ≥ g (the maps are singular there): then `usage` is meaningless.
    pub singular_at: Option<f64>,
    /// Number of exact refinement evaluations done.
    pub refinements: usize,
}

impl Check {
    /// Feasible: no singularity and every usage ≤ 1.
    pub fn feasible(&self) -> bool {
        self.singular_at.is_none() && self.usage.max() <= 1.0
    }

    /// Peak usage − 1 (positive when infeasible; +∞ when singular): the function the
    /// bracketing search finds the root of.
    pub fn excess(&self) -> f64 {
        if self.singular_at.is_some() {
            f64::INFINITY
        } else {
            self.usage.max() - 1.0
        }
    }
}

/// The dense constraint grid of one flat profile: everything that does not depend on T.
#[derive(Debug, Clone)]
pub struct Grid {
    profile: FlatProfile,
    taus: Vec<f64>,
    /// For points at hoist breakpoints: which side's piece was used.
    right_side: Vec<bool>,
    n: usize,
    /// `search.grid_points` it was built with (at least 3).
    npts: usize,
    cols: Columns,
    /// c = m1 l2 / (m1 + m2), l2, g.
    c: f64,
    l2: f64,
    g: f64,
    limits: LimitSet,
    /// max over τ of Y″ (for the singularity T² ≤ max Y″ / g) and where.
    max_ydd: (f64, f64),
    /// The hoist quantities' τ-peaks ([`HOIST_QUANTITIES`]: max |Y′|, max |Y″|,
    /// min (Y − l2), max |Y‴|) with their τ; (0, 0) for the kernel's quantities.
    hoist_peaks: PerQuantity<(f64, f64)>,
    /// Whether the columns hold the jerk's inputs (built for a trolley jerk limit).
    jerk: bool,
}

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

    /// Whether this grid's columns are the ones [`Grid::new`] would build for `profile`
    /// and `spec`: they depend only on the flat profile, the grid size, the sling
    /// length (the hook ratio, gravity and limits enter as scalars at check time) and
    /// whether the trolley jerk is limited (its columns).
    pub fn columns_match(&self, profile: &FlatProfile, spec: &GridSpec) -> bool {
        self.npts == spec.points()
            && self.l2.to_bits() == spec.consts.sling_length.to_bits()
            && self.jerk == spec.limits.limits_jerk()
            && self.profile == *profile
    }

    /// Takes the scalars of `spec` (hook ratio, gravity, limits), keeping the columns:
    /// the grid [`Grid::new`] would build, when [`Grid::columns_match`] holds.
    pub fn retarget(&mut self, spec: &GridSpec) {
        self.c = spec.consts.hook_ratio;
        self.g = spec.consts.gravity;
        self.limits = spec.limits;
    }

    /// The flat profile the grid was built from.
    pub fn profile(&self) -> &FlatProfile {
        &self.profile
    }

    /// The limits the grid checks, in kernel units.
    pub fn limits(&self) -> &LimitSet {
        &self.limits
    }

    /// Number of grid points (uniform points plus breakpoint sides).
    pub fn len(&self) -> usize {
        self.n
    }

    /// Always false (a grid has at least 3 points).
    pub fn is_empty(&self) -> bool {
        self.n == 0
    }

    /// T-independent hoist extrema with refinement: max Y″ (singularity), max |Y′|,
    /// max |Y″|, min (Y − l2), max |Y‴|.
    #[inline(always)]
    fn hoist_extrema(&mut self) {
        let n = self.n;
        // Quantity q at τ from a fresh jet (a function, not a closure: closures are not
        // inlined into the SIMD copies reliably, see `crate::simd`).
        #[inline(always)]
        fn quantity(y2: &HoistProfile, l2: f64, tau: f64, right: bool, q: usize) -> f64 {
            if q == 4 {
                // Y‴ = 6 Y₃ (the column Y″₁ = DD_FACTORS[1]·Y₃).
                let j = y2.jet_side_inline::<4>(tau, right);
                return (DD_FACTORS[1] * j.0[3]).abs();
            }
            let j = y2.jet_side_inline::<3>(tau, right);
            match q {
                0 => 2.0 * j.0[2],
                1 => j.0[1].abs(),
                2 => 2.0 * j.0[2].abs(),
                _ => -(j.0[0] - l2),
            }
        }
        // Sampled peaks: the maximum of each quantity (a branch-free max reduction), then
        // its first grid index.
        let ydd0 = &self.cols.ydd[0][..n];
        let yddd = &self.cols.ydd[1][..n];
        let yd = &self.cols.l1[1][..n];
        let depth = &self.cols.l1[0][..n];
        // Eight independent running maxima, then across them: a single running maximum is
        // a chain of dependent max instructions, 4 cycles per point. The maximum of a set
        // does not depend on the order, so this is the plain fold's value.
        #[inline(always)]
        fn fmax(v: &[f64], f: impl Fn(f64) -> f64) -> f64 {
            let m = |a: f64, x: f64| if x > a { x } else { a };
            let mut acc = [f64::NEG_INFINITY; LANES];
            let chunks = v.chunks_exact(LANES);
            let rest = chunks.remainder();
            for c in chunks {
                for l in 0..LANES {
                    acc[l] = m(acc[l], f(c[l]));
                }
            }
            for &x in rest {
                acc[0] = m(acc[0], f(x));
            }
            acc.iter().fold(f64::NEG_INFINITY, |a, &x| m(a, x))
        }
        let peak = [
            fmax(ydd0, |v| v),
            fmax(yd, f64::abs),
            fmax(ydd0, f64::abs),
            fmax(depth, |v| -v),
            fmax(yddd, f64::abs),
        ];
        let value = |q: usize, i: usize| match q {
            0 => ydd0[i],
            1 => yd[i].abs(),
            2 => ydd0[i].abs(),
            3 => -depth[i],
            _ => yddd[i].abs(),
        };
        // The first index where f(v[i]) equals the peak (0 if none): a plain loop per
        // quantity, which compiles into the SIMD copies (a `position` closure does not).
        #[inline(always)]
        fn first_index(v: &[f64], f: impl Fn(f64) -> f64, target: f64) -> usize {
            for (i, &x) in v.iter().enumerate() {
                if f(x) == target {
                    return i;
                }
            }
            0
        }
        let best_i = [
            first_index(ydd0, |v| v, peak[0]),
            first_index(yd, f64::abs, peak[1]),
            first_index(ydd0, f64::abs, peak[2]),
            first_index(depth, |v| -v, peak[3]),
            first_index(yddd, f64::abs, peak[4]),
        ];
        let mut best = [(f64::NEG_INFINITY, 0.0); 5];
        for q in 0..5 {
            let i = best_i[q];
            best[q] = (value(q, i), self.taus[i]);
        }
        let h = 1.0 / (n.max(2) - 1) as f64;
        for q in 0..5 {
            // Golden-section refinement on the neighbouring interval of the sampled peak.
            let i = best_i[q];
            let right = self.right_side[i];
            let (y2, l2) = (&self.profile.y2, self.l2);
            let (a, b) = ((self.taus[i] - h).max(0.0), (self.taus[i] + h).min(1.0));
            let best_q = &mut best[q];
            golden_section_max(
                a,
                b,
                HOIST_REFINE_STEPS,
                Interior::Carried,
                #[inline(always)]
                |tau| quantity(y2, l2, tau, right, q),
                #[inline(always)]
                |m, fv| {
                    if fv > best_q.0 {
                        *best_q = (fv, m);
                    }
                },
            );
        }
        self.max_ydd = best[0];
        for (q, (v, tau)) in HOIST_QUANTITIES.into_iter().zip(&best[1..]) {
            // A minimum was searched for as the maximum of its negative.
            let v = match q.spec().bound {
                Bound::Magnitude => *v,
                Bound::Minimum => -*v,
            };
            self.hoist_peaks[q] = (v, *tau);
        }
    }

    /// T below which ÿ2 reaches g somewhere (the maps are singular): sqrt(max Y″ / g).
    pub fn singular_time(&self) -> f64 {
        if self.max_ydd.0 > 0.0 {
            (self.max_ydd.0 / self.g).sqrt()
        } else {
            0.0
        }
    }

    /// The exact kernel τ-quantities at an arbitrary τ (fresh basis jets; the jerk when
    /// `NK` = [`NQ`], else 0).
    #[inline(always)]
    fn exact_quantities<const NK: usize>(&self, tau: f64, right: bool, big_g: f64) -> [f64; NQ] {
        let p = profile_inputs(&self.profile, tau, right, self.l2, NK > NQ_BASE);
        point_quantities(&p, big_g, self.c, self.l2)
    }

    /// Converts τ-unit peaks of the kernel's quantities (in the kernel's order) and the
    /// grid's hoist peaks into usage at T: a τ-peak divided by Tᵏ
    /// ([`QuantitySpec::time_scale`](crate::quantity::QuantitySpec::time_scale)) is the
    /// peak at T.
    fn usage_from(&self, kernel_peaks: &[f64; NQ], t: f64) -> Usage {
        let mut peaks = self.hoist_peaks.map(|_, p| p.0);
        for (q, v) in KERNEL_QUANTITIES.into_iter().zip(kernel_peaks) {
            peaks[q] = *v;
        }
        self.limits.usage(&peaks, t)
    }

    /// The τ of each hoist quantity's peak (0 for the kernel's quantities).
    fn hoist_peak_taus(&self) -> PerQuantity<f64> {
        self.hoist_peaks.map(|_, p| p.1)
    }

    /// Whether checks evaluate the trolley jerk: its limit is set (and the columns,
    /// built for it, hold its inputs).
    fn checks_jerk(&self) -> bool {
        self.jerk && self.limits.limits_jerk()
    }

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

    fn finish_check(
        &self,
        t: f64,
        peaks: [f64; NQ],
        peak_tau: [f64; NQ],
        mut peak_fraction: PerQuantity<f64>,
        refinements: usize,
    ) -> Check {
        let usage = self.usage_from(&peaks, t);
        for (q, tau) in KERNEL_QUANTITIES.into_iter().zip(peak_tau) {
            peak_fraction[q] = tau;
        }
        Check {
            transport_time: t,
            usage,
            peak_fraction,
            singular_at: None,
            refinements,
        }
    }

    /// A cheap infeasibility test: the six quantities evaluated exactly at the given τ
    /// points only (e.g. the peaks of an earlier check). They are exact values of the
    /// constrained quantities, so a usage above 1 proves T infeasible; a usage at or below
    /// 1 proves nothing (run [`Grid::check`]). Builds a [`ProbeSet`] each call; searches
    /// keep one and call [`Grid::probe_set`].
    pub fn probe(&self, t: f64, taus: &[f64]) -> Check {
        let mut probes = ProbeSet::new();
        for &tau in taus {
            self.add_probe(&mut probes, tau);
        }
        self.probe_set(t, &probes)
    }

    /// Adds `tau` to a probe set (both sides of y2 when `tau` is a hoist breakpoint,
    /// where the quantities jump): its kernel inputs are T-independent, so they are
    /// computed once here and every later [`Grid::probe_set`] costs a few dozen flops per
    /// point.
    pub fn add_probe(&self, probes: &mut ProbeSet, tau: f64) {
        grid_add_probe(self, probes, tau);
    }

    /// The body of [`Grid::add_probe`], inlined into its SIMD copies.
    #[inline(always)]
    fn add_probe_inline(&self, probes: &mut ProbeSet, tau: f64) {
        if !tau.is_finite() || probes.taus.contains(&tau) {
            return;
        }
        let at_break = self.profile.y2.breakpoints().contains(&tau);
        let jerk = self.checks_jerk();
        for right in [true, false] {
            if right || at_break {
                probes.taus.push(tau);
                probes
                    .inputs
                    .push(profile_inputs(&self.profile, tau, right, self.l2, jerk));
            }
        }
    }

    /// The exact quantities at the points of a [`ProbeSet`] (see [`Grid::probe`]), without
    /// recomputing the basis jets.
    pub fn probe_set(&self, t: f64, probes: &ProbeSet) -> Check {
        grid_probe_set(self, t, probes)
    }

    /// The body of [`Grid::probe_set`], inlined into its SIMD copies.
    #[inline(always)]
    fn probe_set_inline(&self, t: f64, probes: &ProbeSet) -> Check {
        let big_g = self.g * t * t;
        if self.max_ydd.0 >= big_g * (1.0 - SINGULAR_MARGIN) {
            return Check {
                transport_time: t,
                usage: self.usage_from(&[f64::INFINITY; NQ], t),
                peak_fraction: PerQuantity::default(),
                singular_at: Some(self.max_ydd.1),
                refinements: 0,
            };
        }
        let mut peaks = [0.0f64; NQ];
        let mut peak_tau = [0.0f64; NQ];
        for (p, &tau) in probes.inputs.iter().zip(&probes.taus) {
            let q = point_quantities(p, big_g, self.c, self.l2);
            for k in 0..NQ {
                if q[k] > peaks[k] {
                    peaks[k] = q[k];
                    peak_tau[k] = tau;
                }
            }
        }
        self.finish_check(
            t,
            peaks,
            peak_tau,
            self.hoist_peak_taus(),
            probes.taus.len(),
        )
    }

    /// A slow reference check: every grid point through the full time-domain flatness map
    /// ([`crate::flatness::crane_state`]) and golden-section refinement of every local
    /// maximum. For tests and certification, not for the search.
    pub fn check_reference(&self, t: f64, params: &crate::dynamics::Params) -> Usage {
        grid_check_reference(self, t, params)
    }

    /// The body of [`Grid::check_reference`], inlined into its SIMD copies.
    #[inline(always)]
    fn check_reference_inline(&self, t: f64, params: &crate::dynamics::Params) -> Usage {
        let n = self.n;
        if t <= self.singular_time() * (1.0 + SINGULAR_MARGIN) {
            // ÿ2 reaches g somewhere: the maps are singular, nothing is feasible.
            return self.usage_from(&[f64::INFINITY; NQ], t);
        }
        // A function, not a closure, so that it is inlined into the SIMD copies.
        #[inline(always)]
        fn eval(
            profile: &FlatProfile,
            params: &crate::dynamics::Params,
            t: f64,
            tau: f64,
            right: bool,
        ) -> [f64; NQ] {
            let (x, y) = profile.jets_inline::<8>(tau, right);
            let s =
                crate::flatness::crane_state_inline(params, &x.rescale_time(t), &y.rescale_time(t));
            state_magnitudes(&s)
        }
        let mut vals: Vec<[f64; NQ]> = Vec::with_capacity(n);
        for i in 0..n {
            vals.push(eval(
                &self.profile,
                params,
                t,
                self.taus[i],
                self.right_side[i],
            ));
        }
        let mut peaks = [0.0f64; NQ];
        for k in 0..NQ {
            for i in 0..n {
                // NaN must not be dropped by f64::max: it makes the usage NaN (> nothing),
                // so propagate it as +inf (infeasible).
                peaks[k] = if vals[i][k].is_nan() {
                    f64::INFINITY
                } else {
                    peaks[k].max(vals[i][k])
                };
                let local = i > 0
                    && i + 1 < n
                    && vals[i][k] >= vals[i - 1][k]
                    && vals[i][k] >= vals[i + 1][k];
                if local {
                    let right = self.right_side[i];
                    let peak = &mut peaks[k];
                    golden_section_max(
                        self.taus[i - 1],
                        self.taus[i + 1],
                        REFERENCE_REFINE_STEPS,
                        Interior::Recomputed,
                        #[inline(always)]
                        |tau| eval(&self.profile, params, t, tau, right)[k],
                        #[inline(always)]
                        |_, v| *peak = peak.max(v),
                    );
                }
            }
        }
        // Time-domain peaks (SI) to τ units, the inverse of usage_from's scaling: one
        // multiplication by T per power (p·T·T, as usage_from divides by T·T).
        let mut tau_peaks = peaks;
        for (v, q) in tau_peaks.iter_mut().zip(KERNEL_QUANTITIES) {
            for _ in 0..q.spec().time_power {
                *v *= t;
            }
        }
        self.usage_from(&tau_peaks, t)
    }
}

multiversion! {
    fn grid_new(profile: FlatProfile, spec: &GridSpec) -> Grid {
        Grid::new_inline(profile, spec)
    }
}

multiversion! {
    fn grid_check<const NK: usize>(grid: &Grid, t: f64, scratch: &mut Scratch) -> Check {
        grid.check_inline::<NK>(t, scratch)
    }
}

multiversion! {
    fn grid_add_probe(grid: &Grid, probes: &mut ProbeSet, tau: f64) {
        grid.add_probe_inline(probes, tau)
    }
}

multiversion! {
    fn grid_probe_set(grid: &Grid, t: f64, probes: &ProbeSet) -> Check {
        grid.probe_set_inline(t, probes)
    }
}

multiversion! {
    fn grid_check_reference(grid: &Grid, t: f64, params: &crate::dynamics::Params) -> Usage {
        grid.check_reference_inline(t, params)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dynamics::Params;

    fn paper_grid(points: usize) -> (Grid, Params) {
        let mut s = Scenario::paper();
        s.search.grid_points = points;
        let p = crate::plan::flat_profile_polynomial(&s);
        (
            Grid::new(p, &GridSpec::from_scenario(&s)),
            Params::from(&s.crane),
        )
    }

    /// The paper scenario with both jerk limits (|x⁽³⁾| ≤ 5, |l1⁽³⁾| ≤ 5 m/s³) and hoist
    /// limits 1 m/s, 1 m/s².
    fn jerk_scenario(points: usize) -> Scenario {
        let mut s = Scenario::paper();
        s.search.grid_points = points;
        s.limits.trolley_jerk = Some(5.0);
        s.limits.hoist_jerk = Some(5.0);
        s.limits.hoist_velocity = Some(1.0);
        s.limits.hoist_acceleration = Some(1.0);
        s
    }

    /// The kernel's quantities (with and without the jerk's order) against the jet
    /// oracle [`crate::flatness::crane_state`] at every grid point.
    #[test]
    fn kernel_equals_time_domain_flatness_map() {
        for s in [Scenario::paper(), jerk_scenario(101)] {
            let mut s = s;
            s.search.grid_points = 101;
            let g = Grid::new(
                crate::plan::flat_profile_polynomial(&s),
                &GridSpec::from_scenario(&s),
            );
            let params = Params::from(&s.crane);
            let jerk = s.limits.trolley_jerk.is_some();
            assert_eq!(g.checks_jerk(), jerk);
            let t = 9.3;
            let big_g = params.g * t * t;
            let mut jerk_peak = 0.0f64;
            for i in 0..g.len() {
                let tau = g.taus[i];
                let (x, y) = g.profile.jets::<8>(tau, g.right_side[i]);
                let st =
                    crate::flatness::crane_state(&params, &x.rescale_time(t), &y.rescale_time(t));
                let q = if jerk {
                    g.exact_quantities::<NQ>(tau, g.right_side[i], big_g)
                } else {
                    g.exact_quantities::<NQ_BASE>(tau, g.right_side[i], big_g)
                };
                // SI values times Tᵏ are the τ-unit values.
                let mut expect = state_magnitudes(&st);
                for (v, quantity) in expect.iter_mut().zip(KERNEL_QUANTITIES) {
                    *v *= t.powi(quantity.spec().time_power);
                }
                let nk = if jerk { NQ } else { NQ_BASE };
                for k in 0..nk {
                    assert!(
                        (q[k] - expect[k]).abs() <= 1e-12 * (1.0 + expect[k]),
                        "jerk={jerk} i={i} k={k}: {} vs {}",
                        q[k],
                        expect[k]
                    );
                }
                if !jerk {
                    assert_eq!(q[NQ_BASE], 0.0, "no jerk without its inputs");
                }
                jerk_peak = jerk_peak.max(q[NQ_BASE]);
            }
            assert_eq!(jerk_peak > 0.0, jerk);
        }
    }

    /// With jerk limits the dense check (both jerks) agrees with the reference check
    /// through the jet oracle, and the unlimited quantities agree with the check without
    /// jerk limits bit for bit.
    #[test]
    fn jerk_check_matches_reference_check() {
        let s = jerk_scenario(4001);
        let params = Params::from(&s.crane);
        let g = Grid::new(
            crate::plan::flat_profile_polynomial(&s),
            &GridSpec::from_scenario(&s),
        );
        let (plain, _) = paper_grid(4001);
        for &t in &[8.0, 9.4, 12.0] {
            let fast = g.check(t);
            let slow = g.check_reference(t, &params);
            for q in [Quantity::TrolleyJerk, Quantity::HoistJerk] {
                let v = slow.get(q);
                assert!(v > 0.0);
                assert!(
                    (fast.usage.get(q) - v).abs() <= 1e-9 * v,
                    "T={t} {q}: {} vs {v}",
                    fast.usage.get(q)
                );
            }
            let p = plain.check(t);
            for q in Quantity::PAPER {
                assert_eq!(p.usage.get(q).to_bits(), fast.usage.get(q).to_bits(), "{q}");
            }
        }
        // A grid built without the jerk's columns does not match a jerk-limited spec.
        assert!(!plain.columns_match(plain.profile(), &GridSpec::from_scenario(&s)));
    }

    /// Hoist jerk from the grid (located once, scaled by T³) against a plain dense
    /// sampling of Y‴, and the trolley jerk against central differences of the
    /// trolley acceleration (Richardson-extrapolated) at the grid's jerk peak.
    #[test]
    fn jerks_match_finite_differences() {
        let s = jerk_scenario(4001);
        let params = Params::from(&s.crane);
        let g = Grid::new(
            crate::plan::flat_profile_polynomial(&s),
            &GridSpec::from_scenario(&s),
        );
        let t = 9.0;
        let c = g.check(t);
        let y2 = &g.profile().y2;
        let n = 200_000;
        let mut jmax = 0.0f64;
        for i in 0..=n {
            let tau = i as f64 / n as f64;
            for right in [false, true] {
                let j = y2.jet_side::<4>(tau, right);
                jmax = jmax.max(6.0 * j.0[3].abs() / (t * t * t));
            }
        }
        let u = c.usage.get(Quantity::HoistJerk);
        assert!(jmax > 0.0);
        assert!(u >= jmax / 5.0 * (1.0 - 1e-12) && u <= jmax / 5.0 * (1.0 + 1e-6));
        // ẍ(t) from the oracle; x⁽³⁾ by Richardson on central differences.
        let acc = |time: f64| {
            let (x, y) = g.profile.jets::<8>(time / t, true);
            crate::flatness::crane_state(&params, &x.rescale_time(t), &y.rescale_time(t)).x[2]
        };
        let at = c.peak_fraction[Quantity::TrolleyJerk] * t;
        let d = |h: f64| (acc(at + h) - acc(at - h)) / (2.0 * h);
        let h = 1e-3;
        let richardson = (4.0 * d(h / 2.0) - d(h)) / 3.0;
        let usage = c.usage.get(Quantity::TrolleyJerk);
        assert!(
            (richardson.abs() / 5.0 - usage).abs() <= 1e-6 * usage,
            "{} vs {usage}",
            richardson.abs() / 5.0
        );
    }

    /// The grid's points against their definition, sorted plainly: every uniform point,
    /// both sides of every breakpoint (only the left one on a uniform point, whose own
    /// entry is the right side) and the extra points of short moves; at equal τ the order
    /// is left side, right side, uniform point, extra point. Also checks that a grid
    /// built in a dropped grid's buffers equals one built fresh.
    #[test]
    fn grid_points_are_the_merged_point_sets() {
        let mut scenarios = Vec::new();
        for (points, obstacles) in [
            (3, vec![]),
            (21, vec![(0.8, 1.1, 1.2)]),
            (101, vec![(0.3, 0.4, 0.9), (1.2, 1.25, 1.1)]),
            (4001, vec![]),
            (
                4001,
                vec![(0.5, 0.52, 1.3), (0.9, 1.0, 1.0), (1.5, 1.9, 1.2)],
            ),
        ] {
            let mut s = Scenario::paper();
            s.search.grid_points = points;
            s.obstacles = obstacles
                .into_iter()
                .map(|(left, right, top)| crate::scenario::Obstacle { left, right, top })
                .collect();
            scenarios.push(s);
        }
        for s in &scenarios {
            let profile = crate::plan::flat_profile_polynomial(s);
            let npts = s.search.grid_points.max(3);
            let last = (npts - 1) as f64;
            // (τ, rank, right side)
            let mut want: Vec<(f64, u8, bool)> =
                (0..npts).map(|j| (j as f64 / last, 2, true)).collect();
            for b in profile.y2.breakpoints() {
                want.push((b, 0, false));
                if !(0..npts).any(|j| j as f64 / last == b) {
                    want.push((b, 1, true));
                }
            }
            for (a, b) in profile.y2.move_spans() {
                if ((b - a) * last) < MIN_MOVE_POINTS as f64 {
                    for i in 1..=MIN_MOVE_POINTS {
                        let e = a + (b - a) * i as f64 / (MIN_MOVE_POINTS + 1) as f64;
                        want.push((e, 3, true));
                    }
                }
            }
            want.sort_by(|x, y| x.0.total_cmp(&y.0).then(x.1.cmp(&y.1)));
            let fresh = Grid::new(profile.clone(), &GridSpec::from_scenario(s));
            let got: Vec<(u64, bool)> = fresh.taus[..fresh.n]
                .iter()
                .zip(&fresh.right_side)
                .map(|(t, r)| (t.to_bits(), *r))
                .collect();
            let want: Vec<(u64, bool)> = want.iter().map(|w| (w.0.to_bits(), w.2)).collect();
            assert_eq!(got, want, "grid_points = {npts}");
            // Built again in the buffers of a dropped (larger or smaller) grid.
            for other in &scenarios {
                drop(Grid::new(
                    crate::plan::flat_profile_polynomial(other),
                    &GridSpec::from_scenario(other),
                ));
                let again = Grid::new(profile.clone(), &GridSpec::from_scenario(s));
                let bits = |v: &[f64]| v.iter().map(|x| x.to_bits()).collect::<Vec<_>>();
                assert_eq!(bits(&again.taus), bits(&fresh.taus));
                assert_eq!(again.right_side, fresh.right_side);
                for (a, b) in [
                    (&again.cols.xdd, &fresh.cols.xdd),
                    (&again.cols.ydd, &fresh.cols.ydd),
                ] {
                    for k in 0..5 {
                        assert_eq!(bits(&a[k]), bits(&b[k]));
                    }
                }
                for k in 0..2 {
                    assert_eq!(bits(&again.cols.x12[k]), bits(&fresh.cols.x12[k]));
                }
                for k in 0..3 {
                    assert_eq!(bits(&again.cols.l1[k]), bits(&fresh.cols.l1[k]));
                }
            }
        }
    }

    /// The hoist quantities' usage (y2 alone, located once per grid and scaled by the
    /// table's power of T) against a plain dense sampling of the hoist jets.
    #[test]
    fn hoist_usage_matches_dense_sampling_of_the_hoist_profile() {
        let mut s = Scenario::paper();
        s.limits.hoist_velocity = Some(0.5);
        s.limits.hoist_acceleration = Some(0.8);
        s.limits.min_rope_length = Some(0.3);
        let grid = Grid::new(
            crate::plan::flat_profile_polynomial(&s),
            &GridSpec::from_scenario(&s),
        );
        let t = 9.5;
        let usage = grid.check(t).usage;
        let y2 = &grid.profile().y2;
        let (mut vmax, mut amax, mut lmin) = (0.0f64, 0.0f64, f64::INFINITY);
        let n = 200_000;
        for i in 0..=n {
            let tau = i as f64 / n as f64;
            for right in [false, true] {
                let j = y2.jet_side::<3>(tau, right);
                vmax = vmax.max(j.0[1].abs() / t);
                amax = amax.max(2.0 * j.0[2].abs() / (t * t));
                lmin = lmin.min(j.0[0] - s.crane.sling_length);
            }
        }
        assert!(vmax > 0.0 && amax > 0.0, "the paper's plan hoists");
        for (q, sampled) in [
            (Quantity::HoistVelocity, vmax / 0.5),
            (Quantity::HoistAcceleration, amax / 0.8),
            (Quantity::MinRopeLength, 0.3 / lmin),
        ] {
            let u = usage.get(q);
            // The grid's refined extremum is at least the sampled one, and the sampling
            // on 2e5 points misses the true extremum by far less than 1e-6.
            assert!(
                u >= sampled * (1.0 - 1e-12),
                "{q}: {u} vs sampled {sampled}"
            );
            assert!(u <= sampled * (1.0 + 1e-6), "{q}: {u} vs sampled {sampled}");
        }
    }

    /// A grid built for one scenario and retargeted to another's constants and limits
    /// (same profile, grid size and sling length) checks bit for bit like a fresh one.
    #[test]
    fn retargeted_grid_checks_like_a_fresh_one() {
        let a = Scenario::paper();
        let mut b = Scenario::paper();
        b.crane.hook_mass = 7.0;
        b.crane.gravity = 9.81;
        b.limits.trolley_velocity = 0.4;
        let profile = crate::plan::flat_profile_polynomial(&a);
        assert_eq!(profile, crate::plan::flat_profile_polynomial(&b));
        let spec_b = GridSpec::from_scenario(&b);
        let mut grid = Grid::new(profile.clone(), &GridSpec::from_scenario(&a));
        assert!(grid.columns_match(&profile, &spec_b));
        grid.retarget(&spec_b);
        let fresh = Grid::new(profile, &spec_b);
        for t in [8.0, 9.4, 12.0] {
            let (x, y) = (grid.check(t), fresh.check(t));
            assert_eq!(format!("{:?}", x.usage), format!("{:?}", y.usage));
            assert_eq!(x.peak_fraction, y.peak_fraction);
        }
        let mut c = b.clone();
        c.search.grid_points = 2001;
        assert!(!grid.columns_match(
            &crate::plan::flat_profile_polynomial(&c),
            &GridSpec::from_scenario(&c)
        ));
    }

    #[test]
    fn fast_check_matches_reference_check() {
        let (g, params) = paper_grid(4001);
        for &t in &[8.0, 9.4, 12.0] {
            let fast = g.check(t).usage;
            let slow = g.check_reference(t, &params);
            for (k, v) in slow.iter() {
                assert!(
                    (fast.get(k) - v).abs() <= 1e-9 * v.max(1e-3),
                    "T={t} {k}: {} vs {v}",
                    fast.get(k)
                );
            }
        }
    }

    #[test]
    fn refinement_finds_peaks_between_samples() {
        // With only 11 points the sampled peaks are far off; refinement must move every
        // peak up toward the dense value, never above it.
        let (coarse, params) = paper_grid(11);
        let (dense, _) = paper_grid(20001);
        let t = 10.0;
        let c = coarse.check(t).usage;
        let d = dense.check_reference(t, &params);
        for (k, v) in d.iter() {
            assert!(c.get(k) <= v * (1.0 + 1e-9), "{k}");
        }
        assert!(coarse.check(t).refinements > 0);
    }
}
