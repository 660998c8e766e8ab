//! Shared set-up for the property suites.

use proptest::test_runner::{Config, RngSeed};

/// The seed every property suite draws from, so that a CI run is reproducible: the same
/// cases on every machine and every run. `PROPTEST_RNG_SEED=N` picks another seed and
/// `PROPTEST_CASES=N` another case count, for a deliberate wider search.
pub const SEED: u64 = 0x0D0C_2A4E;

/// A property-test configuration with `cases` cases (unless `PROPTEST_CASES` says
/// otherwise), a fixed seed (unless `PROPTEST_RNG_SEED` says otherwise), no failure
/// persistence file, and `max_shrink_iters` shrink steps.
pub fn config(cases: u32, max_shrink_iters: u32) -> Config {
    let from_env = Config::default();
    Config {
        cases: self::cases(cases),
        rng_seed: match from_env.rng_seed {
            RngSeed::Random => RngSeed::Fixed(SEED),
            fixed => fixed,
        },
        failure_persistence: None,
        max_shrink_iters,
        ..from_env
    }
}

/// `PROPTEST_CASES` if it is set to a number, `default` otherwise.
pub fn cases(default: u32) -> u32 {
    std::env::var("PROPTEST_CASES")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(default)
}
