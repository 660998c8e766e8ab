"""simulate(): metrics keys and values (against the CLI), series arrays, options."""

from __future__ import annotations

import pickle
import subprocess

import numpy as np
import pytest

import dpcrane
from conftest import CLI, find_dict

def test_metrics_keys_and_values(paper_sim, paper_plan):
    m = paper_sim.metrics
    # The keys are the core's metric table (dpcrane_core::simulate::METRICS), in order:
    # every scalar a METRIC_COLUMNS column, in CSV order.
    assert list(m) == list(paper_sim.units)
    assert list(dpcrane.METRIC_COLUMNS) == [k for k in m if k != "obstacle_clearance"]
    assert len(m) == 25
    # The rope reaches the paper's wall no closer than the payload's path over it, the
    # hook (0.4 m above the payload) not at all.
    assert 0.0 <= m["min_rope_clearance"] < m["min_hook_clearance"]
    assert m["min_hook_clearance"] > 0.3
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
    for k in paper_sim.units:
        if k in out:
            assert out[k] == mine[k], k


@pytest.mark.parametrize("controller", ["flatness_pd", "prescribed"])
def test_controllers_equal_cli(paper, cli, controller):
    out = find_dict(cli("simulate", "--format", "json", "--controller", controller),
                    "final_trolley_error")
    sim = dpcrane.simulate(paper, controller=controller)
    assert sim.controller == controller
    for k in sim.units:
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


def test_units_and_broken_limits(paper_sim):
    units = paper_sim.units
    assert units["max_payload_swing_deg"] == "deg"
    assert units["max_hook_swing_rate_deg"] == "deg/s"
    assert units["max_trolley_acceleration"] == "m/s²"
    assert units["max_hoist_jerk"] == "m/s³"
    assert units["max_trolley_force"] == "N" and units["duration"] == "s"
    # The paper's pd run: 2.078° payload swing against the 2° limit (and 0.535 m/s
    # trolley speed against 0.5): exactly the metrics the CLI's table marks.
    broken = paper_sim.broken_limits
    assert broken["max_payload_swing_deg"] == 2.0
    assert paper_sim.metrics["max_payload_swing_deg"] > 2.0
    if CLI.is_file():
        table = subprocess.run([str(CLI), "simulate"], capture_output=True, text=True,
                               check=True, timeout=300).stdout
        marked = [line.split()[0] for line in table.splitlines() if " limit " in line]
        assert list(broken) == marked
    for k, limit in broken.items():
        assert paper_sim.metrics[k] > limit
    within = dpcrane.simulate(plan=paper_sim.plan, controller="prescribed", record_every=0)
    assert within.broken_limits == {}
    # An optional limit set below the run's peak breaks; a minimum breaks from below.
    hv = dpcrane.simulate(
        paper_sim.scenario.replace(**{"limits.hoist_velocity": 0.5}), paper_sim.plan,
        record_every=0,
    )
    assert hv.broken_limits["max_hoist_velocity"] == 0.5
    rope = dpcrane.simulate(
        paper_sim.scenario.replace(**{"limits.min_rope_length": 0.3995}), paper_sim.plan,
        record_every=0,
    )
    assert rope.metrics["min_rope_length"] < 0.3995
    assert rope.broken_limits["min_rope_length"] == 0.3995


def test_repr_html_marks_broken_limits(paper_sim):
    html = paper_sim._repr_html_()
    assert html.startswith("<table>") and html.endswith("</table>")
    assert html.count("<tr>") == 1 + 24  # header + the metrics (one obstacle: no rows per obstacle)
    row = next(r for r in html.split("<tr>") if r.startswith("<td>max_payload_swing_deg<"))
    assert "<td>deg</td>" in row
    assert "&gt; limit 2 deg (limits.payload_swing_deg)" in row
    assert html.count("&gt; limit") == len(paper_sim.broken_limits)
    within = dpcrane.simulate(plan=paper_sim.plan, controller="prescribed", record_every=0)
    assert "limit " not in within._repr_html_().replace("<th>limit</th>", "")


def _bits(a):
    return np.asarray(a, dtype=np.float64).view(np.uint64)


def test_pickle_round_trip_bit_for_bit(paper_sim):
    again = pickle.loads(pickle.dumps(paper_sim))
    assert again == paper_sim and again is not paper_sim
    assert again.metrics == paper_sim.metrics
    assert again.controller == paper_sim.controller and again.dt == paper_sim.dt
    assert again.scenario == paper_sim.scenario and again.plan == paper_sim.plan
    assert list(again.series) == list(paper_sim.series)
    for k, v in paper_sim.series.items():
        assert np.array_equal(_bits(again.series[k]), _bits(v)), k
    for k, v in paper_sim.metrics.items():
        w = again.metrics[k]
        if isinstance(v, float):
            assert _bits(w) == _bits(v), k
        else:
            assert w == v, k
    assert again.broken_limits == paper_sim.broken_limits
    assert again._repr_html_() == paper_sim._repr_html_()
    # A different run is not equal; neither is another type.
    other = dpcrane.simulate(plan=paper_sim.plan, record_every=0)
    assert other != paper_sim and pickle.loads(pickle.dumps(other)) == other
    assert paper_sim != "Simulation"
