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
