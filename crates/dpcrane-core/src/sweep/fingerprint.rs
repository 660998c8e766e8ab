//! The fingerprint of a sweep: everything that determines its rows besides the point
//! index, carried beside a sweep file so that resuming refuses the rows of another sweep.

use crate::sample::MonteCarlo;
use crate::scenario::{echo, Scenario};
use crate::simulate::SimOptions;

use super::{Axis, Values};

/// Everything that determines the rows of a sweep besides the point index, as one JSON
/// object: the crate version, the base scenario (after overrides, with its planner
/// method), the simulation options and the axes. A sweep file carries it so that
/// resuming refuses the rows of another sweep ([`fingerprint_difference`]).
pub fn fingerprint(base: &Scenario, axes: &[Axis], simulate: Option<&SimOptions>) -> String {
    fingerprint_of(base, axes, None, simulate)
}

/// [`fingerprint`] of a sweep that may have a Monte Carlo: its samples, seed and
/// distributions are the object's `monte_carlo` (absent without one, so that the
/// fingerprint of a grid sweep is the same as without this field).
pub fn fingerprint_of(
    base: &Scenario,
    axes: &[Axis],
    mc: Option<&MonteCarlo>,
    simulate: Option<&SimOptions>,
) -> String {
    use serde_json::{json, Value};
    let axes: Vec<Value> = axes
        .iter()
        .map(|a| match &a.values {
            Values::List(v) => json!({ "path": a.path, "values": v }),
            Values::Range { start, stop, count } => {
                json!({ "path": a.path, "start": start, "stop": stop, "count": count })
            }
        })
        .collect();
    let simulate = simulate.map_or(
        Value::Null,
        |o| json!({ "controller": o.controller.name(), "dt": o.dt, "settle": o.settle }),
    );
    let scenario: Value = serde_json::from_str(&base.to_json_string()).unwrap_or(Value::Null);
    let mut v = json!({
        "dpcrane_sweep": 1,
        "version": env!("CARGO_PKG_VERSION"),
        "scenario": scenario,
        "simulate": simulate,
        "axes": axes,
    });
    if let (Some(mc), Value::Object(o)) = (mc, &mut v) {
        let keys: Vec<String> = mc.keys.iter().map(|k| k.text()).collect();
        o.insert(
            "monte_carlo".into(),
            // "plant_seed": each sample's gust seed is derived ([`MonteCarlo::plant_seed`]),
            // so a file written before that rule is not resumed with it.
            json!({ "samples": mc.samples, "seed": mc.seed, "keys": keys, "plant_seed": "per_sample" }),
        );
    }
    format!("{v}\n")
}

/// How two [`fingerprint`]s differ, naming up to three differing dotted paths with both
/// values (`None`: they describe the same sweep).
pub fn fingerprint_difference(found: &str, want: &str) -> Option<String> {
    use serde_json::Value;
    fn walk(path: &str, a: &Value, b: &Value, out: &mut Vec<String>) {
        match (a, b) {
            (Value::Object(x), Value::Object(y)) => {
                let mut keys: Vec<&String> = x.keys().chain(y.keys()).collect();
                keys.sort();
                keys.dedup();
                for k in keys {
                    let p = if path.is_empty() {
                        k.clone()
                    } else {
                        format!("{path}.{k}")
                    };
                    walk(
                        &p,
                        x.get(k).unwrap_or(&Value::Null),
                        y.get(k).unwrap_or(&Value::Null),
                        out,
                    );
                }
            }
            (Value::Array(x), Value::Array(y)) if x.len() == y.len() => {
                for (i, (u, v)) in x.iter().zip(y).enumerate() {
                    walk(&format!("{path}.{i}"), u, v, out);
                }
            }
            _ if a == b => {}
            _ => out.push(format!(
                "{} is {} in the file but {} here",
                if path.is_empty() {
                    "the fingerprint".to_string()
                } else {
                    echo(path)
                },
                echo(&a.to_string()),
                echo(&b.to_string())
            )),
        }
    }
    let found: Value = match serde_json::from_str(found) {
        Ok(v) => v,
        Err(e) => {
            return Some(format!(
                "the fingerprint does not parse ({})",
                echo(&e.to_string())
            ))
        }
    };
    let want: Value = serde_json::from_str(want).unwrap_or(Value::Null);
    let mut diffs = Vec::new();
    walk("", &found, &want, &mut diffs);
    if diffs.is_empty() {
        return None;
    }
    let more = diffs.len().saturating_sub(3);
    diffs.truncate(3);
    let mut text = diffs.join("; ");
    if more > 0 {
        text.push_str(&format!("; and {more} more"));
    }
    Some(text)
}
