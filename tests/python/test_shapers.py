"""``dpcrane.simulate_command`` (a prescribed command that is not a plan) and the input
shapers of ``benches/python/shapers.py`` built on it."""
from __future__ import annotations

import math

import numpy as np
import pytest

import dpcrane

NAMES = ("x", "xdot", "xddot", "l1", "l1dot", "l1ddot")


def _no_wall():
    # The paper plan's x_r steps by ~3e-5 m at its wall crossing, which no sampling of a
    # continuous command reproduces: the comparison runs without the wall.
    return dpcrane.Scenario.paper().replace(**{"task.obstacle_position": None, "task.obstacle_top": None})


def _samples(plan, n=2001):
    t = np.linspace(0.0, plan.transport_time, n)
    r = plan.reference(t)
    return [t] + [r[f"{k}_r"] for k in NAMES]


@pytest.mark.parametrize("plant", [{}, {"plant.sling_length": 0.5, "plant.payload_mass": 2.0}])
def test_a_plans_own_samples_run_as_the_plan(plant):
    s = _no_wall().replace(**plant)
    p = dpcrane.plan(s)
    sim = dpcrane.simulate(s, p, controller="prescribed", settle=10.0, record_every=0)
    out = dpcrane.simulate_command(s, *_samples(p), settle=10.0, record_every=0)
    assert set(out) == {"metrics", "series", "broken_limits", "units", "controller", "dt"}
    assert out["controller"] == "prescribed" and out["dt"] == 1e-3
    a, b = sim.metrics, out["metrics"]
    assert set(a) == set(b)
    for key in ("residual_payload_swing_amplitude_deg", "residual_hook_swing_amplitude_deg",
                "max_payload_swing_deg", "max_hook_swing_deg", "max_hoist_force", "duration"):
        assert b[key] == pytest.approx(a[key], rel=1e-5, abs=1e-7), key
    assert b["final_trolley_error"] < 1e-12
    assert out["broken_limits"] == sim.broken_limits
    if plant:
        # The plant integrated is the scenario's: off nominal the swing is left.
        assert b["residual_payload_swing_amplitude_deg"] > 0.1


def test_series_has_the_simulation_columns():
    p = dpcrane.plan(_no_wall())
    out = dpcrane.simulate_command(_no_wall(), *_samples(p, 201), settle=1.0, record_every=10)
    series = out["series"]
    assert tuple(series) == dpcrane.SERIES_COLUMNS
    n = len(series["t"])
    assert n > 10 and all(len(v) == n for v in series.values())
    assert series["x"][-1] == pytest.approx(1.5, abs=1e-12)
    # A command has no planned swing: those reference columns are 0.
    for name in ("theta1_r_deg", "theta2_r_deg", "x2_r", "y2_r", "fx_ff", "fl_ff"):
        assert not np.any(series[name]), name
    assert np.any(series["theta2_deg"])


def _ok(n=3):
    t = np.linspace(0.0, 2.0, n)
    return {"t": t, "x": np.zeros(n), "xdot": np.zeros(n), "xddot": np.zeros(n),
            "l1": np.full(n, 2.2), "l1dot": np.zeros(n), "l1ddot": np.zeros(n)}


def _call(**over):
    a = _ok()
    a.update(over)
    return dpcrane.simulate_command(None, *(a[k] for k in ("t",) + NAMES), record_every=0)


@pytest.mark.parametrize(
    "over, want",
    [
        ({"t": [0.0, 2.0, 1.0]}, "t[2] = 1: must be > t[1] = 2"),
        ({"t": [0.5, 1.0, 2.0]}, "t[0] = 0.5: must be 0"),
        ({"xdot": [0.0, math.nan, 0.0]}, "xdot[1] = NaN: must be finite"),
        ({"l1ddot": [0.0, 0.0]}, "l1ddot = 2 samples: must hold as many samples as t (3)"),
        ({"l1": [2.2, 0.0, 2.2]}, "l1[1] = 0: must be > 0"),
        ({"x": np.zeros((3, 1))}, "x = an array of shape [3, 1]: must be a 1-D array"),
        ({"xddot": 0.0}, "xddot = an array of shape []: must be a 1-D array"),
        ({"t": [0.0], "x": [0.0], "xdot": [0.0], "xddot": [0.0], "l1": [1.0], "l1dot": [0.0],
          "l1ddot": [0.0]}, "t = 1 samples: must hold at least 2 samples"),
    ],
)
def test_bad_samples_raise_value_error_naming_the_argument(over, want):
    with pytest.raises(ValueError) as e:
        _call(**over)
    assert want in str(e.value)


def test_bad_options_and_types():
    a = _ok()
    args = [a[k] for k in ("t",) + NAMES]
    with pytest.raises(ValueError, match="dt = True: must be a number"):
        dpcrane.simulate_command(None, *args, dt=True)
    with pytest.raises(ValueError, match="dt = 3: must not exceed the command's duration 2 s"):
        dpcrane.simulate_command(None, *args, dt=3.0)
    with pytest.raises(ValueError, match="record_every = -1: must be >= 0"):
        dpcrane.simulate_command(None, *args, record_every=-1)
    with pytest.raises(TypeError, match="x must be real numbers"):
        dpcrane.simulate_command(None, a["t"], ["a", "b", "c"], *args[2:])


def test_a_hanging_rest_command_leaves_no_swing():
    out = _call()
    m = out["metrics"]
    assert m["max_payload_swing_deg"] == 0.0 and m["residual_payload_swing_amplitude_deg"] == 0.0
    assert m["duration"] == pytest.approx(7.0)


# --- benches/python/shapers.py -------------------------------------------------------

import sys  # noqa: E402

from conftest import REPO  # noqa: E402

sys.path.insert(0, str(REPO / "benches" / "python"))
import shapers  # noqa: E402


def test_mode_frequencies_solve_the_linearized_double_pendulum():
    m1, m2, l1, l2, g = 5.0, 1.0, 0.4, 0.4, 9.8
    w1, w2 = shapers.mode_frequencies(m1, m2, l1, l2, g)
    assert 0 < w1 < w2
    # det(K - w^2 M) = 0 for the absolute-angle equations of the hanging double pendulum.
    M = np.array([[(m1 + m2) * l1, m2 * l2], [l1, l2]])
    K = np.array([[(m1 + m2) * g, 0.0], [0.0, g]])
    for w in (w1, w2):
        assert abs(np.linalg.det(K - w * w * M)) < 1e-9 * np.abs(K).max() ** 2


@pytest.mark.parametrize("kind", shapers.SHAPERS)
def test_shapers_cancel_their_modes(kind):
    w1, w2 = 2.0, 5.5
    a, t = shapers.two_mode(kind, w1, w2)
    assert a.sum() == pytest.approx(1.0) and np.all(a > 0) and t[0] == 0.0
    # The residual vibration of a unit impulse at frequency w, relative to the unshaped one.
    def residual(a, t, w):
        return abs(np.sum(a * np.exp(1j * w * t)))

    for w in (w1, w2):
        one = shapers.one_mode(kind, w)
        if kind == "ei":
            assert residual(*one, w) == pytest.approx(shapers.EI_V, abs=1e-12)
            assert residual(a, t, w) <= shapers.EI_V + 1e-12
        else:
            assert residual(*one, w) < 1e-12 and residual(a, t, w) < 1e-12
    length = {"zv": 0.5, "zvd": 1.0, "ei": 1.0}[kind] * (2 * np.pi / w1 + 2 * np.pi / w2)
    assert t[-1] == pytest.approx(length)


def test_the_base_command_is_exact_between_its_samples():
    # The sampled command is piecewise quintic: its Hermite interpolation in the simulator
    # is the command itself, so position, velocity and acceleration at any time agree.
    s = dpcrane.Scenario.paper()
    mv = shapers.sequential_move(s, "zvd", peaks=(2.0, 4.0))
    smp = mv.samples
    assert smp["x"][-1] == pytest.approx(1.5, abs=1e-12) and smp["xdot"][-1] == pytest.approx(0, abs=1e-12)
    assert np.max(np.abs(smp["xddot"])) <= 0.5 + 1e-12 and np.max(np.abs(smp["xdot"])) <= 0.5 + 1e-12
    assert smp["l1"][0] == pytest.approx(2.2) and smp["l1"][-1] == pytest.approx(2.2)
    assert np.min(smp["l1"]) == pytest.approx(0.4)
    out = dpcrane.simulate_command(s, *mv.args(), settle=1.0, record_every=1)
    ser = out["series"]
    travel = (ser["t"] > mv.lift) & (ser["t"] < mv.lift + mv.travel)
    t = ser["t"][travel]
    steps = [(mv.lift + ti + c, ai * da) for ai, ti in zip(*mv.impulses)
             for c, da in shapers.bang_bang(1.5, 0.5, 0.5)]
    exact = shapers._steps(t, steps, shapers.RAMP)
    assert np.max(np.abs(ser["x"][travel] - exact[0])) < 1e-9
    assert np.max(np.abs(ser["xdot"][travel] - exact[1])) < 1e-9


def test_sequential_zvd_clears_the_wall_and_keeps_the_limits_on_the_paper_crane():
    s = dpcrane.Scenario.paper()
    mv = shapers.sequential_move(s, "zvd")
    out = shapers.run(s, mv)
    m = out["metrics"]
    assert m["min_obstacle_clearance"] >= 0.0
    assert shapers.broken(out) == []
    assert m["residual_payload_swing_amplitude_deg"] < 1e-3
    # Off nominal the shaper leaves swing: a heavier payload moves the second mode.
    off = shapers.run(s.replace(**{"plant.payload_mass": 5.0}), mv)["metrics"]
    assert off["residual_payload_swing_amplitude_deg"] > 0.1
    # The phases add up; the travel is 4 s of bang-bang, the two periods and the ramp.
    w1, w2 = mv.frequencies
    assert mv.travel == pytest.approx(4.0 + 2 * np.pi / w1 + 2 * np.pi / w2 + shapers.RAMP)
    assert mv.duration == pytest.approx(m["duration"] - 10.0, abs=1e-3)


def test_hoist_limits_of_the_scenario_set_the_lift():
    s = dpcrane.Scenario.paper().replace(**{"limits.hoist_velocity": 1.0, "limits.hoist_acceleration": 1.0})
    assert shapers.hoist_peaks(s) == (1.0, 1.0)
    mv = shapers.sequential_move(s, "zv")
    # 1.8 m: the velocity bound (35/16 * 1.8 s) is the longer one.
    assert mv.lift == pytest.approx(35 / 16 * 1.8)
    assert np.max(np.abs(mv.samples["l1dot"])) <= 1.0 + 1e-12
    assert np.max(np.abs(mv.samples["l1ddot"])) <= 1.0 + 1e-12
    with pytest.raises(ValueError, match="shaper = 'zvdd'"):
        shapers.one_mode("zvdd", 1.0)
