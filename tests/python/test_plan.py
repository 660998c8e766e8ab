"""plan(): agreement with the Rust CLI bit for bit, determinism, sampling."""

from __future__ import annotations

import math
import subprocess

import numpy as np
import pytest

import dpcrane
from conftest import find_dict

REPORT_KEYS = {
    "transport_time",
    "obstacle_time",
    "active_constraint",
    "usage",
    "feasibility_checks",
    "solves",
    "start_method",
    "method",
    "crossings",
    "infeasible_below",
    "hoist",
}


def test_paper_plan_summary(paper_plan):
    p = paper_plan
    assert p.method == "polynomial"
    assert 8.0 < p.transport_time < 11.0
    assert 0.0 < p.obstacle_time < p.transport_time
    assert p.active_constraint in dpcrane.CONSTRAINTS
    assert set(p.usage) <= set(dpcrane.CONSTRAINTS)
    assert max(p.usage.values()) <= 1.0
    assert p.usage[p.active_constraint] == max(p.usage.values())
    assert isinstance(p.feasibility_checks, int) and p.feasibility_checks > 0
    # No solver and no start plan: the polynomial planner searches by dense checks.
    assert p.solves == 0 and p.start_method is None
    assert p.crossings == [{"entry_time": p.obstacle_time, "exit_time": p.obstacle_time}]
    assert p.transport_time - p.infeasible_below <= p.scenario.search.tolerance
    assert p.scenario == dpcrane.Scenario.paper()
    d = p.to_dict()
    assert set(d) == REPORT_KEYS
    assert d["transport_time"] == p.transport_time and d["usage"] == p.usage
    # What the plan asks of the hoist, against the reference sampled densely.
    h = d["hoist"]
    assert set(h) == {"peak_hoist_velocity", "peak_hoist_acceleration", "min_rope_tension"}
    r = p.sample(n=20001)
    assert h["peak_hoist_velocity"] >= abs(r["l1dot_r"]).max()
    assert h["peak_hoist_velocity"] <= abs(r["l1dot_r"]).max() * (1 + 1e-6)
    assert h["min_rope_tension"] <= (-r["fl_ff"]).min()
    assert "transport_time=" in repr(p)


def test_plan_defaults_to_paper(paper_plan):
    assert dpcrane.plan().to_dict() == paper_plan.to_dict()


def test_plan_is_deterministic(paper):
    a, b = dpcrane.plan(paper), dpcrane.plan(paper)
    assert a.transport_time.hex() == b.transport_time.hex()
    assert a.to_dict() == b.to_dict()
    sa, sb = a.sample(n=301), b.sample(n=301)
    for k in dpcrane.SAMPLE_COLUMNS:
        assert np.array_equal(sa[k], sb[k]), k


def test_paper_plan_equals_cli_bit_for_bit(paper_plan, cli):
    out = cli("plan", "--format", "json")
    rep = find_dict(out, "transport_time")
    assert rep is not None, out
    assert float(rep["transport_time"]).hex() == paper_plan.transport_time.hex()
    mine = paper_plan.to_dict()
    for key in REPORT_KEYS & set(rep):
        assert rep[key] == mine[key], key


def test_method_argument(paper):
    assert dpcrane.plan(paper, method="polynomial").method == "polynomial"
    assert dpcrane.plan(paper, method=None).method == "polynomial"
    with pytest.raises(ValueError, match="planner.method"):
        dpcrane.plan(paper, method="quadratic")


def test_sample_default_grid(paper_plan):
    d = paper_plan.sample()
    assert list(d) == list(dpcrane.SAMPLE_COLUMNS)
    for k, v in d.items():
        assert isinstance(v, np.ndarray) and v.dtype == np.float64 and v.shape == (2001,), k
        assert np.all(np.isfinite(v)), k
    T = paper_plan.transport_time
    assert np.array_equal(d["t"], np.linspace(0.0, T, 2001))
    s = paper_plan.scenario
    assert d["x_r"][0] == pytest.approx(s.task.start, abs=1e-12)
    assert d["x_r"][-1] == pytest.approx(s.task.target, abs=1e-9)
    assert d["x2"][-1] == pytest.approx(s.task.target, abs=1e-9)
    assert d["y2"][0] == pytest.approx(s.task.depth, abs=1e-12)
    assert d["l1_r"][0] == pytest.approx(s.task.depth - s.crane.sling_length, abs=1e-12)
    assert np.max(np.abs(d["theta2_deg"])) <= s.limits.payload_swing_deg * (1 + 1e-9)
    assert np.max(np.abs(d["xdot_r"])) <= s.limits.trolley_velocity * (1 + 1e-6)
    assert paper_plan.sample(n=7)["t"].shape == (7,)
    assert paper_plan.sample(n=1)["t"].tolist() == [0.0]


def test_sample_at_single_times_agrees(paper_plan):
    d = paper_plan.sample(n=101)
    for i in (0, 1, 37, 50, 99, 100):
        one = paper_plan.sample(t=float(d["t"][i]))
        for k in dpcrane.SAMPLE_COLUMNS:
            assert one[k].shape == ()
            assert float(one[k]) == d[k][i], (k, i)
    some = paper_plan.sample(t=d["t"][[3, 60, 80]])
    for k in dpcrane.SAMPLE_COLUMNS:
        assert np.array_equal(some[k], d[k][[3, 60, 80]]), k


def test_sample_shapes_and_hold(paper_plan):
    T = paper_plan.transport_time
    grid = paper_plan.sample(t=[[0.0, 1.0, 2.0], [3.0, 4.0, 5.0]])
    assert all(v.shape == (2, 3) for v in grid.values())
    assert grid["t"][1, 2] == 5.0
    held = paper_plan.sample(t=[T, T + 3.0, -1.0])
    assert held["x_r"][1] == pytest.approx(held["x_r"][0], abs=1e-9)
    assert held["xdot_r"][1] == 0.0 and held["theta2_deg"][1] == 0.0
    assert held["x_r"][2] == pytest.approx(0.0, abs=1e-12)
    with pytest.raises(ValueError, match="t = NaN"):
        paper_plan.sample(t=[1.0, float("nan")])
    with pytest.raises(ValueError, match="t = inf"):
        paper_plan.sample(t=float("inf"))


def test_no_obstacle_plan(paper):
    s = paper.replace(**{"task.obstacle_position": None, "task.obstacle_top": None})
    p = dpcrane.plan(s)
    assert p.obstacle_time is None and p.crossings == []
    assert p.transport_time < dpcrane.plan(paper).transport_time


@pytest.mark.parametrize(
    "changes",
    [
        {"crane.payload_mass": 4.0, "limits.payload_swing_deg": 1.5},
        {"task.obstacle_position": None, "task.obstacle_top": None, "search.algorithm": "itp"},
        {"limits.hoist_velocity": 0.8, "planner.hoist_order": 15},
    ],
)
def test_other_scenarios_equal_cli(paper, cli, tmp_path, changes):
    s = paper.replace(**changes)
    f = tmp_path / "scenario.toml"
    f.write_text(s.to_toml())
    rep = find_dict(cli("plan", "--scenario", str(f), "--format", "json"), "transport_time")
    mine = dpcrane.plan(s).to_dict()
    for key in REPORT_KEYS & set(rep):
        assert rep[key] == mine[key], key


def test_optimal_method_equals_cli(paper, cli):
    """method="optimal" selects the core's LP planner (when this build has it). The
    plumbing is tested with the fixed hoist, which plans in milliseconds (the default
    co-optimizer takes seconds; it is tested in the core)."""
    paper = paper.replace(**{"planner.optimal.hoist": "fixed"})
    try:
        p = dpcrane.plan(paper, method="optimal")
    except ValueError as e:
        pytest.skip(f"optimal planner unavailable: {e}")
    assert p.method == "optimal" and p.scenario.planner.method == "optimal"
    assert dpcrane.plan(paper.replace(**{"planner.method": "optimal"}), method=None).to_dict() \
        == p.to_dict()
    rep = find_dict(cli("plan", "--method", "optimal", "--set", "planner.optimal.hoist=fixed",
                        "--format", "json"), "transport_time")
    mine = p.to_dict()
    for key in REPORT_KEYS & set(rep):
        assert rep[key] == mine[key], key


# ----------------------------------------------------------------- plans that travel


@pytest.mark.parametrize("method", ["polynomial", "optimal"])
def test_plan_save_load_and_pickle_are_bit_for_bit(tmp_path, method):
    import pickle

    s = dpcrane.Scenario.paper()
    p = dpcrane.plan(s, method=method)
    path = tmp_path / "plan.json"
    p.save(path)
    q = dpcrane.load_plan(path)
    r = pickle.loads(pickle.dumps(p))
    for other in (q, r):
        assert other == p and other.to_json() == p.to_json()
        assert other.transport_time == p.transport_time
        assert other.scenario == p.scenario
        t = np.linspace(0.0, p.transport_time, 101)
        a, b = p.reference(t), other.reference(t)
        assert all(np.array_equal(a[k], b[k]) for k in a)
        m1 = dpcrane.simulate(s, p, controller="flatness_pd").metrics
        m2 = dpcrane.simulate(other.scenario, other, controller="flatness_pd").metrics
        assert m1 == m2
    assert p != dpcrane.plan(s.replace(**{"task.target": 1.4}), method="polynomial")


def test_load_plan_refuses_foreign_files(tmp_path):
    p = dpcrane.plan(dpcrane.Scenario.paper())
    text = p.to_json()
    bad = tmp_path / "bad.json"
    bad.write_text(text.replace('"version": 1', '"version": 9'))
    with pytest.raises(ValueError, match=r"invalid plan file: version = 9: must be 1"):
        dpcrane.load_plan(bad)
    with pytest.raises(ValueError, match="invalid plan file: not JSON"):
        dpcrane.Plan.from_json("[")
    with pytest.raises(OSError, match="cannot read"):
        dpcrane.load_plan(tmp_path / "missing.json")


def test_sample_at_rate_is_the_reference_and_integrates_to_it():
    """Rows at t = k / rate exactly, equal to Plan.reference; the exported velocities
    integrate (Simpson, 1 kHz) to the exported positions within 1e-9 m; dpcrane export
    --format mat writes the same columns (scipy reads it)."""
    p = dpcrane.plan(dpcrane.Scenario.paper(), method="optimal")
    tab = p.sample_at_rate(1000.0)
    assert list(tab) == list(dpcrane.EXPORT_COLUMNS)
    n = len(tab["t"])
    assert n == math.ceil(p.transport_time * 1000) + 1
    assert np.array_equal(tab["t"], np.arange(n) / 1000.0)
    r = p.reference(tab["t"])
    assert np.array_equal(tab["trolley_position"], r["x_r"])
    assert np.array_equal(tab["hoist_velocity"], r["l1dot_r"])
    assert np.array_equal(tab["trolley_force"], r["fx_ff"])
    for pos, vel in (("trolley_position", "trolley_velocity"), ("hoist_position", "hoist_velocity")):
        m = (n - 1) // 2 * 2  # an even number of intervals
        v, h = tab[vel][: m + 1], 1e-3
        simpson = h / 3 * (v[0:-1:2] + 4 * v[1::2] + v[2::2])
        integrated = tab[pos][0] + np.cumsum(simpson)
        assert np.max(np.abs(integrated - tab[pos][2 : m + 1 : 2])) < 1e-9, pos
    with pytest.raises(ValueError, match="rate"):
        p.sample_at_rate(0.0)


def test_export_mat_reads_back_with_scipy(tmp_path):
    scipy_io = pytest.importorskip("scipy.io")
    from conftest import CLI

    if not CLI.is_file():
        pytest.skip(f"CLI binary {CLI} not built")
    plan = tmp_path / "plan.json"
    p = dpcrane.plan(dpcrane.Scenario.paper())
    p.save(plan)
    out = tmp_path / "plan.mat"
    r = subprocess.run([str(CLI), "export", "--plan", str(plan), "--rate", "100",
                        "--format", "mat", "--out", str(out)], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    m = scipy_io.loadmat(out)
    tab = p.sample_at_rate(100.0)
    for k in dpcrane.EXPORT_COLUMNS:
        assert np.array_equal(m[k].ravel(), tab[k]), k
    assert m["rate"].item() == 100.0


def test_plan_html_lists_the_usage_the_active_limit_and_the_hoist():
    p = dpcrane.plan(dpcrane.Scenario.paper())
    h = p._repr_html_()
    assert h.startswith("<table>") and h.endswith("</table>")
    assert "dpcrane.Plan (polynomial method)" in h
    for k in p.usage:
        assert f"usage {k}" in h
    assert h.count(">active<") == 1 and "least rope tension" in h
    assert "8.888931" in h


def test_robust_report_from_a_plan_file(paper):
    """Issue 29: a plan file's ``robust`` report reads as ``robust_residual_deg``,
    ``robust_design_models`` and ``robust``, and ``to_dict`` has the CLI's ``robust_``
    keys; without one they are None and the keys are absent."""
    import json

    s = paper.replace({"planner.robust.payload_mass": [0.5, 5.0]})
    p = dpcrane.plan(s)
    assert p.robust_residual_deg is None and p.robust_design_models is None
    assert p.robust is None
    assert not any(k.startswith("robust") for k in p.to_dict())
    report = {
        "residual_deg": 0.048,
        "worst": {"sling_length": 0.4, "hook_mass": 5.0, "payload_mass": 5.0},
        "design_models": 5,
        "verification_models": 9,
        "bound_deg": 0.046,
    }
    d = json.loads(p.to_json())
    d["plan"]["robust"] = report
    q = dpcrane.Plan.from_json(json.dumps(d))
    assert q.robust_residual_deg == 0.048 and q.robust_design_models == 5
    assert q.robust == report
    t = q.to_dict()
    assert t["robust_residual_deg"] == 0.048 and t["robust_design_models"] == 5
    assert t["robust_verification_models"] == 9 and t["robust_bound_deg"] == 0.046
    assert t["robust_worst"] == report["worst"]
    assert "robust worst residual" in q._repr_html_()
    assert dpcrane.Plan.from_json(q.to_json()).robust == report
    d["plan"]["robust"]["residual_deg"] = -1.0
    with pytest.raises(ValueError, match=r"plan\.robust\.residual_deg = -1"):
        dpcrane.Plan.from_json(json.dumps(d))
