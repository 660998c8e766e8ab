"""Type stubs of the native module ``dpcrane._dpcrane`` (PyO3 bindings of dpcrane-core)."""

import os
from typing import Any, Dict, List, Literal, Mapping, Optional, Sequence, Tuple, Union, overload

import numpy as np
import numpy.typing as npt
from typing_extensions import TypeAlias, final

__all__ = [
    "__version__",
    "Scenario",
    "Section",
    "Plan",
    "Simulation",
    "Tracker",
    "plan",
    "load_plan",
    "simulate",
    "sweep",
    "InfeasibleError",
    "DivergedError",
    "SAMPLE_COLUMNS",
    "SERIES_COLUMNS",
    "EXPORT_COLUMNS",
    "REFERENCE_COLUMNS",
    "METRIC_COLUMNS",
    "CONSTRAINTS",
    "CONTROLLERS",
]

__version__: str

#: Columns of :meth:`Plan.sample` (the CLI's trajectory CSV).
SAMPLE_COLUMNS: Tuple[str, ...]
#: Columns of :attr:`Simulation.series` (the CLI's simulation CSV).
SERIES_COLUMNS: Tuple[str, ...]
EXPORT_COLUMNS: Tuple[str, ...]
#: Keys of :meth:`Plan.reference`: ``t``, the reference states in :class:`Tracker` state
#: order (SI units, angles in rad) with ``xddot_r``, ``l1ddot_r``, the payload ``x2_r``,
#: ``y2_r`` and the feedforward forces ``fx_ff``, ``fl_ff`` (N).
REFERENCE_COLUMNS: Tuple[str, ...]
#: Scalar metric columns of a simulated sweep, in CSV order.
METRIC_COLUMNS: Tuple[str, ...]
#: Constraint names, in reporting order (keys of ``usage``).
CONSTRAINTS: Tuple[str, ...]
#: The planner methods (the core's names).
_MethodName: TypeAlias = Literal["polynomial", "optimal"]
#: The controllers (the core's names, in the order of :data:`CONTROLLERS`).
_ControllerName: TypeAlias = Literal["pd", "flatness_pd", "prescribed", "lqr"]

#: Controller names accepted by :func:`simulate` and :func:`sweep`.
CONTROLLERS: Tuple[_ControllerName, ...]
_Value: TypeAlias = Union[float, int, str, bool, None, Sequence[float]]
_ArrayLike: TypeAlias = Union[float, Sequence[float], npt.NDArray[np.floating[Any]]]

class InfeasibleError(ValueError):
    """No transport time in the search interval keeps every limit (or the given
    ``planner.duration`` breaks one)."""

    #: Constraint name -> peak / limit at ``search.upper`` (at ``planner.duration`` for
    #: reason ``duration``); None where the peak is unbounded (every limit when
    #: ``reason`` is ``singular``).
    usage: Dict[str, Optional[float]]
    #: ``upper_bound_infeasible``, ``singular``, ``no_feasible_program`` or ``duration``.
    reason: str
    #: ``search.upper``, s (``planner.duration`` for reason ``duration``).
    upper: float
    #: t/T at which the flatness maps are singular (reason ``singular``), else None.
    at_fraction: Optional[float]

class DivergedError(RuntimeError):
    """The simulation left the physical domain or produced a non-finite state."""

    #: Simulated time of the failure, s.
    time: float
    #: What happened.
    reason: str

@final
class Section:
    """A read-only view of one scenario section (fields as attributes or items)."""

    @property
    def name(self) -> str:
        """The dotted name of the section, e.g. ``crane`` or ``planner.optimal``."""
    def keys(self) -> List[str]:
        """The field names, in struct (TOML) order."""
    def to_dict(self) -> Dict[str, Any]:
        """The section as a new plain dict."""
    def __getattr__(self, key: str) -> Any: ...
    def __getitem__(self, key: str, /) -> Any: ...
    def __contains__(self, key: str, /) -> bool: ...
    def __len__(self) -> int: ...
    def __eq__(self, other: object, /) -> bool: ...

@final
class Scenario:
    """A planning and simulation scenario (immutable; see :meth:`replace`)."""

    def __init__(self) -> None:
        """The paper's scenario (same as :meth:`paper`)."""
    @staticmethod
    def paper() -> "Scenario":
        """The paper's Section IV scenario."""
    @staticmethod
    def from_toml(source: Union[str, "os.PathLike[str]"]) -> "Scenario":
        """From TOML text, a path-like, or a str naming an existing file."""
    @staticmethod
    def from_dict(d: Mapping[str, Any]) -> "Scenario":
        """From a dict of sections (as :meth:`to_dict` returns)."""
    def to_dict(self) -> Dict[str, Any]:
        """The scenario as a dict of sections."""
    def to_toml(self) -> str:
        """The scenario as TOML text."""
    def replace(
        self, changes: Optional[Mapping[str, _Value]] = None, /, **kwargs: _Value
    ) -> "Scenario":
        """A copy with fields overridden by dotted path."""
    def validate(self) -> None:
        """Raises ValueError listing every violated rule."""
    def field_paths(self) -> List[str]:
        """Every dotted field path that :meth:`replace` and :func:`sweep` accept."""
    @property
    def crane(self) -> Section: ...
    @property
    def task(self) -> Section: ...
    @property
    def limits(self) -> Section: ...
    @property
    def search(self) -> Section: ...
    @property
    def planner(self) -> Section: ...
    @property
    def control(self) -> Section: ...
    @property
    def plant(self) -> Section: ...
    @property
    def obstacles(self) -> List[Section]: ...
    def __eq__(self, other: object, /) -> bool: ...

@final
class Plan:
    """A planned motion (made by :func:`plan`)."""

    @property
    def transport_time(self) -> float:
        """T*, s."""
    @property
    def obstacle_time(self) -> Optional[float]:
        """ts, s (None without obstacle)."""
    @property
    def active_constraint(self) -> str:
        """Name of the constraint with the largest usage."""
    @property
    def usage(self) -> Dict[str, float]:
        """Constraint name -> peak / limit at T* (set limits only)."""
    @property
    def feasibility_checks(self) -> int:
        """Dense feasibility checks made by the search."""
    @property
    def solves(self) -> int:
        """LP/QP solves of the optimal planners (0 for the polynomial method)."""
    @property
    def start_method(self) -> Optional[str]:
        """The co-optimizer's start plan: ``fixed_hoist``, ``polynomial``,
        ``polynomial_shape`` or ``default_sizes``; None for the other planners and at a
        fixed duration."""
    @property
    def method(self) -> _MethodName:
        """``polynomial`` or ``optimal``."""
    @property
    def crossings(self) -> List[Dict[str, float]]:
        """``[{"entry_time": s, "exit_time": s}]`` per obstacle span."""
    @property
    def infeasible_below(self) -> float:
        """The infeasible end of the final bracket, s."""
    @property
    def robust_residual_deg(self) -> Optional[float]:
        """Robust planning: the worst nonlinear residual swing over the verification
        grid, deg (None without a robust report)."""
    @property
    def robust_design_models(self) -> Optional[int]:
        """Robust planning: models in the final design set (None without a report)."""
    @property
    def robust(self) -> Optional[Dict[str, Any]]:
        """Robust planning's report (``residual_deg``, ``worst``, ``design_models``,
        ``verification_models``, ``bound_deg``); None without one."""
    @property
    def scenario(self) -> Scenario:
        """The scenario planned."""
    def to_dict(self) -> Dict[str, Any]:
        """The summary with the CLI's JSON keys (``hoist``: peak rope speed and
        acceleration, least rope tension)."""
    def _repr_html_(self) -> str: ...
    def to_json(self) -> str:
        """The plan and its scenario as a plan file's JSON text (versioned, exact)."""
    @staticmethod
    def from_json(text: str) -> "Plan":
        """The plan of a plan file's JSON text, bit for bit."""
    def sample_at_rate(self, rate: float) -> Dict[str, npt.NDArray[np.float64]]:
        """The plan at ``rate`` Hz: ``{EXPORT_COLUMNS[i]: float64 array}``, t = k / rate."""
    def save(self, path: Union[str, "os.PathLike[str]"]) -> None:
        """Writes the plan file to ``path`` (read by :func:`load_plan`)."""
    def __eq__(self, value: object, /) -> bool: ...
    def __reduce__(self) -> Tuple[Any, Tuple[str]]: ...
    def sample(
        self, t: Optional[_ArrayLike] = None, n: int = 2001
    ) -> Dict[str, npt.NDArray[np.float64]]:
        """The reference as ``{SAMPLE_COLUMNS[i]: float64 array}``; at most 100,000,000 samples."""
    def to_pandas(self, t: Optional[_ArrayLike] = None, n: int = 2001) -> Any:
        """The reference as a ``pandas.DataFrame`` indexed by ``t`` (set by ``dpcrane``)."""
    @overload
    def reference(self, t: float) -> Dict[str, float]:
        """The reference at one time: ``{REFERENCE_COLUMNS[i]: float}``."""
    @overload
    def reference(
        self, t: Union[Sequence[float], npt.NDArray[np.floating[Any]]]
    ) -> Dict[str, npt.NDArray[np.float64]]:
        """The reference at many times: ``{REFERENCE_COLUMNS[i]: float64 array of t's shape}``."""

@final
class Simulation:
    """A closed-loop simulation run (made by :func:`simulate`)."""

    @property
    def metrics(self) -> Dict[str, Any]:
        """Summary metrics (the CLI's JSON keys)."""
    @property
    def series(self) -> Dict[str, npt.NDArray[np.float64]]:
        """Recorded series ``{SERIES_COLUMNS[i]: float64 array}``."""
    @property
    def plan(self) -> Plan:
        """The plan tracked."""
    @property
    def scenario(self) -> Scenario:
        """The scenario simulated."""
    @property
    def controller(self) -> _ControllerName:
        """The controller name."""
    @property
    def dt(self) -> float:
        """The RK4 step, s."""
    @property
    def units(self) -> Dict[str, str]:
        """The unit of each metric, with the keys of :attr:`metrics` in their order."""
    @property
    def broken_limits(self) -> Dict[str, float]:
        """Metric name -> the limit of :attr:`scenario` it breaks (empty within limits)."""
    def _repr_html_(self) -> str: ...
    def __eq__(self, value: object, /) -> bool: ...
    def __reduce__(self) -> Tuple[Any, Tuple[Any, ...]]: ...
    @staticmethod
    def _from_state(
        plan: Plan,
        scenario: Scenario,
        controller: str,
        dt: float,
        metrics: str,
        series: Dict[str, npt.NDArray[np.float64]],
    ) -> "Simulation": ...
    def to_pandas(self) -> Any:
        """The series as a ``pandas.DataFrame`` indexed by ``t`` (set by ``dpcrane``)."""

#: The controllers a :class:`Tracker` runs (``prescribed`` has no force law).
_TrackerLaw: TypeAlias = Literal["pd", "flatness_pd", "lqr"]
_State: TypeAlias = Union[Sequence[float], npt.NDArray[np.floating[Any]]]

@final
class Tracker:
    """A plan as a controller: ``tracker(t, state) -> (fx, fl)`` for any simulator.

    ``state = (x, xdot, l1, l1dot, theta1, theta1dot, theta2, theta2dot)`` (m, m/s, rad,
    rad/s); ``gains`` overrides fields of ``plan.scenario.control`` (``kp1``, ``kd1``,
    ``kp2``, ``kd2``, ``max_trolley_force``, ``max_hoist_force``, the ``lqr_*`` weights).
    """

    def __new__(
        cls,
        plan: Plan,
        controller: _TrackerLaw = "flatness_pd",
        gains: Optional[Union[Mapping[str, Optional[float]], Section]] = None,
    ) -> "Tracker": ...
    def __call__(self, t: float, state: _State) -> Tuple[float, float]:
        """The forces ``(fx, fl)`` in N."""
    def reset(self, plant: Optional[Any] = None) -> None:
        """Does nothing (stateless); accepts a harness's ``plant`` argument."""
    @property
    def plan(self) -> Plan:
        """The plan tracked."""
    @property
    def controller(self) -> _TrackerLaw:
        """``pd`` or ``flatness_pd``."""
    @property
    def gains(self) -> Dict[str, Optional[float]]:
        """The gains and saturations used (the keys of ``scenario.control``)."""

def load_plan(path: Union[str, "os.PathLike[str]"]) -> Plan:
    """Reads a plan file (:meth:`Plan.save`): the same plan, bit for bit."""

def plan(
    scenario: Optional[Scenario] = None,
    method: Optional[_MethodName] = None,
    duration: Optional[float] = None,
) -> Plan:
    """Plans a scenario (None: the paper's) with ``method`` (None: its ``planner.method``);
    ``duration`` (s) sets ``planner.duration``, the fixed transport time."""

def simulate(
    scenario: Optional[Scenario] = None,
    plan: Optional[Plan] = None,
    controller: _ControllerName = "pd",
    dt: float = 1e-3,
    settle: float = 5.0,
    duration: Optional[float] = None,
    record_every: int = 1,
) -> Simulation:
    """Simulates a plan on the nonlinear model."""

def sweep(
    scenario: Optional[Scenario],
    axes: Union[Mapping[str, _ArrayLike], Sequence[Tuple[str, _ArrayLike]]],
    simulate: bool = False,
    controller: _ControllerName = "pd",
    dt: float = 1e-3,
    settle: float = 5.0,
    jobs: Optional[int] = None,
    out: Optional[str] = None,
    samples: Optional[int] = None,
    seed: Optional[int] = None,
    distributions: Optional[Mapping[str, str]] = None,
) -> Union[Dict[str, npt.NDArray[Any]], int]:
    """Runs a sweep; returns the CLI's sweep columns as arrays, or with ``out`` streams
    them to that CSV file and returns the number of rows."""

def _summary(
    columns: Sequence[Tuple[str, Sequence[float]]],
    within: Sequence[bool],
) -> Dict[str, Any]:
    """Statistics of metric columns and the share of points within limits (the core's)."""

# The sweep's schema, defaults and checks (from the core).
TEXT_COLUMNS: Tuple[str, ...]
CHUNK_PER_JOB: int
DEFAULT_DT: float
DEFAULT_SETTLE: float

def validate_axes(
    scenario: Optional[Scenario],
    axes: Union[Mapping[str, _ArrayLike], Sequence[Tuple[str, _ArrayLike]]],
) -> None:
    """Checks a sweep's axes as ``sweep`` does before any point runs."""

def _sweep_check(
    scenario: Optional[Scenario],
    axes: Mapping[str, _ArrayLike],
    simulate: bool,
    controller: str,
    dt: float,
    settle: float,
    jobs: Optional[int] = None,
    samples: Optional[int] = None,
    seed: Optional[int] = None,
    distributions: Optional[Mapping[str, str]] = None,
) -> int: ...
def _sweep_csv_rows(
    scenario: Optional[Scenario],
    axes: Mapping[str, _ArrayLike],
    simulate: bool,
    controller: str,
    dt: float,
    settle: float,
    jobs: Optional[int] = None,
    samples: Optional[int] = None,
    seed: Optional[int] = None,
    distributions: Optional[Mapping[str, str]] = None,
    rows: Optional[Tuple[int, int]] = None,
) -> str: ...
def _sweep_columns(
    scenario: Optional[Scenario],
    axes: Mapping[str, _ArrayLike],
    simulate: bool,
    controller: str,
    dt: float,
    settle: float,
    jobs: Optional[int] = None,
    samples: Optional[int] = None,
    seed: Optional[int] = None,
    distributions: Optional[Mapping[str, str]] = None,
    rows: Optional[Tuple[int, int]] = None,
) -> Dict[str, npt.NDArray[Any]]: ...
def _sweep_csv_start(
    scenario: Optional[Scenario],
    axes: Mapping[str, _ArrayLike],
    out: str,
    simulate: bool,
    controller: str,
    dt: float,
    settle: float,
    samples: Optional[int] = None,
    seed: Optional[int] = None,
    distributions: Optional[Mapping[str, str]] = None,
) -> None: ...

__all__ += [
    "TEXT_COLUMNS",
    "CHUNK_PER_JOB",
    "DEFAULT_DT",
    "DEFAULT_SETTLE",
    "validate_axes",
    "_sweep_check",
    "_sweep_csv_rows",
    "_sweep_columns",
    "_sweep_csv_start",
    "_summary",
]

def simulate_command(
    scenario: Optional[Scenario],
    t: _ArrayLike,
    x: _ArrayLike,
    xdot: _ArrayLike,
    xddot: _ArrayLike,
    l1: _ArrayLike,
    l1dot: _ArrayLike,
    l1ddot: _ArrayLike,
    dt: float = 1e-3,
    settle: float = 5.0,
    duration: Optional[float] = None,
    record_every: int = 1,
) -> Dict[str, Any]:
    """Simulates a prescribed trolley and rope command (samples, quintic Hermite between
    them) on the scenario's plant; returns ``metrics``, ``series``, ``broken_limits``,
    ``units``, ``controller`` and ``dt``."""

__all__ += ["simulate_command"]
