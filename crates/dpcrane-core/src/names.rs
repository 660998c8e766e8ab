//! Enums chosen by name (`planner.method`, `search.algorithm`, the controller): one list
//! of names per enum, from which its `FromStr`, `Display`, the CLI's choices and the
//! Python bindings' names all come.
//!
//! The names are the enums' serde names too (the enums derive serde with
//! `rename_all = "snake_case"`); a test checks that the two agree for every variant.

use std::fmt;

/// An enum whose values are chosen by name.
pub trait Named: Copy + Sized + 'static {
    /// Every value, in documentation order.
    const ALL: &'static [Self];
    /// Every name, in the order of [`Named::ALL`].
    const NAMES: &'static [&'static str];

    /// The name used in files, JSON, the CLI and Python.
    fn name(self) -> &'static str;

    /// A one-line description for help texts (no final period), where the enum has one.
    fn help(self) -> Option<&'static str> {
        None
    }

    /// The value of `name` (exact, case-sensitive), or the list of names it is not.
    fn from_name(name: &str) -> Result<Self, UnknownName> {
        Self::ALL
            .iter()
            .copied()
            .find(|v| v.name() == name)
            .ok_or_else(|| UnknownName {
                given: crate::text::echo(name),
                expected: Self::NAMES,
            })
    }
}

/// A name that is not one of an enum's names (`FromStr` error of the [`Named`] enums).
#[derive(Debug, Clone, PartialEq, Eq, thiserror::Error)]
#[error("unknown name `{given}`: must be one of {}", .expected.join(", "))]
pub struct UnknownName {
    /// The name given (escaped and cut as messages echo user text).
    pub given: String,
    /// The names accepted.
    pub expected: &'static [&'static str],
}

/// `", "`-joined names of `T` (`pd, flatness_pd, prescribed`), for rules and help texts.
pub fn joined<T: Named>() -> String {
    T::NAMES.join(", ")
}

/// Implements [`Named`], `FromStr` and `Display` for a field-less enum from one list of
/// `Variant => "name"` rows (optionally `Variant => "name" : "help"`), and gives the enum
/// the inherent `ALL` array and `name()` (so callers need not import the trait).
macro_rules! named_enum {
    ($ty:ident { $($variant:ident => $name:literal $(: $help:literal)?),+ $(,)? }) => {
        impl $ty {
            /// Every value, in documentation order.
            pub const ALL: [$ty; [$($name),+].len()] = [$($ty::$variant),+];

            /// The name used in files, JSON, the CLI and Python.
            pub fn name(self) -> &'static str {
                match self {
                    $($ty::$variant => $name),+
                }
            }
        }

        impl $crate::names::Named for $ty {
            const ALL: &'static [Self] = &$ty::ALL;
            const NAMES: &'static [&'static str] = &[$($name),+];

            fn name(self) -> &'static str {
                $ty::name(self)
            }

            fn help(self) -> Option<&'static str> {
                match self {
                    $($ty::$variant => $crate::names::named_enum!(@help $($help)?)),+
                }
            }
        }

        impl ::std::str::FromStr for $ty {
            type Err = $crate::names::UnknownName;

            fn from_str(s: &str) -> ::std::result::Result<Self, Self::Err> {
                <$ty as $crate::names::Named>::from_name(s)
            }
        }

        impl ::std::fmt::Display for $ty {
            fn fmt(&self, f: &mut ::std::fmt::Formatter<'_>) -> ::std::fmt::Result {
                $crate::names::write_name(*self, f)
            }
        }
    };
    (@help $help:literal) => { Some($help) };
    (@help) => { None };
}
pub(crate) use named_enum;

/// The `Display` of a [`Named`] enum: its name (padding and width flags honoured).
pub fn write_name<T: Named>(v: T, f: &mut fmt::Formatter<'_>) -> fmt::Result {
    f.pad(v.name())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::{Method, SearchAlgorithm};
    use crate::Controller;

    /// The serde name of every variant is its [`Named`] name, and every name parses back.
    fn agrees<T>()
    where
        T: Named + serde::Serialize + serde::de::DeserializeOwned + PartialEq + fmt::Debug,
        T: std::str::FromStr<Err = UnknownName> + fmt::Display,
    {
        assert_eq!(T::ALL.len(), T::NAMES.len());
        for (&v, &name) in T::ALL.iter().zip(T::NAMES) {
            assert_eq!(v.name(), name);
            assert_eq!(v.to_string(), name);
            assert_eq!(name.parse::<T>().unwrap(), v);
            assert_eq!(
                serde_json::to_value(v).unwrap(),
                serde_json::Value::from(name)
            );
            assert_eq!(
                serde_json::from_value::<T>(serde_json::Value::from(name)).unwrap(),
                v
            );
        }
        let e = "No-Such".parse::<T>().unwrap_err();
        assert_eq!(
            e.to_string(),
            format!("unknown name `No-Such`: must be one of {}", joined::<T>())
        );
    }

    #[test]
    fn names_are_the_serde_names() {
        agrees::<Method>();
        agrees::<SearchAlgorithm>();
        agrees::<Controller>();
        assert_eq!(joined::<Controller>(), "pd, flatness_pd, prescribed, lqr");
        assert_eq!(format!("{:>8}|", Method::Optimal), " optimal|");
    }
}
