//! Probes: the exact kernel quantities at chosen τ only (e.g. the peaks of an earlier
//! check), with their T-independent inputs computed once ([`ProbeSet`]): a cheap proof of
//! infeasibility for the time searches.

use crate::kernel::NQ;
use crate::quantity::PerQuantity;
use crate::simd::multiversion;

use super::columns::{point_quantities, profile_inputs, PointInputs};
use super::{Check, Grid, SINGULAR_MARGIN};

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

impl Grid {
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
