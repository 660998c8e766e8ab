//! Which compiled copy of the hot kernels runs: the one place that decides the SIMD path.
//!
//! The crate is built for its target's baseline (on x86-64: SSE2, no FMA), so its code runs
//! on every CPU of the target. The kernels that carry the time — the dense constraint check
//! and its probes, the grid precompute, the basis and hoist lane jets, the flatness lane
//! maps and the reference forces, the simulator's step loop — are compiled three times on
//! x86-64 with the `multiversion!` macro: for the baseline (`generic`), for AVX2 + FMA (`avx2`) and
//! for AVX-512F (`avx512`). The path is chosen once per process, the first time a kernel
//! runs:
//!
//! * `DPCRANE_SIMD` unset or empty: the best path the CPU has;
//! * `DPCRANE_SIMD=generic|avx2|avx512`: that path if the CPU has it; a path the CPU lacks
//!   falls back to the best one below it (avx512 → avx2 → generic), never to code that
//!   would fault; any other value falls back to the best path. [`choice`] tells what was
//!   asked and what runs ([`Choice::note`] is the one-line explanation of a fallback).
//!
//! On other architectures every path is the portable code (`generic`).
//!
//! **Why every path gives the same bits.** The kernels spell out every fused
//! multiply-add with [`f64::mul_add`], which is correctly rounded on every path (an FMA
//! instruction on `avx2`/`avx512`, a call of compiler-builtins' `fma` on `generic`), and
//! they never reassociate: Rust does not contract `a * b + c` into an FMA, and vectorizing an
//! elementwise loop keeps each lane's operations. So each path computes the same IEEE
//! operations in the same order; `tests/golden.rs` runs the golden file under every path
//! the CPU has.

use std::sync::OnceLock;

/// A compiled copy of the hot kernels.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum SimdPath {
    /// The target's baseline instructions (x86-64: SSE2; `mul_add` by a call of `fma`).
    Generic,
    /// x86-64 with AVX2 and FMA (Haswell and later): 4-wide f64 vectors.
    Avx2,
    /// x86-64 with AVX-512F (and AVX2, FMA): 8-wide f64 vectors.
    Avx512,
}

impl SimdPath {
    /// Every path, slowest first.
    pub const ALL: [SimdPath; 3] = [SimdPath::Generic, SimdPath::Avx2, SimdPath::Avx512];

    /// The name `DPCRANE_SIMD` takes.
    pub fn name(self) -> &'static str {
        match self {
            SimdPath::Generic => "generic",
            SimdPath::Avx2 => "avx2",
            SimdPath::Avx512 => "avx512",
        }
    }

    /// The path of a `DPCRANE_SIMD` value (`None` for an unknown name).
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|p| p.name() == name)
    }

    /// Whether this CPU can run the path.
    pub fn is_available(self) -> bool {
        match self {
            SimdPath::Generic => true,
            #[cfg(target_arch = "x86_64")]
            SimdPath::Avx2 => {
                std::arch::is_x86_feature_detected!("avx2")
                    && std::arch::is_x86_feature_detected!("fma")
            }
            #[cfg(target_arch = "x86_64")]
            SimdPath::Avx512 => {
                SimdPath::Avx2.is_available() && std::arch::is_x86_feature_detected!("avx512f")
            }
            #[cfg(not(target_arch = "x86_64"))]
            _ => false,
        }
    }

    /// The paths this CPU can run, slowest first.
    pub fn available() -> Vec<SimdPath> {
        Self::ALL.into_iter().filter(|p| p.is_available()).collect()
    }

    /// The best path this CPU can run.
    pub fn best_available() -> Self {
        Self::best_up_to(SimdPath::Avx512)
    }

    /// The best available path not above `self`.
    fn best_up_to(self) -> Self {
        Self::ALL
            .into_iter()
            .rev()
            .find(|p| *p <= self && p.is_available())
            .unwrap_or(SimdPath::Generic)
    }
}

impl std::fmt::Display for SimdPath {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(self.name())
    }
}

/// The process's path and how it was chosen.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Choice {
    /// The path the kernels run.
    pub path: SimdPath,
    /// The value of `DPCRANE_SIMD` (`None` when unset or empty).
    pub requested: Option<String>,
}

impl Choice {
    /// The choice for a `DPCRANE_SIMD` value on this CPU (see the module docs).
    pub fn for_request(requested: Option<&str>) -> Self {
        let requested = requested.map(str::trim).filter(|v| !v.is_empty());
        let path = match requested.and_then(SimdPath::from_name) {
            Some(p) => p.best_up_to(),
            None => SimdPath::best_available(),
        };
        Self {
            path,
            requested: requested.map(str::to_string),
        }
    }

    /// Why the path differs from the one asked for, in one line; `None` when
    /// `DPCRANE_SIMD` is unset or honoured.
    pub fn note(&self) -> Option<String> {
        let asked = self.requested.as_deref()?;
        match SimdPath::from_name(asked) {
            Some(p) if p == self.path => None,
            Some(p) => Some(format!(
                "DPCRANE_SIMD={asked}: this CPU does not support the {p} path; using {}",
                self.path
            )),
            None => Some(format!(
                "DPCRANE_SIMD={asked}: unknown path (must be one of generic, avx2, avx512); using {}",
                self.path
            )),
        }
    }
}

/// The process's choice, made on first use from `DPCRANE_SIMD` and the CPU.
pub fn choice() -> &'static Choice {
    static CHOICE: OnceLock<Choice> = OnceLock::new();
    CHOICE.get_or_init(|| Choice::for_request(std::env::var("DPCRANE_SIMD").ok().as_deref()))
}

/// The path the kernels run (one atomic load after the first call).
#[inline]
pub fn active() -> SimdPath {
    choice().path
}

/// Whether the crate's baseline build already assumes AVX2 (a global `target-cpu` or
/// `target-feature` flag): then the `generic` path is not portable. The repository's
/// build does not (tested).
pub fn baseline_has_avx2() -> bool {
    cfg!(target_feature = "avx2")
}

/// Defines a function whose body is compiled once per [`SimdPath`] and runs in the
/// process's path ([`active`]): a thin dispatching entry point over `#[target_feature]`
/// copies of one `#[inline(always)]` body. The copies are never inlined into their
/// callers, so a kernel stays a function of its own in every path, as it is in the
/// generic one. Everything the body inlines is compiled for
/// the copy's instructions; what it calls without inlining runs in the baseline copy
/// (itself a dispatching entry point where it is hot).
///
/// Only free functions, with const generic parameters, type parameters of one bound
/// each, or one type parameter followed by const ones (no `self`, no `Self`): methods wrap
/// one.
macro_rules! multiversion {
    // One type parameter with one bound, then const ones
    // (`fn f<D: Drive<S>, const S: usize>(...)`).
    (
        $(#[$attr:meta])*
        $vis:vis fn $name:ident <$g:ident: $bound:path, $(const $c:ident: $ct:ty),+ $(,)?>
            ($($arg:ident: $ty:ty),* $(,)?) $(-> $ret:ty)? $body:block
    ) => {
        $(#[$attr])*
        #[inline]
        $vis fn $name <$g: $bound, $(const $c: $ct),+> ($($arg: $ty),*) $(-> $ret)? {
            #[inline(always)]
            fn body <$g: $bound, $(const $c: $ct),+> ($($arg: $ty),*) $(-> $ret)? $body

            #[inline(never)]
            fn generic <$g: $bound, $(const $c: $ct),+> ($($arg: $ty),*) $(-> $ret)? {
                body::<$g, $($c),+>($($arg),*)
            }

            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx2,fma")]
                #[inline(never)]
                unsafe fn avx2 <$g: $bound, $(const $c: $ct),+> ($($arg: $ty),*) $(-> $ret)? {
                    body::<$g, $($c),+>($($arg),*)
                }

                #[target_feature(enable = "avx2,fma,avx512f")]
                #[inline(never)]
                unsafe fn avx512 <$g: $bound, $(const $c: $ct),+> ($($arg: $ty),*) $(-> $ret)? {
                    body::<$g, $($c),+>($($arg),*)
                }

                match $crate::simd::active() {
                    // SAFETY: as in the const-generic arm below.
                    $crate::simd::SimdPath::Avx512 => {
                        return unsafe { avx512::<$g, $($c),+>($($arg),*) }
                    }
                    $crate::simd::SimdPath::Avx2 => {
                        return unsafe { avx2::<$g, $($c),+>($($arg),*) }
                    }
                    $crate::simd::SimdPath::Generic => {}
                }
            }
            generic::<$g, $($c),+>($($arg),*)
        }
    };
    (
        $(#[$attr:meta])*
        $vis:vis fn $name:ident $(<$(const $g:ident: $gt:ty),* $(,)?>)?
            ($($arg:ident: $ty:ty),* $(,)?) $(-> $ret:ty)? $body:block
    ) => {
        $(#[$attr])*
        #[inline]
        $vis fn $name $(<$(const $g: $gt),*>)? ($($arg: $ty),*) $(-> $ret)? {
            #[inline(always)]
            fn body $(<$(const $g: $gt),*>)? ($($arg: $ty),*) $(-> $ret)? $body

            #[inline(never)]
            fn generic $(<$(const $g: $gt),*>)? ($($arg: $ty),*) $(-> $ret)? {
                body $(::<$($g),*>)? ($($arg),*)
            }

            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx2,fma")]
                #[inline(never)]
                unsafe fn avx2 $(<$(const $g: $gt),*>)? ($($arg: $ty),*) $(-> $ret)? {
                    body $(::<$($g),*>)? ($($arg),*)
                }

                #[target_feature(enable = "avx2,fma,avx512f")]
                #[inline(never)]
                unsafe fn avx512 $(<$(const $g: $gt),*>)? ($($arg: $ty),*) $(-> $ret)? {
                    body $(::<$($g),*>)? ($($arg),*)
                }

                match $crate::simd::active() {
                    // SAFETY: `active` returns a path only when the CPU has its
                    // features (`SimdPath::is_available`), the one requirement of a
                    // `target_feature` function beyond those of a safe one.
                    $crate::simd::SimdPath::Avx512 => {
                        return unsafe { avx512 $(::<$($g),*>)? ($($arg),*) }
                    }
                    $crate::simd::SimdPath::Avx2 => {
                        return unsafe { avx2 $(::<$($g),*>)? ($($arg),*) }
                    }
                    $crate::simd::SimdPath::Generic => {}
                }
            }
            generic $(::<$($g),*>)? ($($arg),*)
        }
    };
    // Type generic parameters with one bound each (`fn f<D: Drive>(...)`).
    (
        $(#[$attr:meta])*
        $vis:vis fn $name:ident <$($g:ident: $bound:path),+ $(,)?>
            ($($arg:ident: $ty:ty),* $(,)?) $(-> $ret:ty)? $body:block
    ) => {
        $(#[$attr])*
        #[inline]
        $vis fn $name <$($g: $bound),+> ($($arg: $ty),*) $(-> $ret)? {
            #[inline(always)]
            fn body <$($g: $bound),+> ($($arg: $ty),*) $(-> $ret)? $body

            #[inline(never)]
            fn generic <$($g: $bound),+> ($($arg: $ty),*) $(-> $ret)? {
                body::<$($g),+>($($arg),*)
            }

            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx2,fma")]
                #[inline(never)]
                unsafe fn avx2 <$($g: $bound),+> ($($arg: $ty),*) $(-> $ret)? {
                    body::<$($g),+>($($arg),*)
                }

                #[target_feature(enable = "avx2,fma,avx512f")]
                #[inline(never)]
                unsafe fn avx512 <$($g: $bound),+> ($($arg: $ty),*) $(-> $ret)? {
                    body::<$($g),+>($($arg),*)
                }

                match $crate::simd::active() {
                    // SAFETY: as in the const-generic arm.
                    $crate::simd::SimdPath::Avx512 => {
                        return unsafe { avx512::<$($g),+>($($arg),*) }
                    }
                    $crate::simd::SimdPath::Avx2 => {
                        return unsafe { avx2::<$($g),+>($($arg),*) }
                    }
                    $crate::simd::SimdPath::Generic => {}
                }
            }
            generic::<$($g),+>($($arg),*)
        }
    };
}
pub(crate) use multiversion;

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn requests_resolve_to_an_available_path() {
        let best = SimdPath::best_available();
        assert!(best.is_available());
        assert_eq!(Choice::for_request(None).path, best);
        assert_eq!(Choice::for_request(Some("")).path, best);
        assert_eq!(Choice::for_request(None).note(), None);
        let generic = Choice::for_request(Some("generic"));
        assert_eq!(generic.path, SimdPath::Generic);
        assert_eq!(generic.note(), None);
        for p in SimdPath::ALL {
            let c = Choice::for_request(Some(p.name()));
            assert!(c.path <= p && c.path.is_available(), "{p}");
            // Honoured exactly when available, explained otherwise.
            assert_eq!(c.path == p, p.is_available(), "{p}");
            assert_eq!(c.note().is_some(), !p.is_available(), "{p}");
        }
        let unknown = Choice::for_request(Some("sse9"));
        assert_eq!(unknown.path, best);
        let note = unknown.note().expect("an unknown name is explained");
        assert!(
            note.contains("sse9") && note.contains("generic, avx2, avx512"),
            "{note}"
        );
    }

    multiversion! {
        /// A small kernel with a const parameter, for the dispatch test.
        fn dot<const L: usize>(a: &[f64; L], b: &[f64; L]) -> f64 {
            let mut acc = 0.0f64;
            for l in 0..L {
                acc = a[l].mul_add(b[l], acc);
            }
            acc
        }
    }

    #[test]
    fn multiversioned_function_gives_the_plain_functions_bits() {
        let a: [f64; 16] = std::array::from_fn(|i| (i as f64 * 0.731).sin());
        let b: [f64; 16] = std::array::from_fn(|i| (i as f64 * 1.37).cos() * 1e3);
        let mut want = 0.0f64;
        for l in 0..16 {
            want = a[l].mul_add(b[l], want);
        }
        assert_eq!(dot(&a, &b).to_bits(), want.to_bits());
    }
}
