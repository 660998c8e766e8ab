//! The linearized swing against the flat maps (the planning model) and the nonlinear
//! simulation (other models); a robust plan of the paper scenario verified.

use super::ltv::{respond, Forcing, Model, Response, NODES, NODE_EVERY, STEPS};
use super::residual::{ModalRows, Modes};
use super::*;
use crate::scenario::{HoistMode, Scenario};
use crate::simulate::{simulate, Controller, SimOptions};

/// The paper scenario's optimal plan with the fixed hoist (a spline x2).
fn fixed_plan(s: &Scenario) -> Plan {
    let p = Problem::new(s);
    super::super::plan_optimal_on(&p, &p.options.with_hoist(HoistMode::Fixed)).unwrap()
}

fn parts(plan: &Plan) -> (&crate::basis::bspline::BSplineCurve, f64) {
    let X2Profile::Spline { curve, .. } = &plan.profile.x2 else {
        panic!("a spline plan")
    };
    (curve, plan.transport_time)
}

fn paper_model(s: &Scenario) -> Model {
    Model {
        sling_length: s.crane.sling_length,
        hook_mass: s.crane.hook_mass,
        payload_mass: s.crane.payload_mass,
    }
}

/// The fixed-hoist plan of `s`, its T, the forcing of its hoist and its normalized
/// coefficients ξ.
fn forcing_of(s: &Scenario) -> (Plan, f64, Forcing, Vec<f64>) {
    let plan = fixed_plan(s);
    let p = Problem::new(s);
    let (curve, t) = parts(&plan);
    let span = s.task.target - s.task.start;
    let f = Forcing::new(curve.basis(), &plan.profile.y2, &p.consts(), span, t);
    let xi: Vec<f64> = curve.coefficients().iter().map(|c| c / span).collect();
    (plan, t, f, xi)
}

/// For the planning crane the linearized swing along the plan is the flat maps' θ1, θ2
/// (21)–(22) and it ends at rest: the rows are the flatness of the model.
#[test]
fn the_planning_model_swings_as_the_flat_maps_say_and_ends_at_rest() {
    let s = Scenario::paper();
    let (plan, t, f, xi) = forcing_of(&s);
    let r = respond(&f, &paper_model(&s));
    let mut worst = [0.0f64; 2];
    let mut peak = [0.0f64; 2];
    for node in 0..NODES {
        let tt = t * (node * NODE_EVERY) as f64 / STEPS as f64;
        let reference = plan.reference(tt);
        for (k, (state, want)) in [(0, reference.theta1[0]), (2, reference.theta2[0])]
            .into_iter()
            .enumerate()
        {
            let got = Response::dot(r.at(node, state), &xi);
            worst[k] = worst[k].max((got - want).abs());
            peak[k] = peak[k].max(want.abs());
        }
    }
    for k in 0..2 {
        assert!(peak[k] > 0.01, "the plan swings: {peak:?}");
        assert!(
            worst[k] < 1e-5 * peak[k],
            "θ{}: {worst:?} of {peak:?}",
            k + 1
        );
    }
    let modes = Modes::new(&paper_model(&s), f.final_rope(), s.crane.gravity);
    let amp = ModalRows::new(&r, modes, t).amplitudes(&xi);
    assert!(amp[0] < 1e-6 && amp[1] < 1e-6, "residual {amp:?} rad");
}

/// For other models the linearized residual amplitude is the nonlinear simulation's
/// (the `prescribed` run on the plant of that model) to within a few per cent.
#[test]
fn the_linearized_residual_is_the_nonlinear_one_off_nominal() {
    let s = Scenario::paper();
    let (plan, t, f, xi) = forcing_of(&s);
    let p = Problem::new(&s);
    let opts = SimOptions {
        controller: Controller::Prescribed,
        settle: super::verify::SETTLE,
        record_every: 0,
        ..Default::default()
    };
    for (l2, m2) in [(0.3, 0.5), (0.5, 5.0), (0.45, 2.0)] {
        let model = Model {
            sling_length: l2,
            hook_mass: s.crane.hook_mass,
            payload_mass: m2,
        };
        let r = respond(&f, &model);
        let modes = Modes::new(&model, f.final_rope(), s.crane.gravity);
        let [hook, payload] = ModalRows::new(&r, modes, t)
            .amplitudes(&xi)
            .map(f64::to_degrees);
        let m = simulate(&p.model_plant(l2, model.hook_mass, m2), &plan, &opts)
            .unwrap()
            .metrics;
        let (nh, np) = (
            m.residual_hook_swing_amplitude_deg,
            m.residual_payload_swing_amplitude_deg,
        );
        assert!(np > 0.05, "off nominal the plan leaves swing: {np}");
        // The linear bound Σ|V| r is reached as the modes drift into phase; in 10 s they
        // nearly do.
        for (lin, nl) in [(hook, nh), (payload, np)] {
            assert!(
                (nl / lin - 1.0).abs() < 0.1,
                "sling {l2}, payload {m2}: linear {lin} deg, nonlinear {nl} deg"
            );
        }
    }
}

fn paper_config(s: &Scenario, residual_deg: f64) -> Config {
    Config {
        sling_length: [0.3, 0.5],
        hook_mass: [s.crane.hook_mass; 2],
        payload_mass: [0.5, 5.0],
        residual: residual_deg.to_radians(),
        models: 5,
        verification_models: 9,
    }
}

/// The paper scenario robust over sling 0.3–0.5 m and payload 0.5–5 kg.
#[test]
fn a_robust_plan_of_the_paper_scenario_keeps_the_bound_on_the_verification_grid() {
    for hoist in [HoistMode::Fixed, HoistMode::Optimized] {
        let s = Scenario::paper();
        let p = Problem::new(&s);
        let o = p.options.with_hoist(hoist);
        let cfg = paper_config(&s, 0.05);
        let out = plan(&p, &o, &cfg).unwrap();
        eprintln!(
            "{hoist:?}: T = {} s, residual {} deg at {:?}, design {}, bound {} deg, solves {}",
            out.plan.transport_time,
            out.residual_deg,
            out.worst,
            out.design_models,
            out.bound_deg,
            out.plan.solves
        );
        assert!(out.residual_deg <= 0.05);
    }
}
