"""dpcrane.distributed.sweep on a local Dask cluster (two worker processes on 127.0.0.1):
row-for-row equality with dpcrane.sweep, streaming to CSV / Parquet, a worker killed
mid-sweep. Skipped as a whole when dask.distributed is not installed."""

from __future__ import annotations

import csv
import math
import os
import signal
import subprocess
import sys
import time

import numpy as np
import pytest

pytest.importorskip("distributed", reason="needs dask[distributed] (pip install 'dpcrane[distributed]')")

from distributed import Client, LocalCluster  # noqa: E402

# The scheduler's HTTP server (health, metrics; 127.0.0.1 like everything here) moves
# to a free port when 8787 is taken, with a warning.
pytestmark = pytest.mark.filterwarnings("ignore:Port 8787 is already in use")

import dpcrane  # noqa: E402
import dpcrane.distributed as dd  # noqa: E402
from conftest import CLI  # noqa: E402

# Invalid (mass -1, grid_points 50: below the minimum grid), infeasible (search.upper 5)
# and ok points.
AXES = {
    "search.grid_points": [4001.0, 1201.0, 50.0],
    "crane.payload_mass": [-1.0, 1.0, 2.5],
    "search.upper": [5.0, 20.0],
}
SIZES = [len(v) for v in AXES.values()]


def cluster_kwargs(n_workers=2):
    return dict(n_workers=n_workers, processes=True, threads_per_worker=1,
                host="127.0.0.1", dashboard_address=None)


@pytest.fixture(scope="module")
def client():
    # Not the default client: sweep(client=c) must not depend on one.
    with LocalCluster(**cluster_kwargs()) as cluster, \
            Client(cluster, set_as_default=False) as c:
        c.wait_for_workers(2, timeout=60)
        yield c


def assert_same(got, want):
    """Same columns in the same order, same values bit for bit, same text."""
    assert list(got) == list(want)
    for k, w in want.items():
        g = got[k]
        assert g.dtype == w.dtype and g.shape == w.shape, k
        if k in dpcrane.TEXT_COLUMNS:
            assert g.tolist() == w.tolist(), k
        else:
            assert np.array_equal(g.view(np.uint64), w.view(np.uint64)), k


# --------------------------------------------------------------------- no cluster needed


@pytest.mark.parametrize("sizes", [(), (1,), (7,), (3, 4), (2, 1, 5), (4, 3, 2), (1, 9, 1)])
@pytest.mark.parametrize("chunk", [1, 2, 3, 5, 8, 100])
def test_chunks_are_contiguous_products(sizes, chunk):
    total = math.prod(sizes)
    index = np.arange(total).reshape(sizes)
    next_start = 0
    for start, stop, sel in dd._chunk_selections(sizes, chunk):
        assert start == next_start and start < stop
        assert stop - start <= chunk
        assert index[tuple(slice(s, s + 1) if isinstance(s, int) else s for s in sel)
                     ].ravel().tolist() == list(range(start, stop))
        next_start = stop
    assert next_start == total


def test_import_error_names_the_extra():
    code = ("import sys; sys.modules['distributed'] = None\n"
            "try:\n    import dpcrane.distributed\n"
            "except ImportError as e:\n    print(e)\n")
    p = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True,
                       timeout=120)
    assert 'pip install "dpcrane[distributed]"' in p.stdout, p.stdout + p.stderr


# --------------------------------------------------------------------- on the cluster


def test_cluster_is_on_loopback(client):
    workers = client.scheduler_info()["workers"]
    assert len(workers) == 2
    assert client.scheduler.address.startswith("tcp://127.0.0.1:")
    assert all(a.startswith("tcp://127.0.0.1:") for a in workers)


@pytest.mark.parametrize("chunk", [1, 5, 7, 1000])
def test_equals_local_sweep(client, paper, chunk):
    want = dpcrane.sweep(paper, AXES, jobs=2)
    assert set(want["status"]) == {"ok", "infeasible", "invalid"}
    got = dd.sweep(paper, AXES, client=client, chunk=chunk)
    assert_same(got, want)


def test_simulated_optimal_and_diverged(client, paper):
    axes = {"crane.payload_mass": [1.0, -1.0, 2.0], "limits.payload_swing_deg": [1.5, 2.0]}
    want = dpcrane.sweep(paper, axes, simulate=True, controller="flatness_pd", settle=1.0)
    got = dd.sweep(paper, axes, client=client, chunk=2, simulate=True,
                   controller="flatness_pd", settle=1.0)
    assert_same(got, want)

    # Force saturations that never bind: the step check does not judge the loop, and
    # RK4 at dt = 0.5 diverges.
    saturated = paper.replace(
        **{"control.max_trolley_force": 1e300, "control.max_hoist_force": 1e300})
    want = dpcrane.sweep(saturated, {"crane.payload_mass": [1.0, 2.0]}, simulate=True, dt=0.5)
    assert want["status"].tolist() == ["diverged", "diverged"]
    got = dd.sweep(saturated, {"crane.payload_mass": [1.0, 2.0]}, client=client, chunk=1,
                   simulate=True, dt=0.5)
    assert_same(got, want)

    # Any optimal plans serve (the method's plumbing): the fixed hoist's take milliseconds.
    axes = {"crane.payload_mass": [1.0, 2.0]}
    paper = paper.replace(**{"planner.optimal.hoist": "fixed"})
    want = dpcrane.sweep(paper.replace(**{"planner.method": "optimal"}), axes)
    got = dd.sweep(paper, axes, client=client, chunk=1, method="optimal")
    assert_same(got, want)
    assert not np.array_equal(got["transport_time"], dd.sweep(paper, axes, client=client)[
        "transport_time"])  # the method took effect


def test_default_client_frame_progress_and_empty_axes(client, paper):
    calls = []
    with pytest.raises(ValueError, match="needs a Dask client"):
        dd.sweep(None, {"crane.payload_mass": [1.0]})
    with client.as_current():  # client=None: the current client
        got = dd.sweep(None, {"crane.payload_mass": [1.0, 2.0, 3.0]}, chunk=2,
                       as_frame=True, progress=lambda done, total: calls.append((done, total)))
    assert calls == [(1, 3), (3, 3)]  # 3 points in chunks of at most 2: 1 + 2
    want = dpcrane.sweep(None, {"crane.payload_mass": [1.0, 2.0, 3.0]}, as_frame=True)
    assert got.equals(want)
    assert_same(dd.sweep(paper, {}, client=client), dpcrane.sweep(paper, {}))


def test_errors_raise_before_any_task(client, paper, monkeypatch):
    def no_submit(*args, **kwargs):
        raise AssertionError("a task was submitted")

    monkeypatch.setattr(client, "submit", no_submit)

    def both(exc, axes, **kw):
        with pytest.raises(exc) as local:
            dpcrane.sweep(paper, axes, **kw)
        with pytest.raises(exc) as dist:
            dd.sweep(paper, axes, client=client, **kw)
        return str(local.value), str(dist.value)

    a, b = both(ValueError, {"crane.payload_mas": [1.0]})
    assert a == b and "crane.payload_mas" in b
    a, b = both(ValueError, {"crane.payload_mass": []})
    assert a == b
    # Every value is checked up front, not only the first.
    for values in ([100.5, 101], [101, 4001, 100.5]):
        a, b = both(ValueError, {"crane.payload_mass": [1.0, 2.0], "search.grid_points": values})
        assert a == b and "100.5" in b
        with pytest.raises(ValueError) as v:
            dpcrane.validate_axes(paper, {"search.grid_points": values})
        assert str(v.value) == a
    a, b = both(ValueError, {"crane.payload_mass": [1.0]}, simulate=True, controller="x")
    assert a == b
    both(TypeError, {"crane.payload_mass": ["heavy"]})
    with pytest.raises(ValueError, match="planner.method"):
        dd.sweep(paper, {}, client=client, method="fastest")
    with pytest.raises(ValueError, match="as_frame"):
        dd.sweep(paper, {}, client=client, out="x.csv", as_frame=True)
    with pytest.raises(ValueError, match="chunk"):
        dd.sweep(paper, {}, client=client, chunk=0)


def test_stream_csv_equals_memory_and_cli(client, paper, tmp_path):
    out = tmp_path / "sweep.csv"
    want = dd.sweep(paper, AXES, client=client, chunk=3)
    assert_same(want, dpcrane.sweep(paper, AXES))
    rows_seen = []
    n = dd.sweep(paper, AXES, client=client, chunk=3, out=out, window=2,
                 progress=lambda done, total: rows_seen.append(
                     sum(1 for _ in open(out, newline="")) - 1))
    assert n == len(want["status"]) == math.prod(SIZES)
    # Streamed: after each chunk the file holds the rows delivered so far.
    assert rows_seen == [stop for _, stop, _ in dd._chunk_selections(SIZES, 3)]
    with open(out, newline="") as f:
        rows = list(csv.reader(f))
    assert rows[0] == list(want) and len(rows) == n + 1
    for i, row in enumerate(rows[1:]):
        for name, field in zip(rows[0], row):
            w = want[name][i]
            if name in dpcrane.TEXT_COLUMNS:
                assert field == w, (name, i)
            elif field == "":
                assert math.isnan(w) and name not in AXES, (name, i)
            else:
                assert float(field).hex() == float(w).hex(), (name, i)
    # The fingerprint file of dpcrane.sweep(out=) for the same sweep.
    local = tmp_path / "local.csv"
    dpcrane.sweep(paper, AXES, out=local)
    assert out.read_bytes() == local.read_bytes()
    side = tmp_path / "sweep.csv.sweep.json"
    assert side.read_bytes() == (tmp_path / "local.csv.sweep.json").read_bytes()

    # Byte for byte the CLI's sweep CSV, and the CLI resumes the file.
    if not CLI.is_file():
        pytest.skip(f"CLI binary {CLI} not built")
    dd.sweep(paper, AXES, client=client, chunk=4, out=out)
    ref = tmp_path / "cli.csv"
    args = [str(CLI), "sweep"]
    for k, v in AXES.items():
        args += ["--vary", f"{k}={','.join(repr(x) for x in v)}"]
    p = subprocess.run(args + ["--out", str(ref)], capture_output=True, text=True, timeout=300)
    assert p.returncode == 0, p.stderr
    whole = out.read_bytes()
    assert whole == ref.read_bytes()
    out.write_bytes(whole[: whole.index(b"\n", whole.index(b"\n") + 1) + 1])  # header + 1 row
    p = subprocess.run(args + ["--out", str(out), "--resume"], capture_output=True, text=True,
                       timeout=300)
    assert p.returncode == 0, p.stderr
    assert "(1 kept from the existing file)" in p.stderr, p.stderr
    assert out.read_bytes() == whole


MC = dict(samples=200, seed=7, distributions={
    "plant.sling_length": "uniform(0.3,0.5)",
    "plant.payload_mass": ("uniform", 0.5, 5.0),
    "plant.gust_intensity": "choice(0,0.5)",
})


@pytest.mark.parametrize("chunk", [1000, 37])
def test_monte_carlo_equals_local(client, paper, tmp_path, chunk):
    """A 200-sample Monte Carlo with simulation on the 2-worker cluster: the table, its
    summary and the streamed CSV (with its fingerprint file) are dpcrane.sweep's byte for
    byte, for one chunk and for chunks that cut the samples anywhere."""
    axes = {"limits.payload_swing_deg": [2.0, 3.0]}
    want = dpcrane.sweep(paper, axes, simulate=True, **MC)
    got = dd.sweep(paper, axes, client=client, chunk=chunk, simulate=True, **MC)
    assert len(want["sample"]) == 400
    assert_same(got, want)
    assert dpcrane.summary(got) == dpcrane.summary(want)
    seen = []
    out, local = tmp_path / "mc.csv", tmp_path / "local.csv"
    n = dd.sweep(paper, axes, client=client, chunk=chunk, simulate=True, out=out,
                 progress=lambda done, total: seen.append((done, total)), **MC)
    assert n == 400 and seen[-1] == (400, 400)
    assert [d for d, _ in seen] == sorted({min(400, k) for k in range(chunk, 400 + chunk, chunk)})
    dpcrane.sweep(paper, axes, simulate=True, out=local, **MC)
    assert out.read_bytes() == local.read_bytes()
    assert (tmp_path / "mc.csv.sweep.json").read_bytes() == \
        (tmp_path / "local.csv.sweep.json").read_bytes()


def test_monte_carlo_errors_raise_before_any_task(client, paper):
    with pytest.raises(ValueError, match="samples"):
        dd.sweep(paper, {}, client=client, samples=0, distributions={"plant.sling_length": "uniform(0.3,0.5)"})
    with pytest.raises(ValueError, match="needs samples"):
        dd.sweep(paper, {}, client=client, distributions={"plant.sling_length": "uniform(0.3,0.5)"})
    with pytest.raises(ValueError, match="uniform"):
        dd.sweep(paper, {}, client=client, samples=3, distributions={"plant.sling_length": "uniform(0.5,0.3)"})


def test_stream_parquet(client, paper, tmp_path):
    pq = pytest.importorskip("pyarrow.parquet")
    out = tmp_path / "sweep.parquet"
    want = dpcrane.sweep(paper, AXES)
    assert dd.sweep(paper, AXES, client=client, chunk=5, out=out) == math.prod(SIZES)
    table = pq.read_table(out)
    assert table.column_names == list(want)
    got = {k: (np.array(table[k].to_pylist(), dtype=object) if k in dpcrane.TEXT_COLUMNS
               else table[k].to_numpy()) for k in table.column_names}
    assert_same(got, want)


def test_worker_killed_mid_sweep(paper):
    """SIGKILL one worker process while it runs a chunk: the nanny restarts it, the
    scheduler reruns the lost chunk, and every row is there once, in order."""
    axes = {"crane.payload_mass": np.linspace(0.5, 5.0, 30),
            "limits.payload_swing_deg": np.linspace(1.0, 3.0, 8)}
    kw = dict(simulate=True, settle=2.0)
    with LocalCluster(**cluster_kwargs()) as cluster, \
            Client(cluster, set_as_default=False) as c:
        c.wait_for_workers(2, timeout=60)
        killed = {}

        def kill_a_busy_worker(done, total):
            if killed:
                return
            executing = c.run(lambda dask_worker: [str(ts.key) for ts in
                                                   dask_worker.state.executing])
            pids = c.run(os.getpid)
            for addr, keys in executing.items():
                if any(k.startswith("dpcrane-sweep-") for k in keys):
                    killed.update(addr=addr, pid=pids[addr], keys=keys, done=done)
                    os.kill(pids[addr], signal.SIGKILL)
                    return

        t0 = time.perf_counter()
        got = dd.sweep(paper, axes, client=c, chunk=8, progress=kill_a_busy_worker, **kw)
        took = time.perf_counter() - t0
        assert killed, "no worker was busy with a chunk when one was delivered"
        assert killed["done"] < len(got["status"])  # mid-sweep
        with pytest.raises(ProcessLookupError):
            os.kill(killed["pid"], 0)
        # The chunks running on the dead worker were run again on a live one.
        story = c.story(*killed["keys"])
        reran = [e for e in story if e[0] not in ("scheduler", killed["addr"])
                 and tuple(e[2:4]) == ("executing", "memory")]
        assert reran, story
    assert_same(got, dpcrane.sweep(paper, axes, jobs=2, **kw))
    print(f"killed {killed['addr']} after {killed['done']} rows; sweep took {took:.1f} s")
