//! Numbers in messages: one format, shortest round trip, exponents for
//! extremes, `unbounded` for an infinite usage, and short messages for extreme inputs.

use dpcrane_core::error::{format_rounded, format_usage, format_value};
use dpcrane_core::{simulate, Controller, Error, InfeasibleReason, Scenario, SimOptions, Usage};
use proptest::prelude::*;

/// Extreme values for every numeric field (finite and not, tiny and huge, both signs).
const EXTREMES: [f64; 16] = [
    1e300,
    -1e300,
    1e-300,
    -1e-300,
    5e-324,
    f64::MAX,
    f64::MIN,
    f64::MIN_POSITIVE,
    f64::INFINITY,
    f64::NEG_INFINITY,
    f64::NAN,
    0.0,
    -0.0,
    1e16,
    123_456_789_012_345_680_000.0,
    0.1 + 0.2,
];

/// Longest message an extreme input may produce (931 characters were found before).
const SHORT: usize = 300;

#[test]
fn format_value_is_plain_in_the_middle_and_exponential_at_the_extremes() {
    let cases = [
        (0.0, "0"),
        (-0.0, "-0"),
        (1.5, "1.5"),
        (4001.0, "4001"),
        (0.1 + 0.2, "0.30000000000000004"),
        (1e-5, "0.00001"),
        (9.9e-6, "9.9e-6"),
        (1e15, "1000000000000000"),
        (1e16, "1e16"),
        (1e300, "1e300"),
        (-1e-300, "-1e-300"),
        (5e-324, "5e-324"),
        (f64::MAX, "1.7976931348623157e308"),
        (f64::INFINITY, "inf"),
        (f64::NEG_INFINITY, "-inf"),
        (f64::NAN, "NaN"),
    ];
    for (v, text) in cases {
        assert_eq!(format_value(v), text, "{v:?}");
    }
}

proptest! {
    // A fixed seed: the same cases on every run (PROPTEST_RNG_SEED overrides it).
    #![proptest_config(ProptestConfig {
        rng_seed: match ProptestConfig::default().rng_seed {
            proptest::test_runner::RngSeed::Random => proptest::test_runner::RngSeed::Fixed(0x0D0C_2A4E),
            fixed => fixed,
        },
        failure_persistence: None,
        ..ProptestConfig::default()
    })]
    /// Every finite f64 prints in at most 24 characters and parses back to the same bits.
    #[test]
    fn format_value_round_trips(bits in any::<u64>()) {
        let v = f64::from_bits(bits);
        let text = format_value(v);
        if v.is_finite() {
            prop_assert!(text.len() <= 24, "{text}");
            let back: f64 = text.parse().unwrap();
            prop_assert_eq!(back.to_bits(), v.to_bits(), "{}", text);
        } else {
            prop_assert!(["NaN", "inf", "-inf"].contains(&text.as_str()));
        }
    }

    /// Rounded values keep `digits` significant digits and stay short.
    #[test]
    fn format_rounded_keeps_the_leading_digits(bits in any::<u64>(), digits in 1usize..10) {
        let v = f64::from_bits(bits);
        prop_assume!(v.is_finite() && v != 0.0);
        let text = format_rounded(v, digits);
        let back: f64 = text.parse().unwrap();
        let rel = ((back - v) / v).abs();
        prop_assert!(rel <= 0.5 * 10f64.powi(1 - digits as i32) * (1.0 + 1e-12), "{v:e} {text}");
        prop_assert!(text.len() <= 24, "{text}");
    }
}

#[test]
fn usage_prints_four_digits_never_one_for_a_broken_limit_and_unbounded_for_inf() {
    assert_eq!(format_usage(3.499011217268068), "3.499");
    assert_eq!(format_usage(1.0), "1");
    assert_eq!(format_usage(0.5), "0.5");
    // Just above (and just below) the limit: all digits, not a rounded "1".
    assert_eq!(format_usage(1.0000219), "1.0000219");
    assert_eq!(format_usage(0.99996), "0.99996");
    assert_eq!(format_usage(1e300), "1e300");
    assert_eq!(format_usage(f64::INFINITY), "unbounded");
    assert_eq!(format_usage(f64::NAN), "NaN");
}

#[test]
fn infeasible_messages_say_unbounded_and_stay_short() {
    let mut usage = Usage::default();
    for k in dpcrane_core::ConstraintKind::ALL {
        usage.set(k, Some(f64::INFINITY));
    }
    let upper = f64::MAX;
    for reason in [
        InfeasibleReason::UpperBoundInfeasible { upper },
        InfeasibleReason::Singular {
            upper,
            at_fraction: 1e-300,
        },
        InfeasibleReason::NoFeasibleProgram { upper },
    ] {
        let e = Error::Infeasible {
            reason,
            usage: Box::new(usage),
        };
        let m = e.to_string();
        assert!(!m.contains("inf "), "{m}");
        assert!(!m.contains("inf)"), "{m}");
        assert!(m.len() < SHORT, "{} characters: {m}", m.len());
    }
    let m = Error::Infeasible {
        reason: InfeasibleReason::UpperBoundInfeasible { upper: 20.0 },
        usage: Box::new(usage),
    }
    .to_string();
    assert!(
        m.contains("largest usage is trolley_velocity = unbounded"),
        "{m}"
    );
    let broken = format!("{} limits broken", dpcrane_core::ConstraintKind::ALL.len());
    assert!(m.contains(&broken), "{m}");
    let m = Error::Diverged {
        time: 1e-300,
        reason: "x".into(),
    }
    .to_string();
    assert_eq!(m, "simulation diverged at t = 1e-300 s: x");
}

fn check_short(what: &str, e: &Error) {
    let m = e.to_string();
    assert!(m.len() < SHORT, "{what}: {} characters: {m}", m.len());
    // A 17-digit mantissa plus sign, point and exponent is the longest number there is.
    let longest_number = m
        .split(|c: char| !(c.is_ascii_digit() || c == '.'))
        .map(str::len)
        .max()
        .unwrap_or(0);
    assert!(longest_number <= 20, "{what}: {m}");
}

/// Every numeric scenario field set to every extreme value: the validation message, and
/// the planning and simulation messages where the scenario is valid, stay short.
#[test]
fn every_message_for_an_extreme_input_stays_short() {
    let base = Scenario::paper();
    let paths: Vec<String> = base
        .field_paths()
        .into_iter()
        .filter(|p| {
            let mut s = base.clone();
            s.set_number(p, 3.0).is_ok()
        })
        .collect();
    assert!(paths.len() > 30, "{paths:?}");
    let mut planned = 0;
    let opts = SimOptions {
        controller: Controller::Pd,
        record_every: 0,
        ..SimOptions::default()
    };
    for path in &paths {
        for v in EXTREMES {
            let what = format!("{path} = {v:e}");
            let mut s = base.clone();
            if let Err(e) = s.set_number(path, v) {
                check_short(&what, &e);
                continue;
            }
            if let Err(e) = s.validate() {
                check_short(&what, &e);
                continue;
            }
            planned += 1;
            match dpcrane_core::plan(&s) {
                Err(e) => check_short(&what, &e),
                Ok(p) => {
                    if let Err(e) = simulate(&s, &p, &opts) {
                        check_short(&what, &e);
                    }
                }
            }
        }
    }
    assert!(planned > 20, "only {planned} extreme scenarios were valid");
}

/// The optimal planner's "no feasible program" is a search result (the
/// durations and crossing parameters it tried), and the message says so instead of
/// claiming "no solution for any T up to search.upper".
#[test]
fn no_feasible_program_says_what_was_tried_not_a_proof() {
    let mut usage = Usage::default();
    usage.set(dpcrane_core::ConstraintKind::TrolleyVelocity, Some(1.089));
    let m = Error::Infeasible {
        reason: InfeasibleReason::NoFeasibleProgram { upper: 11.0 },
        usage: Box::new(usage),
    }
    .to_string();
    assert!(
        m.contains("no feasible plan at the durations it tried up to search.upper = 11 s"),
        "{m}"
    );
    assert!(m.contains("raise search.upper"), "{m}");
    assert!(!m.contains("for any T"), "{m}");
}
