"""pandas forms: Plan.to_pandas(), Simulation.to_pandas(), sweep(..., as_frame=True) share
one naming scheme, the CLI's CSV headers."""

from __future__ import annotations

import csv
import subprocess
import sys

import numpy as np
import pytest

import dpcrane
from conftest import CLI

pd = pytest.importorskip("pandas")


def test_plan_to_pandas(paper_plan):
    df = paper_plan.to_pandas(n=101)
    ref = paper_plan.sample(n=101)
    assert df.index.name == "t"
    assert list(df.columns) == list(dpcrane.SAMPLE_COLUMNS[1:])
    assert np.array_equal(df.index.to_numpy(), ref["t"])
    for c in df.columns:
        assert np.array_equal(df[c].to_numpy(), ref[c]), c
    assert df.index[-1] == paper_plan.transport_time
    assert df.dtypes.unique().tolist() == [np.dtype("float64")]


def test_plan_to_pandas_at_given_times(paper_plan):
    t = [0.0, 1.0, 20.0]  # after T*: the rest state
    df = paper_plan.to_pandas(t)
    assert df.index.tolist() == t
    assert df.loc[20.0, "x_r"] == paper_plan.sample(20.0)["x_r"]
    one = paper_plan.to_pandas(2.5)
    assert one.index.tolist() == [2.5] and len(one) == 1
    with pytest.raises(ValueError, match=r"t has shape \(2, 2\): must be a scalar or 1-D"):
        paper_plan.to_pandas([[0.0, 1.0], [2.0, 3.0]])
    with pytest.raises(ValueError, match="t = NaN: sample times must be finite"):
        paper_plan.to_pandas([0.0, float("nan")])


def test_simulation_to_pandas(paper_sim):
    df = paper_sim.to_pandas()
    assert df.index.name == "t"
    assert list(df.columns) == list(dpcrane.SERIES_COLUMNS[1:])
    assert np.array_equal(df.index.to_numpy(), paper_sim.series["t"])
    assert np.array_equal(df["theta2_deg"].to_numpy(), paper_sim.series["theta2_deg"])
    empty = dpcrane.simulate(paper_sim.scenario, paper_sim.plan, record_every=0).to_pandas()
    assert len(empty) == 0 and list(empty.columns) == list(dpcrane.SERIES_COLUMNS[1:])


def test_sweep_frame_columns_are_the_dict_keys(paper):
    axes = {"crane.payload_mass": [1.0, 2.0]}
    cols = dpcrane.sweep(paper, axes, simulate=True, dt=5e-3, settle=1.0)
    df = dpcrane.sweep(paper, axes, simulate=True, dt=5e-3, settle=1.0, as_frame=True)
    assert list(df.columns) == list(cols)
    assert df.index.tolist() == [0, 1]
    assert df["status"].tolist() == ["ok", "ok"]


def _csv_header(path) -> list:
    with open(path, newline="") as f:
        return next(csv.reader(f))


def test_one_naming_scheme_with_the_cli_csv(paper, paper_plan, paper_sim, tmp_path):
    """The frames' columns (with the index ``t``) are the headers of the CLI's trajectory,
    simulation and sweep CSV files."""
    if not CLI.is_file():
        pytest.skip(f"CLI binary {CLI} not built")

    def run(*args):
        p = subprocess.run([str(CLI), *args], capture_output=True, text=True, timeout=300,
                           cwd=tmp_path)
        assert p.returncode == 0, p.stderr

    run("plan", "--trajectory", "traj.csv")
    run("simulate", "--output", "series.csv")
    run("sweep", "--vary", "crane.payload_mass=1,2", "--simulate", "--out", "sweep.csv")
    plan_df = paper_plan.to_pandas(n=3)
    sim_df = paper_sim.to_pandas()
    sweep_df = dpcrane.sweep(paper, {"crane.payload_mass": [1.0, 2.0]}, simulate=True,
                             as_frame=True)
    assert _csv_header(tmp_path / "traj.csv") == [plan_df.index.name, *plan_df.columns]
    assert _csv_header(tmp_path / "series.csv") == [sim_df.index.name, *sim_df.columns]
    assert _csv_header(tmp_path / "sweep.csv") == list(sweep_df.columns)


def test_missing_pandas_message(paper_plan, paper_sim, monkeypatch):
    monkeypatch.setitem(sys.modules, "pandas", None)
    for call, what in [
        (lambda: paper_plan.to_pandas(), r"Plan\.to_pandas\(\)"),
        (lambda: paper_sim.to_pandas(), r"Simulation\.to_pandas\(\)"),
        (lambda: dpcrane.sweep(None, {"crane.payload_mass": [1.0]}, as_frame=True),
         r"dpcrane\.sweep\(\.\.\., as_frame=True\)"),
    ]:
        with pytest.raises(ImportError, match=what + r" needs pandas, which is not installed: pip install pandas"):
            call()
