"""Plots of a simulation in the form of the paper's Figures 2-5 (Zhang et al. 2021).

Needs matplotlib (``pip install 'dpcrane[plot]'``), imported only when a function here
is called. The figures are plain :class:`matplotlib.figure.Figure` objects rendered with
the Agg backend, so nothing needs a display; when :mod:`matplotlib.pyplot` is already
imported they are made through it instead, so that ``plt.show()`` shows them.

Line styles follow the paper: black solid for the simulation, red dashed / dash-dotted
for references and limits, red dotted for the swing-angle limits.

>>> import dpcrane, dpcrane.plot
>>> sim = dpcrane.simulate()                     # the paper's scenario, PD control
>>> figs = dpcrane.plot.figures(sim, outdir="figures")   # figure2.png ... figure5.png
"""

from __future__ import annotations

import os
import sys
from typing import TYPE_CHECKING, Any, Dict, List, Optional, Tuple, Union, cast

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.axes import Axes
    from matplotlib.figure import Figure

    from . import Plan, Scenario, Simulation

__all__ = [
    "figures",
    "figure2",
    "figure3",
    "figure4",
    "figure5",
    "payload_path",
    "draw_obstacles",
]

_BLACK = "k"
_RED = "tab:red"


def _matplotlib() -> Any:
    try:
        import matplotlib
    except ImportError as e:
        raise ImportError(
            "dpcrane.plot needs matplotlib, which is not installed: "
            "pip install 'dpcrane[plot]' (or: pip install matplotlib)"
        ) from e
    return matplotlib


def _new_figure(figsize: Tuple[float, float]) -> "Figure":
    _matplotlib()
    if "matplotlib.pyplot" in sys.modules:
        import matplotlib.pyplot as plt

        return plt.figure(figsize=figsize, layout="constrained")
    from matplotlib.figure import Figure

    # A figure without pyplot has no GUI canvas: savefig renders it with Agg.
    return Figure(figsize=figsize, layout="constrained")


def _scenario_of(sim: Any = None, plan: Any = None, scenario: Any = None) -> Any:
    if scenario is not None:
        return scenario
    if sim is not None:
        return sim.scenario
    if plan is not None:
        return plan.scenario
    from . import Scenario

    return Scenario.paper()


def _context(sim: "Simulation", plan: Optional["Plan"], scenario: Optional["Scenario"]):
    if sim is None:
        raise ValueError("dpcrane.plot: a Simulation is required (dpcrane.simulate(...))")
    plan = plan if plan is not None else sim.plan
    scenario = _scenario_of(sim, plan, scenario)
    return sim.series, plan, scenario


def _mark_transport_time(ax: "Axes", plan: Optional["Plan"]) -> None:
    if plan is not None:
        ax.axvline(plan.transport_time, color="0.6", lw=0.8, ls=":", zorder=0)


def _limits(ax: "Axes", value: float, style: str, label: str) -> None:
    ax.axhline(value, color=_RED, ls=style, lw=1.2, label=label)
    ax.axhline(-value, color=_RED, ls=style, lw=1.2)


def _finish(ax: "Axes", ylabel: str, legend: bool = True) -> None:
    ax.set_xlabel("t [s]")
    ax.set_ylabel(ylabel)
    ax.grid(True, lw=0.4, alpha=0.5)
    if legend:
        ax.legend(loc="best", fontsize="small")


def figure2(
    sim: "Simulation", plan: Optional["Plan"] = None, scenario: Optional["Scenario"] = None
) -> "Figure":
    """Figure 2: trolley displacement x with its reference x_r, rope length l1 with l1_r,
    hook swing θ1 and payload swing θ2 with their ±limits."""
    d, plan, s = _context(sim, plan, scenario)
    fig = _new_figure((10, 7))
    axs = fig.subplots(2, 2)
    t = d["t"]
    ax = axs[0, 0]
    ax.plot(t, d["x"], color=_BLACK, lw=1.3, label="x")
    ax.plot(t, d["x_r"], color=_RED, ls="--", lw=1.2, label="x_r")
    _mark_transport_time(ax, plan)
    _finish(ax, "x [m]")
    ax = axs[0, 1]
    ax.plot(t, d["l1"], color=_BLACK, lw=1.3, label="l1")
    ax.plot(t, d["l1_r"], color=_RED, ls="-.", lw=1.2, label="l1_r")
    _mark_transport_time(ax, plan)
    _finish(ax, "l1 [m]")
    ax = axs[1, 0]
    ax.plot(t, d["theta1_deg"], color=_BLACK, lw=1.3, label="θ1")
    _limits(ax, s.limits.hook_swing_deg, ":", "±θ1max")
    _mark_transport_time(ax, plan)
    _finish(ax, "θ1 [deg]")
    ax = axs[1, 1]
    ax.plot(t, d["theta2_deg"], color=_BLACK, lw=1.3, label="θ2")
    _limits(ax, s.limits.payload_swing_deg, ":", "±θ2max")
    _mark_transport_time(ax, plan)
    _finish(ax, "θ2 [deg]")
    fig.suptitle("Trolley displacement, rope length, hook and payload swing angles")
    return fig


def figure3(
    sim: "Simulation", plan: Optional["Plan"] = None, scenario: Optional["Scenario"] = None
) -> "Figure":
    """Figure 3: trolley velocity ẋ and acceleration ẍ with their ±limits, trolley force
    fx and hoist force fl."""
    d, plan, s = _context(sim, plan, scenario)
    fig = _new_figure((10, 7))
    axs = fig.subplots(2, 2)
    t = d["t"]
    ax = axs[0, 0]
    ax.plot(t, d["xdot"], color=_BLACK, lw=1.3, label="ẋ")
    _limits(ax, s.limits.trolley_velocity, "--", "±vmax")
    _mark_transport_time(ax, plan)
    _finish(ax, "ẋ [m/s]")
    ax = axs[0, 1]
    ax.plot(t, d["xddot"], color=_BLACK, lw=1.3, label="ẍ")
    _limits(ax, s.limits.trolley_acceleration, "-.", "±amax")
    _mark_transport_time(ax, plan)
    _finish(ax, "ẍ [m/s²]")
    ax = axs[1, 0]
    ax.plot(t, d["fx"], color=_BLACK, lw=1.3, label="fx")
    _mark_transport_time(ax, plan)
    _finish(ax, "fx [N]", legend=False)
    ax = axs[1, 1]
    ax.plot(t, d["fl"], color=_BLACK, lw=1.3, label="fl")
    _mark_transport_time(ax, plan)
    _finish(ax, "fl [N]", legend=False)
    fig.suptitle("Trolley velocity, acceleration, trolley force and hoisting force")
    return fig


def figure4(
    sim: "Simulation", plan: Optional["Plan"] = None, scenario: Optional["Scenario"] = None
) -> "Figure":
    """Figure 4: hook and payload swing rates θ̇1, θ̇2 with their ±limits."""
    d, plan, s = _context(sim, plan, scenario)
    fig = _new_figure((10, 4.2))
    axs = fig.subplots(1, 2)
    t = d["t"]
    ax = axs[0]
    ax.plot(t, d["theta1dot_deg"], color=_BLACK, lw=1.3, label="θ̇1")
    _limits(ax, s.limits.hook_swing_rate_deg, "--", "±ω1max")
    _mark_transport_time(ax, plan)
    _finish(ax, "θ̇1 [deg/s]")
    ax = axs[1]
    ax.plot(t, d["theta2dot_deg"], color=_BLACK, lw=1.3, label="θ̇2")
    _limits(ax, s.limits.payload_swing_rate_deg, "-.", "±ω2max")
    _mark_transport_time(ax, plan)
    _finish(ax, "θ̇2 [deg/s]")
    fig.suptitle("Hook and payload swing angular velocities")
    return fig


def draw_obstacles(ax: "Axes", scenario: "Scenario", floor: Optional[float] = None) -> None:
    """Draws the scenario's obstacles on a payload-path axes (x horizontal, depth y
    downward): the paper form as a vertical wall at ``task.obstacle_position`` rising
    to ``task.obstacle_top``, ``[[obstacles]]`` as boxes from their ``top`` down to
    ``floor`` (default: the payload's rest depth ``task.depth`` plus
    ``task.payload_half_height``)."""
    _matplotlib()
    from matplotlib.patches import Rectangle

    task = scenario.task
    if floor is None:
        floor = task.depth + (task.payload_half_height or 0.0)
    style: Dict[str, Any] = dict(facecolor="0.75", edgecolor="0.3", hatch="///", lw=1.0, zorder=1)
    if task.obstacle_position is not None and task.obstacle_top is not None:
        xb, lb = task.obstacle_position, task.obstacle_top
        ax.plot([xb, xb], [floor, lb], color="0.3", lw=4, solid_capstyle="butt", zorder=1,
                label="obstacle")
        ax.plot([xb], [lb], marker="_", color="0.3", ms=12, zorder=1)
    for i, o in enumerate(scenario.obstacles):
        ax.add_patch(
            Rectangle((o.left, o.top), o.right - o.left, floor - o.top,
                      label="obstacle" if i == 0 else None, **style)
        )
    ax.axhline(floor, color="0.3", lw=0.8)


def payload_path(
    sim: Optional["Simulation"] = None,
    plan: Optional["Plan"] = None,
    scenario: Optional["Scenario"] = None,
    ax: Optional["Axes"] = None,
    n: int = 2001,
    label: Optional[str] = None,
) -> "Axes":
    """One panel of the payload path (x2, y2), depth y downward (inverted y axis), with
    the obstacles drawn.

    Draws the simulated path of ``sim`` (black) and the planned path of ``plan`` (red
    dashed; default ``sim.plan``; sampled at ``n`` points), the obstacles of
    ``scenario`` (default: the simulation's or the plan's scenario), start and target.
    Several calls on one ``ax`` overlay paths (``label`` names the curve). Returns the
    axes (a new figure's when ``ax`` is None).
    """
    if sim is None and plan is None:
        raise ValueError("dpcrane.plot.payload_path: give a Simulation, a Plan or both")
    if plan is None and sim is not None:
        plan = sim.plan
    s = _scenario_of(sim, plan, scenario)
    if ax is None:
        ax = _new_figure((8, 5)).subplots()
    if plan is not None:
        ref = plan.sample(n=n)
        ax.plot(ref["x2"], ref["y2"], color=_RED, ls="--", lw=1.3,
                label=(label + " (plan)") if label and sim is not None else (label or "planned path"))
    if sim is not None:
        d = sim.series
        ax.plot(d["x2"], d["y2"], color=_BLACK, lw=1.4, label=label or "payload path")
    draw_obstacles(ax, s)
    task = s.task
    ax.plot([task.start], [task.depth], "o", color="tab:blue", ms=5, label="start xi")
    ax.plot([task.target], [task.depth], "s", color="tab:green", ms=5, label="target xd")
    ax.set_xlabel("x2 [m]")
    ax.set_ylabel("y2 [m] (depth below the rail)")
    if not ax.yaxis_inverted():
        ax.invert_yaxis()
    ax.grid(True, lw=0.4, alpha=0.5)
    ax.legend(loc="best", fontsize="small")
    return ax


def figure5(
    sim: "Simulation", plan: Optional["Plan"] = None, scenario: Optional["Scenario"] = None
) -> "Figure":
    """Figure 5: the payload path (x2, y2), y downward, with the obstacle."""
    _, plan, s = _context(sim, plan, scenario)
    ax = payload_path(sim, plan, s)
    fig = cast("Figure", ax.figure)
    fig.suptitle("Payload moving path")
    return fig


def figures(
    sim: "Simulation",
    plan: Optional["Plan"] = None,
    scenario: Optional["Scenario"] = None,
    outdir: Optional[Union[str, "os.PathLike[str]"]] = None,
    prefix: str = "figure",
    dpi: int = 150,
) -> List["Figure"]:
    """The paper's Figures 2-5 for a simulation: ``[figure2, figure3, figure4, figure5]``.

    ``plan`` defaults to ``sim.plan`` (its T* is marked by a dotted vertical line),
    ``scenario`` (the limits drawn, the obstacles) to ``sim.scenario``. With ``outdir``
    the figures are also saved as ``{outdir}/{prefix}2.png`` … ``{prefix}5.png``
    (the directory is created).
    """
    figs = [f(sim, plan, scenario) for f in (figure2, figure3, figure4, figure5)]
    if outdir is not None:
        os.makedirs(outdir, exist_ok=True)
        for number, fig in zip((2, 3, 4, 5), figs):
            fig.savefig(os.path.join(os.fspath(outdir), f"{prefix}{number}.png"), dpi=dpi)
    return figs
