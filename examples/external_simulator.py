"""Drives the crane's nonlinear equations in scipy with a dpcrane plan as the controller.

Usage:  python examples/external_simulator.py [--controller flatness_pd|pd] [--dt DT]

A simulator of one's own (here eqs (1)-(4) of the paper written out below as
M(q) q'' = f(q, q', fx, fl) and integrated by ``scipy.integrate.solve_ivp``) gets the
forces from ``dpcrane.Tracker(plan, controller)`` at every right-hand-side evaluation
and the initial state from ``plan.reference(0)``. The result is compared with
``dpcrane.simulate`` on the paper's scenario at the simulator's step times.

Why the two agree, and how closely: ``dpcrane.simulate`` is classic RK4 with a fixed
step dt that evaluates the controller at every stage (no zero-order hold), so it
approximates the same continuous closed loop dy/dt = F(t, y, tracker(t, y)) that
solve_ivp integrates (DOP853, rtol = atol = 1e-12, restarted at the reference's
breakpoints); the difference is RK4's global error. Where the reference is smooth that
error is O(dt^4): with ``planner.hoist_order = 15`` it is 1.2e-8 at dt = 4 ms, 7.6e-10 at
2 ms and at the integrator's tolerance floor (~5e-10) below. With the paper's default
hoist_order 7, y2 has three continuous derivatives at the obstacle crossing ts, so
x_r, theta1_r and the feedforward jump there (by 3e-5 m, 7.5e-5 rad and 0.05 N), and
the one RK4 step that straddles ts errs by an amount that depends on where ts falls in
the step: on the paper scenario the largest state difference is 1.1e-8 (flatness_pd)
and 1.5e-9 (pd) at dt = 1 ms, but 6.3e-7 at 0.5 ms and 3.8e-6 at 2 ms (flatness_pd).
tests/python/test_tracker.py checks the paper scenario at dt = 1 ms within 1e-6 and the
smooth reference within 1e-7 at dt = 2 ms.
Needs scipy (``pip install scipy``).
"""

from __future__ import annotations

import argparse
import math
from typing import Callable, Dict, List

import numpy as np

import dpcrane

#: The tracker's state order; the keys of plan.reference(t) for each component.
STATE_KEYS = (
    "x_r",
    "xdot_r",
    "l1_r",
    "l1dot_r",
    "theta1_r",
    "theta1dot_r",
    "theta2_r",
    "theta2dot_r",
)


def crane_rhs(crane, tracker: Callable) -> Callable:
    """dy/dt of the closed loop, y = (x, xdot, l1, l1dot, th1, th1dot, th2, th2dot).

    Eqs (1)-(4) as the mass matrix and right-hand side of the Euler-Lagrange equations
    (q = (x, l1, th1, th2), y downward), solved with numpy: an implementation of its own,
    independent of dpcrane's closed-form solver.
    """
    m, m1, m2 = crane["trolley_mass"], crane["hook_mass"], crane["payload_mass"]
    l2, g = crane["sling_length"], crane["gravity"]
    m12, mt, ml = m1 + m2, m + m1 + m2, m2 * l2

    def rhs(t: float, y: np.ndarray) -> np.ndarray:
        x, xd, l1, l1d, th1, w1, th2, w2 = y
        fx, fl = tracker(t, y)
        s1, c1, s2, c2 = math.sin(th1), math.cos(th1), math.sin(th2), math.cos(th2)
        sd, cd = math.sin(th1 - th2), math.cos(th1 - th2)
        mass = np.array(
            [
                [mt, m12 * s1, m12 * l1 * c1, ml * c2],
                [m12 * s1, m12, 0.0, ml * sd],
                [m12 * l1 * c1, 0.0, m12 * l1 * l1, ml * l1 * cd],
                [ml * c2, ml * sd, ml * l1 * cd, ml * l2],
            ]
        )
        f = np.array(
            [
                fx - m12 * (2 * l1d * w1 * c1 - l1 * w1 * w1 * s1) + ml * w2 * w2 * s2,
                fl + m12 * l1 * w1 * w1 + ml * w2 * w2 * cd + m12 * g * c1,
                -2 * m12 * l1 * l1d * w1 - ml * l1 * w2 * w2 * sd - m12 * g * l1 * s1,
                ml * (l1 * w1 * w1 * sd - 2 * l1d * w1 * cd) - ml * g * s2,
            ]
        )
        xdd, l1dd, th1dd, th2dd = np.linalg.solve(mass, f)
        return np.array([xd, xdd, l1d, l1dd, w1, th1dd, w2, th2dd])

    return rhs


def breakpoints(plan) -> List[float]:
    """Times inside the run where the reference is not smooth: the ends of the hoist
    moves (the obstacle crossings' entry and exit; with the default hoist_order 7, y2 has
    three continuous derivatives there and x_r, theta1_r and the feedforward jump) and
    T* (where the rest state takes over)."""
    ts = {plan.transport_time}
    for c in plan.crossings:
        ts.update((c["entry_time"], c["exit_time"]))
    return sorted(t for t in ts if t > 0.0)


def compare(controller: str = "flatness_pd", dt: float = 1e-3, scenario=None,
            rtol: float = 1e-12, atol: float = 1e-12) -> Dict[str, float]:
    """solve_ivp driven by the Tracker against dpcrane.simulate (default: the paper's
    scenario), on the simulator's step times.

    solve_ivp is restarted at every :func:`breakpoints` time, so it resolves the
    reference's jumps exactly. Returns the largest absolute difference of each state
    component (keys of STATE_KEYS without ``_r``), ``max_state_diff`` (their maximum),
    ``max_fx_diff``/``max_fl_diff`` (N, the forces at the step times) and ``rhs_calls``.
    """
    from scipy.integrate import solve_ivp

    scenario = scenario if scenario is not None else dpcrane.Scenario.paper()
    plan = dpcrane.plan(scenario)
    sim = dpcrane.simulate(scenario, plan, controller=controller, dt=dt)
    s = sim.series
    t = s["t"]
    ours = np.stack(
        [s["x"], s["xdot"], s["l1"], s["l1dot"], np.radians(s["theta1_deg"]),
         np.radians(s["theta1dot_deg"]), np.radians(s["theta2_deg"]),
         np.radians(s["theta2dot_deg"])]
    )

    tracker = dpcrane.Tracker(plan, controller)
    calls = 0

    def counted(tt: float, y: np.ndarray):
        nonlocal calls
        calls += 1
        return tracker(tt, y)

    rhs = crane_rhs(scenario.crane, counted)
    r0 = plan.reference(0.0)
    y = np.array([r0[k] for k in STATE_KEYS])
    theirs = np.empty_like(ours)
    edges = [0.0] + [b for b in breakpoints(plan) if b < t[-1]] + [float(t[-1])]
    for a, b in zip(edges[:-1], edges[1:]):
        sol = solve_ivp(rhs, (a, b), y, method="DOP853", rtol=rtol, atol=atol,
                        dense_output=True)
        if not sol.success:
            raise RuntimeError(f"solve_ivp failed on [{a}, {b}]: {sol.message}")
        inside = (t >= a) & (t <= b)
        theirs[:, inside] = sol.sol(t[inside])
        y = sol.y[:, -1]
    diff = np.abs(theirs - ours).max(axis=1)
    out = {k[:-2]: float(d) for k, d in zip(STATE_KEYS, diff)}
    out["max_state_diff"] = float(diff.max())
    forces = np.array([tracker(ti, yi) for ti, yi in zip(t, theirs.T)])
    out["max_fx_diff"] = float(np.abs(forces[:, 0] - s["fx"]).max())
    out["max_fl_diff"] = float(np.abs(forces[:, 1] - s["fl"]).max())
    out["rhs_calls"] = calls
    return out


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--controller", default="flatness_pd", choices=["flatness_pd", "pd"])
    ap.add_argument("--dt", type=float, default=1e-3, help="dpcrane.simulate's RK4 step, s")
    args = ap.parse_args(argv)
    d = compare(args.controller, args.dt)
    print(f"controller {args.controller}, dpcrane.simulate dt = {args.dt} s vs solve_ivp "
          f"(DOP853, rtol = atol = 1e-12, {d['rhs_calls']} right-hand-side calls)")
    for k in STATE_KEYS:
        print(f"  max |{k[:-2]:>9} difference| = {d[k[:-2]]:.3e}")
    print(f"  max |fx difference| = {d['max_fx_diff']:.3e} N, "
          f"max |fl difference| = {d['max_fl_diff']:.3e} N")
    ok = d["max_state_diff"] <= 1e-6
    print("match within 1e-6" if ok else "NO match within 1e-6")
    return 0 if ok else 1


if __name__ == "__main__":
    raise SystemExit(main())
