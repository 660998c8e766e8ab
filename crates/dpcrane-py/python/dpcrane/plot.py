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
>>> anim = dpcrane.plot.animate(sim, "crane.gif")          # the move as a GIF (or .mp4)
"""

from __future__ import annotations

import math
import numbers
import os
import sys
import tempfile
from typing import TYPE_CHECKING, Any, Dict, List, Optional, Tuple, Union, cast

if TYPE_CHECKING:  # pragma: no cover
    import numpy as np
    from matplotlib.animation import FuncAnimation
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
    "animate",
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


#: File extensions :func:`animate` writes: GIF by Pillow, MP4 by ffmpeg.
_EXTENSIONS = (".gif", ".mp4")


def _positive(name: str, value: Any) -> float:
    """``value`` as a float if it is a finite number > 0, else one clear ValueError."""
    real = isinstance(value, numbers.Real) and not isinstance(value, bool)
    v = float(value) if real else math.nan
    if not (math.isfinite(v) and v > 0):
        raise ValueError(f"dpcrane.plot.animate: {name} = {value!r}: must be a finite number > 0")
    return v


def _frame_indices(t: "np.ndarray", fps: float, speed: float) -> "np.ndarray":
    """Indices into the recorded times ``t`` of the frames of an animation at ``fps``
    frames per second of video that plays ``speed`` seconds of simulated time per second:
    frame k shows the last recorded sample at or before ``k * speed / fps`` (and the
    last frame the end of the record)."""
    import numpy as np

    t = np.asarray(t, dtype=float)
    if t.size == 0:
        return np.zeros(0, dtype=np.intp)
    step = speed / fps
    n = int(math.floor((t[-1] - t[0]) / step + 1e-9)) + 1
    want = t[0] + step * np.arange(n)
    idx = np.searchsorted(t, want, side="right") - 1
    idx = np.clip(idx, 0, t.size - 1)
    if idx[-1] != t.size - 1:
        idx = np.append(idx, t.size - 1)
    return idx


def _crane_geometry(sim: "Simulation") -> Dict[str, "np.ndarray"]:
    """The points an animation draws, per recorded sample (depth y downward, m):
    ``trolley_x`` (the trolley on the rail, y = 0), ``hook_x``, ``hook_y`` (end of the
    hoist rope: x + l1 sin θ1, l1 cos θ1) and ``payload_x``, ``payload_y`` (the
    simulated x2, y2, one sling length l2 below the hook along θ2)."""
    import numpy as np

    d = sim.series
    th1 = np.radians(d["theta1_deg"])
    return {
        "t": d["t"],
        "trolley_x": d["x"],
        "hook_x": d["x"] + d["l1"] * np.sin(th1),
        "hook_y": d["l1"] * np.cos(th1),
        "payload_x": d["x2"],
        "payload_y": d["y2"],
    }


def animate(
    sim: "Simulation",
    path: Optional[Union[str, "os.PathLike[str]"]] = None,
    fps: float = 30,
    speed: float = 1.0,
    trail: bool = True,
    dpi: int = 100,
    figsize: Optional[Tuple[float, float]] = None,
) -> "FuncAnimation":
    """The simulated move as a :class:`matplotlib.animation.FuncAnimation`: the trolley
    on the rail, the hoist rope to the hook, the sling to the payload, the obstacles,
    the planned payload path (red dashed) and, with ``trail``, the path the payload has
    taken so far (black). The title shows the simulated time.

    ``fps`` frames per second of video, ``speed`` seconds of simulated time per second
    of video (2.0 plays twice as fast); every recorded sample of ``sim.series`` up to its
    end is covered (simulate with ``record_every`` small enough for the ``fps``). With
    ``path`` the animation is also written, by the extension: ``.gif`` (Pillow, which
    matplotlib depends on) or ``.mp4`` (needs ffmpeg on ``PATH``). The file is written to a
    temporary file beside it and renamed when complete, so an existing file is replaced
    only by a whole new one.

    Raises ``ValueError`` for ``fps`` or ``speed`` that is not a finite number > 0, an
    extension other than ``.gif`` or ``.mp4``, or a simulation recorded with
    ``record_every=0``; ``RuntimeError`` for ``.mp4`` without ffmpeg.

    The axes have equal scales (the swing angles look as they are); ``figsize`` (inches)
    defaults to a height of 4 and the width that fits the move; ``dpi`` is the resolution
    of a written file.
    """
    fps = _positive("fps", fps)
    speed = _positive("speed", speed)
    _positive("dpi", dpi)
    ext = None
    if path is not None:
        ext = os.path.splitext(os.fspath(path))[1].lower()
        if ext not in _EXTENSIONS:
            raise ValueError(
                f"dpcrane.plot.animate: path = {os.fspath(path)!r}: the extension must be "
                f"{' or '.join(_EXTENSIONS)}"
            )
    if sim is None:
        raise ValueError("dpcrane.plot.animate: a Simulation is required (dpcrane.simulate(...))")
    if len(sim.series["t"]) == 0:
        raise ValueError(
            "dpcrane.plot.animate: sim.series is empty: simulate with record_every >= 1"
        )
    mpl = _matplotlib()
    from matplotlib import animation
    from matplotlib.patches import Rectangle

    if ext == ".mp4" and not animation.writers.is_available("ffmpeg"):
        raise RuntimeError(
            "dpcrane.plot.animate: writing .mp4 needs ffmpeg, which is not on PATH "
            f"(matplotlib's animation.ffmpeg_path = {mpl.rcParams['animation.ffmpeg_path']!r}); "
            "install ffmpeg or write a .gif"
        )

    s = sim.scenario
    task = s.task
    g = _crane_geometry(sim)
    idx = _frame_indices(g["t"], fps, speed)
    ref = sim.plan.sample(n=1001)
    half = task.payload_half_height or 0.0
    floor = task.depth + half
    trolley_w, trolley_h = 0.16, 0.08

    xs: List[Any] = [g["trolley_x"], g["payload_x"], ref["x2"], [task.start, task.target]]
    for o in s.obstacles:
        xs.append([o.left, o.right])
    if task.obstacle_position is not None:
        xs.append([task.obstacle_position])
    lo = min(float(min(v)) for v in xs) - 0.3
    hi = max(float(max(v)) for v in xs) + 0.3
    top, bottom = -trolley_h - 0.15, floor + 0.15
    if figsize is None:
        # Equal scales: the axes' width follows the move; room for labels and legend.
        figsize = (4.0 * (hi - lo) / (bottom - top) + 2.4, 4.0)
    fig = _new_figure(figsize)
    ax = fig.subplots()
    ax.set_xlim(lo, hi)
    ax.set_ylim(bottom, top)  # depth downward
    ax.set_aspect("equal")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("depth below the rail [m]")
    ax.axhline(0.0, color="0.2", lw=2.0, zorder=1)  # the rail
    draw_obstacles(ax, s, floor=floor)
    ax.plot(ref["x2"], ref["y2"], color=_RED, ls="--", lw=1.0, label="planned path", zorder=2)
    ax.plot([task.target], [task.depth], "s", color="tab:green", ms=5, label="target xd", zorder=2)

    trolley = Rectangle((0, 0), trolley_w, trolley_h, facecolor="tab:blue", edgecolor="k",
                        zorder=5)
    ax.add_patch(trolley)
    (rope,) = ax.plot([], [], color="0.25", lw=1.2, zorder=4)
    (sling,) = ax.plot([], [], color="0.25", lw=1.2, zorder=4)
    (hook,) = ax.plot([], [], "o", color="k", ms=4, zorder=6)
    side = 2.0 * half if half > 0 else 0.1
    payload = Rectangle((0, 0), side, side, facecolor="tab:orange", edgecolor="k", zorder=6,
                        label="payload")
    ax.add_patch(payload)
    (path_line,) = ax.plot([], [], color=_BLACK, lw=1.2, label="payload path", zorder=3)
    ax.legend(loc="center left", bbox_to_anchor=(1.02, 0.5), fontsize="x-small")
    title = ax.set_title("")

    def draw(k: int) -> List[Any]:
        i = int(idx[k])
        x = float(g["trolley_x"][i])
        hx, hy = float(g["hook_x"][i]), float(g["hook_y"][i])
        px, py = float(g["payload_x"][i]), float(g["payload_y"][i])
        trolley.set_xy((x - trolley_w / 2, -trolley_h))
        rope.set_data([x, hx], [0.0, hy])
        sling.set_data([hx, px], [hy, py])
        hook.set_data([hx], [hy])
        payload.set_xy((px - side / 2, py - side / 2))
        if trail:
            path_line.set_data(g["payload_x"][: i + 1], g["payload_y"][: i + 1])
        title.set_text(f"t = {float(g['t'][i]):.2f} s   (T* = {sim.plan.transport_time:.2f} s)")
        return [trolley, rope, sling, hook, payload, path_line, title]

    draw(0)
    anim = animation.FuncAnimation(fig, draw, frames=len(idx), interval=1000.0 / fps,
                                   blit=False, repeat=True)
    if path is not None:
        _save_animation(anim, os.fspath(path), cast(str, ext), fps, dpi)
    return anim


def _save_animation(anim: Any, path: str, ext: str, fps: float, dpi: int) -> None:
    """Writes ``anim`` to ``path`` through a temporary file in the same directory (same
    extension, so that the writer picks the format) and renames it when complete."""
    from matplotlib import animation

    directory = os.path.dirname(os.path.abspath(path))
    os.makedirs(directory, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix="." + os.path.basename(path) + ".", suffix=ext,
                               dir=directory)
    os.close(fd)
    try:
        # Both writers take a float fps (matplotlib's annotations say int).
        writer_cls: Any = animation.PillowWriter if ext == ".gif" else animation.FFMpegWriter
        writer = writer_cls(fps=fps)
        anim.save(tmp, writer=writer, dpi=dpi)
        # mkstemp makes the file private (0600): give it the mode of the file it
        # replaces, or the usual 0644.
        mode = os.stat(path).st_mode & 0o777 if os.path.exists(path) else 0o644
        os.chmod(tmp, mode)
        os.replace(tmp, path)
    except BaseException:
        if os.path.exists(tmp):
            os.remove(tmp)
        raise
