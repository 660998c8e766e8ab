"""pandas forms of dpcrane's tables: :meth:`Plan.to_pandas`, :meth:`Simulation.to_pandas`
and ``sweep(..., as_frame=True)``.

One naming scheme for all three: the column names are those of the CLI's CSV files
(``dpcrane.SAMPLE_COLUMNS``, ``SERIES_COLUMNS``, the sweep header), SI units with angles
in degrees marked by the ``_deg`` suffix. Time series are indexed by their time column
``t`` (s); a sweep has one row per point in product order (a ``RangeIndex``).
pandas is optional and imported only here, when a frame is asked for.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, Mapping, Optional

import numpy as np

if TYPE_CHECKING:  # pragma: no cover
    from ._dpcrane import Plan, Simulation


def pandas(what: str) -> Any:
    """The pandas module, or ``ImportError`` naming ``what`` needs it."""
    try:
        import pandas as pd  # type: ignore[import-untyped,unused-ignore]
    except ImportError as e:
        raise ImportError(f"{what} needs pandas, which is not installed: pip install pandas") from e
    return pd


def frame(columns: Mapping[str, Any], what: str, index: Optional[str] = None) -> Any:
    """A ``pandas.DataFrame`` of ``{column: array}`` in the mapping's order; with ``index``
    that column becomes the (named) index."""
    pd = pandas(what)
    df = pd.DataFrame(dict(columns))
    if index is not None:
        df = df.set_index(index)
    return df


def plan_to_pandas(self: "Plan", t: Any = None, n: int = 2001) -> Any:
    """The reference trajectory as a ``pandas.DataFrame`` indexed by ``t`` (s), with the
    columns of :meth:`sample` and of the CLI's trajectory CSV (``x_r``, ``xdot_r``, …,
    ``theta2_deg``, ``fx_ff``, ``fl_ff``, ``xjerk_r``; angles in degrees).

    ``t`` and ``n`` as in :meth:`sample`; ``t`` must be a scalar or 1-D (``ValueError``
    otherwise). Needs pandas (``ImportError`` naming it when missing).
    """
    what = "Plan.to_pandas()"
    if t is not None:
        t = np.asarray(t, dtype=float)
        if t.ndim > 1:
            raise ValueError(f"{what}: t has shape {t.shape}: must be a scalar or 1-D")
        t = np.atleast_1d(t)
    pandas(what)  # before sampling: a missing pandas is reported first
    return frame(self.sample(t, n=n), what, index="t")


def simulation_to_pandas(self: "Simulation") -> Any:
    """The recorded series as a ``pandas.DataFrame`` indexed by ``t`` (s), with the columns
    of :attr:`series` and of the CLI's simulation CSV (``x``, ``xdot``, …, ``theta2_deg``,
    ``fx``, ``fl``, references ``*_r``, feedforward ``fx_ff``, ``fl_ff``; angles in
    degrees). No rows when simulated with ``record_every=0``. Needs pandas
    (``ImportError`` naming it when missing).
    """
    return frame(self.series, "Simulation.to_pandas()", index="t")
