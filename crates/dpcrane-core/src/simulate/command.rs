//! A trolley and rope command that is not a plan ([`Command`]) and its run under
//! `prescribed` on the scenario's plant ([`simulate_command`]).
//!
//! Why: a baseline (an input-shaped move, another planner's output) is judged with the
//! same integrator, `[plant]` and metrics as a plan only if the simulator can follow it.
//! A command is samples (t_k, x, ẋ, ẍ, l1, l̇1, l̈1) at strictly increasing times from
//! t_0 = 0; between two samples each coordinate is the quintic Hermite polynomial that
//! matches the value, rate and acceleration at both ends (C² and exact for any
//! polynomial of degree ≤ 5); from the last sample t_N on the command holds x(t_N),
//! l1(t_N) at rest. The run is that of `prescribed` on a plan
//! (trolley and rope kinematic, the swing integrated from the hanging rest state), with T*
//! = t_N: the residual metrics are measured from t_N, and `final_trolley_error` against
//! x(t_N). A command has no planned swing, payload path or feedforward forces: those
//! reference columns of the recorded series are 0.

use super::drive::{Drive, Env, Loaded, Prescribed};
use super::metrics;
use super::options::{Controller, SimOptions};
use super::rk4::Run;
use super::series::{RowSink, Simulation};
use super::state::{for_model, ForModel, SimModel};
use super::{plant_of, Gusts};
use crate::dynamics::Params;
use crate::error::{format_value, Error, Result, Violation};
use crate::plan::{Reference, ReferenceBlock};
use crate::scenario::Scenario;
use crate::simd::multiversion;

/// A prescribed trolley and rope motion: samples of x, ẋ, ẍ and l1, l̇1, l̈1 at strictly
/// increasing times from 0, interpolated by quintic Hermite polynomials (module docs).
#[derive(Debug, Clone, PartialEq)]
pub struct Command {
    t: Vec<f64>,
    x: Vec<[f64; 3]>,
    l1: Vec<[f64; 3]>,
}

impl Command {
    /// The command of the samples `t` (s), `x`, `xdot`, `xddot` (m, m/s, m/s²) and `l1`,
    /// `l1dot`, `l1ddot`. Refused ([`Error::Invalid`], naming the argument, e.g. `t[3]`):
    /// fewer than 2 samples, arrays of another length than `t`, a non-finite value,
    /// t_0 ≠ 0, times not strictly increasing, a rope length l1 ≤ 0.
    pub fn new(
        t: &[f64],
        x: &[f64],
        xdot: &[f64],
        xddot: &[f64],
        l1: &[f64],
        l1dot: &[f64],
        l1ddot: &[f64],
    ) -> Result<Self> {
        let n = t.len();
        let invalid = |field: String, value: String, rule: String| {
            Error::Invalid(vec![Violation { field, value, rule }])
        };
        if n < 2 {
            return Err(invalid(
                "t".into(),
                format!("{n} samples"),
                "must hold at least 2 samples".into(),
            ));
        }
        let named = [
            ("t", t),
            ("x", x),
            ("xdot", xdot),
            ("xddot", xddot),
            ("l1", l1),
            ("l1dot", l1dot),
            ("l1ddot", l1ddot),
        ];
        for (name, a) in named {
            if a.len() != n {
                return Err(invalid(
                    name.into(),
                    format!("{} samples", a.len()),
                    format!("must hold as many samples as t ({n})"),
                ));
            }
            if let Some(i) = a.iter().position(|v| !v.is_finite()) {
                return Err(invalid(
                    format!("{name}[{i}]"),
                    format_value(a[i]),
                    "must be finite".into(),
                ));
            }
        }
        if t[0] != 0.0 {
            return Err(invalid(
                "t[0]".into(),
                format_value(t[0]),
                "must be 0".into(),
            ));
        }
        if let Some(i) = (1..n).find(|&i| t[i] <= t[i - 1]) {
            return Err(invalid(
                format!("t[{i}]"),
                format_value(t[i]),
                format!(
                    "must be > t[{}] = {} (times strictly increasing)",
                    i - 1,
                    format_value(t[i - 1])
                ),
            ));
        }
        if let Some(i) = l1.iter().position(|&v| v <= 0.0) {
            return Err(invalid(
                format!("l1[{i}]"),
                format_value(l1[i]),
                "must be > 0".into(),
            ));
        }
        Ok(Self {
            t: t.to_vec(),
            x: (0..n).map(|i| [x[i], xdot[i], xddot[i]]).collect(),
            l1: (0..n).map(|i| [l1[i], l1dot[i], l1ddot[i]]).collect(),
        })
    }

    /// The time of the last sample, s: the command's T*.
    pub fn duration(&self) -> f64 {
        self.t[self.t.len() - 1]
    }

    /// (x, ẋ, ẍ) and (l1, l̇1, l̈1) at time t: the interpolant between the samples around t,
    /// the first sample before 0 and the last one at rest from [`Command::duration`] on.
    pub fn at(&self, t: f64) -> ([f64; 3], [f64; 3]) {
        let last = self.t.len() - 1;
        if t >= self.t[last] {
            let (x, l) = (self.x[last], self.l1[last]);
            return ([x[0], 0.0, 0.0], [l[0], 0.0, 0.0]);
        }
        if t <= 0.0 {
            return (self.x[0], self.l1[0]);
        }
        // The interval [t_k, t_k+1) holding t (t_0 = 0 < t < t_N).
        let k = self.t.partition_point(|&v| v <= t) - 1;
        let h = self.t[k + 1] - self.t[k];
        let s = (t - self.t[k]) / h;
        (
            hermite5(self.x[k], self.x[k + 1], h, s),
            hermite5(self.l1[k], self.l1[k + 1], h, s),
        )
    }

    /// The reference of the `prescribed` drive at time t: [`Command::at`], hanging at rest.
    fn reference(&self, t: f64) -> Reference {
        let (x, l1) = self.at(t);
        Reference {
            x,
            l1,
            ..Reference::default()
        }
    }
}

/// Value, rate and acceleration at s ∈ [0, 1) of the quintic on an interval of length h
/// with value, rate and acceleration `a` at its start and `b` at its end.
fn hermite5(a: [f64; 3], b: [f64; 3], h: f64, s: f64) -> [f64; 3] {
    let (p, v0, a0, v1, a1) = (b[0] - a[0], h * a[1], h * h * a[2], h * b[1], h * h * b[2]);
    let c = [
        a[0],
        v0,
        0.5 * a0,
        10.0 * p - 6.0 * v0 - 4.0 * v1 - 1.5 * a0 + 0.5 * a1,
        -15.0 * p + 8.0 * v0 + 7.0 * v1 + 1.5 * a0 - a1,
        6.0 * p - 3.0 * v0 - 3.0 * v1 - 0.5 * a0 + 0.5 * a1,
    ];
    let value = c[0] + s * (c[1] + s * (c[2] + s * (c[3] + s * (c[4] + s * c[5]))));
    let rate = c[1] + s * (2.0 * c[2] + s * (3.0 * c[3] + s * (4.0 * c[4] + s * 5.0 * c[5])));
    let acc = 2.0 * c[2] + s * (6.0 * c[3] + s * (12.0 * c[4] + s * 20.0 * c[5]));
    [value, rate / h, acc / (h * h)]
}

/// Simulates `command` on the plant of `scenario` (its `[plant]`: masses, sling, damping,
/// wind, gusts, initial swing) under `prescribed`, with the options' `dt`, `settle`
/// (after the command's last sample), `duration` and `record_every`; the metrics are those
/// of [`super::simulate`] (module docs). Errors: invalid options or a controller other
/// than `prescribed` ([`Error::Invalid`]), [`Error::Diverged`] as for a plan.
pub fn simulate_command(
    scenario: &Scenario,
    command: &Command,
    opts: &SimOptions,
) -> Result<Simulation> {
    crate::cancel::guarded(|| {
        scenario.validate()?;
        if opts.controller != Controller::Prescribed {
            return Err(Error::Invalid(vec![Violation {
                field: "controller".into(),
                value: opts.controller.to_string(),
                rule: "must be prescribed for a command".into(),
            }]));
        }
        opts.validate_span(command.duration(), "command's duration")?;
        for_model(
            scenario.crane.model,
            RunCommand {
                scenario,
                command,
                opts,
            },
        )
    })
}

/// One command run's arguments, handed to the model picked ([`for_model`]).
struct RunCommand<'a> {
    scenario: &'a Scenario,
    command: &'a Command,
    opts: &'a SimOptions,
}

impl ForModel for RunCommand<'_> {
    type Out = Result<Simulation>;

    fn run<M: SimModel<S>, const S: usize>(self) -> Result<Simulation> {
        let RunCommand {
            scenario: s,
            command: c,
            opts: o,
        } = self;
        if s.plant.loaded() {
            command_with::<Loaded<Prescribed<M>>, S>(s, c, o)
        } else {
            command_with::<Prescribed<M>, S>(s, c, o)
        }
    }
}

multiversion! {
    /// The run of a command under drive `D`, in the process's SIMD path.
    fn command_with<D: Drive<S>, const S: usize>(
        scenario: &Scenario,
        command: &Command,
        opts: &SimOptions,
    ) -> Result<Simulation> {
        command_with_inline::<D, S>(scenario, command, opts)
    }
}

#[inline(always)]
fn command_with_inline<D: Drive<S>, const S: usize>(
    scenario: &Scenario,
    command: &Command,
    opts: &SimOptions,
) -> Result<Simulation> {
    let (p, loads, swing) = plant_of(scenario);
    let pl = &scenario.plant;
    let dt = opts.dt;
    let half = 0.5 * dt;
    let tt = command.duration();
    let duration = opts.duration.unwrap_or(tt + opts.settle);
    let steps = (duration / dt).ceil() as usize;
    let record = opts.record_every;
    let env = Env::<D::M, S>::new(&p, &Params::from(&scenario.crane), &scenario.control, loads);
    let r0 = command.reference(0.0);
    let mut run: Run<'_, D::M, S> = Run {
        sink: None::<RowSink<'_>>,
        env,
        wind: pl.wind_force,
        gusts: (pl.gust_intensity > 0.0)
            .then(|| Gusts::new(pl.gust_intensity, pl.gust_time_constant, dt, pl.seed)),
        dt,
        steps,
        z: D::M::initial(&r0, swing),
        acc: metrics::Accumulator::new(scenario, tt),
        rows: Vec::with_capacity(steps.checked_div(record).map_or(0, |n| n + 2)),
        record,
        next_record: if record > 0 { 0 } else { usize::MAX },
    };
    let mut blk = ReferenceBlock::<3>::new();
    blk.set(0, &r0);
    for n in 0..=steps {
        let k = 2 * n;
        blk.set(1, &command.reference((k + 1) as f64 * half));
        blk.set(2, &command.reference((k + 2) as f64 * half));
        run.step::<D, 3>(n, &blk, 0)?;
        let end = blk.get(2);
        blk.set(0, &end);
    }
    let target = command.at(tt).0[0];
    Ok(Simulation {
        rows: run.rows,
        metrics: run.acc.finish_at(target),
        controller: opts.controller,
        dt,
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;

    /// The plan's reference sampled at n + 1 equally spaced times over [0, T*].
    fn sampled(plan: &crate::plan::Plan, n: usize) -> Command {
        let tt = plan.transport_time;
        let t: Vec<f64> = (0..=n)
            .map(|i| {
                if i == n {
                    tt
                } else {
                    i as f64 * (tt / n as f64)
                }
            })
            .collect();
        let r: Vec<Reference> = t.iter().map(|&t| plan.reference(t)).collect();
        let col = |f: fn(&Reference) -> f64| r.iter().map(f).collect::<Vec<f64>>();
        Command::new(
            &t,
            &col(|r| r.x[0]),
            &col(|r| r.x[1]),
            &col(|r| r.x[2]),
            &col(|r| r.l1[0]),
            &col(|r| r.l1[1]),
            &col(|r| r.l1[2]),
        )
        .unwrap()
    }

    #[test]
    fn a_densely_sampled_plan_runs_as_the_plan() {
        // Without the wall: the paper plan's x_r has a ~3e-5 m step at its crossing
        // (t ≈ 4.159 s), which no sampling of a continuous command reproduces.
        let mut s = Scenario::paper();
        s.task.obstacle_position = None;
        s.task.obstacle_top = None;
        let plan = crate::plan(&s).unwrap();
        // A plant off the planning crane, with damping: the loaded loop too.
        for plant in [None, Some((0.5, 2.0, 0.01))] {
            if let Some((sling, mass, damping)) = plant {
                s.plant.sling_length = Some(sling);
                s.plant.payload_mass = Some(mass);
                s.plant.swing_damping = damping;
            }
            let opts = SimOptions {
                controller: Controller::Prescribed,
                settle: 10.0,
                record_every: 0,
                ..SimOptions::default()
            };
            let a = crate::simulate(&s, &plan, &opts).unwrap().metrics;
            let b = simulate_command(&s, &sampled(&plan, 2000), &opts)
                .unwrap()
                .metrics;
            let close = |x: f64, y: f64| (x - y).abs() <= 1e-6 * (1.0 + x.abs());
            for (x, y) in [
                (
                    a.residual_payload_swing_amplitude_deg,
                    b.residual_payload_swing_amplitude_deg,
                ),
                (
                    a.residual_hook_swing_amplitude_deg,
                    b.residual_hook_swing_amplitude_deg,
                ),
                (a.max_payload_swing_deg, b.max_payload_swing_deg),
                (a.max_hoist_force, b.max_hoist_force),
                (a.duration, b.duration),
            ] {
                assert!(close(x, y), "{plant:?}: {x} vs {y}");
            }
            assert!(b.final_trolley_error < 1e-12, "{}", b.final_trolley_error);
            if plant.is_some() {
                // The plant is the one integrated: off nominal, the swing is left.
                assert!(b.residual_payload_swing_amplitude_deg > 0.1);
            }
        }
    }

    #[test]
    fn the_interpolant_matches_the_samples_and_a_quintic_exactly() {
        // x = t⁵ on a non-uniform grid: the quintic Hermite reproduces it.
        let t = [0.0, 0.3, 1.0, 1.5];
        let f = |t: f64| [t.powi(5), 5.0 * t.powi(4), 20.0 * t.powi(3)];
        let col = |i: usize| t.iter().map(|&t| f(t)[i]).collect::<Vec<f64>>();
        let ones = [1.0; 4];
        let zeros = [0.0; 4];
        let c = Command::new(&t, &col(0), &col(1), &col(2), &ones, &zeros, &zeros).unwrap();
        for tq in [0.0, 0.1, 0.3, 0.77, 1.2, 1.499] {
            let (x, l) = c.at(tq);
            for i in 0..3 {
                assert!((x[i] - f(tq)[i]).abs() < 1e-12, "{tq} {i}: {x:?}");
            }
            assert_eq!(l, [1.0, 0.0, 0.0]);
        }
        assert_eq!(c.at(2.0).0, [f(1.5)[0], 0.0, 0.0]);
        assert_eq!(c.duration(), 1.5);
    }

    #[test]
    fn bad_samples_are_refused_naming_the_argument() {
        let ok = [0.0, 1.0, 2.0];
        let l = [1.0; 3];
        let msg = |t: &[f64], x: &[f64], l1: &[f64]| {
            Command::new(t, x, &ok, &ok, l1, &ok, &ok)
                .unwrap_err()
                .to_string()
        };
        for (m, want) in [
            (
                msg(&[0.0, 2.0, 1.0], &ok, &l),
                "t[2] = 1: must be > t[1] = 2",
            ),
            (
                msg(&[0.0, 1.0, 1.0], &ok, &l),
                "t[2] = 1: must be > t[1] = 1",
            ),
            (msg(&[0.5, 1.0, 2.0], &ok, &l), "t[0] = 0.5: must be 0"),
            (
                msg(&ok, &[0.0, f64::NAN, 1.0], &l),
                "x[1] = NaN: must be finite",
            ),
            (
                msg(&ok, &ok[..2], &l),
                "x = 2 samples: must hold as many samples as t (3)",
            ),
            (
                msg(&[0.0], &[0.0], &[1.0]),
                "t = 1 samples: must hold at least 2",
            ),
            (msg(&ok, &ok, &[1.0, 0.0, 1.0]), "l1[1] = 0: must be > 0"),
        ] {
            assert!(m.contains(want), "{m} lacks {want}");
        }
        let c = Command::new(&ok, &ok, &ok, &ok, &l, &ok, &ok).unwrap();
        let s = Scenario::paper();
        let mut o = SimOptions {
            controller: Controller::Lqr,
            ..SimOptions::default()
        };
        let m = simulate_command(&s, &c, &o).unwrap_err().to_string();
        assert!(m.contains("controller = lqr: must be prescribed"), "{m}");
        o.controller = Controller::Prescribed;
        o.dt = 3.0;
        let m = simulate_command(&s, &c, &o).unwrap_err().to_string();
        assert!(
            m.contains("dt = 3: must not exceed the command's duration 2 s"),
            "{m}"
        );
    }
}
