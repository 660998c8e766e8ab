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

Errors: invalid input raises ``ValueError`` with the core's message (the text the CLI
prints, naming every broken field); no feasible transport time raises
:class:`InfeasibleError` (a ``ValueError``) with ``.usage`` (``None`` for an unbounded
peak); a diverging simulation raises :class:`DivergedError` (a ``RuntimeError``). Ctrl-C
during ``plan``, ``simulate`` or ``Plan.sample`` raises ``KeyboardInterrupt``.

Plots of the paper's Figures 2-5: :mod:`dpcrane.plot` (needs matplotlib, extra ``[plot]``).
"""

from __future__ import annotations

from typing import Any, Dict, Mapping, Optional, Sequence, Tuple, Union

import numpy as np

from . import _dpcrane
from ._dpcrane import (
    CONSTRAINTS,
    CONTROLLERS,
    METRIC_COLUMNS,
    SAMPLE_COLUMNS,
    SERIES_COLUMNS,
    DivergedError,
    InfeasibleError,
    Plan,
    Scenario,
    Section,
    Simulation,
    plan,
    simulate,
)

__version__: str = _dpcrane.__version__

__all__ = [
    "CONSTRAINTS",
    "CONTROLLERS",
    "METRIC_COLUMNS",
    "SAMPLE_COLUMNS",
    "SERIES_COLUMNS",
    "TEXT_COLUMNS",
    "DivergedError",
    "InfeasibleError",
    "Plan",
    "Scenario",
    "Section",
    "Simulation",
    "plan",
    "simulate",
    "sweep",
    "__version__",
]

#: Sweep columns that hold text (object arrays of str); all other columns are float64.
TEXT_COLUMNS = ("status", "error", "active_constraint")

ArrayLike = Union[float, Sequence[float], "np.ndarray"]


def sweep(
    scenario: Optional[Scenario],
    axes: Union[Mapping[str, ArrayLike], Sequence[Tuple[str, ArrayLike]]],
    simulate: bool = False,
    controller: str = "pd",
    jobs: Optional[int] = None,
    as_frame: bool = False,
    *,
    dt: float = 1e-3,
    settle: float = 5.0,
) -> Union[Dict[str, np.ndarray], Any]:
    """Plan (and optionally simulate) every point of a parameter grid, in parallel.

    ``axes`` maps dotted scenario paths to values (a number or a 1-D array-like), e.g.
    ``{"crane.payload_mass": np.linspace(0.5, 5, 10), "limits.payload_swing_deg": [1, 2]}``
    (a sequence of ``(path, values)`` pairs works too); the axis order is the key order;
    the points are the cartesian product in row-major order (the last axis varies
    fastest), as in the CLI's ``dpcrane sweep``. ``scenario=None`` sweeps around the
    paper's scenario.

    Returns ``{column: numpy.ndarray}`` with the columns of the CLI's sweep CSV: the axis
    paths, ``status`` (``ok`` / ``infeasible`` / ``invalid`` / ``diverged``), ``error``
    (the core's message, empty when ok), ``transport_time``, ``obstacle_time``,
    ``active_constraint``, ``feasibility_checks``, ``usage_<constraint>`` for every name
    in :data:`CONSTRAINTS` and, with ``simulate=True``, the :data:`METRIC_COLUMNS`
    (simulated with ``controller``, ``dt`` and ``settle``).

    Numeric columns are float64; NaN marks a value that does not exist, exactly where the
    CLI's CSV has an empty field: plan and metric columns of points that were not planned
    (``invalid``, ``infeasible``) or not simulated (``diverged``), usage of limits that are
    not set (``usage_hoist_velocity`` …), ``obstacle_time`` and
    ``min_obstacle_clearance`` without obstacle. ``status``, ``error`` and
    ``active_constraint`` (:data:`TEXT_COLUMNS`) are object arrays of str.

    ``jobs`` threads run the points (default: one per core); the GIL is released for the
    whole sweep. ``as_frame=True`` returns a ``pandas.DataFrame`` with the same columns
    (requires pandas). An unknown axis path raises ``ValueError`` before any point runs;
    invalid or infeasible points do not raise, they are rows with that status.
    """
    cols = _dpcrane.sweep(
        scenario,
        dict(axes),
        simulate=simulate,
        controller=controller,
        dt=dt,
        settle=settle,
        jobs=jobs,
    )
    if not as_frame:
        return cols
    try:
        import pandas as pd  # type: ignore[import-untyped,unused-ignore]
    except ImportError as e:  # pragma: no cover - depends on the environment
        raise ImportError(
            "dpcrane.sweep(..., as_frame=True) needs pandas: pip install pandas"
        ) from e
    return pd.DataFrame(cols)
