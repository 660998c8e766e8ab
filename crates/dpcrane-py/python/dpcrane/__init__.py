"""dpcrane: time-optimal, swing-free, obstacle-avoiding motions for double-pendulum
overhead cranes (after Zhang et al., IEEE Access 9, 2021).

A thin Python layer over the Rust core ``dpcrane-core``::

    import dpcrane

    s = dpcrane.Scenario.paper()                 # the paper's Section IV scenario
    p = dpcrane.plan(s)                          # Algorithm 1: minimal T* within limits
    p.transport_time, p.obstacle_time, p.active_constraint, p.usage
    ref = p.sample(n=501)                        # dict of numpy arrays (SAMPLE_COLUMNS)
    sim = dpcrane.simulate(s, p, controller="pd")
    sim.metrics["residual_payload_swing_deg"], sim.series["theta2_deg"]
    table = dpcrane.sweep(s, {"crane.payload_mass": [0.5, 1, 2, 4]})
    ctl = dpcrane.Tracker(p, "flatness_pd")      # the plan as a controller elsewhere
    fx, fl = ctl(t, state)                       # state: x, xdot, l1, l1dot, theta1, ..., theta2dot
    p.reference(t)                               # reference states and fx_ff, fl_ff at any t

Errors: invalid input raises ``ValueError`` with the core's message (the text the CLI
prints, naming every broken field); no feasible transport time raises
:class:`InfeasibleError` (a ``ValueError``) with ``.usage`` (``None`` for an unbounded
peak); a diverging simulation raises :class:`DivergedError` (a ``RuntimeError``). Ctrl-C
during ``plan``, ``simulate`` or ``Plan.sample`` raises ``KeyboardInterrupt``.

Tables as pandas DataFrames (pandas optional): ``p.to_pandas()``, ``sim.to_pandas()``
(indexed by ``t``, the CLI's CSV column names), ``sweep(..., as_frame=True)``.

Plots of the paper's Figures 2-5 and animations of a move: :mod:`dpcrane.plot` (needs
matplotlib, extra ``[plot]``).
"""

from __future__ import annotations

import os
from typing import (
    TYPE_CHECKING,
    Any,
    Dict,
    Literal,
    Mapping,
    Optional,
    Sequence,
    Tuple,
    Union,
    overload,
)

import numpy as np

from . import _dpcrane, _frames
from ._dpcrane import (
    CONSTRAINTS,
    CONTROLLERS,
    METRIC_COLUMNS,
    REFERENCE_COLUMNS,
    SAMPLE_COLUMNS,
    SERIES_COLUMNS,
    EXPORT_COLUMNS,
    TEXT_COLUMNS,
    DivergedError,
    InfeasibleError,
    Plan,
    Scenario,
    Section,
    Simulation,
    Tracker,
    load_plan,
    plan,
    simulate,
    simulate_command,
    validate_axes,
)

if TYPE_CHECKING:
    from ._dpcrane import _ControllerName

__version__: str = _dpcrane.__version__

# pandas forms (pure Python, pandas optional): methods of the native classes, typed in
# _dpcrane.pyi.
Plan.to_pandas = _frames.plan_to_pandas  # type: ignore[method-assign]
Simulation.to_pandas = _frames.simulation_to_pandas  # type: ignore[method-assign]

__all__ = [
    "CONSTRAINTS",
    "CONTROLLERS",
    "METRIC_COLUMNS",
    "REFERENCE_COLUMNS",
    "SAMPLE_COLUMNS",
    "SERIES_COLUMNS",
    "EXPORT_COLUMNS",
    "TEXT_COLUMNS",
    "DivergedError",
    "InfeasibleError",
    "Plan",
    "Scenario",
    "Section",
    "Simulation",
    "Tracker",
    "load_plan",
    "plan",
    "simulate",
    "simulate_command",
    "summary",
    "sweep",
    "SweepTable",
    "validate_axes",
    "__version__",
]

class SweepTable(Dict[str, np.ndarray]):
    """The columns of a sweep, ``{column: numpy.ndarray}`` (a ``dict``), shown in
    notebooks as an HTML table of its first rows."""

    #: Rows :meth:`_repr_html_` shows.
    HTML_ROWS = 20

    def _repr_html_(self) -> str:
        import html

        rows = len(next(iter(self.values()))) if self else 0
        shown = min(rows, self.HTML_ROWS)

        def cell(v: Any) -> str:
            if isinstance(v, (float, np.floating)):
                return "" if np.isnan(v) else f"{float(v):.7g}"
            return html.escape(str(v))

        head = "".join(f"<th>{html.escape(c)}</th>" for c in self)
        body = "".join(
            "<tr>" + "".join(f"<td>{cell(col[i])}</td>" for col in self.values()) + "</tr>"
            for i in range(shown)
        )
        more = f", the first {shown}" if shown < rows else ""
        return (f"<table><caption>dpcrane sweep: {rows} rows{more}</caption>"
                f"<thead><tr>{head}</tr></thead><tbody>{body}</tbody></table>")


ArrayLike = Union[float, Sequence[float], "np.ndarray"]
_Axes = Union[Mapping[str, ArrayLike], Sequence[Tuple[str, ArrayLike]]]
_Distributions = Optional[Mapping[str, Union[str, Tuple[Any, ...]]]]


# The table's type follows from the arguments: columns (the default), a row count with
# out=, a pandas.DataFrame with as_frame=True (Any: pandas is optional).
@overload
def sweep(
    scenario: Optional[Scenario],
    axes: _Axes,
    simulate: bool = ...,
    controller: _ControllerName = ...,
    jobs: Optional[int] = ...,
    as_frame: Literal[False] = ...,
    *,
    dt: float = ...,
    settle: float = ...,
    out: None = ...,
    samples: Optional[int] = ...,
    seed: Optional[int] = ...,
    distributions: _Distributions = ...,
) -> SweepTable: ...
@overload
def sweep(
    scenario: Optional[Scenario],
    axes: _Axes,
    simulate: bool = ...,
    controller: _ControllerName = ...,
    jobs: Optional[int] = ...,
    as_frame: Literal[False] = ...,
    *,
    dt: float = ...,
    settle: float = ...,
    out: Union[str, "os.PathLike[str]"],
    samples: Optional[int] = ...,
    seed: Optional[int] = ...,
    distributions: _Distributions = ...,
) -> int: ...
@overload
def sweep(
    scenario: Optional[Scenario],
    axes: _Axes,
    simulate: bool = ...,
    controller: _ControllerName = ...,
    jobs: Optional[int] = ...,
    as_frame: bool = ...,
    *,
    dt: float = ...,
    settle: float = ...,
    out: None = ...,
    samples: Optional[int] = ...,
    seed: Optional[int] = ...,
    distributions: _Distributions = ...,
) -> Any: ...


def sweep(
    scenario: Optional[Scenario],
    axes: _Axes,
    simulate: bool = False,
    controller: _ControllerName = "pd",
    jobs: Optional[int] = None,
    as_frame: bool = False,
    *,
    dt: float = _dpcrane.DEFAULT_DT,
    settle: float = _dpcrane.DEFAULT_SETTLE,
    out: Union[str, "os.PathLike[str]", None] = None,
    samples: Optional[int] = None,
    seed: Optional[int] = None,
    distributions: _Distributions = None,
) -> Union[SweepTable, int, Any]:
    """Plan (and optionally simulate) every point of a parameter grid, in parallel.

    ``axes`` maps dotted scenario paths to values (a number or a 1-D array-like), e.g.
    ``{"crane.payload_mass": np.linspace(0.5, 5, 10), "limits.payload_swing_deg": [1, 2]}``
    (a sequence of ``(path, values)`` pairs works too; a path given twice and values of
    more than one dimension raise ``ValueError``); the axis order is the key order;
    the points are the cartesian product in row-major order (the last axis varies
    fastest), as in the CLI's ``dpcrane sweep``. ``scenario=None`` sweeps around the
    paper's scenario.

    Returns a :class:`SweepTable` ``{column: numpy.ndarray}`` (a ``dict``) with the
    columns of the CLI's sweep CSV: the axis
    paths, ``status`` (``ok`` / ``infeasible`` / ``invalid`` / ``diverged``), ``error``
    (the core's message, empty when ok), ``transport_time``, ``obstacle_time``,
    ``active_constraint``, ``feasibility_checks``, ``usage_<constraint>`` for every name
    in :data:`CONSTRAINTS` and, with ``simulate=True``, the :data:`METRIC_COLUMNS`
    (simulated with ``controller``, ``dt`` and ``settle``).

    Numeric columns are float64; NaN marks a value that does not exist, exactly where the
    CLI's CSV has an empty field: plan and metric columns of points that were not planned
    (``invalid``, ``infeasible``) or not simulated (``diverged``), usage of limits that are
    not set (``usage_hoist_velocity`` …), ``obstacle_time``,
    ``min_obstacle_clearance``, ``min_rope_clearance`` and ``min_hook_clearance``
    without obstacle. ``status``, ``error`` and
    ``active_constraint`` (:data:`TEXT_COLUMNS`) are object arrays of str.

    ``jobs`` threads run the points (1 to 1024, default: one per core, never more than the
    points); the GIL is released for the whole sweep, and Ctrl-C stops it with
    ``KeyboardInterrupt``. ``as_frame=True`` returns a ``pandas.DataFrame`` with the same
    columns, one row per point (requires pandas; the naming of :meth:`Plan.to_pandas` and
    :meth:`Simulation.to_pandas`).

    ``out=PATH`` streams the rows to that CSV file instead of returning them (the CLI's
    ``dpcrane sweep --out`` file: same header, rows and number format, and its fingerprint
    file ``PATH.sweep.json``, so ``dpcrane sweep --resume`` can continue it) and returns
    the number of rows; memory stays at one chunk of rows whatever the sweep size.

    An unknown axis path or a value its field does not accept (a fraction for a count,
    anywhere in the axis) raises ``ValueError`` before any point runs
    (:func:`validate_axes` makes the same checks alone); invalid or infeasible points do
    not raise, they are rows with that status.

    Monte Carlo (the CLI's ``--sample``, ``--samples``, ``--seed``): ``samples=N`` and
    ``distributions={path: "uniform(A,B)" | "normal(MU,SIGMA)" | "choice(V1,V2,...)"}``
    (or tuples ``("uniform", A, B)``, ``("normal", MU, SIGMA)``, ``("choice", V1, ...)``)
    run N random points at every grid point of ``axes`` (``axes={}`` for none), the
    samples varying fastest; sample i draws its values from stream i of ``seed`` (default
    0), whatever ``jobs`` is. The table gains ``sample`` and one column per sampled path
    after the axis columns and, with ``simulate=True``, ``within_limits`` (1 when the
    point kept every limit); :func:`summary` gives its statistics. A bad distribution
    (B < A, SIGMA < 0, a non-finite number, an empty choice), ``samples`` < 1, an
    unknown path or a path both sampled and varied raise ``ValueError``.
    """
    if out is not None and as_frame:
        raise ValueError("sweep: out= streams the rows to a file; as_frame=True cannot be used with it")
    cols = _dpcrane.sweep(
        scenario,
        axes,
        simulate=simulate,
        controller=controller,
        dt=dt,
        settle=settle,
        jobs=jobs,
        out=None if out is None else os.fspath(out),
        samples=samples,
        seed=seed,
        distributions=None if distributions is None else _distribution_texts(distributions),
    )
    if out is not None:
        return cols
    assert not isinstance(cols, int)  # a row count only with out=
    if not as_frame:
        return SweepTable(cols)
    return _frames.frame(cols, "dpcrane.sweep(..., as_frame=True)")


def _distribution_texts(distributions: Mapping[str, Any]) -> Dict[str, Any]:
    """The distributions as the core's text (``("uniform", 0.3, 0.5)`` is
    ``"uniform(0.3,0.5)"``; ``repr`` of a float parses back to the same float); text and
    anything else are passed on for the core to check."""
    if not isinstance(distributions, Mapping):
        raise TypeError(f"distributions must be a dict {{path: distribution}}, not {type(distributions).__name__}")
    out: Dict[str, Any] = {}
    for path, d in distributions.items():
        if isinstance(d, tuple) and d and isinstance(d[0], str):
            try:
                args = ",".join(repr(float(x)) for x in d[1:])
            except (TypeError, ValueError):
                raise TypeError(f"distributions[{path!r}]: the values of {d!r} must be numbers") from None
            out[path] = f"{d[0]}({args})"
        else:
            out[path] = d
    return out


def summary(table: Any) -> Dict[str, Any]:
    """Statistics of a simulated Monte Carlo sweep's table (from :func:`sweep`, a dict of
    arrays or a DataFrame): per metric column (:data:`METRIC_COLUMNS`) ``count`` (points
    with a value), ``mean``, nearest-rank ``p50``, ``p95``, ``p99`` and ``max``, and the
    points that kept every limit (the ``within_limits`` column): ``{"points",
    "within_limits", "within_share", "columns": {name: {...}}}`` -- the numbers that
    ``dpcrane sweep --summary`` prints. A table without a ``within_limits`` column (not a
    simulated Monte Carlo) raises ``ValueError``."""
    if "within_limits" not in table:
        raise ValueError(
            "summary: the table has no within_limits column: it needs a Monte Carlo sweep "
            "(samples=, distributions=) with simulate=True"
        )
    cols = [(c, np.asarray(table[c], dtype=np.float64).tolist()) for c in METRIC_COLUMNS if c in table]
    within = (np.asarray(table["within_limits"], dtype=np.float64) == 1.0).tolist()
    return _dpcrane._summary(cols, within)
