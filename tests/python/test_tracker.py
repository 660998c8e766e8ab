"""Plan.reference and Tracker: the plan as a controller in another simulator."""

from __future__ import annotations

import importlib.util
import math
import os

import numpy as np
import pytest

import dpcrane
from conftest import REPO

STATE_KEYS = ("x_r", "xdot_r", "l1_r", "l1dot_r", "theta1_r", "theta1dot_r", "theta2_r",
              "theta2dot_r")


def on_reference(ref) -> list:
    return [ref[k] for k in STATE_KEYS]


def test_reference_scalar_and_array(paper_plan):
    r = paper_plan.reference(1.25)
    assert list(r) == list(dpcrane.REFERENCE_COLUMNS)
    assert all(isinstance(v, float) for v in r.values())
    assert r["t"] == 1.25
    t = np.linspace(-1.0, paper_plan.transport_time + 2.0, 12).reshape(3, 4)
    a = paper_plan.reference(t)
    assert list(a) == list(dpcrane.REFERENCE_COLUMNS)
    for k, v in a.items():
        assert isinstance(v, np.ndarray) and v.dtype == np.float64 and v.shape == (3, 4), k
    np.testing.assert_array_equal(a["t"], t)
    for i, ti in enumerate(t.ravel()):
        one = paper_plan.reference(float(ti))
        for k in one:
            assert a[k].ravel()[i] == one[k], (k, ti)
    assert paper_plan.reference([0.5, 1.0])["x_r"].shape == (2,)


def test_reference_is_the_sampled_plan(paper_plan):
    t = np.linspace(0.0, paper_plan.transport_time, 301)
    r, s = paper_plan.reference(t), paper_plan.sample(t)
    for ref_key, sample_key in [("x_r", "x_r"), ("xdot_r", "xdot_r"), ("xddot_r", "xddot_r"),
                                ("l1_r", "l1_r"), ("l1dot_r", "l1dot_r"),
                                ("l1ddot_r", "l1ddot_r"), ("x2_r", "x2"), ("y2_r", "y2"),
                                ("fx_ff", "fx_ff"), ("fl_ff", "fl_ff")]:
        np.testing.assert_array_equal(r[ref_key], s[sample_key], err_msg=ref_key)
    for k in ("theta1", "theta1dot", "theta2", "theta2dot"):
        np.testing.assert_allclose(np.degrees(r[k + "_r"]), s[k + "_deg"], rtol=1e-14,
                                   atol=1e-16, err_msg=k)


def test_reference_outside_the_plan_is_held(paper, paper_plan):
    tt = paper_plan.transport_time
    end = paper_plan.reference(tt)
    task = paper.task
    assert end["x_r"] == task.target and end["xdot_r"] == 0.0 and end["xddot_r"] == 0.0
    assert end["l1_r"] == pytest.approx(task.depth - paper.crane.sling_length, abs=1e-12)
    m12g = (paper.crane.hook_mass + paper.crane.payload_mass) * paper.crane.gravity
    assert end["fl_ff"] == pytest.approx(-m12g, rel=1e-12)
    for t in (tt + 1e-9, tt + 3.0, 1e6):
        later = paper_plan.reference(t)
        assert {k: v for k, v in later.items() if k != "t"} == \
            {k: v for k, v in end.items() if k != "t"}
    before, start = paper_plan.reference(-2.0), paper_plan.reference(0.0)
    assert {k: v for k, v in before.items() if k != "t"} == \
        {k: v for k, v in start.items() if k != "t"}


def test_reference_matches_the_simulators_recorded_reference(paper_sim, paper_plan):
    s = paper_sim.series
    r = paper_plan.reference(s["t"])
    for ref_key, series_key in [("x_r", "x_r"), ("xdot_r", "xdot_r"), ("l1_r", "l1_r"),
                                ("l1dot_r", "l1dot_r"), ("x2_r", "x2_r"), ("y2_r", "y2_r"),
                                ("fx_ff", "fx_ff"), ("fl_ff", "fl_ff")]:
        # The simulator evaluates the same maps in lane batches: equal to rounding.
        np.testing.assert_allclose(r[ref_key], s[series_key], rtol=0, atol=1e-11,
                                   err_msg=ref_key)


@pytest.mark.parametrize("controller", ["pd", "flatness_pd", "lqr"])
def test_tracker_gives_the_simulators_forces(paper, paper_plan, controller):
    sim = dpcrane.simulate(paper, paper_plan, controller=controller)
    s = sim.series
    tracker = dpcrane.Tracker(paper_plan, controller)
    assert tracker.controller == controller and tracker.plan is paper_plan
    states = np.stack([s["x"], s["xdot"], s["l1"], s["l1dot"], np.radians(s["theta1_deg"]),
                       np.radians(s["theta1dot_deg"]), np.radians(s["theta2_deg"]),
                       np.radians(s["theta2dot_deg"])], axis=1)
    f = np.array([tracker(t, z) for t, z in zip(s["t"], states)])
    np.testing.assert_allclose(f[:, 0], s["fx"], rtol=0, atol=1e-9)
    np.testing.assert_allclose(f[:, 1], s["fl"], rtol=0, atol=1e-9)
    # The same call with a tuple, a list and an array.
    z = states[4000]
    assert tracker(4.0, tuple(z)) == tracker(4.0, list(z)) == tracker(4.0, z)
    assert tracker(4.0, z[::-1][::-1]) == tracker(4.0, z)  # non-contiguous view
    tracker.reset()
    tracker.reset(object())


def test_tracker_laws_on_and_off_the_reference(paper, paper_plan):
    ctl = paper.control
    ff = dpcrane.Tracker(paper_plan, "flatness_pd")
    pd = dpcrane.Tracker(paper_plan, "pd")
    m12g = (paper.crane.hook_mass + paper.crane.payload_mass) * paper.crane.gravity
    for t in (0.0, 2.0, 4.1, 6.5, 30.0):
        r = paper_plan.reference(t)
        z = on_reference(r)
        assert ff(t, z) == pytest.approx((r["fx_ff"], r["fl_ff"]), abs=1e-12)
        assert pd(t, z) == pytest.approx((0.0, -m12g), abs=1e-12)
        off = list(z)
        off[0] += 0.01  # x
        off[3] += 0.02  # l1dot
        fx, fl = pd(t, off)
        assert fx == pytest.approx(-ctl.kp1 * 0.01, abs=1e-9)
        assert fl == pytest.approx(-m12g - ctl.kd2 * 0.02, abs=1e-9)


def test_lqr_tracker_feeds_back_the_angles(paper, paper_plan):
    """lqr applies the feedforward on the reference and moves the trolley for a payload
    angle error, which flatness_pd ignores; its weights are control fields."""
    lqr = dpcrane.Tracker(paper_plan, "lqr")
    ff = dpcrane.Tracker(paper_plan, "flatness_pd")
    r = paper_plan.reference(3.0)
    z = on_reference(r)
    assert lqr(3.0, z) == pytest.approx((r["fx_ff"], r["fl_ff"]), abs=1e-12)
    off = list(z)
    off[6] += 0.01  # theta2
    assert ff(3.0, off) == ff(3.0, z)
    assert abs(lqr(3.0, off)[0] - r["fx_ff"]) > 0.1
    g = dpcrane.Tracker(paper_plan, "lqr", gains={"lqr_r_trolley": 10.0})
    assert g.gains["lqr_r_trolley"] == 10.0
    assert abs(g(3.0, off)[0] - r["fx_ff"]) < abs(lqr(3.0, off)[0] - r["fx_ff"])
    sim = dpcrane.simulate(paper, paper_plan, controller="lqr", record_every=0)
    assert sim.metrics["residual_payload_swing_deg"] < 1e-3


def test_tracker_gains(paper, paper_plan):
    assert dpcrane.Tracker(paper_plan).gains == paper.control.to_dict()
    assert dpcrane.Tracker(paper_plan, gains=paper.control).gains == paper.control.to_dict()
    g = dpcrane.Tracker(paper_plan, "pd", gains={"kp1": 300, "max_trolley_force": 2.0})
    assert g.gains["kp1"] == 300.0 and g.gains["kd1"] == paper.control.kd1
    z = on_reference(paper_plan.reference(3.0))
    z[0] += 1.0  # far off: the saturation holds
    assert g(3.0, z)[0] == -2.0
    # The plan's scenario control is the default (what simulate uses).
    s2 = paper.replace({"control.kd2": 50.0})
    p2 = dpcrane.plan(s2)
    assert dpcrane.Tracker(p2).gains["kd2"] == 50.0


@pytest.mark.parametrize("call, match", [
    (lambda p, t: t(1.0, [0.0] * 7), "state has 7 components: must have 8"),
    (lambda p, t: t(1.0, np.zeros(9)), "state has 9 components"),
    (lambda p, t: t(1.0, np.zeros((2, 4))), "state has shape"),
    (lambda p, t: t(1.0, ["a"] + [0.0] * 7), r"state\[0\] \(x\) = 'a': must be a number"),
    (lambda p, t: t(float("nan"), [0.0, 0, 2.2, 0, 0, 0, 0, 0]), "t = NaN: must be finite"),
    (lambda p, t: t(math.inf, [0.0, 0, 2.2, 0, 0, 0, 0, 0]), "t = inf: must be finite"),
    (lambda p, t: t(1.0, [0.0, 0, 2.2, 0, 0, math.nan, 0, 0]),
     r"state\[5\] \(theta1dot\) = NaN: must be finite"),
    (lambda p, t: dpcrane.Tracker(p, "mpc"), "controller = mpc"),
    (lambda p, t: dpcrane.Tracker(p, "lqr", gains={"lqr_q_trolley": -1.0}),
     "control.lqr_q_trolley = -1: must be finite and > 0"),
    (lambda p, t: dpcrane.Tracker(p, "prescribed"), "controller = prescribed: a tracker needs"),
    (lambda p, t: dpcrane.Tracker(p, gains={"kp1": -1.0}), "control.kp1 = -1"),
    (lambda p, t: dpcrane.Tracker(p, gains={"kd2": math.inf}), "control.kd2 = inf"),
    (lambda p, t: dpcrane.Tracker(p, gains={"max_hoist_force": 0.0}),
     "control.max_hoist_force = 0"),
    (lambda p, t: dpcrane.Tracker(p, gains={"kq": 1.0}), "control.kq"),
    (lambda p, t: dpcrane.Tracker(p, gains={"kp1": "high"}), "control.kp1"),
    (lambda p, t: dpcrane.Tracker(p, gains=3.0), "gains = 3.0"),
    (lambda p, t: p.reference(float("nan")), "t = NaN"),
    (lambda p, t: p.reference([0.0, math.inf]), "t = inf"),
])
def test_bad_input_raises_value_error(paper_plan, call, match):
    tracker = dpcrane.Tracker(paper_plan)
    with pytest.raises(ValueError, match=match):
        call(paper_plan, tracker)


def load_example():
    try:
        import scipy  # noqa: F401
    except ImportError:
        if os.environ.get("CI"):
            raise
        pytest.skip("scipy is not installed (a test dependency; required in CI)")
    path = REPO / "examples" / "external_simulator.py"
    spec = importlib.util.spec_from_file_location("external_simulator", path)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


@pytest.mark.parametrize("controller", ["flatness_pd", "pd"])
def test_external_simulator_matches_simulate(controller):
    ex = load_example()
    d = ex.compare(controller, dt=1e-3)
    assert d["max_state_diff"] < 1e-6, d
    assert d["rhs_calls"] > 1000
    if controller == "flatness_pd":
        _readme_says(f"({_short_e(d['max_state_diff'])} for `flatness_pd` at dt = 1 ms;")


def test_external_simulator_converges_on_a_smooth_reference():
    # hoist_order 15: no jumps in the reference, so RK4's O(dt^4) error alone.
    ex = load_example()
    s = dpcrane.Scenario.paper().replace({"planner.hoist_order": 15})
    assert ex.compare("flatness_pd", dt=2e-3, scenario=s)["max_state_diff"] < 1e-7
    # The crate README's bound up to 4 ms: RK4's error grows with dt, so 4 ms is the worst.
    worst = ex.compare("flatness_pd", dt=4e-3, scenario=s)["max_state_diff"]
    _readme_says(f"it is RK4's O(dt⁴) error, ≤ {_short_e(worst)} up to dt = 4 ms")


def _short_e(v: float) -> str:
    """1.1e-8, as crates/dpcrane-py/README.md prints it."""
    mantissa, exp = f"{v:.1e}".split("e")
    return f"{mantissa}e{int(exp)}"


def _readme_says(text: str) -> None:
    readme = " ".join((REPO / "crates" / "dpcrane-py" / "README.md").read_text(encoding="utf-8").split())
    assert " ".join(text.split()) in readme, f"crates/dpcrane-py/README.md does not say: {text}"

