"""Two-mode input shapers (ZV, ZVD, EI) as a baseline for dpcrane's plans (issue 29).

A shaper is not a planner method: it is the classic way to move a crane without residual
swing, and this script builds its command so that dpcrane's own simulator and ``[plant]``
judge it exactly as they judge a plan (``dpcrane.simulate_command``, controller
``prescribed``).

The move is sequential, as a shaped crane without a planner moves past a wall:

1. **lift**: the rope from ``task.depth - sling`` to the travel length, the payload bottom
   ``task.clearance`` above the highest obstacle top (no lift without an obstacle);
2. **travel**: the trolley from ``task.start`` to ``task.target`` with a rest-to-rest
   bang-bang acceleration (``limits.trolley_acceleration``, cruising at
   ``limits.trolley_velocity``) convolved with the two-mode shaper;
3. **lower**: the rope back to ``task.depth - sling``.

Formulas (undamped modes, ``T_i = 2 pi / w_i``; the two-mode shaper is the convolution of
the two one-mode shapers, its length ``T_1 + T_2`` for ZVD and EI, ``(T_1 + T_2) / 2`` for
ZV):

* ZV: amplitudes ``1/2, 1/2`` at ``0, T/2``;
* ZVD: ``1/4, 1/2, 1/4`` at ``0, T/2, T``;
* EI (Singer and Seering, tolerable residual ``V = 5 %``): ``(1+V)/4, (1-V)/2, (1+V)/4``
  at ``0, T/2, T``.

The mode frequencies are those of the double pendulum linearized about the hanging rest
state at the travel rope length ``l1``, with the crane's nominal hook mass ``m1``, payload
mass ``m2`` and sling ``l2`` (``[crane]``; R = m2/m1)::

    w^2 = g/2 [ (1+R)(1/l1 + 1/l2) -+ sqrt((1+R)^2 (1/l1 + 1/l2)^2 - 4 (1+R)/(l1 l2)) ]

Each step of the bang-bang acceleration is a cubic smoothstep of ``RAMP`` = 1 ms (so the
command is piecewise quintic and the simulator's quintic Hermite interpolation of the
samples reproduces it exactly); it delays the travel by 1 ms and changes nothing else.
The shaped acceleration and velocity keep the trolley limits (positive amplitudes summing
to 1). The lift and the lower are order-7 smoothsteps of the rope (rest to rest, as the
polynomial planner moves its hoist), as short as ``limits.hoist_velocity`` and
``limits.hoist_acceleration`` allow; where the scenario sets neither (the paper's), as
short as the peak hoist velocity and acceleration of the scenario's fixed-hoist optimal
plan allow (``hoist_peaks``), so the shaper's hoist is no faster than a plan's.

Run from the repository root::

    python benches/python/shapers.py            # ZV / ZVD / EI on the paper scenario and
                                                # the fixed-rope no-obstacle case
"""
from __future__ import annotations

import argparse
import math
from dataclasses import dataclass
from typing import Dict, List, Optional, Tuple

import numpy as np

import dpcrane

#: Width of each acceleration step of the base command, s.
RAMP = 1e-3
#: EI's tolerable residual vibration (fraction of the unshaped one).
EI_V = 0.05
#: Peak of |s7'| and |s7''| of the order-7 smoothstep s7(u) = 35u^4 - 84u^5 + 70u^6 - 20u^7.
S7_RATE = 35.0 / 16.0
S7_ACC = 16.8 / math.sqrt(5.0)
#: Spacing of the samples of the hoist moves (the trolley's are exact), s.
HOIST_SAMPLE = 2e-3
SHAPERS = ("zv", "zvd", "ei")


def mode_frequencies(hook_mass: float, payload_mass: float, l1: float, l2: float, g: float) -> Tuple[float, float]:
    """The two natural frequencies (rad/s, low first) of the linearized double pendulum."""
    r = payload_mass / hook_mass
    a = (1.0 + r) * (1.0 / l1 + 1.0 / l2)
    d = math.sqrt(a * a - 4.0 * (1.0 + r) / (l1 * l2))
    return math.sqrt(0.5 * g * (a - d)), math.sqrt(0.5 * g * (a + d))


def one_mode(kind: str, w: float) -> Tuple[np.ndarray, np.ndarray]:
    """(amplitudes, times) of the undamped one-mode shaper ``kind`` for frequency w."""
    half = math.pi / w
    if kind == "zv":
        return np.array([0.5, 0.5]), np.array([0.0, half])
    if kind == "zvd":
        return np.array([0.25, 0.5, 0.25]), np.array([0.0, half, 2.0 * half])
    if kind == "ei":
        v = EI_V
        return np.array([(1 + v) / 4, (1 - v) / 2, (1 + v) / 4]), np.array([0.0, half, 2.0 * half])
    raise ValueError(f"shaper = {kind!r}: must be one of {', '.join(SHAPERS)}")


def two_mode(kind: str, w1: float, w2: float) -> Tuple[np.ndarray, np.ndarray]:
    """The convolution of the one-mode shapers of w1 and w2 (impulses sorted by time)."""
    a1, t1 = one_mode(kind, w1)
    a2, t2 = one_mode(kind, w2)
    a = np.outer(a1, a2).ravel()
    t = np.add.outer(t1, t2).ravel()
    order = np.argsort(t, kind="stable")
    return a[order], t[order]


def bang_bang(distance: float, v: float, a: float) -> List[Tuple[float, float]]:
    """(start time, acceleration step) of the rest-to-rest move over ``distance`` with
    |ẍ| <= a, |ẋ| <= v (trapezoidal velocity, triangular when v is not reached)."""
    sign = 1.0 if distance >= 0 else -1.0
    d = abs(distance)
    ta = v / a
    if d <= v * ta:
        ta, tc = math.sqrt(d / a), 0.0
    else:
        tc = d / v - ta
    s = sign * a
    return [(0.0, s), (ta, -s), (ta + tc, -s), (2 * ta + tc, s)]


def _steps(t: np.ndarray, steps: List[Tuple[float, float]], width: float) -> np.ndarray:
    """(x, ẋ, ẍ) at times t of a sum of acceleration steps, each a cubic smoothstep
    3u² - 2u³ of ``width`` from its start time (rows: value, rate, acceleration)."""
    out = np.zeros((3, t.size))
    for c, da in steps:
        tau = t - c
        u = np.clip(tau / width, 0.0, 1.0)
        inside = (tau > 0) & (tau < width)
        after = tau >= width
        acc = da * (3 * u**2 - 2 * u**3)
        vel = np.where(after, da * (tau - width / 2), da * width * (u**3 - u**4 / 2))
        s = tau - width
        pos = np.where(after, da * (0.15 * width**2 + width / 2 * s + s * s / 2),
                       da * width**2 * (u**4 / 4 - u**5 / 10))
        for row, v in enumerate((pos, vel, acc)):
            out[row] += np.where(inside | after, v, 0.0)
    return out


def _s7(u: np.ndarray) -> np.ndarray:
    """s7 and its first two derivatives at u in [0, 1] (clipped)."""
    u = np.clip(u, 0.0, 1.0)
    return np.array([
        35 * u**4 - 84 * u**5 + 70 * u**6 - 20 * u**7,
        140 * u**3 * (1 - u) ** 3,
        420 * u**2 * (1 - u) ** 2 * (1 - 2 * u),
    ])


def travel_rope(s: dpcrane.Scenario) -> Optional[float]:
    """The rope length over the obstacles: payload bottom ``task.clearance`` above the
    highest top (the paper's wall or ``[[obstacles]]``), or None without an obstacle."""
    task = s.task.to_dict()
    tops = [o["top"] for o in (o.to_dict() for o in s.obstacles)]
    if task.get("obstacle_top") is not None:
        tops.append(task["obstacle_top"])
    if not tops:
        return None
    half = task.get("payload_half_height") or 0.0
    clearance = task.get("clearance") or 0.0
    return min(tops) - half - clearance - s.crane.sling_length


def hoist_peaks(s: dpcrane.Scenario) -> Tuple[float, float]:
    """The hoist velocity and acceleration (m/s, m/s²) the lift and the lower may use: the
    scenario's limits, or where it sets none, the peaks of its fixed-hoist optimal plan
    (simulated under ``prescribed``, i.e. the plan's own rope)."""
    lim = s.limits.to_dict()
    vh, ah = lim.get("hoist_velocity"), lim.get("hoist_acceleration")
    if vh is not None and ah is not None:
        return vh, ah
    fixed = s.replace(**{"planner.method": "optimal", "planner.optimal.hoist": "fixed"})
    m = dpcrane.simulate(fixed, dpcrane.plan(fixed), controller="prescribed", record_every=0).metrics
    return (vh if vh is not None else m["max_hoist_velocity"],
            ah if ah is not None else m["max_hoist_acceleration"])


@dataclass
class Move:
    """A sequential shaped move: its samples for ``simulate_command`` and its phases."""

    kind: str
    frequencies: Tuple[float, float]
    impulses: Tuple[np.ndarray, np.ndarray]
    lift: float  # duration of the lift (and of the lower), s
    travel: float  # duration of the shaped trolley move, s
    samples: Dict[str, np.ndarray]

    @property
    def duration(self) -> float:
        return 2 * self.lift + self.travel

    def args(self) -> List[np.ndarray]:
        return [self.samples[k] for k in ("t", "x", "xdot", "xddot", "l1", "l1dot", "l1ddot")]


def sequential_move(s: dpcrane.Scenario, kind: str = "zvd", peaks: Optional[Tuple[float, float]] = None) -> Move:
    """The lift / shaped travel / lower command of scenario ``s`` with shaper ``kind``
    (``zv``, ``zvd``, ``ei``), designed for the crane's nominal values (``[crane]``)."""
    crane, task, lim = s.crane.to_dict(), s.task.to_dict(), s.limits.to_dict()
    l2 = crane["sling_length"]
    l_rest = task["depth"] - l2
    l_travel = travel_rope(s)
    if l_travel is None or l_travel >= l_rest:
        l_travel, lift, dl = l_rest, 0.0, 0.0
    else:
        dl = l_rest - l_travel
        vh, ah = peaks if peaks is not None else hoist_peaks(s)
        lift = max(S7_RATE * dl / vh, math.sqrt(S7_ACC * dl / ah))
    w = mode_frequencies(crane["hook_mass"], crane["payload_mass"], l_travel, l2, crane["gravity"])
    amps, times = two_mode(kind, *w)
    base = bang_bang(task["target"] - task["start"], lim["trolley_velocity"], lim["trolley_acceleration"])
    steps = [(lift + ti + c, ai * da) for ai, ti in zip(amps, times) for c, da in base]
    travel = times[-1] + base[-1][0] + RAMP
    total = 2 * lift + travel
    # Every breakpoint of the trolley's piecewise quintic, and the hoist moves sampled.
    knots = [c for c, _ in steps] + [c + RAMP for c, _ in steps]
    if lift > 0:
        n = max(2, int(math.ceil(lift / HOIST_SAMPLE)) + 1)
        grid = np.linspace(0.0, lift, n)
        knots += list(grid) + list(lift + travel + grid)
    t = np.unique(np.array([0.0, total] + knots))
    t = t[(t >= 0.0) & (t <= total)]
    t = t[np.concatenate(([True], np.diff(t) > 1e-9))]
    t[-1] = total
    x = _steps(t, steps, RAMP)
    x[0] += task["start"]
    rope = np.zeros((3, t.size))
    rope[0] = l_rest
    if lift > 0:
        up = _s7(t / lift)
        down = _s7((t - lift - travel) / lift)
        scale = np.array([1.0, 1.0 / lift, 1.0 / lift**2])[:, None]
        rope = rope - dl * up * scale + dl * down * scale
    samples = {"t": t, "x": x[0], "xdot": x[1], "xddot": x[2], "l1": rope[0], "l1dot": rope[1], "l1ddot": rope[2]}
    return Move(kind, w, (amps, times), lift, travel, samples)


def run(plant: dpcrane.Scenario, move: Move, settle: float = 10.0, dt: float = 1e-3) -> Dict:
    """``simulate_command`` of the move on the plant of scenario ``plant`` (metrics only)."""
    return dpcrane.simulate_command(plant, *move.args(), dt=dt, settle=settle, record_every=0)


def no_obstacle(s: dpcrane.Scenario) -> dpcrane.Scenario:
    """The fixed-rope case: the scenario without its wall."""
    return s.replace(**{"task.obstacle_position": None, "task.obstacle_top": None})


def broken(out: Dict, rel: float = 1e-9) -> List[str]:
    """The limits a run breaks by more than ``rel`` of the limit (the quintic interpolation
    of a velocity plateau at the limit may exceed it by a rounding error)."""
    m = out["metrics"]
    return [k for k, lim in out["broken_limits"].items()
            if k == "min_obstacle_clearance" or abs(m[k] - lim) > rel * max(abs(lim), 1e-12)]


def cases() -> List[Tuple[str, dpcrane.Scenario]]:
    paper = dpcrane.Scenario.paper()
    return [("paper", paper), ("fixed rope, no obstacle", no_obstacle(paper))]


TABLE_HEADER = ("| case | shaper | T | lift, lower | modes (rad/s) | residual (deg) | max payload swing (deg) "
                "| min clearance | limits broken |")


def table(settle: float = 10.0) -> str:
    """ZV, ZVD and EI on the paper scenario and its fixed-rope no-obstacle case, on the
    nominal plant, as Markdown."""
    lines = [TABLE_HEADER, "|" + "---|" * 9]
    for name, s in cases():
        peaks = hoist_peaks(s)
        for kind in SHAPERS:
            mv = sequential_move(s, kind, peaks)
            out = run(s, mv, settle)
            met = out["metrics"]
            clear = met["min_obstacle_clearance"]
            lines.append(
                f"| {name} | {kind.upper()} | {mv.duration:.3f} s | {mv.lift:.3f} s | "
                f"{mv.frequencies[0]:.3f}, {mv.frequencies[1]:.3f} | "
                f"{met['residual_payload_swing_amplitude_deg']:.2g} | {met['max_payload_swing_deg']:.3f} | "
                f"{'–' if clear is None else f'{clear:.1e} m'} | {', '.join(broken(out)) or 'none'} |")
    return "\n".join(lines)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description="Two-mode ZV, ZVD and EI shapers on the paper scenario.")
    ap.add_argument("--settle", type=float, default=10.0, help="time after the move for the residual, s")
    args = ap.parse_args(argv)
    print(table(args.settle))


if __name__ == "__main__":
    main()
