//! Monte Carlo sampling of scenario fields and the statistics of a sweep's metric columns.
//!
//! A sampled field is `KEY=uniform(A,B)`, `KEY=normal(MU,SIGMA)` or `KEY=choice(V1,V2,…)`
//! ([`Sampled::parse`], the one parser of the CLI's `--sample` and Python's
//! `distributions`). Sample `s` of a [`MonteCarlo`] draws its values from
//! [`Stream::new`]`(seed, s)`, one key after the other in the order given: a sample's
//! values depend on nothing but the seed, its index and the distributions, so they are
//! the same for every thread count, chunk size and resumed run, and every grid point of a
//! sweep sees the same N samples (common random numbers: two grid points are compared on
//! the same draws).

use crate::error::{format_value, Error, Result, Violation};
use crate::random::Stream;
use crate::scenario::{echo, FieldKind, Scenario, FIELDS};
use crate::simulate::Metrics;

/// Most values a `choice(…)` may list.
pub const MAX_CHOICES: usize = 1_000_000;

/// A distribution of one sampled field.
#[derive(Debug, Clone, PartialEq)]
pub enum Distribution {
    /// Uniform on [lo, hi) (`lo` when they are equal): `lo + (hi − lo)·u`.
    Uniform {
        /// A.
        lo: f64,
        /// B (≥ A).
        hi: f64,
    },
    /// Normal: `mu + sigma·z` with z standard normal (Box–Muller, [`Stream::normal`]).
    Normal {
        /// MU.
        mu: f64,
        /// SIGMA (≥ 0).
        sigma: f64,
    },
    /// One of these values, each equally likely ([`Stream::index`]).
    Choice(Vec<f64>),
}

impl Distribution {
    /// Draws one value from `stream`.
    pub fn draw(&self, stream: &mut Stream) -> f64 {
        match self {
            Distribution::Uniform { lo, hi } => stream.uniform_in(*lo, *hi),
            Distribution::Normal { mu, sigma } => mu + sigma * stream.normal(),
            Distribution::Choice(v) => v[stream.index(v.len())],
        }
    }

    /// The distribution as `uniform(A,B)`, `normal(MU,SIGMA)` or `choice(V1,…)`, numbers
    /// as [`format_value`] writes them (they parse back to the same values).
    pub fn text(&self) -> String {
        let list = |v: &[f64]| v.iter().map(|x| format_value(*x)).collect::<Vec<_>>();
        match self {
            Distribution::Uniform { lo, hi } => format!("uniform({})", list(&[*lo, *hi]).join(",")),
            Distribution::Normal { mu, sigma } => {
                format!("normal({})", list(&[*mu, *sigma]).join(","))
            }
            Distribution::Choice(v) => format!("choice({})", list(v).join(",")),
        }
    }

    /// Parses `uniform(A,B)`, `normal(MU,SIGMA)` or `choice(V1,V2,…)` (spaces allowed);
    /// `field` and `spec` name it in the error: numbers must be finite, B ≥ A, SIGMA ≥ 0,
    /// a choice lists 1 to [`MAX_CHOICES`] values.
    pub fn parse(field: &str, text: &str) -> Result<Self> {
        let bad = |rule: String| invalid(field, text, rule);
        let t = text.trim();
        let (name, args) = t
            .strip_suffix(')')
            .and_then(|t| t.split_once('('))
            .ok_or_else(|| {
                bad("must be uniform(A,B), normal(MU,SIGMA) or choice(V1,V2,...)".into())
            })?;
        let mut args: Vec<&str> = args.split(',').map(str::trim).collect();
        if args == [""] {
            args.clear();
        }
        let mut nums = Vec::with_capacity(args.len().min(MAX_CHOICES));
        for a in &args {
            let v: f64 = a
                .parse()
                .map_err(|_| bad(format!("`{}` is not a number", echo(a))))?;
            // An integer the f64 would round (past 2^53): refused as written, as `--vary`
            // does, so that an integer field never draws a neighbour of what was asked.
            if a.parse::<i128>().is_ok_and(|i| v as i128 != i) {
                return Err(bad(format!(
                    "`{}` is an integer past 2^53 = 9007199254740992 that a sampled value (f64) cannot hold exactly",
                    echo(a)
                )));
            }
            if !v.is_finite() {
                return Err(bad(format!("`{}` is not finite", echo(a))));
            }
            nums.push(v);
        }
        let two = |what: &str| {
            if nums.len() == 2 {
                Ok((nums[0], nums[1]))
            } else {
                Err(bad(format!("{what} takes two numbers")))
            }
        };
        match name.trim() {
            "uniform" => {
                let (lo, hi) = two("uniform(A,B)")?;
                if hi < lo {
                    return Err(bad(format!(
                        "B = {} must be >= A = {}",
                        format_value(hi),
                        format_value(lo)
                    )));
                }
                if !(hi - lo).is_finite() {
                    return Err(bad("B − A overflows".into()));
                }
                Ok(Distribution::Uniform { lo, hi })
            }
            "normal" => {
                let (mu, sigma) = two("normal(MU,SIGMA)")?;
                if sigma < 0.0 {
                    return Err(bad(format!("SIGMA = {} must be >= 0", format_value(sigma))));
                }
                // Every draw is within NORMAL_BOUND·SIGMA of MU: it must be a number.
                if !(mu.abs() + crate::random::NORMAL_BOUND * sigma).is_finite() {
                    return Err(bad("|MU| + 8.6·SIGMA overflows".into()));
                }
                Ok(Distribution::Normal { mu, sigma })
            }
            "choice" => {
                if nums.is_empty() {
                    return Err(bad("choice() lists no value".into()));
                }
                if nums.len() > MAX_CHOICES {
                    return Err(bad(format!("choice lists more than {MAX_CHOICES} values")));
                }
                Ok(Distribution::Choice(nums))
            }
            other => Err(bad(format!(
                "`{}` is not a distribution (uniform, normal or choice)",
                echo(other)
            ))),
        }
    }
}

fn invalid(field: &str, value: &str, rule: String) -> Error {
    Error::Distribution(Violation {
        field: echo(field),
        value: echo(value.trim()),
        rule,
    })
}

/// One sampled scenario field: its dotted path and distribution.
#[derive(Debug, Clone, PartialEq)]
pub struct Sampled {
    /// Dotted scenario path (a [`FIELDS`] row), e.g. `crane.sling_length`.
    pub path: String,
    /// Its distribution.
    pub distribution: Distribution,
}

impl Sampled {
    /// Parses `KEY=uniform(A,B)`, `KEY=normal(MU,SIGMA)` or `KEY=choice(V1,…)`.
    pub fn parse(spec: &str) -> Result<Self> {
        let (path, rest) = spec.split_once('=').ok_or_else(|| {
            invalid(
                "sample",
                spec,
                "must be KEY=uniform(A,B), KEY=normal(MU,SIGMA) or KEY=choice(V1,V2,...)".into(),
            )
        })?;
        let path = path.trim();
        if path.is_empty() {
            return Err(invalid("sample", spec, "names no field".into()));
        }
        Ok(Self {
            path: path.to_string(),
            distribution: Distribution::parse(path, rest)?,
        })
    }

    /// `KEY=DISTRIBUTION` as [`Distribution::text`] writes it.
    pub fn text(&self) -> String {
        format!("{}={}", self.path, self.distribution.text())
    }
}

/// The high bit of the stream of a sample's gust seed ([`MonteCarlo::plant_seed`]); sample
/// indices stay far below it.
const SEED_STREAM: u64 = 1 << 63;

/// N random points: `samples` draws of the `keys`' distributions from generator `seed`.
#[derive(Debug, Clone, PartialEq)]
pub struct MonteCarlo {
    /// N ≥ 1.
    pub samples: usize,
    /// The generator's seed.
    pub seed: u64,
    /// The sampled fields, drawn in this order.
    pub keys: Vec<Sampled>,
}

impl MonteCarlo {
    /// The values of sample `sample`, in key order (module docs).
    pub fn values(&self, sample: usize) -> Vec<f64> {
        let mut stream = Stream::new(self.seed, sample as u64);
        self.keys
            .iter()
            .map(|k| k.distribution.draw(&mut stream))
            .collect()
    }

    /// The gust seed (`plant.seed`) of sample `sample`: the first 53-bit word of
    /// [`Stream::new`]`(seed, 2⁶³ + sample)`, a stream apart from the samples' key draws
    /// (streams 0..N), so a sample's gust record depends on nothing but the seed and its
    /// index, whatever the keys, and every grid point sees the same N records. The word
    /// is below 2⁵³, within the field's range.
    pub fn plant_seed(&self, sample: usize) -> u64 {
        Stream::new(self.seed, SEED_STREAM | sample as u64).word53()
    }

    /// Checks N ≥ 1 (the sweep bounds grid points × N by its point cap), that every key is a numeric [`FIELDS`] path given
    /// once and not also a grid axis (`varied`), that a uniform or normal key is a
    /// real-valued field and that the field accepts every value of a choice.
    pub fn validate(&self, base: &Scenario, varied: &[&str]) -> Result<()> {
        if self.samples == 0 {
            return Err(Error::Invalid(vec![Violation::number(
                "samples",
                0.0,
                "must be >= 1",
            )]));
        }
        for (i, k) in self.keys.iter().enumerate() {
            let spec = k.text();
            let field = FIELDS.iter().find(|f| f.path == k.path).ok_or_else(|| {
                invalid(
                    "sample",
                    &spec,
                    format!(
                        "`{}` is not a scenario field (`dpcrane scenario --fields` lists them){}",
                        echo(&k.path),
                        base.did_you_mean(&k.path)
                    ),
                )
            })?;
            if self.keys[..i].iter().any(|o| o.path == k.path) {
                return Err(invalid(
                    "sample",
                    &spec,
                    format!("`{}` is sampled more than once", echo(&k.path)),
                ));
            }
            if varied.contains(&k.path.as_str()) {
                return Err(invalid(
                    "sample",
                    &spec,
                    format!("`{}` is both sampled and varied", echo(&k.path)),
                ));
            }
            let real = matches!(field.kind(), FieldKind::Number | FieldKind::OptionalNumber);
            match &k.distribution {
                Distribution::Choice(values) => {
                    let mut s = base.clone();
                    for v in values {
                        s.set_number(&k.path, *v)?;
                    }
                }
                _ if !real => {
                    return Err(invalid(
                        "sample",
                        &spec,
                        format!(
                            "`{}` is not a real-valued field: sample it with choice(...)",
                            echo(&k.path)
                        ),
                    ))
                }
                _ => {}
            }
        }
        Ok(())
    }
}

/// The largest final trolley error of a run that arrived, as a fraction of the travel
/// |task.target − task.start| ([`within_limits`]): 1 % (15 mm on the paper's 1.5 m move).
/// A tracking controller under a steady payload force settles off the target by
/// F / kp1 (1 cm for 2 N on the paper's gains), which arrives; a run that stops short of
/// the target does not.
pub const ARRIVAL_TOLERANCE: f64 = 0.01;

/// Whether a simulated run kept every limit of its scenario and completed its move:
///
/// - no metric breaks its limit ([`Metrics::broken_limits`]: every metric of the table
///   [`crate::simulate::METRICS`] checked against a limited quantity whose limit `s`
///   sets is within it, ≤ for a magnitude, ≥ for a minimum, no tolerance). A single
///   pendulum has no hook ([`crate::single::ABSENT`]): its planner does not apply the
///   hook limits and its `*_hook_*` metric columns only repeat the payload's, so they
///   are not checked;
/// - the run arrived: `final_trolley_error` ≤ [`ARRIVAL_TOLERANCE`] · |target − start|;
/// - the payload passed over every obstacle (all lie strictly between start and target,
///   so a run that arrives passes each) with a clearance ≥ 0: an obstacle the payload
///   never reached (`obstacle_clearance` entry `None`) fails;
/// - the rope and the hook kept out of every box (`min_rope_clearance`,
///   `min_hook_clearance` ≥ 0: their rows of the metric table, limit "no collision").
///
/// The residual swing is not checked: the swing limits hold over the settle window too.
/// A NaN fails.
pub fn within_limits(s: &Scenario, m: &Metrics) -> bool {
    // The limited peaks of the metric table (its clearance row is implied by `passed`).
    let limits_kept = m.broken_limits(s).is_empty();
    let travel = (s.task.target - s.task.start).abs();
    let arrived = m.final_trolley_error <= ARRIVAL_TOLERANCE * travel;
    let passed = m
        .obstacle_clearance
        .iter()
        .all(|c| c.is_some_and(|c| c >= 0.0));
    limits_kept && arrived && passed
}

/// Statistics of one metric column over the points that have a value there.
#[derive(Debug, Clone, PartialEq)]
pub struct ColumnStats {
    /// The column's name.
    pub name: String,
    /// Points with a (non-NaN) value.
    pub count: usize,
    /// Arithmetic mean (NaN when `count` is 0, as are the others).
    pub mean: f64,
    /// Nearest-rank percentiles: the p-th is the ⌈p·n/100⌉-th smallest value.
    pub p50: f64,
    /// 95th percentile.
    pub p95: f64,
    /// 99th percentile.
    pub p99: f64,
    /// Largest value.
    pub max: f64,
}

/// Statistics of a sweep: per metric column and the share of points within limits.
#[derive(Debug, Clone, PartialEq)]
pub struct Summary {
    /// Points summarized.
    pub points: usize,
    /// Points that kept every limit ([`within_limits`]; a point not planned or not
    /// simulated did not).
    pub within_limits: usize,
    /// One entry per metric column, in column order.
    pub columns: Vec<ColumnStats>,
}

impl Summary {
    /// `within_limits / points` (NaN for no points).
    pub fn within_share(&self) -> f64 {
        self.within_limits as f64 / self.points as f64
    }
}

/// The statistics of `columns` (name, one value per point, NaN where a point has none)
/// and `within` (one flag per point). NaNs are left out of a column's statistics.
pub fn summarize(columns: &[(&str, &[f64])], within: &[bool]) -> Summary {
    let stats = columns
        .iter()
        .map(|(name, values)| {
            let mut v: Vec<f64> = values.iter().copied().filter(|x| !x.is_nan()).collect();
            v.sort_by(f64::total_cmp);
            let n = v.len();
            let rank = |p: f64| {
                if n == 0 {
                    f64::NAN
                } else {
                    // ⌈p·n/100⌉ in integers (p is 50, 95 or 99): exact for every n.
                    let k = (p as usize * n).div_ceil(100).max(1);
                    v[k - 1]
                }
            };
            let mean = if n == 0 {
                f64::NAN
            } else {
                v.iter().sum::<f64>() / n as f64
            };
            ColumnStats {
                name: name.to_string(),
                count: n,
                mean,
                p50: rank(50.0),
                p95: rank(95.0),
                p99: rank(99.0),
                max: v.last().copied().unwrap_or(f64::NAN),
            }
        })
        .collect();
    Summary {
        points: within.len(),
        within_limits: within.iter().filter(|w| **w).count(),
        columns: stats,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Quantity;

    /// The metric ([`crate::simulate::METRICS`] row) checked against the limit of `q`, if
    /// any.
    fn metric_of(q: Quantity) -> Option<&'static crate::simulate::MetricSpec> {
        crate::simulate::METRICS
            .iter()
            .find(|m| m.limit == Some(crate::simulate::MetricLimit::Quantity(q)))
    }

    #[test]
    fn distributions_parse_and_print_back() {
        for (text, want) in [
            (
                " uniform( 0.3 , 0.5 )",
                Distribution::Uniform { lo: 0.3, hi: 0.5 },
            ),
            ("uniform(1,1)", Distribution::Uniform { lo: 1.0, hi: 1.0 }),
            (
                "normal(2,0.1)",
                Distribution::Normal {
                    mu: 2.0,
                    sigma: 0.1,
                },
            ),
            (
                "normal(2,0)",
                Distribution::Normal {
                    mu: 2.0,
                    sigma: 0.0,
                },
            ),
            (
                "choice(401,4001)",
                Distribution::Choice(vec![401.0, 4001.0]),
            ),
        ] {
            let d = Distribution::parse("k", text).unwrap();
            assert_eq!(d, want, "{text}");
            assert_eq!(Distribution::parse("k", &d.text()).unwrap(), d);
        }
    }

    /// Each bad value is refused in one line naming the field, its value and the rule.
    #[test]
    fn bad_distributions_name_the_field() {
        for (spec, rule) in [
            (
                "crane.sling_length=uniform(0.5,0.3)",
                "B = 0.3 must be >= A = 0.5",
            ),
            (
                "crane.sling_length=normal(0.4,-0.1)",
                "SIGMA = -0.1 must be >= 0",
            ),
            ("crane.sling_length=uniform(0.3,inf)", "`inf` is not finite"),
            ("crane.sling_length=normal(nan,1)", "`nan` is not finite"),
            ("crane.sling_length=choice()", "choice() lists no value"),
            ("crane.sling_length=choice(1,x)", "`x` is not a number"),
            (
                "crane.sling_length=beta(1,2)",
                "`beta` is not a distribution",
            ),
            (
                "crane.sling_length=uniform(1)",
                "uniform(A,B) takes two numbers",
            ),
            ("crane.sling_length=0.4", "must be uniform(A,B)"),
            (
                "crane.sling_length=uniform(-1e308,1e308)",
                "B − A overflows",
            ),
            (
                "crane.sling_length=normal(0,1e308)",
                "|MU| + 8.6·SIGMA overflows",
            ),
        ] {
            let e = Sampled::parse(spec).unwrap_err().to_string();
            let value = spec.split_once('=').unwrap().1;
            assert!(
                e.contains(&format!("crane.sling_length = {value}: ")) && e.contains(rule),
                "{spec}: {e}"
            );
            assert!(!e.contains('\n'));
        }
        let base = Scenario::paper();
        let mc = |keys: &[&str], n: usize| MonteCarlo {
            samples: n,
            seed: 1,
            keys: keys.iter().map(|k| Sampled::parse(k).unwrap()).collect(),
        };
        for (m, varied, want) in [
            (
                mc(&["crane.sling_length=uniform(0.3,0.5)"], 0),
                vec![],
                "samples = 0: must be >= 1",
            ),
            (
                mc(&["crane.sling_lenght=uniform(0.3,0.5)"], 5),
                vec![],
                "`crane.sling_lenght` is not a scenario field",
            ),
            (
                mc(&["crane.sling_length=uniform(0.3,0.5)"], 5),
                vec!["crane.sling_length"],
                "`crane.sling_length` is both sampled and varied",
            ),
            (
                mc(
                    &[
                        "crane.sling_length=uniform(0.3,0.5)",
                        "crane.sling_length=normal(0.4,0.1)",
                    ],
                    5,
                ),
                vec![],
                "sampled more than once",
            ),
            (
                mc(&["search.grid_points=uniform(401,4001)"], 5),
                vec![],
                "not a real-valued field",
            ),
            (
                mc(&["search.grid_points=choice(401,400.5)"], 5),
                vec![],
                "400.5",
            ),
        ] {
            let e = m.validate(&base, &varied).unwrap_err().to_string();
            assert!(e.contains(want), "{e}");
        }
        mc(
            &[
                "search.grid_points=choice(401,4001)",
                "crane.payload_mass=normal(2,1)",
            ],
            5,
        )
        .validate(&base, &["crane.sling_length"])
        .unwrap();
    }

    /// A sample's values depend on the seed, its index and the distributions only; the
    /// uniform stays in [A, B), a choice takes its listed values, and the first key's
    /// value is the stream's first draw.
    #[test]
    fn samples_are_drawn_from_their_own_stream() {
        let mc = MonteCarlo {
            samples: 1000,
            seed: 9,
            keys: vec![
                Sampled::parse("crane.sling_length=uniform(0.3,0.5)").unwrap(),
                Sampled::parse("crane.payload_mass=normal(2,0.5)").unwrap(),
                Sampled::parse("search.grid_points=choice(401,4001)").unwrap(),
            ],
        };
        let mut s = Stream::new(9, 7);
        let u = s.uniform_in(0.3, 0.5);
        let z = 2.0 + 0.5 * s.normal();
        let c = [401.0, 4001.0][s.index(2)];
        assert_eq!(mc.values(7), vec![u, z, c]);
        let all: Vec<Vec<f64>> = (0..1000).map(|i| mc.values(i)).collect();
        assert!(all.iter().all(|v| (0.3..0.5).contains(&v[0])));
        assert!(all.iter().all(|v| v[2] == 401.0 || v[2] == 4001.0));
        // Mean of the uniform within 5 standard errors (0.2/√12/√1000 ≈ 0.0018).
        let mean = all.iter().map(|v| v[0]).sum::<f64>() / 1000.0;
        assert!((mean - 0.4).abs() < 0.01, "{mean}");
        let other = MonteCarlo {
            seed: 10,
            ..mc.clone()
        };
        assert_ne!(other.values(7), mc.values(7));
    }

    #[test]
    fn nearest_rank_statistics() {
        let v: Vec<f64> = (1..=200).map(f64::from).collect();
        let mut with_nan = v.clone();
        with_nan.push(f64::NAN);
        let s = summarize(
            &[("a", &with_nan), ("e", &[f64::NAN])],
            &[true, false, true, true],
        );
        let a = &s.columns[0];
        assert_eq!(
            (a.count, a.mean, a.p50, a.p95, a.p99, a.max),
            (200, 100.5, 100.0, 190.0, 198.0, 200.0)
        );
        assert_eq!(s.columns[1].count, 0);
        assert!(s.columns[1].p95.is_nan() && s.columns[1].max.is_nan());
        assert_eq!((s.points, s.within_limits), (4, 3));
        assert_eq!(s.within_share(), 0.75);
        // One value: every percentile is it.
        let one = summarize(&[("b", &[3.0])], &[true]);
        assert_eq!((one.columns[0].p50, one.columns[0].p99), (3.0, 3.0));
    }

    /// Every angle, velocity and acceleration limit of the paper maps to its metric, and a
    /// peak above a limit (or a negative clearance) fails the point.
    #[test]
    fn within_limits_compares_each_limited_peak() {
        for q in Quantity::ALL {
            assert!(metric_of(q).is_some(), "{q:?}");
        }
        let s = Scenario::paper();
        let p = crate::plan(&s).unwrap();
        let opts = crate::SimOptions {
            controller: crate::Controller::Prescribed,
            ..Default::default()
        };
        let m = crate::simulate(&s, &p, &opts).unwrap().metrics;
        assert!(within_limits(&s, &m), "{m:?}");
        let mut t = s.clone();
        t.limits.payload_swing_deg = m.max_payload_swing_deg * 0.999;
        assert!(!within_limits(&t, &m));
        let mut t = s.clone();
        t.limits.min_rope_length = Some(m.min_rope_length * 1.001);
        assert!(!within_limits(&t, &m));
        let mut n = m.clone();
        (n.min_obstacle_clearance, n.obstacle_clearance) = (Some(-1e-9), vec![Some(-1e-9)]);
        assert!(!within_limits(&s, &n));
        let mut n = m.clone();
        n.max_trolley_velocity = f64::NAN;
        assert!(!within_limits(&s, &n));
    }

    /// A run is within limits only if it arrived (final trolley error within 1 % of the
    /// travel) and its payload reached every obstacle.
    #[test]
    fn within_limits_needs_arrival_and_every_obstacle_passed() {
        let s = Scenario::paper();
        let p = crate::plan(&s).unwrap();
        let opts = crate::SimOptions {
            controller: crate::Controller::Prescribed,
            ..Default::default()
        };
        let m = crate::simulate(&s, &p, &opts).unwrap().metrics;
        assert!(within_limits(&s, &m), "{m:?}");
        let travel = (s.task.target - s.task.start).abs();
        let mut n = m.clone();
        n.final_trolley_error = ARRIVAL_TOLERANCE * travel;
        assert!(within_limits(&s, &n));
        n.final_trolley_error = 1.001 * ARRIVAL_TOLERANCE * travel;
        assert!(!within_limits(&s, &n));
        n.final_trolley_error = f64::NAN;
        assert!(!within_limits(&s, &n));
        let mut n = m.clone();
        (n.min_obstacle_clearance, n.obstacle_clearance) = (None, vec![None]);
        assert!(!within_limits(&s, &n));
    }
    /// A single pendulum has no hook: its hook limits are not checked, however tight
    /// (its `*_hook_*` metrics repeat the payload's swing, 2° on the paper's task).
    #[test]
    fn within_limits_of_a_single_pendulum_ignores_the_hook_limits() {
        let mut s = Scenario::paper();
        s.crane.model = crate::scenario::CraneModel::Single;
        s.limits.hook_swing_deg = 1.0;
        s.limits.hook_swing_rate_deg = 1.0;
        let p = crate::plan(&s).unwrap();
        let opts = crate::SimOptions {
            controller: crate::Controller::Prescribed,
            ..Default::default()
        };
        let m = crate::simulate(&s, &p, &opts).unwrap().metrics;
        assert!(m.max_hook_swing_deg > 1.0, "{m:?}");
        assert!(within_limits(&s, &m), "{m:?}");
        // The payload's limit still binds.
        let mut t = s.clone();
        t.limits.payload_swing_deg = m.max_payload_swing_deg * 0.999;
        assert!(!within_limits(&t, &m));
        // The double pendulum's hook limit does.
        let mut d = s.clone();
        d.crane.model = crate::scenario::CraneModel::Double;
        assert!(!within_limits(&d, &m));
    }

    /// A run that stops short (a trolley damping of 1e4 N·s/m against `flatness_pd` on
    /// the paper's 1.5 m move: the trolley ends more than 1 m short, before the
    /// obstacle) is not within limits, although no peak exceeds a limit.
    #[test]
    fn a_run_that_never_arrived_is_not_within_limits() {
        let mut s = Scenario::paper();
        s.plant.trolley_damping = 1e4;
        let p = crate::plan(&s).unwrap();
        let opts = crate::SimOptions {
            controller: crate::Controller::FlatnessPd,
            record_every: 0,
            ..Default::default()
        };
        let m = crate::simulate(&s, &p, &opts).unwrap().metrics;
        assert!(m.final_trolley_error > 1.0, "{m:?}");
        assert_eq!(m.obstacle_clearance, vec![None]);
        assert!(!within_limits(&s, &m), "{m:?}");
    }
}
