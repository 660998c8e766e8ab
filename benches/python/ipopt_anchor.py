"""General-purpose anchor for dpcrane's planners: the minimum-time problem solved by direct
multiple shooting with IPOPT (CasADi), and dpcrane's planners on the same scenario, in one
run.

The anchor's problem (the paper's scenario unless options change it):

* states s = (x, ẋ, l1, l̇1, θ1, θ̇1, θ2, θ̇2) of the nonlinear double pendulum, eqs (3)–(4)
  of the paper with the trolley and rope accelerations (ẍ, l̈1) as inputs (kinematic
  trolley and hoist, as ``controller = "prescribed"``), piecewise constant on N intervals;
* one RK4 step per interval (``--substeps`` for more), free T;
* at every node: |ẋ| ≤ v, |θ1|, |θ2| ≤ θmax, |θ̇1|, |θ̇2| ≤ ωmax, and with hoist limits
  |l̇1| ≤ vh; on every interval |ẍ| ≤ a, |l̈1| ≤ ah (and, with ``--jerk J``, the jump of ẍ and
  of l̈1 between intervals at most J·h); the rope between ``limits.min_rope_length`` (0.2 m
  when the scenario has none, as the issue's unlimited case) and the start rope length;
* rest at both ends at the task's depth; the paper's point obstacle as two phases of N/2
  intervals each: at the phase boundary the payload is at the wall (x2 = obstacle_position)
  with its bottom at or above the wall top (y2 + payload_half_height + clearance ≤
  obstacle_top); x2 ≤ wall before and ≥ wall after.

Run from the repository root (CasADi is a benchmark dependency, not a runtime one):

    pip install casadi
    python benches/python/ipopt_anchor.py                 # vh = 1 (the issue's case)
    python benches/python/ipopt_anchor.py --vh none       # no hoist limit (rope ≥ 0.2 m)
    python benches/python/ipopt_anchor.py --vh 1 --jerk 5

It prints the anchor's T and solve time, then dpcrane's polynomial plan and its optimal
plans with the fixed and the co-optimized hoist (``planner.optimal.hoist``) of the same
scenario (T and median solve time); the ratios to the anchor are the figures the README's
planner table quotes.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import time


def swing_accelerations(ca, p, s, u):
    """θ̈1, θ̈2 of rows 3–4 of M(q) q̈ = f with ẍ, l̈1 given (dynamics.rs, module docs)."""
    m1, m2, l2, g = p["hook_mass"], p["payload_mass"], p["sling_length"], p["gravity"]
    m12 = m1 + m2
    x, xd, l1, l1d, t1, t1d, t2, t2d = [s[i] for i in range(8)]
    xdd, l1dd = u[0], u[1]
    s1, c1, s2, c2 = ca.sin(t1), ca.cos(t1), ca.sin(t2), ca.cos(t2)
    sd, cd = ca.sin(t1 - t2), ca.cos(t1 - t2)
    # Row 3: m12 l1 c1 ẍ + m12 l1² θ̈1 + m2 l2 l1 cδ θ̈2 = −2 m12 l1 l̇1 θ̇1 − m2 l2 l1 θ̇2² sδ − m12 g l1 s1
    # Row 4: m2 l2 c2 ẍ + m2 l2 sδ l̈1 + m2 l2 l1 cδ θ̈1 + m2 l2² θ̈2
    #        = m2 l2 (l1 θ̇1² sδ − 2 l̇1 θ̇1 cδ) − m2 l2 g s2
    a11, a12 = m12 * l1 * l1, m2 * l2 * l1 * cd
    a21, a22 = m2 * l2 * l1 * cd, m2 * l2 * l2
    b1 = -2 * m12 * l1 * l1d * t1d - m2 * l2 * l1 * t2d**2 * sd - m12 * g * l1 * s1 - m12 * l1 * c1 * xdd
    b2 = (m2 * l2 * (l1 * t1d**2 * sd - 2 * l1d * t1d * cd) - m2 * l2 * g * s2
          - m2 * l2 * c2 * xdd - m2 * l2 * sd * l1dd)
    det = a11 * a22 - a12 * a21
    return (b1 * a22 - a12 * b2) / det, (a11 * b2 - a21 * b1) / det


def solve_anchor(scn: dict, vh: float | None, jerk: float | None, n: int, substeps: int):
    import casadi as ca

    crane, task, lim = scn["crane"], scn["task"], scn["limits"]
    l2 = crane["sling_length"]
    deg = math.pi / 180
    v, a = lim["trolley_velocity"], lim["trolley_acceleration"]
    th1, th2 = lim["hook_swing_deg"] * deg, lim["payload_swing_deg"] * deg
    w1, w2 = lim["hook_swing_rate_deg"] * deg, lim["payload_swing_rate_deg"] * deg
    min_rope = lim.get("min_rope_length") or 0.2
    l_rest = task["depth"] - l2
    xb, top = task["obstacle_position"], task["obstacle_top"]
    bottom_margin = task.get("payload_half_height", 0.0) + task.get("clearance", 0.0)

    s = ca.MX.sym("s", 8)
    u = ca.MX.sym("u", 2)
    t1dd, t2dd = swing_accelerations(ca, crane, s, u)
    rhs = ca.vertcat(s[1], u[0], s[3], u[1], s[5], t1dd, s[7], t2dd)
    f = ca.Function("f", [s, u], [rhs])
    h = ca.MX.sym("h")
    z = s
    for _ in range(substeps):
        k1 = f(z, u)
        k2 = f(z + h / (2 * substeps) * k1, u)
        k3 = f(z + h / (2 * substeps) * k2, u)
        k4 = f(z + h / substeps * k3, u)
        z = z + h / (6 * substeps) * (k1 + 2 * k2 + 2 * k3 + k4)
    step = ca.Function("step", [s, u, h], [z])

    def payload(sk):
        return (sk[0] + sk[2] * ca.sin(sk[4]) + l2 * ca.sin(sk[6]),
                sk[2] * ca.cos(sk[4]) + l2 * ca.cos(sk[6]))

    opti = ca.Opti()
    half = n // 2
    S = opti.variable(8, n + 1)
    U = opti.variable(2, n)
    T1 = opti.variable()
    T2 = opti.variable()
    opti.minimize(T1 + T2)
    for k in range(n):
        hk = (T1 if k < half else T2) / (half if k < half else n - half)
        opti.subject_to(S[:, k + 1] == step(S[:, k], U[:, k], hk))
    opti.subject_to(S[:, 0] == ca.vertcat(task["start"], 0, l_rest, 0, 0, 0, 0, 0))
    opti.subject_to(S[:, n] == ca.vertcat(task["target"], 0, l_rest, 0, 0, 0, 0, 0))
    opti.subject_to(opti.bounded(-v, S[1, :], v))
    opti.subject_to(opti.bounded(-th1, S[4, :], th1))
    opti.subject_to(opti.bounded(-w1, S[5, :], w1))
    opti.subject_to(opti.bounded(-th2, S[6, :], th2))
    opti.subject_to(opti.bounded(-w2, S[7, :], w2))
    opti.subject_to(opti.bounded(min_rope, S[2, :], l_rest))
    opti.subject_to(opti.bounded(-a, U[0, :], a))
    if vh is not None:
        opti.subject_to(opti.bounded(-vh, S[3, :], vh))
        opti.subject_to(opti.bounded(-vh, U[1, :], vh))
    else:
        # Keep the rope taut: the payload's vertical acceleration stays below g.
        opti.subject_to(U[1, :] >= -0.9 * crane["gravity"])
    if jerk is not None:
        for k in range(n - 1):
            hk = (T1 if k < half else T2) / (half if k < half else n - half)
            opti.subject_to(opti.bounded(-jerk * hk, U[:, k + 1] - U[:, k], jerk * hk))
        # The accelerations start and end at zero (a jerk-limited drive starts from rest).
        opti.subject_to(opti.bounded(-jerk * T1 / half, U[:, 0], jerk * T1 / half))
        opti.subject_to(opti.bounded(-jerk * T2 / (n - half), U[:, n - 1], jerk * T2 / (n - half)))
    x2b, y2b = payload(S[:, half])
    opti.subject_to(x2b == xb)
    opti.subject_to(y2b + bottom_margin <= top)
    for k in range(n + 1):
        x2k, _ = payload(S[:, k])
        opti.subject_to(x2k <= xb if k < half else x2k >= xb)
    opti.subject_to(opti.bounded(0.5, T1, 30))
    opti.subject_to(opti.bounded(0.5, T2, 30))

    # Initial guess: a lift–travel–lower motion over 10 s.
    tg = 10.0
    opti.set_initial(T1, tg / 2)
    opti.set_initial(T2, tg / 2)
    for k in range(n + 1):
        r = k / n
        sm = r * r * (3 - 2 * r)
        opti.set_initial(S[0, k], task["start"] + (task["target"] - task["start"]) * sm)
        lift = math.sin(math.pi * r) ** 2
        opti.set_initial(S[2, k], l_rest - (l_rest - max(min_rope, top - l2 - bottom_margin - 0.05)) * lift)
    opti.set_initial(U, 0)
    opti.solver("ipopt", {"print_time": False}, {"print_level": 0, "max_iter": 3000, "tol": 1e-9,
                                                "acceptable_tol": 1e-7})
    t0 = time.perf_counter()
    sol = opti.solve()
    elapsed = time.perf_counter() - t0
    return float(sol.value(T1) + sol.value(T2)), elapsed


def scenario(vh, min_rope, jerk):
    """The paper's scenario with the hoist (and jerk) limits of the comparison."""
    import dpcrane

    changes = {}
    if vh is not None:
        changes["limits.hoist_velocity"] = vh
        changes["limits.hoist_acceleration"] = vh
    if min_rope is not None:
        changes["limits.min_rope_length"] = min_rope
    if jerk is not None:
        changes["limits.trolley_jerk"] = jerk
        changes["limits.hoist_jerk"] = jerk
    return dpcrane.Scenario.paper().replace(changes)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--vh", default="1", help="hoist velocity and acceleration limit, or 'none'")
    ap.add_argument("--jerk", type=float, default=None, help="trolley and hoist jerk limit (m/s³)")
    ap.add_argument("--intervals", type=int, default=300)
    ap.add_argument("--substeps", type=int, default=1)
    ap.add_argument("--no-dpcrane", action="store_true", help="only the anchor")
    args = ap.parse_args(argv)
    vh = None if args.vh == "none" else float(args.vh)
    try:
        import casadi  # noqa: F401
    except ImportError:
        sys.exit("ipopt_anchor.py needs CasADi (a benchmark dependency): pip install casadi")

    import dpcrane

    min_rope = 0.2 if vh is None else None
    s = scenario(vh, min_rope, args.jerk)
    scn = s.to_dict()
    t_anchor, dt_anchor = solve_anchor(scn, vh, args.jerk, args.intervals, args.substeps)
    label = f"vh = {args.vh}" + (f", jerk {args.jerk:g} m/s³" if args.jerk else "")
    print(f"scenario: paper, {label}")
    print(f"IPOPT multiple shooting ({args.intervals} intervals): T = {t_anchor:.4f} s "
          f"in {dt_anchor:.1f} s")
    if args.no_dpcrane:
        return
    runs = (("polynomial", None, 21), ("optimal", "fixed", 5), ("optimal", "optimized", 3))
    for method, hoist, repeats in runs:
        sc = s if hoist is None else s.replace({"planner.optimal.hoist": hoist})
        label = method if hoist is None else f"{method} ({hoist} hoist)"
        times = []
        try:
            for _ in range(repeats):
                t0 = time.perf_counter()
                p = dpcrane.plan(sc, method=method)
                times.append(time.perf_counter() - t0)
        except dpcrane.InfeasibleError as e:
            print(f"dpcrane {label:<26}: no plan ({e})")
            continue
        med = statistics.median(times)
        print(f"dpcrane {label:<26}: T = {p.transport_time:.4f} s in {med * 1e3:.2f} ms "
              f"(median of {len(times)}; T / anchor = {p.transport_time / t_anchor:.4f})")


if __name__ == "__main__":
    main()
