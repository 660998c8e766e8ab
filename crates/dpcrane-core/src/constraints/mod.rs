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
//!
//! **Files.** [`Grid`] and the values it hands out ([`LimitSet`], [`GridSpec`], [`Check`])
//! are here; the rest is split by concern: `profile` (the flat profile [`FlatProfile`] in
//! normalized time), `columns` (the grid's structure-of-arrays kernel inputs and the
//! one-point kernel), `grid` (building a grid: the merged point set, the columns, the
//! cached smoothstep table), `peaks` (the T-independent hoist extrema, located once per
//! grid), `check` (the dense check), `probe` ([`ProbeSet`] and the exact probes) and
//! `reference` (the slow reference check through the time-domain maps). Each hot entry
//! point is a [`multiversion!`](crate::simd) wrapper next to the body it wraps.

mod check;
mod columns;
mod grid;
mod peaks;
mod probe;
mod profile;
mod reference;
#[cfg(test)]
mod tests;

pub use crate::kernel::MapConstants;
use crate::kernel::{KERNEL_QUANTITIES, NQ, NQ_BASE};
use crate::quantity::{Bound, PerQuantity, Quantity};
pub use crate::quantity::{ConstraintKind, Usage};
use crate::scenario::{Limits, Scenario};

use columns::{point_quantities, profile_inputs, Columns};
pub use probe::ProbeSet;
pub use profile::{FlatProfile, X2Profile};

/// Relative margin by which a T counts as singular before the maps' denominator
/// Y″ − gT² reaches 0 (G = gT² within this fraction of max Y″; T within it of
/// [`Grid::singular_time`] for the reference check). Closer to the singularity the
/// denominator keeps fewer than 7 of its 16 digits, and the swing |θ2| = |X″|/|Y″ − G| is
/// above 1e9 |X″|/G there, beyond any swing limit, so no feasible T is lost.
pub(crate) const SINGULAR_MARGIN: f64 = 1e-9;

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
        Self::from_limits(&s.limits)
    }

    /// From a `limits` section, through the constraint table's unit rule.
    pub fn from_limits(l: &Limits) -> Self {
        Self {
            values: PerQuantity::from_fn(|q| l.get(q).map(|v| q.spec().to_kernel_units(v))),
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

    /// The same spec with `grid_points` uniform points (a certification's denser grid).
    pub fn with_points(self, grid_points: usize) -> Self {
        Self {
            grid_points,
            ..self
        }
    }

    /// The grid size used: at least 3 points.
    fn points(&self) -> usize {
        self.grid_points.max(3)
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
    /// The τ-peaks of the hoist quantities (the table's `hoist` rows: max |Y′|, max |Y″|,
    /// min (Y − l2), max |Y‴|) with their τ; (0, 0) for the kernel's quantities.
    hoist_peaks: PerQuantity<(f64, f64)>,
    /// Whether the columns hold the jerk's inputs (built for a trolley jerk limit).
    jerk: bool,
}

impl Grid {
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
    // Inlined into the multiversioned check and probe kernels, as when they shared a file
    // (outlined, the polynomial plan ran 3.7 % more instructions, callgrind).
    #[inline(always)]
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

    /// A check's result from the τ-peaks of the kernel's quantities (in the kernel's
    /// order) and their τ, and the hoist peaks' τ.
    // Inlined into the multiversioned check and probe kernels, as when they shared a file
    // (outlined, the polynomial plan ran 3.7 % more instructions, callgrind).
    #[inline(always)]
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
}
