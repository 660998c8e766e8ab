//! The limited quantities: one enum, one container indexed by it, one specification
//! table.
//!
//! |ẋ| ≤ vmax, |ẍ| ≤ amax (30);  |θ1| ≤ θ1max, |θ̇1| ≤ ω1max (31);  |θ2| ≤ θ2max, |θ̇2| ≤ ω2max (32);
//! optional hoist limits |l̇1| ≤ l̇1max, |l̈1| ≤ l̈1max, l1 ≥ l1min; optional jerk limits
//! |x⁽³⁾| ≤ jx,max, |l1⁽³⁾| ≤ jl,max.
//!
//! In normalized time τ = t/T a quantity that is the k-th time derivative of a
//! T-independent τ-shape scales as T⁻ᵏ: its peak at T is (τ-peak)/Tᵏ, with k =
//! [`QuantitySpec::time_power`]. Everything that reports, limits or linearizes a quantity
//! loops over [`Quantity::ALL`] and reads [`Quantity::spec`]; nothing else names a
//! quantity by position. This module sits below every other one (it imports nothing from
//! the crate).

use std::fmt;
use std::ops::{Index, IndexMut};

use serde::ser::SerializeMap;
use serde::Serialize;

/// A limited quantity, in reporting order (the order of JSON keys, CSV columns and
/// [`Quantity::ALL`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, PartialOrd, Ord)]
pub enum Quantity {
    /// |ẋ| ≤ `limits.trolley_velocity` (30).
    TrolleyVelocity,
    /// |ẍ| ≤ `limits.trolley_acceleration` (30).
    TrolleyAcceleration,
    /// |θ1| ≤ `limits.hook_swing_deg` (31).
    HookSwing,
    /// |θ̇1| ≤ `limits.hook_swing_rate_deg` (31).
    HookSwingRate,
    /// |θ2| ≤ `limits.payload_swing_deg` (32).
    PayloadSwing,
    /// |θ̇2| ≤ `limits.payload_swing_rate_deg` (32).
    PayloadSwingRate,
    /// |l̇1| ≤ `limits.hoist_velocity` (optional).
    HoistVelocity,
    /// |l̈1| ≤ `limits.hoist_acceleration` (optional).
    HoistAcceleration,
    /// l1 ≥ `limits.min_rope_length` (optional; usage = limit / min l1).
    MinRopeLength,
    /// |x⁽³⁾| ≤ `limits.trolley_jerk` (optional; x from (11)).
    TrolleyJerk,
    /// |l1⁽³⁾| ≤ `limits.hoist_jerk` (optional).
    HoistJerk,
}

/// The constrained quantities under the name the reports use.
pub type ConstraintKind = Quantity;

/// How a quantity is bounded.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Bound {
    /// |q| ≤ limit; usage = peak |q| / limit.
    Magnitude,
    /// q ≥ limit (> 0); usage = limit / min q.
    Minimum,
}

/// One row of the constraint table.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct QuantitySpec {
    /// The quantity this row describes.
    pub quantity: Quantity,
    /// The name used in JSON, CSV and Python (`usage_<name>` columns).
    pub name: &'static str,
    /// The scenario field holding the limit (a dotted path).
    pub limit_field: &'static str,
    /// The unit of the limit as the scenario gives it.
    pub unit: &'static str,
    /// `true` when the scenario gives the limit in degrees (the kernel compares radians).
    pub degrees: bool,
    /// `true` when the limit may be absent (then the quantity is not checked).
    pub optional: bool,
    /// The power k of T by which the T-independent τ-peak is divided: 0 for angles and
    /// lengths, 1 for velocities and rates, 2 for accelerations, 3 for jerks.
    pub time_power: i32,
    /// How the limit bounds the quantity.
    pub bound: Bound,
    /// `true` for a hoist quantity: l1 = y2 − l2 or its `time_power`-th derivative, a
    /// function of the hoist profile alone (no trolley profile changes it, so a check
    /// locates its extrema once per hoist profile).
    pub hoist: bool,
    /// The paper equation the limit comes from (`""` for the hoist limits, which are not
    /// in the paper).
    pub equation: &'static str,
}

impl QuantitySpec {
    /// The limit in the units the kernel compares with (radians for angles), from the
    /// value the scenario gives.
    pub fn to_kernel_units(&self, scenario_value: f64) -> f64 {
        if self.degrees {
            scenario_value * (std::f64::consts::PI / 180.0)
        } else {
            scenario_value
        }
    }

    /// Tᵏ with k = [`QuantitySpec::time_power`]: the factor by which a τ-peak is divided
    /// to give the peak at transport time `t` (products, not `powi`, so that the rounding
    /// is that of `t`, `t * t`).
    pub fn time_scale(&self, t: f64) -> f64 {
        match self.time_power {
            0 => 1.0,
            1 => t,
            2 => t * t,
            3 => t * t * t,
            k => t.powi(k),
        }
    }

    /// The k-th root of `ratio`, k = [`QuantitySpec::time_power`]: the inverse of
    /// [`QuantitySpec::time_scale`]. A quantity of τ-peak p keeps a limit L for
    /// T ≥ `time_root(p / L)`, and a usage u at T is 1 at T · `time_root(u)` (`sqrt`,
    /// `cbrt` for k = 2, 3). 0 for k = 0: T does not scale the quantity, so it bounds no T.
    pub fn time_root(&self, ratio: f64) -> f64 {
        match self.time_power {
            0 => 0.0,
            1 => ratio,
            2 => ratio.sqrt(),
            3 => ratio.cbrt(),
            k => ratio.powf(1.0 / f64::from(k)),
        }
    }

    /// Whether the limit alone bounds the transport time from below, whatever the
    /// trolley does: a [`hoist`](QuantitySpec::hoist) quantity that T scales (time power
    /// above 0; see [`QuantitySpec::time_root`]).
    pub fn bounds_time(&self) -> bool {
        self.hoist && self.time_power > 0
    }
}

/// The constraint table, one row per [`Quantity`] in reporting order.
pub const SPECS: [QuantitySpec; Quantity::COUNT] = {
    use Bound::{Magnitude, Minimum};
    use Quantity::*;
    [
        QuantitySpec {
            quantity: TrolleyVelocity,
            name: "trolley_velocity",
            limit_field: "limits.trolley_velocity",
            unit: "m/s",
            degrees: false,
            optional: false,
            time_power: 1,
            bound: Magnitude,
            hoist: false,
            equation: "(30)",
        },
        QuantitySpec {
            quantity: TrolleyAcceleration,
            name: "trolley_acceleration",
            limit_field: "limits.trolley_acceleration",
            unit: "m/s²",
            degrees: false,
            optional: false,
            time_power: 2,
            bound: Magnitude,
            hoist: false,
            equation: "(30)",
        },
        QuantitySpec {
            quantity: HookSwing,
            name: "hook_swing",
            limit_field: "limits.hook_swing_deg",
            unit: "deg",
            degrees: true,
            optional: false,
            time_power: 0,
            bound: Magnitude,
            hoist: false,
            equation: "(31)",
        },
        QuantitySpec {
            quantity: HookSwingRate,
            name: "hook_swing_rate",
            limit_field: "limits.hook_swing_rate_deg",
            unit: "deg/s",
            degrees: true,
            optional: false,
            time_power: 1,
            bound: Magnitude,
            hoist: false,
            equation: "(31)",
        },
        QuantitySpec {
            quantity: PayloadSwing,
            name: "payload_swing",
            limit_field: "limits.payload_swing_deg",
            unit: "deg",
            degrees: true,
            optional: false,
            time_power: 0,
            bound: Magnitude,
            hoist: false,
            equation: "(32)",
        },
        QuantitySpec {
            quantity: PayloadSwingRate,
            name: "payload_swing_rate",
            limit_field: "limits.payload_swing_rate_deg",
            unit: "deg/s",
            degrees: true,
            optional: false,
            time_power: 1,
            bound: Magnitude,
            hoist: false,
            equation: "(32)",
        },
        QuantitySpec {
            quantity: HoistVelocity,
            name: "hoist_velocity",
            limit_field: "limits.hoist_velocity",
            unit: "m/s",
            degrees: false,
            optional: true,
            time_power: 1,
            bound: Magnitude,
            hoist: true,
            equation: "",
        },
        QuantitySpec {
            quantity: HoistAcceleration,
            name: "hoist_acceleration",
            limit_field: "limits.hoist_acceleration",
            unit: "m/s²",
            degrees: false,
            optional: true,
            time_power: 2,
            bound: Magnitude,
            hoist: true,
            equation: "",
        },
        QuantitySpec {
            quantity: MinRopeLength,
            name: "min_rope_length",
            limit_field: "limits.min_rope_length",
            unit: "m",
            degrees: false,
            optional: true,
            time_power: 0,
            bound: Minimum,
            hoist: true,
            equation: "",
        },
        QuantitySpec {
            quantity: TrolleyJerk,
            name: "trolley_jerk",
            limit_field: "limits.trolley_jerk",
            unit: "m/s³",
            degrees: false,
            optional: true,
            time_power: 3,
            bound: Magnitude,
            hoist: false,
            equation: "(11)",
        },
        QuantitySpec {
            quantity: HoistJerk,
            name: "hoist_jerk",
            limit_field: "limits.hoist_jerk",
            unit: "m/s³",
            degrees: false,
            optional: true,
            time_power: 3,
            bound: Magnitude,
            hoist: true,
            equation: "",
        },
    ]
};

impl Quantity {
    /// The number of quantities.
    pub const COUNT: usize = 11;

    /// All quantities in reporting order.
    pub const ALL: [Quantity; Quantity::COUNT] = [
        Quantity::TrolleyVelocity,
        Quantity::TrolleyAcceleration,
        Quantity::HookSwing,
        Quantity::HookSwingRate,
        Quantity::PayloadSwing,
        Quantity::PayloadSwingRate,
        Quantity::HoistVelocity,
        Quantity::HoistAcceleration,
        Quantity::MinRopeLength,
        Quantity::TrolleyJerk,
        Quantity::HoistJerk,
    ];

    /// The quantities of the paper's limits (30)–(32), which every scenario sets.
    pub const PAPER: [Quantity; 6] = [
        Quantity::TrolleyVelocity,
        Quantity::TrolleyAcceleration,
        Quantity::HookSwing,
        Quantity::HookSwingRate,
        Quantity::PayloadSwing,
        Quantity::PayloadSwingRate,
    ];

    /// The hoist quantities whose limit bounds T from below alone
    /// ([`QuantitySpec::bounds_time`]), in reporting order.
    pub fn time_bounding_hoist() -> impl Iterator<Item = Quantity> {
        Quantity::ALL.into_iter().filter(|q| q.spec().bounds_time())
    }

    /// This quantity's row of the constraint table.
    pub fn spec(self) -> &'static QuantitySpec {
        &SPECS[self.index()]
    }

    /// The name used in JSON, CSV and Python.
    pub fn name(self) -> &'static str {
        self.spec().name
    }

    /// Position in [`Quantity::ALL`].
    pub fn index(self) -> usize {
        self as usize
    }

    /// The quantity called `name` (as [`Quantity::name`] spells it).
    pub fn from_name(name: &str) -> Option<Quantity> {
        Quantity::ALL.into_iter().find(|q| q.name() == name)
    }
}

impl fmt::Display for Quantity {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

impl std::str::FromStr for Quantity {
    type Err = UnknownQuantity;

    fn from_str(s: &str) -> Result<Self, Self::Err> {
        Quantity::from_name(s).ok_or_else(|| UnknownQuantity(s.to_string()))
    }
}

/// A name that is not one of [`Quantity::ALL`]'s.
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown quantity {0:?}; the quantities are {names}", names = Quantity::ALL.map(Quantity::name).join(", "))]
pub struct UnknownQuantity(pub String);

/// One value per [`Quantity`], indexed by it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Hash, Default)]
pub struct PerQuantity<T>(pub [T; Quantity::COUNT]);

impl<T> PerQuantity<T> {
    /// The values `f(q)` for every quantity.
    pub fn from_fn(mut f: impl FnMut(Quantity) -> T) -> Self {
        PerQuantity(Quantity::ALL.map(&mut f))
    }

    /// `(quantity, &value)` in reporting order.
    pub fn iter(&self) -> impl Iterator<Item = (Quantity, &T)> + '_ {
        Quantity::ALL.into_iter().zip(self.0.iter())
    }

    /// `f` applied to every value.
    pub fn map<U>(&self, mut f: impl FnMut(Quantity, &T) -> U) -> PerQuantity<U> {
        PerQuantity::from_fn(|q| f(q, &self[q]))
    }
}

impl<T> Index<Quantity> for PerQuantity<T> {
    type Output = T;

    fn index(&self, q: Quantity) -> &T {
        &self.0[q.index()]
    }
}

impl<T> IndexMut<Quantity> for PerQuantity<T> {
    fn index_mut(&mut self, q: Quantity) -> &mut T {
        &mut self.0[q.index()]
    }
}

/// Peak usage (peak / limit) of each constraint; `None` for limits that are not set.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct Usage {
    values: PerQuantity<Option<f64>>,
}

impl Usage {
    /// Usage of one constraint (0 when its limit is not set).
    pub fn get(&self, k: ConstraintKind) -> f64 {
        self.values[k].unwrap_or(0.0)
    }

    /// Usage of one constraint, `None` when its limit is not set.
    pub fn try_get(&self, k: ConstraintKind) -> Option<f64> {
        self.values[k]
    }

    /// Sets one usage value.
    pub fn set(&mut self, k: ConstraintKind, v: Option<f64>) {
        self.values[k] = v;
    }

    /// The constraint with the largest usage (the first one in reporting order on ties).
    pub fn active(&self) -> ConstraintKind {
        let mut best = ConstraintKind::TrolleyVelocity;
        let mut bv = f64::NEG_INFINITY;
        for k in ConstraintKind::ALL {
            if let Some(v) = self.values[k] {
                if v > bv {
                    bv = v;
                    best = k;
                }
            }
        }
        best
    }

    /// The largest usage.
    pub fn max(&self) -> f64 {
        self.get(self.active())
    }

    /// (kind, usage) for every set limit, in reporting order.
    pub fn iter(&self) -> impl Iterator<Item = (ConstraintKind, f64)> + '_ {
        ConstraintKind::ALL
            .into_iter()
            .filter_map(|k| self.values[k].map(|v| (k, v)))
    }

    /// `name=usage, …` for messages.
    pub fn summary(&self) -> String {
        self.iter()
            .map(|(k, v)| format!("{}={v:.4}", k.name()))
            .collect::<Vec<_>>()
            .join(", ")
    }
}

impl Serialize for Usage {
    fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
        let mut m = s.serialize_map(None)?;
        for (k, v) in self.iter() {
            m.serialize_entry(k.name(), &v)?;
        }
        m.end()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn table_rows_are_in_enum_order() {
        for (i, q) in Quantity::ALL.into_iter().enumerate() {
            assert_eq!(q.index(), i);
            assert_eq!(SPECS[i].quantity, q);
            assert_eq!(q.name().parse::<Quantity>(), Ok(q));
            assert!(q.spec().limit_field.starts_with("limits."));
        }
        assert!("swing".parse::<Quantity>().is_err());
    }

    #[test]
    fn time_scale_is_the_power_of_t() {
        for q in Quantity::ALL {
            let s = q.spec();
            let t = 1.7f64;
            assert_eq!(s.time_scale(t), t.powi(s.time_power));
        }
    }

    /// `time_root` inverts `time_scale` (to rounding; bit for bit for k = 1 and the
    /// products the planners wrote by hand), and the hoist rows that bound T are the
    /// hoist speed, acceleration and jerk.
    #[test]
    fn time_root_inverts_time_scale_and_hoist_rows_bound_time() {
        let t = 1.7f64;
        for q in Quantity::ALL {
            let s = q.spec();
            if s.time_power > 0 {
                let back = s.time_root(s.time_scale(t));
                assert!((back - t).abs() <= 4.0 * f64::EPSILON * t, "{q}: {back}");
            } else {
                assert_eq!(s.time_root(2.0), 0.0, "{q}");
            }
        }
        let s3 = Quantity::HoistJerk.spec();
        assert_eq!(s3.time_scale(t).to_bits(), (t * t * t).to_bits());
        assert_eq!(s3.time_root(8.0), 8.0f64.cbrt());
        assert_eq!(Quantity::HoistAcceleration.spec().time_root(9.0), 3.0);
        let bounding: Vec<_> = Quantity::time_bounding_hoist().collect();
        assert_eq!(
            bounding,
            [
                Quantity::HoistVelocity,
                Quantity::HoistAcceleration,
                Quantity::HoistJerk
            ]
        );
        let hoist: Vec<_> = Quantity::ALL
            .into_iter()
            .filter(|q| q.spec().hoist)
            .collect();
        assert_eq!(hoist.len(), 4);
        assert!(hoist.contains(&Quantity::MinRopeLength));
        assert!(hoist.iter().all(
            |q| q.spec().limit_field.contains("hoist") || q.spec().limit_field.contains("rope")
        ));
    }

    #[test]
    fn per_quantity_indexes_by_quantity() {
        let mut p = PerQuantity::from_fn(|q| q.index() as f64);
        p[Quantity::HookSwing] = -1.0;
        assert_eq!(p.0[2], -1.0);
        let names: Vec<_> = p.iter().map(|(q, _)| q.name()).collect();
        assert_eq!(names.len(), Quantity::COUNT);
    }
}
