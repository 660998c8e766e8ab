"""Sweeps beyond one machine: :func:`dpcrane.sweep` on a Dask cluster.

::

    from dask.distributed import Client
    import dpcrane, dpcrane.distributed

    client = Client("tcp://scheduler-host:8786")      # or Client(LocalCluster(...))
    table = dpcrane.distributed.sweep(
        dpcrane.Scenario.paper(),
        {"crane.payload_mass": np.linspace(0.5, 5, 100), "limits.payload_swing_deg": [1, 2]},
        client=client,
    )
    dpcrane.distributed.sweep(scenario, axes, client=client, out="sweep.csv")  # streamed

The cartesian product of the axes (last axis fastest, the row order of
:func:`dpcrane.sweep`) is cut into chunks of contiguous rows; every chunk is a smaller
product (one value of each leading axis, a slice of one axis, all values of the axes
after it), so the Rust sweep runs it unchanged on a worker, with the GIL released. The
scenario travels as TOML text. Chunks are pure functions of their inputs: a chunk lost
with a worker is recomputed by Dask's scheduler elsewhere, and every row appears exactly
once, in order.

Needs Dask's distributed scheduler: ``pip install "dpcrane[distributed]"``. Scheduler and
workers are Dask's own (``dask scheduler``, ``dask worker tcp://host:8786``); the workers
need this same ``dpcrane`` installed.
"""

from __future__ import annotations

import itertools
import math
import os
import uuid
from dataclasses import dataclass
from typing import (
    IO,
    TYPE_CHECKING,
    Any,
    Callable,
    Dict,
    Iterator,
    List,
    Mapping,
    Optional,
    Sequence,
    Tuple,
    Union,
)

import numpy as np

if TYPE_CHECKING:
    from ._dpcrane import _ControllerName

try:
    from distributed import Client, Future, as_completed, get_client
except ImportError as _e:  # pragma: no cover - depends on the environment
    raise ImportError(
        "dpcrane.distributed needs Dask's distributed scheduler, which is not installed: "
        'pip install "dpcrane[distributed]"  (or: pip install "dask[distributed]")'
    ) from _e

from . import _dpcrane, _frames
from . import SweepTable
from ._dpcrane import TEXT_COLUMNS, Scenario

__all__ = ["DEFAULT_CHUNK", "sweep"]

#: Points per chunk (one Dask task) when ``chunk`` is not given: the core's points per
#: worker thread (the CLI's chunk per thread).
DEFAULT_CHUNK: int = _dpcrane.CHUNK_PER_JOB

ArrayLike = Union[float, Sequence[float], "np.ndarray"]
Columns = Dict[str, np.ndarray]
_Axes = Tuple[Tuple[str, np.ndarray], ...]


# --------------------------------------------------------------------------- chunks


@dataclass(frozen=True)
class _Chunk:
    """Rows ``start..stop`` of the sweep, as the product of ``axes`` (sub-axes)."""

    index: int
    start: int
    stop: int
    axes: _Axes


def _chunk_selections(
    sizes: Sequence[int], chunk: int
) -> Iterator[Tuple[int, int, Tuple[Union[int, slice], ...]]]:
    """Cuts the row-major product of axes of ``sizes`` into runs of contiguous rows, each a
    product itself: yields ``(start, stop, selection)`` in row order, where ``selection``
    holds one index for each of the leading axes ``0..k-1``, a slice of axis ``k``, and
    nothing for the axes after ``k`` (all values). ``k`` is the first axis whose trailing
    block (the product of the sizes after it) has at most ``chunk`` rows, so every run has
    at most ``max(chunk, 1)`` rows."""
    chunk = max(int(chunk), 1)
    n = len(sizes)
    if n == 0:
        yield 0, 1, ()
        return
    inner = [1] * n  # inner[j] = prod(sizes[j+1:])
    for j in range(n - 2, -1, -1):
        inner[j] = inner[j + 1] * sizes[j + 1]
    k = next(j for j in range(n) if inner[j] <= chunk)
    # Axis k in `parts` near-equal slices of at most chunk // inner[k] values.
    parts = -(-sizes[k] // max(1, chunk // inner[k]))
    cuts = [sizes[k] * p // parts for p in range(parts + 1)]
    for outer_flat, outer in enumerate(itertools.product(*(range(s) for s in sizes[:k]))):
        base = outer_flat * sizes[k]
        for lo, hi in zip(cuts, cuts[1:]):
            yield (base + lo) * inner[k], (base + hi) * inner[k], (*outer, slice(lo, hi))


def _chunks(axes: _Axes, chunk: int) -> Iterator[_Chunk]:
    """The chunks of the sweep over ``axes``, in row order (lazily: a sweep of any size)."""
    sizes = [len(v) for _, v in axes]
    for index, (start, stop, sel) in enumerate(_chunk_selections(sizes, chunk)):
        sub: List[Tuple[str, np.ndarray]] = []
        for j, (path, values) in enumerate(axes):
            if j < len(sel):
                s = sel[j]
                part = values[s : s + 1] if isinstance(s, int) else values[s]
            else:
                part = values
            sub.append((path, part))
        yield _Chunk(index, start, stop, tuple(sub))


# --------------------------------------------------------------------------- workers


@dataclass(frozen=True)
class _CsvText:
    """A chunk's rows as CSV text (written on the worker by the core's CSV writer)."""

    rows: str
    n: int


@dataclass(frozen=True)
class _MonteCarlo:
    """A Monte Carlo's arguments as :func:`dpcrane.sweep` takes them (distributions as
    the core's text)."""

    samples: int
    seed: Optional[int]
    distributions: Tuple[Tuple[str, str], ...]


def _run_chunk(
    toml: str,
    axes: _Axes,
    simulate: bool,
    controller: _ControllerName,
    dt: float,
    settle: float,
    jobs: Optional[int],
    csv: bool,
    mc: Optional[_MonteCarlo] = None,
    rows: Optional[Tuple[int, int]] = None,
) -> Union[Columns, _CsvText]:
    """One chunk on a worker (the Dask task): the Rust sweep over the chunk's sub-axes
    (GIL released), as columns or, with ``csv``, as the rows of the CLI's sweep CSV (so
    that the formatting too is spread over the workers). Every value of the sub-axes is
    one of the whole sweep's, which passed :func:`dpcrane.validate_axes` on the client.

    A Monte Carlo chunk (``mc``) gets the whole sweep's axes and its rows ``rows =
    (start, stop)``: each sample draws from the stream of its index in the whole sweep,
    so the rows are the local sweep's whatever the chunking."""
    base = Scenario.from_toml(toml)
    sub = dict(axes)
    extra: Dict[str, Any] = {}
    if mc is not None:
        extra = dict(samples=mc.samples, seed=mc.seed,
                     distributions=dict(mc.distributions), rows=rows)
    if csv:
        text = _dpcrane._sweep_csv_rows(base, sub, simulate, controller, dt, settle, jobs,
                                        **extra)
        n = (rows[1] - rows[0]) if rows is not None else math.prod(len(v) for v in sub.values())
        return _CsvText(text, n)
    if mc is not None:
        return _dpcrane._sweep_columns(base, sub, simulate, controller, dt, settle, jobs,
                                       **extra)
    cols = _dpcrane.sweep(base, sub, simulate=simulate, controller=controller, dt=dt,
                          settle=settle, jobs=jobs)
    assert not isinstance(cols, int)  # a row count only with out=
    return cols


# --------------------------------------------------------------------------- output


class _CsvSink:
    """Writes chunks (as CSV text) to the CLI's sweep CSV: the header and the fingerprint
    file ``PATH.sweep.json`` first (as ``dpcrane sweep`` and :func:`dpcrane.sweep` write
    them, so ``dpcrane sweep --resume`` continues the file), then one ``write`` per chunk
    and a flush, so the file holds complete rows in order."""

    def __init__(self, path: "os.PathLike[str] | str", start: Callable[[str], None]) -> None:
        start(os.fspath(path))
        self._f: Optional[IO[str]] = open(path, "a", encoding="utf-8", newline="")

    def write(self, part: _CsvText) -> None:
        assert self._f is not None
        self._f.write(part.rows)
        self._f.flush()

    def close(self) -> None:
        if self._f is not None:
            self._f.close()
            self._f = None


class _ParquetSink:
    """Writes chunks as row groups of a Parquet file (needs pyarrow): numeric columns
    float64 (NaN where the CSV field is empty), text columns string."""

    def __init__(self, path: "os.PathLike[str] | str") -> None:
        try:
            import pyarrow as pa  # type: ignore[import-untyped,unused-ignore]
            import pyarrow.parquet as pq  # type: ignore[import-untyped,unused-ignore]
        except ImportError as e:
            raise ImportError(
                "dpcrane.distributed.sweep(..., out='*.parquet') needs pyarrow: "
                "pip install pyarrow (or write a .csv)"
            ) from e
        self._pa = pa
        self._pq = pq
        self._path = path
        self._w: Any = None

    def write(self, cols: Columns) -> None:
        pa = self._pa
        arrays = [
            pa.array(v.tolist(), type=pa.string()) if k in TEXT_COLUMNS
            else pa.array(v, type=pa.float64())
            for k, v in cols.items()
        ]
        table = pa.Table.from_arrays(arrays, names=list(cols))
        if self._w is None:
            self._w = self._pq.ParquetWriter(self._path, table.schema)
        self._w.write_table(table)

    def close(self) -> None:
        if self._w is not None:
            self._w.close()
            self._w = None


class _MemorySink:
    def __init__(self) -> None:
        self.parts: List[Columns] = []

    def write(self, cols: Columns) -> None:
        self.parts.append(cols)

    def close(self) -> None:
        pass

    def columns(self) -> Columns:
        if len(self.parts) == 1:
            return self.parts[0]
        return {k: np.concatenate([p[k] for p in self.parts]) for k in self.parts[0]}


# --------------------------------------------------------------------------- sweep


def _as_axes(axes: Union[Mapping[str, ArrayLike], Sequence[Tuple[str, ArrayLike]]]) -> _Axes:
    """``{path: values}`` (or pairs) as float64 1-D arrays, with the type errors of
    :func:`dpcrane.sweep`."""
    if isinstance(axes, Mapping):
        items = list(axes.items())
    elif isinstance(axes, (list, tuple)):
        items = list(dict(axes).items())
    else:
        raise TypeError(f"axes must be a dict {{path: values}}, not {type(axes).__name__}")
    out = []
    for path, values in items:
        if not isinstance(path, str):
            raise TypeError(f"axis names must be str, not {path!r}")
        arr = np.asarray(values)
        if arr.dtype.kind not in "biuf":
            raise TypeError(
                f"axis `{path}`: values must be numbers or an array of numbers "
                f"(got {arr.dtype} values)"
            )
        out.append((path, np.ascontiguousarray(arr, dtype=np.float64).ravel()))
    return tuple(out)


def sweep(
    scenario: Optional[Scenario],
    axes: Union[Mapping[str, ArrayLike], Sequence[Tuple[str, ArrayLike]]],
    client: Optional[Client] = None,
    chunk: int = DEFAULT_CHUNK,
    simulate: bool = False,
    controller: _ControllerName = "pd",
    method: Optional[str] = None,
    out: "Optional[Union[str, os.PathLike[str]]]" = None,
    as_frame: bool = False,
    *,
    dt: float = _dpcrane.DEFAULT_DT,
    settle: float = _dpcrane.DEFAULT_SETTLE,
    jobs: Optional[int] = 1,
    window: Optional[int] = None,
    progress: Optional[Callable[[int, int], None]] = None,
    samples: Optional[int] = None,
    seed: Optional[int] = None,
    distributions: Optional[Mapping[str, Any]] = None,
) -> Union[Columns, Any, int]:
    """:func:`dpcrane.sweep` on a Dask cluster: the same rows, in the same order.

    ``scenario``, ``axes``, ``simulate``, ``controller``, ``dt``, ``settle`` and
    ``as_frame`` are those of :func:`dpcrane.sweep`; without ``out`` the result is the
    same ``{column: numpy.ndarray}`` (or DataFrame), number for number, including the
    ``invalid``, ``infeasible`` and ``diverged`` rows.

    ``client``: a ``distributed.Client`` (``Client("tcp://host:8786")``); ``None`` uses
    the current one (the last ``Client`` made in this process). ``chunk``: points per
    Dask task (default :data:`DEFAULT_CHUNK`); a chunk is a run of contiguous rows, so a
    chunk may have fewer points where an axis boundary falls. ``jobs``: threads of the
    Rust sweep per task (default 1: a worker runs as many tasks at once as it has
    threads, ``dask worker --nthreads``). ``method``: ``"polynomial"`` or
    ``"optimal"`` sets the scenario's ``planner.method``; ``None`` keeps it.

    ``out``: a path; the rows are written there as the chunks finish, in row order
    (chunks that finish early wait in memory for their predecessors; at most ``window``
    chunks, default twice the cluster's threads, are submitted or waiting at a time,
    so memory stays at a few chunks whatever the sweep size), and the number of rows
    written is returned. ``*.parquet`` / ``*.pq`` writes Parquet (row group per chunk;
    needs pyarrow), any other name the CLI's sweep CSV (same header, numbers printed the
    same way, empty fields for missing values). If the sweep fails the file holds the
    rows finished before, in order.

    ``progress(rows_done, rows_total)`` is called after each chunk is delivered.

    Monte Carlo: ``samples``, ``seed`` and ``distributions`` are those of
    :func:`dpcrane.sweep` (N samples at every grid point, samples fastest). The rows are
    cut into chunks of ``chunk`` contiguous rows; sample i draws from stream i of the
    seed whichever worker runs it, so the table and the CSV are the local Monte Carlo's
    byte for byte, and :func:`dpcrane.summary` applies to the table.

    Axis and argument errors raise before any task is submitted, as in
    :func:`dpcrane.sweep`; an exception in a task is re-raised here (the remaining tasks
    are cancelled). A worker that dies mid-chunk is handled by Dask (the chunk is run
    again elsewhere; after ``distributed.scheduler.allowed-failures`` deaths of the same
    chunk Dask raises ``KilledWorker``).
    """
    if out is not None and as_frame:
        raise ValueError("as_frame=True applies to the in-memory result, not with out=")
    if chunk < 1:
        raise ValueError(f"chunk = {chunk}: must be >= 1")
    if window is not None and window < 1:
        raise ValueError(f"window = {window}: must be >= 1")
    base = Scenario.paper() if scenario is None else scenario
    if method is not None:
        base = base.replace(**{"planner.method": method})
    sub_axes = _as_axes(axes)
    mc: Optional[_MonteCarlo] = None
    mc_args: Dict[str, Any] = {}
    if samples is not None or seed is not None or distributions is not None:
        from . import _distribution_texts  # the package's one conversion

        texts = None if distributions is None else _distribution_texts(distributions)
        mc_args = dict(samples=samples, seed=seed, distributions=texts)
    # The Rust sweep's own checks of the whole sweep (every axis value, the controller,
    # jobs, the Monte Carlo), here, before any task.
    total = _dpcrane._sweep_check(base, dict(sub_axes), simulate, controller, dt, settle,
                                  jobs, **mc_args)
    if mc_args:
        assert samples is not None and texts is not None  # checked by _sweep_check
        mc = _MonteCarlo(int(samples), None if seed is None else int(seed),
                         tuple(texts.items()))
    what = "dpcrane.distributed.sweep(..., as_frame=True)"
    if as_frame:
        _frames.pandas(what)  # a missing pandas is reported before any task
    if client is None:
        try:
            client = get_client()
        except ValueError as e:
            raise ValueError(
                "dpcrane.distributed.sweep needs a Dask client: pass client=Client("
                '"tcp://host:8786") or create one first (dask.distributed.Client())'
            ) from e
    if window is None:
        threads = sum(client.nthreads().values())
        window = max(4, 2 * threads)

    toml = base.to_toml()
    sink: Union[_CsvSink, _ParquetSink, _MemorySink]
    if out is None:
        sink = _MemorySink()
    elif os.fspath(out).lower().endswith((".parquet", ".pq")):
        sink = _ParquetSink(out)
    else:
        sink = _CsvSink(out, lambda path: _dpcrane._sweep_csv_start(
            base, dict(sub_axes), path, simulate, controller, dt, settle, **mc_args))
    csv = isinstance(sink, _CsvSink)

    tag = f"dpcrane-sweep-{uuid.uuid4().hex}"
    todo: Iterator[Tuple[int, _Axes, Optional[Tuple[int, int]]]]
    if mc is None:
        todo = ((c.index, c.axes, None) for c in _chunks(sub_axes, chunk))
    else:
        todo = ((i, sub_axes, (start, min(start + chunk, total)))
                for i, start in enumerate(range(0, total, chunk)))
    index_of: Dict[str, int] = {}
    live: Dict[int, "Future[Any]"] = {}
    ready: Dict[int, Any] = {}
    next_out = 0
    rows = 0
    ac = as_completed(loop=client.loop)  # the client's loop: it need not be the default

    def submit() -> None:
        while len(live) + len(ready) < window:
            c = next(todo, None)
            if c is None:
                return
            index, chunk_axes, rows_of = c
            key = f"{tag}-{index}"
            f = client.submit(_run_chunk, toml, chunk_axes, simulate, controller, dt,
                              settle, jobs, csv, mc, rows_of, key=key, pure=False)
            index_of[key] = index
            live[index] = f
            ac.add(f)

    try:
        submit()
        for f in ac:
            i = index_of.pop(f.key)
            result = f.result()  # raises the task's exception
            # Let the cluster forget the chunk now: a result still held there would be
            # recomputed if its worker died.
            f.release()
            live.pop(i, None)
            if i < next_out or i in ready:
                continue  # delivered already: each chunk is written once
            ready[i] = result
            while next_out in ready:
                part = ready.pop(next_out)
                sink.write(part)
                next_out += 1
                rows += part.n if csv else len(next(iter(part.values())))
                if progress is not None:
                    progress(rows, total)
            submit()
    except BaseException:
        client.cancel(list(live.values()))
        sink.close()
        raise
    sink.close()
    if rows != total:  # pragma: no cover - a bug, not a condition
        raise RuntimeError(f"dpcrane.distributed.sweep delivered {rows} of {total} rows")

    if isinstance(sink, _MemorySink):
        cols = sink.columns()
        if as_frame:
            return _frames.frame(cols, what)
        return SweepTable(cols)
    return rows
