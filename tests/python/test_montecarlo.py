"""sweep(samples=, seed=, distributions=) and summary(): the CLI's Monte Carlo from Python."""

from __future__ import annotations

import csv
import subprocess

import numpy as np
import pytest

import dpcrane
from conftest import CLI

DISTRIBUTIONS = {"crane.sling_length": "uniform(0.3,0.5)", "crane.payload_mass": "choice(0.5,2,5)"}
AXES = {"limits.payload_swing_deg": [2.0, 3.0]}
SIM = dict(simulate=True, dt=0.002, settle=1.0)


@pytest.fixture(scope="module")
def table(paper):
    return dpcrane.sweep(paper, AXES, samples=4, seed=7, distributions=DISTRIBUTIONS, jobs=2, **SIM)


def test_columns_order_and_reproducibility(paper, table):
    cols = list(table)
    assert cols[:4] == ["limits.payload_swing_deg", "sample", "crane.sling_length", "crane.payload_mass"]
    assert cols[-1] == "within_limits"
    assert list(table["sample"]) == [0, 1, 2, 3] * 2
    assert list(table["limits.payload_swing_deg"]) == [2.0] * 4 + [3.0] * 4
    assert np.all((table["crane.sling_length"] >= 0.3) & (table["crane.sling_length"] < 0.5))
    assert set(table["crane.payload_mass"]) <= {0.5, 2.0, 5.0}
    # Every grid point sees the same samples; another jobs count gives the same table.
    assert list(table["crane.sling_length"][:4]) == list(table["crane.sling_length"][4:])
    again = dpcrane.sweep(paper, AXES, samples=4, seed=7, distributions=DISTRIBUTIONS, jobs=1, **SIM)
    for k in table:
        assert list(map(str, again[k])) == list(map(str, table[k])), k
    other = dpcrane.sweep(paper, AXES, samples=4, seed=8, distributions=DISTRIBUTIONS, jobs=1, **SIM)
    assert list(other["crane.sling_length"]) != list(table["crane.sling_length"])


def test_tuples_are_the_text(paper, table):
    t = dpcrane.sweep(
        paper, AXES, samples=4, seed=7, jobs=2,
        distributions={"crane.sling_length": ("uniform", 0.3, 0.5), "crane.payload_mass": ("choice", 0.5, 2, 5)},
        **SIM,
    )
    assert list(t["crane.sling_length"]) == list(table["crane.sling_length"])
    assert list(t["crane.payload_mass"]) == list(table["crane.payload_mass"])


def test_out_is_the_cli_file(paper, tmp_path):
    a = tmp_path / "py.csv"
    n = dpcrane.sweep(paper, AXES, samples=4, seed=7, distributions=DISTRIBUTIONS, out=a, **SIM)
    assert n == 8
    b = tmp_path / "cli.csv"
    args = [str(CLI), "sweep", "--vary", "limits.payload_swing_deg=2,3"]
    for k, v in DISTRIBUTIONS.items():
        args += ["--sample", f"{k}={v}"]
    args += ["--samples", "4", "--seed", "7", "--simulate", "--dt", "0.002", "--settle", "1", "--out", str(b)]
    subprocess.run(args, check=True, capture_output=True)
    assert a.read_bytes() == b.read_bytes()
    assert (tmp_path / "py.csv.sweep.json").read_bytes() == (tmp_path / "cli.csv.sweep.json").read_bytes()


def test_summary_is_the_statistics_of_the_table(table):
    s = dpcrane.summary(table)
    within = int(np.sum(table["within_limits"] == 1))
    assert (s["points"], s["within_limits"]) == (8, within)
    assert s["within_share"] == within / 8
    v = np.sort(table["max_payload_swing_deg"])
    c = s["columns"]["max_payload_swing_deg"]
    # Nearest rank: the ceil(p n / 100)-th smallest of 8 values.
    assert (c["count"], c["p50"], c["p95"], c["p99"], c["max"]) == (8, v[3], v[7], v[7], v[7])
    assert c["mean"] == pytest.approx(float(np.mean(v)), rel=1e-15)
    assert list(s["columns"]) == list(dpcrane.METRIC_COLUMNS)
    # A DataFrame gives the same summary.
    pd = pytest.importorskip("pandas")
    assert dpcrane.summary(pd.DataFrame(table)) == s


def test_summary_needs_a_monte_carlo_table(paper):
    t = dpcrane.sweep(paper, AXES, simulate=True, dt=0.002, settle=1.0)
    with pytest.raises(ValueError, match="no within_limits column"):
        dpcrane.summary(t)


@pytest.mark.parametrize(
    "kwargs, match",
    [
        (dict(samples=3, distributions={"crane.sling_length": "uniform(0.5,0.3)"}),
         r"crane\.sling_length = uniform\(0\.5,0\.3\): B = 0\.3 must be >= A = 0\.5"),
        (dict(samples=3, distributions={"crane.sling_length": "normal(0.4,-1)"}), "SIGMA = -1 must be >= 0"),
        (dict(samples=3, distributions={"crane.sling_length": ("uniform", 0.3, float("nan"))}), "`nan` is not finite"),
        (dict(samples=3, distributions={"crane.sling_length": "choice()"}), r"choice\(\) lists no value"),
        (dict(samples=0, distributions={"crane.sling_length": "uniform(0.3,0.5)"}), "samples = 0: must be in 1..="),
        (dict(samples=-2, distributions={"crane.sling_length": "uniform(0.3,0.5)"}), "samples = -2"),
        (dict(samples=3, distributions={"crane.x": "uniform(0.3,0.5)"}), "`crane.x` is not a scenario field"),
        (dict(samples=3, distributions={"limits.payload_swing_deg": "uniform(1,2)"}), "both sampled and varied"),
        (dict(samples=3, seed=-1, distributions={"crane.sling_length": "uniform(0.3,0.5)"}), "seed = -1"),
        (dict(samples=3), "samples = given: needs distributions="),
        (dict(distributions={"crane.sling_length": "uniform(0.3,0.5)"}), "distributions = given: needs samples="),
    ],
)
def test_bad_values_raise_value_error_naming_the_field(paper, kwargs, match):
    with pytest.raises(ValueError, match=match) as e:
        dpcrane.sweep(paper, AXES, **kwargs)
    assert "\n" not in str(e.value)


def test_a_monte_carlo_without_axes(paper):
    t = dpcrane.sweep(paper, {}, samples=3, distributions={"crane.payload_mass": "normal(2,0.5)"})
    assert list(t)[:2] == ["sample", "crane.payload_mass"]
    assert list(t["status"]) == ["ok"] * 3
    assert "within_limits" not in t
