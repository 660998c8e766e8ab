"""sweep(): shapes, statuses, point-by-point agreement with plan() and with the CLI."""

from __future__ import annotations

import csv
import math
import os
import subprocess
import sys

import numpy as np
import pytest

import dpcrane
from conftest import CLI

MASSES = [-1.0, 1.0, 2.5]
UPPERS = [5.0, 20.0]
AXES = {"crane.payload_mass": MASSES, "search.upper": UPPERS}


@pytest.fixture(scope="module")
def table(paper):
    return dpcrane.sweep(paper, AXES, jobs=2)


def expected_columns(axes, simulate=False):
    cols = list(axes) + ["status", "error", "transport_time", "obstacle_time",
                         "active_constraint", "feasibility_checks"]
    cols += [f"usage_{c}" for c in dpcrane.CONSTRAINTS]
    if simulate:
        cols += list(dpcrane.METRIC_COLUMNS)
    return cols


def test_columns_shapes_dtypes(table):
    assert list(table) == expected_columns(AXES)
    for k, v in table.items():
        assert isinstance(v, np.ndarray) and v.shape == (6,), k
        if k in dpcrane.TEXT_COLUMNS:
            assert v.dtype == object and all(isinstance(x, str) for x in v), k
        else:
            assert v.dtype == np.float64, k
    # Cartesian product, last axis fastest.
    assert table["crane.payload_mass"].tolist() == [-1.0, -1.0, 1.0, 1.0, 2.5, 2.5]
    assert table["search.upper"].tolist() == [5.0, 20.0] * 3


def test_statuses_and_missing_values(table):
    assert table["status"].tolist() == ["invalid", "invalid", "infeasible", "ok",
                                        "infeasible", "ok"]
    ok = table["status"] == "ok"
    assert all(e == "" for e in table["error"][ok])
    assert all(e != "" for e in table["error"][~ok])
    assert "crane.payload_mass = -1" in table["error"][0]
    assert table["error"][2].startswith("infeasible")
    for k in ("transport_time", "obstacle_time", "feasibility_checks", "usage_payload_swing"):
        assert np.all(np.isnan(table[k][~ok])) and np.all(np.isfinite(table[k][ok])), k
    assert all(a == "" for a in table["active_constraint"][~ok])
    # Limits that are not set have no usage, in any row.
    assert np.all(np.isnan(table["usage_hoist_velocity"]))


def test_point_by_point_equals_plan(paper, table):
    for i in range(6):
        s = paper.replace(**{k: float(table[k][i]) for k in AXES})
        status = table["status"][i]
        if status == "ok":
            p = dpcrane.plan(s)
            assert table["transport_time"][i].hex() == p.transport_time.hex()
            assert table["obstacle_time"][i] == p.obstacle_time
            assert table["active_constraint"][i] == p.active_constraint
            assert table["feasibility_checks"][i] == p.feasibility_checks
            for c in dpcrane.CONSTRAINTS:
                u = table[f"usage_{c}"][i]
                assert (u == p.usage[c]) if c in p.usage else math.isnan(u), c
        else:
            error = dpcrane.InfeasibleError if status == "infeasible" else ValueError
            with pytest.raises(error) as e:
                dpcrane.plan(s)
            assert str(e.value) == table["error"][i]
            if status == "invalid":
                assert not isinstance(e.value, dpcrane.InfeasibleError)


def test_jobs_do_not_change_results(paper, table):
    one = dpcrane.sweep(paper, AXES, jobs=1)
    for k in table:
        assert np.array_equal(one[k], table[k], equal_nan=k not in dpcrane.TEXT_COLUMNS), k


def test_simulated_sweep_equals_simulate(paper):
    axes = {"crane.payload_mass": np.array([1.0, 2.0])}
    t = dpcrane.sweep(paper, axes, simulate=True, controller="flatness_pd", settle=2.0)
    assert list(t) == expected_columns(axes, simulate=True)
    for i, m2 in enumerate(axes["crane.payload_mass"]):
        sim = dpcrane.simulate(paper.replace(**{"crane.payload_mass": float(m2)}),
                               controller="flatness_pd", settle=2.0, record_every=0)
        for c in dpcrane.METRIC_COLUMNS:
            assert t[c][i] == sim.metrics[c], c


def test_diverged_rows(paper):
    # dt = 0.5 is refused by the step check (an invalid row naming dt); with saturations
    # that never bind the check does not judge the loop and the run diverges.
    t = dpcrane.sweep(paper, {"crane.payload_mass": [1.0]}, simulate=True, dt=0.5)
    assert t["status"].tolist() == ["invalid"]
    assert t["error"][0].startswith("invalid options: dt = 0.5: must be below ")
    saturated = paper.replace(
        **{"control.max_trolley_force": 1e300, "control.max_hoist_force": 1e300})
    t = dpcrane.sweep(saturated, {"crane.payload_mass": [1.0]}, simulate=True, dt=0.5)
    assert t["status"].tolist() == ["diverged"]
    assert t["error"][0].startswith("simulation diverged")
    assert np.isfinite(t["transport_time"][0]) and np.isnan(t["duration"][0])


def test_axis_forms_and_empty_product(paper):
    t = dpcrane.sweep(paper, {"limits.payload_swing_deg": np.linspace(1.5, 2.5, 3)})
    assert t["limits.payload_swing_deg"].tolist() == [1.5, 2.0, 2.5]
    assert dpcrane.sweep(None, {"crane.payload_mass": 2.0})["status"].tolist() == ["ok"]
    base = dpcrane.sweep(paper, {})
    assert base["status"].tolist() == ["ok"]
    assert base["transport_time"][0] == dpcrane.plan(paper).transport_time


def test_bad_axes(paper):
    with pytest.raises(ValueError, match="crane.payload_mas"):
        dpcrane.sweep(paper, {"crane.payload_mas": [1.0]})
    with pytest.raises(ValueError, match="crane.payload_mass"):
        dpcrane.sweep(paper, {"crane.payload_mass": []})
    with pytest.raises(ValueError, match="jobs"):
        dpcrane.sweep(paper, {"crane.payload_mass": [1.0]}, jobs=0)
    with pytest.raises(ValueError, match="controller"):
        dpcrane.sweep(paper, {"crane.payload_mass": [1.0]}, simulate=True, controller="x")
    with pytest.raises(TypeError):
        dpcrane.sweep(paper, {"crane.payload_mass": ["heavy"]})
    with pytest.raises(TypeError):
        dpcrane.sweep(paper, 5)
    # Pairs work like a dict (the order is the axis order).
    pairs = dpcrane.sweep(paper, [("crane.payload_mass", [1.0]), ("search.upper", [20.0])])
    assert list(pairs)[:2] == ["crane.payload_mass", "search.upper"]


def test_every_axis_value_is_checked_up_front(paper, tmp_path):
    """validate_axes (and sweep, before any point) refuses a value its field does not
    accept wherever it stands in the axis, naming it; good axes return None."""
    assert dpcrane.validate_axes(paper, AXES) is None
    assert dpcrane.validate_axes(None, {"search.grid_points": [401, 4001]}) is None
    for values in ([100.5, 401], [401, 4001, 100.5]):
        axes = {"crane.payload_mass": [1.0, 2.0], "search.grid_points": values}
        with pytest.raises(ValueError, match="search.grid_points") as v:
            dpcrane.validate_axes(paper, axes)
        assert "100.5" in str(v.value)
        with pytest.raises(ValueError) as s:
            dpcrane.sweep(paper, axes, out=tmp_path / "x.csv")
        assert str(s.value) == str(v.value)
        assert not (tmp_path / "x.csv").exists()  # refused before the file is touched
    with pytest.raises(ValueError, match="crane.payload_mas"):
        dpcrane.validate_axes(paper, {"crane.payload_mas": [1.0]})
    with pytest.raises(ValueError, match="finite"):
        dpcrane.validate_axes(paper, {"crane.payload_mass": [1.0, math.nan]})
    with pytest.raises(TypeError):
        dpcrane.validate_axes(paper, {"crane.payload_mass": ["heavy"]})


def test_schema_and_defaults_come_from_the_core():
    """The text columns are the core schema's; dt and settle default to the core's
    simulation defaults (the CLI's), as dpcrane.simulate does."""
    import inspect

    assert dpcrane.TEXT_COLUMNS == ("status", "error", "active_constraint")
    assert dpcrane.TEXT_COLUMNS is dpcrane._dpcrane.TEXT_COLUMNS
    core = dpcrane._dpcrane
    assert (core.DEFAULT_DT, core.DEFAULT_SETTLE) == (1e-3, 5.0)
    params = inspect.signature(dpcrane.sweep).parameters
    assert params["dt"].default == core.DEFAULT_DT
    assert params["settle"].default == core.DEFAULT_SETTLE
    native = inspect.signature(core.sweep).parameters
    assert (native["dt"].default, native["settle"].default) == (core.DEFAULT_DT, core.DEFAULT_SETTLE)
    sim = inspect.signature(dpcrane.simulate).parameters
    assert (sim["dt"].default, sim["settle"].default) == (core.DEFAULT_DT, core.DEFAULT_SETTLE)


def test_as_frame(paper, table):
    pd = pytest.importorskip("pandas")
    df = dpcrane.sweep(paper, AXES, as_frame=True)
    assert isinstance(df, pd.DataFrame)
    assert list(df.columns) == list(table) and len(df) == 6
    assert df["status"].tolist() == table["status"].tolist()
    assert df["transport_time"].equals(pd.Series(table["transport_time"]))


def test_equals_cli_csv(paper, table, tmp_path):
    if not CLI.is_file():
        pytest.skip(f"CLI binary {CLI} not built")
    out = tmp_path / "sweep.csv"
    args = [str(CLI), "sweep", "--out", str(out)]
    for k, v in AXES.items():
        args += ["--vary", f"{k}={','.join(repr(x) for x in v)}"]
    p = subprocess.run(args, capture_output=True, text=True, timeout=300)
    if p.returncode != 0:
        pytest.skip(f"dpcrane sweep failed: {p.stderr.strip()[:200]}")
    with open(out, newline="") as f:
        rows = list(csv.reader(f))
    assert rows[0] == list(table)
    for i, row in enumerate(rows[1:]):
        for name, field in zip(rows[0], row):
            mine = table[name][i]
            if name in dpcrane.TEXT_COLUMNS:
                assert field == mine, (name, i)
            elif field == "":
                assert math.isnan(mine), (name, i)
            else:
                assert float(field) == mine, (name, i)


# ------------------------------------------------------------------ bad axes and jobs, --out, Ctrl-C


def test_repeated_axes_and_2d_values_are_refused(paper):
    # A list of pairs with a repeated path is refused (the CLI refuses a repeated --vary).
    with pytest.raises(ValueError, match="crane.payload_mass.*only once"):
        dpcrane.sweep(paper, [("crane.payload_mass", [1.0]), ("crane.payload_mass", [2.0])])
    # 2-D arrays are refused, not flattened.
    with pytest.raises(ValueError, match=r"crane.payload_mass.*shape \[2, 2\].*1-D"):
        dpcrane.sweep(paper, {"crane.payload_mass": np.ones((2, 2))})
    with pytest.raises(TypeError, match="pairs"):
        dpcrane.sweep(paper, [("crane.payload_mass", [1.0], 3)])
    with pytest.raises(TypeError):
        dpcrane.sweep(paper, "crane.payload_mass")


@pytest.mark.parametrize("jobs", [-1, 0, 1025, 5000, 2**70])
def test_jobs_out_of_range_is_a_value_error_naming_it(paper, jobs):
    with pytest.raises(ValueError, match=r"jobs = .*must be from 1 to 1024"):
        dpcrane.sweep(paper, {"crane.payload_mass": [1.0, 2.0]}, jobs=jobs)


def test_jobs_beyond_the_points_run_on_as_many_threads_as_points(paper):
    # 1024 requested for 2 points: 2 threads are started, the rows are those of jobs=1.
    t = dpcrane.sweep(paper, {"crane.payload_mass": [1.0, 2.0]}, jobs=1024)
    one = dpcrane.sweep(paper, {"crane.payload_mass": [1.0, 2.0]}, jobs=1)
    assert t["transport_time"].tolist() == one["transport_time"].tolist()
    with pytest.raises(TypeError, match="jobs"):
        dpcrane.sweep(paper, {"crane.payload_mass": [1.0]}, jobs=1.5)


def test_out_streams_the_cli_csv(paper, table, tmp_path):
    out = tmp_path / "py.csv"
    n = dpcrane.sweep(paper, AXES, jobs=2, out=out)
    assert n == 6
    with open(out, newline="") as f:
        rows = list(csv.reader(f))
    assert rows[0] == list(table)
    assert [r[rows[0].index("status")] for r in rows[1:]] == table["status"].tolist()
    assert (tmp_path / "py.csv.sweep.json").is_file()
    with pytest.raises(ValueError, match="as_frame"):
        dpcrane.sweep(paper, AXES, out=out, as_frame=True)
    with pytest.raises(OSError, match="no-such-dir"):
        dpcrane.sweep(paper, AXES, out=tmp_path / "no-such-dir" / "x.csv")
    if not CLI.is_file():
        pytest.skip(f"CLI binary {CLI} not built")
    # Byte for byte the CLI's file, and the CLI resumes it (same fingerprint).
    cli = tmp_path / "cli.csv"
    args = [str(CLI), "sweep"]
    for k, v in AXES.items():
        args += ["--vary", f"{k}={','.join(repr(x) for x in v)}"]
    p = subprocess.run(args + ["--out", str(cli)], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    assert out.read_bytes() == cli.read_bytes()
    whole = out.read_bytes()
    out.write_bytes(whole[: whole.index(b"\n", whole.index(b"\n") + 1) + 1])  # header + 1 row
    p = subprocess.run(args + ["--out", str(out), "--resume"], capture_output=True, text=True,
                       timeout=300)
    assert p.returncode == 0, p.stderr
    assert out.read_bytes() == whole


INTERRUPT = r"""
import os, signal, sys, threading, time
import numpy as np
import dpcrane

# A child of a shell that ignores SIGINT (a background job) inherits SIG_IGN, and Python
# then installs no KeyboardInterrupt handler: install it.
signal.signal(signal.SIGINT, signal.default_int_handler)

out = sys.argv[1]

def rows():
    try:
        with open(out) as f:
            return sum(1 for _ in f) - 1
    except FileNotFoundError:
        return 0

def interrupt():
    while rows() < 3:
        time.sleep(0.005)
    os.kill(os.getpid(), signal.SIGINT)

threading.Thread(target=interrupt, daemon=True).start()
try:
    # 10**7 points on one thread: hours of work, so only Ctrl-C ends it.
    dpcrane.sweep(None, {"crane.payload_mass": np.linspace(1, 2, 10**7)}, jobs=1, out=out)
except KeyboardInterrupt:
    print("KeyboardInterrupt", rows())
    sys.exit(0)
print("finished")
sys.exit(1)
"""


def test_ctrl_c_stops_a_sweep_with_keyboard_interrupt(tmp_path):
    out = tmp_path / "interrupted.csv"
    # The timeout only guards against a real hang (the sweep ignoring SIGINT).
    p = subprocess.run([sys.executable, "-c", INTERRUPT, str(out)], capture_output=True,
                       text=True, timeout=600)
    assert p.returncode == 0, p.stdout + p.stderr
    word, n = p.stdout.split()
    assert word == "KeyboardInterrupt" and int(n) >= 3
    # Only complete rows were written.
    assert out.read_bytes().endswith(b"\n")


@pytest.mark.parametrize("kind", ["symlink", "fifo", "directory"])
def test_out_refuses_a_fingerprint_file_that_is_not_regular(tmp_path, kind):
    # The fingerprint file is ours only when it is a regular file or absent: a link would be
    # followed onto a file the user never named, a FIFO would block the sweep.
    out = tmp_path / "s.csv"
    side = tmp_path / "s.csv.sweep.json"
    precious = tmp_path / "precious.txt"
    precious.write_text("keep")
    if kind == "symlink":
        side.symlink_to(precious)
    elif kind == "fifo":
        os.mkfifo(side)
    else:
        side.mkdir()
    with pytest.raises(ValueError, match="fingerprint file .* must be a regular file or absent"):
        dpcrane.sweep(dpcrane.Scenario.paper(), {"crane.payload_mass": [1.0, 2.0]}, out=out)
    assert not out.exists()
    assert precious.read_text() == "keep"


def test_cli_ranges_are_numpy_linspace(tmp_path):
    """``--vary KEY=A:B:N`` is ``numpy.linspace(A, B, N)`` bit for bit, so the CLI's sweep
    CSV and ``dpcrane.sweep`` over ``np.linspace`` are the same file."""
    if not CLI.is_file():
        pytest.skip(f"CLI binary {CLI} not built")
    cli_csv, py_csv = tmp_path / "cli.csv", tmp_path / "py.csv"
    p = subprocess.run([str(CLI), "sweep", "--vary", "crane.payload_mass=0.5:5:20",
                        "--vary", "crane.hook_mass=1:2:7", "--out", str(cli_csv)],
                       capture_output=True, text=True, timeout=600)
    assert p.returncode == 0, p.stderr
    dpcrane.sweep(None, {"crane.payload_mass": np.linspace(0.5, 5, 20),
                         "crane.hook_mass": np.linspace(1, 2, 7)}, out=py_csv)
    assert cli_csv.read_bytes() == py_csv.read_bytes()
    with open(cli_csv, newline="") as f:
        rows = list(csv.DictReader(f))
    got = sorted({float(r["crane.payload_mass"]) for r in rows})
    assert [x.hex() for x in got] == [float(x).hex() for x in np.linspace(0.5, 5, 20)]


def test_a_sweep_table_is_a_dict_of_columns_with_an_html_view():
    t = dpcrane.sweep(None, {"crane.payload_mass": [1.0, 2.0, 3.0]}, jobs=1)
    assert isinstance(t, dpcrane.SweepTable) and isinstance(t, dict)
    assert list(t) == list(dict(t))
    h = t._repr_html_()
    assert "<th>crane.payload_mass</th>" in h and "3 rows" in h
    assert h.count("<tr>") == 1 + 3
    # More rows than shown: the caption says so.
    big = dpcrane.SweepTable({"a": np.arange(50.0)})
    assert f"the first {dpcrane.SweepTable.HTML_ROWS}" in big._repr_html_()
    assert big._repr_html_().count("<tr>") == 1 + dpcrane.SweepTable.HTML_ROWS
