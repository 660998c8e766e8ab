"""simulate(): metrics keys and values (against the CLI), series arrays, options."""

from __future__ import annotations

import numpy as np
import pytest

import dpcrane
from conftest import find_dict

#: The serde keys of dpcrane_core::simulate::Metrics (the CLI's `simulate --format json`).
METRIC_KEYS = [
    "final_trolley_error",
    "max_trolley_tracking_error",
    "max_rope_tracking_error",
    "max_hook_swing_deg",
    "max_payload_swing_deg",
    "max_hook_swing_rate_deg",
    "max_payload_swing_rate_deg",
    "residual_hook_swing_deg",
    "residual_payload_swing_deg",
    "residual_hook_swing_amplitude_deg",
    "residual_payload_swing_amplitude_deg",
    "max_trolley_velocity",
    "max_trolley_acceleration",
    "max_trolley_force",
    "max_hoist_force",
    "max_hoist_velocity",
    "max_hoist_acceleration",
    "min_rope_length",
    "min_obstacle_clearance",
    "obstacle_clearance",
    "duration",
    "max_trolley_jerk",
    "max_hoist_jerk",
]


def test_metrics_keys_and_values(paper_sim, paper_plan):
    m = paper_sim.metrics
    assert list(m) == METRIC_KEYS
    assert set(dpcrane.METRIC_COLUMNS) == set(METRIC_KEYS) - {"obstacle_clearance"}
    assert m["duration"] == pytest.approx(paper_plan.transport_time + 5.0, abs=2e-3)
    assert m["final_trolley_error"] < 1e-2
    assert m["residual_payload_swing_deg"] < m["max_payload_swing_deg"]
    assert m["min_obstacle_clearance"] == min(m["obstacle_clearance"])
    assert paper_sim.controller == "pd" and paper_sim.dt == 1e-3
    assert paper_sim.plan is paper_plan
    assert "Simulation(" in repr(paper_sim)


def test_series_arrays(paper_sim, paper_plan):
    d = paper_sim.series
    assert list(d) == list(dpcrane.SERIES_COLUMNS)
    n = len(d["t"])
    assert n == round(paper_sim.metrics["duration"] / 1e-3) + 1
    for k, v in d.items():
        assert isinstance(v, np.ndarray) and v.dtype == np.float64 and v.shape == (n,), k
        assert np.all(np.isfinite(v)), k
    assert d["t"][0] == 0.0 and d["t"][-1] == paper_sim.metrics["duration"]
    assert np.max(np.abs(d["theta2_deg"])) == pytest.approx(
        paper_sim.metrics["max_payload_swing_deg"], rel=1e-12
    )
    # The recorded references are the plan's.
    ref = paper_plan.sample(t=d["t"][:5000:500])
    assert np.allclose(d["x_r"][:5000:500], ref["x_r"], rtol=0, atol=1e-12)
    assert np.allclose(d["x2_r"][:5000:500], ref["x2"], rtol=0, atol=1e-12)
    assert paper_sim.series is paper_sim.series


def test_simulate_defaults(paper_sim):
    sim = dpcrane.simulate()
    assert sim.metrics == paper_sim.metrics
    assert dpcrane.simulate(plan=paper_sim.plan).metrics == paper_sim.metrics


def test_metrics_equal_cli(paper_sim, cli):
    out = find_dict(cli("simulate", "--format", "json"), "final_trolley_error")
    assert out is not None
    mine = paper_sim.metrics
    for k in METRIC_KEYS:
        if k in out:
            assert out[k] == mine[k], k


@pytest.mark.parametrize("controller", ["flatness_pd", "prescribed"])
def test_controllers_equal_cli(paper, cli, controller):
    out = find_dict(cli("simulate", "--format", "json", "--controller", controller),
                    "final_trolley_error")
    sim = dpcrane.simulate(paper, controller=controller)
    assert sim.controller == controller
    for k in METRIC_KEYS:
        if k in out:
            assert out[k] == sim.metrics[k], k


def test_plan_on_other_crane(paper_plan, paper):
    heavy = paper.replace(**{"crane.payload_mass": 3.0})
    sim = dpcrane.simulate(heavy, paper_plan)
    assert sim.scenario == heavy and sim.plan is paper_plan
    assert sim.metrics != dpcrane.simulate(paper, paper_plan).metrics


def test_options(paper_plan):
    quiet = dpcrane.simulate(plan=paper_plan, record_every=0, dt=2e-3, settle=1.0)
    assert all(v.shape == (0,) for v in quiet.series.values())
    assert quiet.metrics["duration"] == pytest.approx(paper_plan.transport_time + 1.0, abs=3e-3)
    sparse = dpcrane.simulate(plan=paper_plan, record_every=10, settle=0.0)
    assert sparse.series["t"][1] == pytest.approx(0.01)
    long = dpcrane.simulate(plan=paper_plan, duration=20.0, record_every=0)
    assert long.metrics["duration"] == pytest.approx(20.0)


@pytest.mark.parametrize(
    "kwargs, field",
    [
        ({"controller": "mpc"}, "controller"),
        ({"dt": 0.0}, "dt"),
        ({"dt": float("nan")}, "dt"),
        ({"dt": 100.0}, "dt"),
        ({"settle": -1.0}, "settle"),
        ({"duration": 1.0}, "duration"),
    ],
)
def test_invalid_options(paper_plan, kwargs, field):
    with pytest.raises(ValueError, match=f"^invalid (scenario|options): {field} = "):
        dpcrane.simulate(plan=paper_plan, **kwargs)


def test_invalid_scenario(paper):
    with pytest.raises(ValueError, match="crane.hook_mass"):
        dpcrane.simulate(paper.replace(**{"crane.hook_mass": 0.0}))


def test_diverged_error(paper_plan):
    assert issubclass(dpcrane.DivergedError, RuntimeError)
    assert not issubclass(dpcrane.DivergedError, ValueError)
    # RK4 with a 0.5 s step is unstable for the paper's hoist gains: the step check
    # refuses it up front, naming dt; with force saturations that never bind (a
    # nonlinear loop, which the check does not judge) the run diverges.
    with pytest.raises(ValueError, match=r"^invalid options: dt = 0\.5: must be below "):
        dpcrane.simulate(plan=paper_plan, dt=0.5)
    saturated = dpcrane.Scenario.paper().replace(
        **{"control.max_trolley_force": 1e300, "control.max_hoist_force": 1e300})
    with pytest.raises(dpcrane.DivergedError, match="^simulation diverged at t = ") as e:
        dpcrane.simulate(saturated, paper_plan, dt=0.5)
    assert 0.0 < e.value.time <= paper_plan.transport_time + 5.0
    assert isinstance(e.value.reason, str) and e.value.reason in str(e.value)
