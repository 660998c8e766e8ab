//! How the core reads what a user writes: integer fields as
//! integers from every front end, messages that show the value written, the kind of
//! error a bad distribution is, the nearest field path of a misspelled one, and times
//! in messages without rounding noise.

use dpcrane_core::sample::Sampled;
use dpcrane_core::sweep::Axis;
use dpcrane_core::{Error, Scenario};

fn paper_toml_with(line: &str) -> String {
    let text = Scenario::paper().to_toml_string();
    assert!(text.contains("seed = 0"), "{text}");
    text.replace("seed = 0", line)
}

#[test]
fn integer_fields_are_read_exactly_from_toml_json_and_set() {
    // 2^53 + 1 is not an f64: read as an integer, refused showing itself.
    let big = 9_007_199_254_740_993u64;
    let s = Scenario::from_toml_str(&paper_toml_with(&format!("seed = {big}"))).unwrap();
    assert_eq!(s.plant.seed, big);
    let e = s.validate().unwrap_err().to_string();
    assert!(
        e.contains("plant.seed = 9007199254740993: must be <= 9007199254740992"),
        "{e}"
    );
    let mut s = Scenario::paper();
    s.set("plant.seed", "9007199254740993").unwrap();
    assert_eq!(s.plant.seed, big);
    // An integral float is the integer it is (7.0 from JSON, 2^53 − 2 from TOML); from
    // 2^53 on a float is no exact integer and is refused as written (`1e16`, from TOML
    // and `--set`), not as the integer it rounds to (hostile pass 4, L1).
    let s = Scenario::from_toml_str(&paper_toml_with("seed = 9007199254740990.0")).unwrap();
    assert_eq!(s.plant.seed, 9_007_199_254_740_990);
    let e = Scenario::from_toml_str(&paper_toml_with("seed = 1e16"))
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("number 1e16") && e.contains("2^53") && !e.contains("10000000000000000"),
        "{e}"
    );
    let e = Scenario::paper()
        .set("plant.seed", "1e16")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("`1e16`") && !e.contains("10000000000000000"),
        "{e}"
    );
    let json = Scenario::paper()
        .to_json_string()
        .replace("\"seed\": 0", "\"seed\": 7.0");
    assert!(json.contains("\"seed\": 7.0"), "{json}");
    assert_eq!(Scenario::from_json_str(&json).unwrap().plant.seed, 7);
    let mut s = Scenario::paper();
    s.set("plant.seed", "1e3").unwrap();
    assert_eq!(s.plant.seed, 1000);
    s.set_number("planner.optimal.coefficients", 60.0).unwrap();
    assert_eq!(s.planner.optimal.coefficients, 60);
    // A fraction, a negative number and one past the type are refused naming the value.
    for (v, shown) in [("2.5", "2.5"), ("-1", "-1"), ("1e30", "1e30")] {
        let e = Scenario::paper()
            .set("plant.seed", v)
            .unwrap_err()
            .to_string();
        assert!(e.contains("plant.seed") && e.contains(shown), "{v}: {e}");
        let t = paper_toml_with(&format!("seed = {v}"));
        let e = Scenario::from_toml_str(&t).unwrap_err().to_string();
        assert!(
            e.contains("seed") && !e.contains("floating point"),
            "{v}: {e}"
        );
    }
    let e = Scenario::paper()
        .set("search.grid_points", "400.5")
        .unwrap_err()
        .to_string();
    assert!(e.contains("400.5"), "{e}");
}

#[test]
fn a_sweep_value_an_f64_cannot_hold_is_refused_as_written() {
    let e = Axis::parse("plant.seed=1,9007199254740993")
        .unwrap_err()
        .to_string();
    assert!(e.contains("`9007199254740993`"), "{e}");
    // 2^53 itself, and integers an f64 holds exactly, are values.
    let a = Axis::parse("plant.seed=9007199254740992,18014398509481984").unwrap();
    assert_eq!(a.values.get(0), 9_007_199_254_740_992.0);
    assert_eq!(a.values.get(1), 18_014_398_509_481_984.0);
}

#[test]
fn a_bad_distribution_is_an_invalid_distribution() {
    let e = Sampled::parse("crane.payload_mass=uniform(1;2)").unwrap_err();
    assert!(matches!(e, Error::Distribution(_)), "{e:?}");
    let m = e.to_string();
    assert!(m.starts_with("invalid distribution: "), "{m}");
    assert!(!m.contains("invalid scenario"), "{m}");
}

#[test]
fn a_misspelled_field_names_the_list_and_the_nearest_field() {
    let mut s = Scenario::paper();
    let e = s.set("crane.payload_mas", "2").unwrap_err().to_string();
    assert!(
        e.contains("`dpcrane scenario --fields` lists them")
            && e.contains("did you mean `crane.payload_mass`?"),
        "{e}"
    );
    let e = s.set("limits.hoist_velocty", "2").unwrap_err().to_string();
    assert!(e.contains("did you mean `limits.hoist_velocity`?"), "{e}");
    let e = s.set("qqqq", "2").unwrap_err().to_string();
    assert!(e.contains("--fields") && !e.contains("did you mean"), "{e}");
    assert_eq!(
        s.did_you_mean("crane.payload_mass"),
        "; did you mean `crane.payload_mass`?"
    );
}

#[test]
fn a_divergence_time_is_printed_without_rounding_noise() {
    let e = Error::Diverged {
        time: 0.009000000000000001,
        reason: "x".into(),
    };
    assert_eq!(e.to_string(), "simulation diverged at t = 0.009 s: x");
    let e = Error::Diverged {
        time: 1234.567,
        reason: "x".into(),
    };
    assert_eq!(e.to_string(), "simulation diverged at t = 1234.567 s: x");
}

/// Hostile pass 4, W6: a choice() value past 2^53 is refused as written, as `--vary`
/// refuses it, instead of being drawn as 2^53.
#[test]
fn a_sampled_integer_an_f64_cannot_hold_is_refused_as_written() {
    let e = Sampled::parse("plant.seed=choice(0, 9007199254740993)")
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("`9007199254740993` is an integer past 2^53"),
        "{e}"
    );
    let s = Sampled::parse("plant.seed=choice(9007199254740992, 3)").unwrap();
    assert_eq!(s.text(), "plant.seed=choice(9007199254740992,3)");
}

/// From 2^53 on a float is no exact integer: 9007199254740993.0 and 9007199254740991.5
/// both read as 2^53, so an integer field refuses a float there instead of rounding.
#[test]
fn an_integer_field_refuses_a_float_from_2_pow_53_on() {
    for written in [
        "9007199254740992.0",
        "9007199254740993.0",
        "9007199254740991.5",
    ] {
        let e = Scenario::from_toml_str(&format!("[plant]\nseed = {written}\n"))
            .unwrap_err()
            .to_string();
        assert!(e.contains("not a float past 2^53"), "{written}: {e}");
        let mut s = Scenario::paper();
        assert!(s.set("plant.seed", written).is_err(), "{written}");
    }
    // Below 2^53 an integral float is the integer it is.
    let s = Scenario::from_toml_str("[plant]\nseed = 9007199254740990.0\n").unwrap();
    assert_eq!(s.plant.seed, 9_007_199_254_740_990);
}
