//! Parameter sweeps: the cartesian product of axes, planned (and optionally simulated) in
//! parallel, delivered as rows in a deterministic order.
//!
//! Point `i` of axes with lengths n₀…n_{k−1} takes value index (i / Π_{j>a} n_j) mod n_a on
//! axis a (the last axis varies fastest). With a Monte Carlo ([`MonteCarlo`], N samples),
//! point `i` is sample `i mod N` of grid point `⌊i / N⌋` ([`point_of`]), its sampled values
//! drawn by [`MonteCarlo::values`]. Points are processed in chunks: each chunk is
//! computed in parallel (rayon) and handed to the sink in order, so memory stays bounded
//! by one chunk whatever the sweep size, and a sink that writes rows as they come keeps
//! every finished row if the process dies.
//!
//! [`MonteCarlo`]: crate::sample::MonteCarlo
//! [`MonteCarlo::values`]: crate::sample::MonteCarlo::values

mod axis;
mod fingerprint;
mod run;
mod schema;

pub use axis::{
    checked_point_count, point_count, point_of, point_values, total_points, validate_axes,
    validate_sweep, Axis, Values, MAX_LIST_VALUES, MAX_POINTS,
};
pub use fingerprint::{fingerprint, fingerprint_difference, fingerprint_of};
pub use run::{
    changes_plan, plan_runs, run_point, run_point_reusing, sweep, sweep_until, SweepOptions,
    CHUNK_PER_JOB, MAX_CHUNK, MAX_JOBS, PLANT_PREFIX,
};
pub use schema::{
    columns, columns_of, csv_cells, csv_line, header, header_of, Cell, Column, Kind, Row, Status,
    WITHIN_LIMITS,
};

#[cfg(test)]
mod tests {
    use std::sync::atomic::{AtomicBool, Ordering};

    use super::run::point_paths;
    use super::*;
    use crate::sample::MonteCarlo;
    use crate::scenario::Scenario;
    use crate::simulate::{simulate, SimOptions};

    #[test]
    fn a_fingerprint_of_another_shape_is_named_and_escaped() {
        let want = r#"{"dpcrane_sweep":1,"scenario":{"crane":{"g":1}}}"#;
        let d = fingerprint_difference("[]", want).unwrap();
        assert!(d.starts_with("the fingerprint is [] in the file"), "{d}");
        let d = fingerprint_difference(
            r#"{"dpcrane_sweep":1,"scenario":{"crane":{"g\u001b[31m":1}}}"#,
            want,
        )
        .unwrap();
        assert!(!d.contains('\u{1b}') && d.contains("g\\u{1b}[31m"), "{d}");
    }

    #[test]
    fn listed_axis_values_must_be_finite() {
        let base = Scenario::paper();
        for bad in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
            let axes = [Axis::list("crane.payload_mass", vec![1.0, bad])];
            let e = validate_axes(&base, &axes).unwrap_err().to_string();
            assert!(
                e.contains("crane.payload_mass = ") && e.contains("axis values must be finite"),
                "{e}"
            );
        }
        let ok = [Axis::list("crane.payload_mass", vec![1.0, 2.0])];
        assert!(validate_axes(&base, &ok).is_ok());
    }

    /// Every value of every axis is checked, not only the first: a fraction anywhere in a
    /// list or a range over a count field is refused, naming it; a range of integers over
    /// a count field passes.
    #[test]
    fn every_axis_value_is_checked() {
        let base = Scenario::paper();
        for (spec, bad) in [
            ("search.grid_points=401,4001,100.5", "100.5"),
            ("search.grid_points=401:402:3", "401.5"),
            (
                "crane.payload_mass=1,2;search.grid_points=401,100.5",
                "100.5",
            ),
        ] {
            let axes: Vec<Axis> = spec.split(';').map(|a| Axis::parse(a).unwrap()).collect();
            let e = validate_axes(&base, &axes).unwrap_err().to_string();
            assert!(
                e.contains("search.grid_points") && e.contains(bad),
                "{spec}: {e}"
            );
        }
        for ok in [
            "search.grid_points=401:403:3",
            "search.grid_points=401,4001",
        ] {
            assert!(
                validate_axes(&base, &[Axis::parse(ok).unwrap()]).is_ok(),
                "{ok}"
            );
        }
    }

    /// Splits one CSV line as RFC 4180 reads it (quotes doubled inside quoted fields).
    fn split_csv(line: &str) -> Vec<String> {
        let line = line.strip_suffix('\n').unwrap();
        let (mut out, mut cur, mut quoted) = (Vec::new(), String::new(), false);
        let mut chars = line.chars().peekable();
        while let Some(c) = chars.next() {
            match c {
                '"' if quoted && chars.peek() == Some(&'"') => {
                    cur.push('"');
                    chars.next();
                }
                '"' => quoted = !quoted,
                ',' if !quoted => out.push(std::mem::take(&mut cur)),
                _ => cur.push(c),
            }
        }
        out.push(cur);
        out
    }

    /// A row's cells have the kinds of the schema's columns, one per column, and its CSV
    /// line reads back to them: numbers to the same bits, counts and text as written,
    /// empty cells as empty fields (rows ok, invalid, infeasible and diverged; errors
    /// with commas and quotes).
    #[test]
    fn cells_follow_the_schema_and_read_back_from_csv() {
        let base = Scenario::paper();
        let axes = vec![
            Axis::parse("crane.payload_mass=-1,1").unwrap(),
            Axis::parse("search.upper=1,20").unwrap(),
        ];
        let schema = columns(&axes, true);
        assert_eq!(
            schema.iter().map(|c| c.name.clone()).collect::<Vec<_>>(),
            header(&axes, true)
        );
        let mut statuses = std::collections::BTreeSet::new();
        // A step of 0.5 s makes the simulation diverge (behind force caps that never bind,
        // which switch off the step check that refuses it up front).
        let mut capped = base.clone();
        capped.control.max_trolley_force = Some(1e300);
        capped.control.max_hoist_force = Some(1e300);
        for (base, dt) in [(&base, SimOptions::default().dt), (&capped, 0.5)] {
            let opts = SweepOptions {
                simulate: Some(SimOptions {
                    dt,
                    ..Default::default()
                }),
                ..Default::default()
            };
            for i in 0..point_count(&axes) {
                let row = run_point(base, &axes, i, &opts);
                statuses.insert(row.status.name());
                let cells = row.cells(true);
                assert_eq!(cells.len(), schema.len());
                let fields = split_csv(&row.csv(true));
                assert_eq!(fields.len(), schema.len(), "{fields:?}");
                for ((col, cell), field) in schema.iter().zip(&cells).zip(&fields) {
                    match (col.kind, cell) {
                        (Kind::Number, Cell::Number(v)) => {
                            assert_eq!(field.parse::<f64>().unwrap().to_bits(), v.to_bits())
                        }
                        (Kind::Integer, Cell::Integer(n)) => assert_eq!(field, &n.to_string()),
                        (Kind::Text, Cell::Text(t)) => assert_eq!(field, t),
                        (_, Cell::Empty) => assert_eq!(field, ""),
                        (k, c) => panic!("column {} ({}) holds {c:?}", col.name, k.name()),
                    }
                }
            }
        }
        assert_eq!(statuses.len(), 4, "{statuses:?}");
    }

    #[test]
    fn axes_parse_ranges_and_lists() {
        let a = Axis::parse("crane.payload_mass=1:5:5").unwrap();
        let got: Vec<f64> = (0..a.values.len()).map(|i| a.values.get(i)).collect();
        assert_eq!(got, vec![1.0, 2.0, 3.0, 4.0, 5.0]);
        let b = Axis::parse("limits.payload_swing_deg=1.5, 2,3").unwrap();
        assert_eq!(b.values, Values::List(vec![1.5, 2.0, 3.0]));
        for bad in [
            "crane.payload_mass",
            "=1,2",
            "x=1:2",
            "x=1:2:0",
            "x=a,b",
            "x=1:2:z",
            "x=nan",
        ] {
            assert!(Axis::parse(bad).is_err(), "{bad}");
        }
    }

    #[test]
    fn product_order_is_last_axis_fastest() {
        let axes = vec![
            Axis::list("a", vec![1.0, 2.0]),
            Axis::list("b", vec![10.0, 20.0, 30.0]),
        ];
        assert_eq!(point_count(&axes), 6);
        assert_eq!(point_values(&axes, 0), vec![1.0, 10.0]);
        assert_eq!(point_values(&axes, 2), vec![1.0, 30.0]);
        assert_eq!(point_values(&axes, 3), vec![2.0, 10.0]);
    }

    /// Rows computed with the worker's reused grid equal rows planned afresh, field for
    /// field, over axes that keep the grid (masses, gravity, limits) and axes that change
    /// it (sling length, obstacle height, grid size), including invalid and infeasible
    /// points between them.
    #[test]
    fn reused_grid_gives_the_rows_of_fresh_plans() {
        let base = Scenario::paper();
        let axes = vec![
            Axis::parse("crane.sling_length=0.3,0.4").unwrap(),
            Axis::parse("task.obstacle_top=1.1,1.2").unwrap(),
            Axis::parse("search.grid_points=401,4001").unwrap(),
            Axis::parse("crane.payload_mass=-1,1,2").unwrap(),
            Axis::parse("crane.gravity=9.79,9.81").unwrap(),
            Axis::parse("limits.payload_swing_deg=0.2,1.5,2").unwrap(),
        ];
        let opts = SweepOptions {
            chunk: 7,
            ..Default::default()
        };
        let mut rows = Vec::new();
        sweep(&base, &axes, &opts, 0, |r| {
            rows.push(r);
            Ok::<(), ()>(())
        })
        .unwrap();
        assert_eq!(rows.len(), point_count(&axes));
        let mut statuses = std::collections::BTreeSet::new();
        for r in &rows {
            let fresh = run_point(&base, &axes, r.index, &opts);
            assert_eq!(r.csv(false), fresh.csv(false), "point {}", r.index);
            statuses.insert(r.status.name());
        }
        assert_eq!(statuses.len(), 3, "{statuses:?}");
    }

    #[test]
    fn sweep_rows_come_in_order_with_statuses() {
        let base = Scenario::paper();
        let axes = vec![
            Axis::parse("crane.payload_mass=-1,1,2").unwrap(),
            Axis::parse("search.upper=1,20").unwrap(),
        ];
        let mut rows = Vec::new();
        let n = sweep(
            &base,
            &axes,
            &SweepOptions {
                chunk: 4,
                ..Default::default()
            },
            0,
            |r| {
                rows.push(r);
                Ok::<(), ()>(())
            },
        )
        .unwrap();
        assert_eq!(n, 6);
        let st: Vec<&str> = rows.iter().map(|r| r.status.name()).collect();
        assert_eq!(
            st,
            vec!["invalid", "invalid", "infeasible", "ok", "infeasible", "ok"]
        );
        assert!(rows.iter().enumerate().all(|(i, r)| r.index == i));
        assert!(rows[0].error.contains("crane.payload_mass = -1"));
        let h = header(&axes, false);
        assert!(rows.iter().all(|r| r.cells(false).len() == h.len()));
    }

    /// Ranges are generated on demand (a 10¹²-point axis takes no memory and gives the
    /// values of the formula), counts past [`MAX_POINTS`] and products past it are
    /// refused, and so are ranges whose points overflow (issue 16.3, 16.12).
    /// Ranges are `numpy.linspace` bit for bit (issue 30 item 8): the bits below are
    /// numpy 2's `np.linspace(START, STOP, COUNT)[i]` (each case has values that the
    /// formula `start + (stop − start) · i / (count − 1)` rounds differently).
    #[test]
    fn ranges_are_numpy_linspace_bit_for_bit() {
        let cases: [(&str, &[(usize, u64)]); 4] = [
            (
                "0.5:5.0:20",
                &[
                    (0, 0x3fe0000000000000),
                    (1, 0x3fe79435e50d7943),
                    (2, 0x3fef286bca1af286),
                    (3, 0x3ff35e50d79435e5),
                    (4, 0x3ff7286bca1af286),
                    (5, 0x3ffaf286bca1af28),
                    (6, 0x3ffebca1af286bca),
                    (7, 0x4001435e50d79436),
                    (8, 0x4003286bca1af286),
                    (9, 0x40050d79435e50d7),
                    (10, 0x4006f286bca1af28),
                    (11, 0x4008d79435e50d79),
                    (12, 0x400abca1af286bca),
                    (13, 0x400ca1af286bca1b),
                    (14, 0x400e86bca1af286b),
                    (15, 0x401035e50d79435e),
                    (16, 0x4011286bca1af286),
                    (17, 0x40121af286bca1af),
                    (18, 0x40130d79435e50d7),
                    (19, 0x4014000000000000),
                ],
            ),
            (
                "1.0:2.0:100",
                &[
                    (19, 0x3ff31219dbcc4868),
                    (33, 0x3ff5555555555556),
                    (46, 0x3ff76f31219dbcc5),
                    (98, 0x3fffd6a052bf5a82),
                    (99, 0x4000000000000000),
                ],
            ),
            (
                "0.001:1.0:1000",
                &[
                    (9, 0x3f847ae147ae147c),
                    (13, 0x3f8cac083126e97a),
                    (18, 0x3f9374bc6a7ef9dc),
                    (500, 0x3fe0083126e978d5),
                    (998, 0x3feff7ced916872b),
                    (999, 0x3ff0000000000000),
                ],
            ),
            (
                "0.3:0.3:4",
                &[(1, 0x3fd3333333333333), (3, 0x3fd3333333333333)],
            ),
        ];
        for (range, want) in cases {
            let a = Axis::parse(&format!("crane.payload_mass={range}")).unwrap();
            for &(i, bits) in want {
                let got = a.values.get(i);
                assert_eq!(
                    got.to_bits(),
                    bits,
                    "{range}[{i}] = {got:e}, numpy {:e}",
                    f64::from_bits(bits)
                );
            }
        }
    }

    #[test]
    fn huge_and_non_finite_ranges() {
        let a = Axis::parse("crane.payload_mass=1:2:1000000000000").unwrap();
        assert_eq!(a.values.len(), 1_000_000_000_000);
        assert_eq!(a.values.get(0), 1.0);
        assert_eq!(a.values.get(999_999_999_999), 2.0);
        let base = Scenario::paper();
        validate_axes(&base, std::slice::from_ref(&a)).unwrap();
        for bad in [
            "crane.payload_mass=1:2:1000000000001",
            "crane.payload_mass=1:2:18446744073709551615",
            "crane.payload_mass=1:2:99999999999999999999999999",
            "crane.payload_mass=1e308:-1e308:3",
            "crane.payload_mass=-1.7e308:1.7e308:2",
        ] {
            let e = Axis::parse(bad).unwrap_err().to_string();
            assert!(e.contains("vary") && e.contains(bad), "{bad}: {e}");
        }
        // Wide ends of opposite sign are fine while STOP − START is finite: numpy's
        // i · step + start never forms (STOP − START) · i.
        let wide = Axis::parse("crane.payload_mass=1e300:-1e300:1000000000000").unwrap();
        assert_eq!(
            wide.values.get(999_999_999_998),
            1e300 - 999_999_999_998.0 * (2e300 / 999_999_999_999.0)
        );
        assert!(wide.values.get(999_999_999_998).is_finite());
        // Two axes of 2^32 points: the product passes the cap.
        let two = vec![
            Axis::parse("crane.payload_mass=1:2:4294967296").unwrap(),
            Axis::parse("crane.hook_mass=1:2:4294967296").unwrap(),
        ];
        let e = validate_axes(&base, &two).unwrap_err().to_string();
        assert!(e.contains("18446744073709551616 points"), "{e}");
        assert_eq!(point_count(&two), usize::MAX);
    }

    /// A chunk of usize::MAX with a start past 0 delivers exactly the remaining points
    /// once each (issue 16.5: `next + chunk` overflowed).
    #[test]
    fn chunk_and_start_arithmetic_is_checked() {
        let base = Scenario::paper();
        let axes = vec![Axis::parse("crane.payload_mass=-1:-2:10").unwrap()];
        for (start, chunk) in [
            (3, usize::MAX),
            (9, usize::MAX - 1),
            (usize::MAX, 1),
            (0, 0),
        ] {
            let mut idx = Vec::new();
            let n = sweep(
                &base,
                &axes,
                &SweepOptions {
                    chunk,
                    ..Default::default()
                },
                start,
                |r| {
                    idx.push(r.index);
                    Ok::<(), ()>(())
                },
            )
            .unwrap();
            let want: Vec<usize> = (start.min(10)..10).collect();
            assert_eq!(idx, want, "start {start} chunk {chunk}");
            assert_eq!(n, want.len());
        }
    }

    /// A set stop flag ends the sweep before the next chunk: rows already delivered stay,
    /// no later row comes.
    #[test]
    fn stop_flag_ends_the_sweep() {
        let base = Scenario::paper();
        let axes = vec![Axis::parse("crane.payload_mass=-1:-2:100").unwrap()];
        let stop = AtomicBool::new(false);
        let opts = SweepOptions {
            chunk: 10,
            ..Default::default()
        };
        let mut seen = 0;
        let n = sweep_until(&base, &axes, &opts, 0, &stop, |_| {
            seen += 1;
            if seen == 25 {
                stop.store(true, Ordering::Relaxed);
            }
            Ok::<(), ()>(())
        })
        .unwrap();
        assert_eq!((n, seen), (30, 30));
    }

    fn monte_carlo(samples: usize, seed: u64, keys: &[&str]) -> MonteCarlo {
        MonteCarlo {
            samples,
            seed,
            keys: keys
                .iter()
                .map(|k| crate::sample::Sampled::parse(k).unwrap())
                .collect(),
        }
    }

    fn collect(base: &Scenario, axes: &[Axis], opts: &SweepOptions, start: usize) -> Vec<Row> {
        let mut rows = Vec::new();
        sweep(base, axes, opts, start, |r| {
            rows.push(r);
            Ok::<(), ()>(())
        })
        .unwrap();
        rows
    }

    /// A Monte Carlo mixed with a grid axis: grid point `i / N`, sample `i % N`; each
    /// row equals the point planned afresh, and the rows are the same for every chunk
    /// size, thread count and start (the values depend on seed, index and distributions
    /// only); the columns follow the schema.
    #[test]
    fn monte_carlo_rows_are_reproducible_and_ordered() {
        let base = Scenario::paper();
        let axes = vec![Axis::parse("limits.payload_swing_deg=1.5,2").unwrap()];
        let mc = monte_carlo(
            3,
            11,
            &[
                "crane.sling_length=uniform(0.3,0.5)",
                "crane.payload_mass=choice(0.5,1,5)",
            ],
        );
        assert_eq!(validate_sweep(&base, &axes, Some(&mc)).unwrap(), 6);
        let opts = SweepOptions {
            simulate: Some(SimOptions::default()),
            chunk: 4,
            monte_carlo: Some(mc.clone()),
        };
        let rows = collect(&base, &axes, &opts, 0);
        assert_eq!(rows.len(), 6);
        let h = header_of(&axes, Some(&mc), true);
        assert_eq!(
            &h[..4],
            [
                "limits.payload_swing_deg",
                "sample",
                "crane.sling_length",
                "crane.payload_mass"
            ]
        );
        assert_eq!(h.last().map(String::as_str), Some(WITHIN_LIMITS));
        for (i, r) in rows.iter().enumerate() {
            assert_eq!((r.index, r.sample), (i, Some(i % 3)));
            assert_eq!(r.values, vec![[1.5, 2.0][i / 3]]);
            assert_eq!(r.sampled, mc.values(i % 3));
            assert_eq!(r.status, Status::Ok, "{}", r.error);
            assert_eq!(r.cells(true).len(), h.len());
            let fresh = run_point(&base, &axes, i, &opts);
            assert_eq!(r.csv(true), fresh.csv(true));
        }
        // Common random numbers: both grid points see the same samples.
        assert_eq!(rows[0].sampled, rows[3].sampled);
        assert_ne!(rows[0].sampled, rows[1].sampled);
        for (threads, chunk, start) in [(1, 1, 0), (3, 5, 2), (2, 1 << 20, 5)] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let o = SweepOptions {
                chunk,
                ..opts.clone()
            };
            let again = pool.install(|| collect(&base, &axes, &o, start));
            let want: Vec<String> = rows[start..].iter().map(|r| r.csv(true)).collect();
            let got: Vec<String> = again.iter().map(|r| r.csv(true)).collect();
            assert_eq!(got, want, "{threads} threads, chunk {chunk}, start {start}");
        }
        let other = SweepOptions {
            monte_carlo: Some(MonteCarlo {
                seed: 12,
                ..mc.clone()
            }),
            ..opts.clone()
        };
        assert_ne!(collect(&base, &axes, &other, 0)[0].sampled, rows[0].sampled);
    }

    /// The reuse rule on its own: consecutive points share a plan exactly when they
    /// differ only under `plant.`; a `crane.` or `limits.` change starts a new run.
    #[test]
    fn plan_runs_join_points_that_differ_only_in_the_plant() {
        assert!(changes_plan("crane.sling_length") && changes_plan("limits.plant"));
        assert!(!changes_plan("plant.sling_length"));
        let paths = [
            "crane.payload_mass",
            "plant.sling_length",
            "plant.wind_force",
        ];
        let points = vec![
            vec![1.0, 0.3, 0.0],
            vec![1.0, 0.4, 0.5],
            vec![1.0, 0.5, 1.0],
            vec![2.0, 0.5, 1.0],
            vec![2.0, 0.3, 1.0],
            vec![1.0, 0.3, 1.0],
            vec![-0.0, 0.3, 1.0],
            vec![0.0, 0.3, 1.0],
        ];
        assert_eq!(
            plan_runs(&paths, &points),
            vec![0..3, 3..5, 5..6, 6..7, 7..8]
        );
        assert_eq!(plan_runs(&paths, &[]), Vec::<std::ops::Range<usize>>::new());
        let crane_only = ["crane.payload_mass", "crane.sling_length"];
        let pts = vec![vec![1.0, 0.3], vec![1.0, 0.4], vec![1.0, 0.4]];
        assert_eq!(plan_runs(&crane_only, &pts), vec![0..1, 1..3]);
    }

    /// Points that share a plan (here: equal values, a one-value choice) are planned once
    /// and simulated each, and give the rows of fresh plans, invalid points included.
    #[test]
    fn a_shared_plan_gives_the_rows_of_fresh_plans() {
        let base = Scenario::paper();
        let axes = vec![Axis::parse("crane.payload_mass=-1,1").unwrap()];
        let mc = monte_carlo(4, 3, &["crane.sling_length=choice(0.4)"]);
        let paths = point_paths(&axes, Some(&mc));
        let points: Vec<Vec<f64>> = (0..8)
            .map(|i| {
                let mut v = point_values(&axes, i / 4);
                v.extend(mc.values(i % 4));
                v
            })
            .collect();
        assert_eq!(plan_runs(&paths, &points), vec![0..4, 4..8]);
        let opts = SweepOptions {
            simulate: Some(SimOptions::default()),
            chunk: 8,
            monte_carlo: Some(mc),
        };
        let rows = collect(&base, &axes, &opts, 0);
        let st: Vec<&str> = rows.iter().map(|r| r.status.name()).collect();
        assert_eq!(
            st,
            ["invalid", "invalid", "invalid", "invalid", "ok", "ok", "ok", "ok"]
        );
        for r in &rows {
            assert_eq!(
                r.csv(true),
                run_point(&base, &axes, r.index, &opts).csv(true)
            );
        }
        assert!(rows[4].within_limits.is_some());
    }

    /// The Monte Carlo is part of the fingerprint (samples, seed, distributions); a grid
    /// sweep's fingerprint has no `monte_carlo` key.
    #[test]
    fn fingerprints_cover_the_monte_carlo() {
        let base = Scenario::paper();
        let axes = vec![];
        let mc = monte_carlo(10, 1, &["crane.sling_length=uniform(0.3,0.5)"]);
        let a = fingerprint_of(&base, &axes, Some(&mc), None);
        assert_eq!(
            fingerprint_of(&base, &axes, None, None),
            fingerprint(&base, &axes, None)
        );
        assert!(!fingerprint(&base, &axes, None).contains("monte_carlo"));
        for (other, want) in [
            (
                MonteCarlo {
                    samples: 11,
                    ..mc.clone()
                },
                "monte_carlo.samples is 10 in the file but 11",
            ),
            (
                MonteCarlo {
                    seed: 2,
                    ..mc.clone()
                },
                "monte_carlo.seed is 1 in the file but 2",
            ),
            (
                monte_carlo(10, 1, &["crane.sling_length=uniform(0.3,0.6)"]),
                "monte_carlo.keys.0 is \"crane.sling_length=uniform(0.3,0.5)\" in the file",
            ),
        ] {
            let d = fingerprint_difference(&a, &fingerprint_of(&base, &axes, Some(&other), None))
                .unwrap();
            assert!(d.contains(want), "{d}");
        }
        let d = fingerprint_difference(&fingerprint(&base, &axes, None), &a).unwrap();
        assert!(d.contains("monte_carlo is null in the file"), "{d}");
    }

    /// The fingerprint names what differs: base field, simulation option, axis.
    #[test]
    fn fingerprints_name_the_difference() {
        let base = Scenario::paper();
        let axes = vec![Axis::parse("crane.payload_mass=1:2:3").unwrap()];
        let a = fingerprint(&base, &axes, None);
        assert_eq!(fingerprint_difference(&a, &a), None);
        let mut g = base.clone();
        g.crane.gravity = 3.0;
        let d = fingerprint_difference(&a, &fingerprint(&g, &axes, None)).unwrap();
        assert!(
            d.contains("scenario.crane.gravity is 9.8 in the file but 3"),
            "{d}"
        );
        let o = SimOptions::default();
        let d = fingerprint_difference(&a, &fingerprint(&base, &axes, Some(&o))).unwrap();
        assert!(d.starts_with("simulate is null in the file"), "{d}");
        let other = vec![Axis::parse("crane.payload_mass=1:2:4").unwrap()];
        let d = fingerprint_difference(&a, &fingerprint(&base, &other, None)).unwrap();
        assert!(d.contains("axes.0.count is 3 in the file but 4"), "{d}");
    }
    /// Each Monte Carlo sample runs in its own gust record, `plant.seed` =
    /// [`MonteCarlo::plant_seed`]: the samples of a gusty sweep differ although no key
    /// moves the plant, a sample equals the plain run at its derived seed bit for bit, the
    /// rows are the same for any chunk size, and a `plant.seed` axis is used as given.
    #[test]
    fn monte_carlo_samples_get_their_own_gust_records() {
        let mut base = Scenario::paper();
        base.plant.gust_intensity = 1.0;
        let mc = MonteCarlo {
            samples: 3,
            seed: 11,
            keys: vec![crate::sample::Sampled::parse("plant.wind_force=uniform(0,0)").unwrap()],
        };
        let sim = SimOptions {
            record_every: 0,
            ..SimOptions::default()
        };
        let opts = |chunk| SweepOptions {
            simulate: Some(sim.clone()),
            chunk,
            monte_carlo: Some(mc.clone()),
        };
        let rows = |axes: &[Axis], chunk| {
            let mut rows = Vec::new();
            sweep::<()>(&base, axes, &opts(chunk), 0, |r| {
                rows.push(r);
                Ok(())
            })
            .unwrap();
            rows
        };
        let swing = |r: &Row| r.metrics.as_ref().unwrap().max_payload_swing_deg;
        let a = rows(&[], 4096);
        assert_eq!(a.len(), 3);
        assert!(swing(&a[0]) != swing(&a[1]) && swing(&a[1]) != swing(&a[2]));
        let seeds: Vec<u64> = (0..3).map(|i| mc.plant_seed(i)).collect();
        assert!(seeds[0] != seeds[1] && seeds.iter().all(|s| *s < 1 << 53));
        let p = crate::plan(&base).unwrap();
        for (i, r) in a.iter().enumerate() {
            let mut s = base.clone();
            s.plant.seed = seeds[i];
            let m = simulate(&s, &p, &sim).unwrap().metrics;
            assert_eq!(r.metrics.as_ref(), Some(&m), "sample {i}");
        }
        let b = rows(&[], 1);
        assert_eq!(
            a.iter().map(|r| r.csv(true)).collect::<Vec<_>>(),
            b.iter().map(|r| r.csv(true)).collect::<Vec<_>>()
        );
        // A `plant.seed` axis is used as given: the samples of one seed share its record.
        let axes = [Axis::list("plant.seed", vec![5.0, 6.0])];
        let c = rows(&axes, 4096);
        assert_eq!(c.len(), 6);
        assert!(swing(&c[0]) == swing(&c[1]) && swing(&c[1]) == swing(&c[2]));
        assert!(swing(&c[0]) != swing(&c[3]));
        let mut s = base.clone();
        s.plant.seed = 5;
        let m = simulate(&s, &p, &sim).unwrap().metrics;
        assert_eq!(c[0].metrics.as_ref(), Some(&m));
    }
}
