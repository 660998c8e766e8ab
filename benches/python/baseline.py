"""Plain NumPy baseline of the dpcrane polynomial planner (Zhang et al., IEEE Access 2021).

This is what a user would write without the Rust core: the same algorithm, written
independently, vectorized over the constraint grid with NumPy array operations. It is
used by ``compare.py`` to time the Rust planner against, and it is an independent
cross-check of T*.

Algorithm (paper's Section III, exact maps instead of the printed expansions):

* x2: X(τ) = xi + (xd − xi) s15(τ), τ = t/T, s_{2k+1} the smoothstep of order 2k+1.
* y2: Y(τ) = li + (lb − li) s7(τ/τs) on [0, τs], lb + (li − lb) s7((τ − τs)/(1 − τs)) on
  [τs, 1], with τs = s15⁻¹((xb − xi)/(xd − xi)) (independent of T).
* Normalized-time maps with G = g T² and ′ = d/dτ:
  θ2 = X″/(Y″ − G),  θ1 = θ2 − c θ2″/(Y″ − G),  c = m1 l2/(m1 + m2),
  x = X − (Y − l2) θ1 − l2 θ2;  θ̇ = θ′/T, ẋ = x′/T, ẍ = x″/T².
  Every derivative comes from truncated Taylor (jet) arithmetic on arrays of shape
  (order, npoints) holding Taylor coefficients f_k = f⁽ᵏ⁾/k!.
* Constraints: peaks of |ẋ|, |ẍ|, |θ1|, |θ̇1|, |θ2|, |θ̇2| on τ_i = i/(n−1) plus τs from
  both pieces, the sampled argmax of each refined at the vertex of the parabola through
  its neighbours; feasible iff every usage ≤ 1 and Y″ − G < 0 on the grid.
* Algorithm 1 (bisection) on T in [lower, upper] to width δ, returning the feasible end.

Only NumPy is required.
"""

from __future__ import annotations

import copy
import math
import sys

import numpy as np

# ---------------------------------------------------------------------------------------
# Scenario
# ---------------------------------------------------------------------------------------

PAPER_SCENARIO = {
    "crane": {
        "trolley_mass": 20.0,
        "hook_mass": 5.0,
        "payload_mass": 1.0,
        "sling_length": 0.4,
        "gravity": 9.8,
    },
    "task": {
        "start": 0.0,
        "target": 1.5,
        "depth": 2.6,
        "obstacle_position": 0.6,
        "obstacle_top": 0.8,
    },
    "limits": {
        "trolley_velocity": 0.5,
        "trolley_acceleration": 0.5,
        "hook_swing_deg": 2.0,
        "payload_swing_deg": 2.0,
        "hook_swing_rate_deg": 5.0,
        "payload_swing_rate_deg": 5.0,
    },
    "search": {
        "lower": 0.0,
        "upper": 20.0,
        "tolerance": 1e-4,
        "grid_points": 4001,
        "algorithm": "bisection",
    },
    "planner": {
        "hoist_order": 7,
    },
}

#: Constraint names in reporting order (the Rust core's order; ties go to the first).
NAMES = (
    "trolley_velocity",
    "trolley_acceleration",
    "hook_swing",
    "hook_swing_rate",
    "payload_swing",
    "payload_swing_rate",
)

X2_ORDER = 15


def scenario_with_defaults(scenario=None):
    """Deep-merges `scenario` (nested dict shaped like the TOML sections) over the paper's."""
    s = copy.deepcopy(PAPER_SCENARIO)
    if scenario is None:
        return s
    for section, values in scenario.items():
        if section == "obstacles":
            if values:
                raise NotImplementedError("baseline: only the paper's obstacle form is supported")
            continue
        if section not in s:
            if section == "control":
                continue  # controller settings do not affect the plan
            raise KeyError(f"unknown scenario section {section!r}")
        if not isinstance(values, dict):
            raise TypeError(f"section {section!r} must be a table")
        for key, v in values.items():
            s[section][key] = v
    # A task given without the obstacle keys means "no obstacle" (as in the TOML files).
    if scenario.get("task") is not None:
        for key in ("obstacle_position", "obstacle_top"):
            if key not in scenario["task"]:
                s["task"][key] = None
    if s["search"].get("algorithm", "bisection") != "bisection":
        raise NotImplementedError("baseline: only search.algorithm = 'bisection'")
    return s


# ---------------------------------------------------------------------------------------
# Smoothstep bases
# ---------------------------------------------------------------------------------------


def smoothstep_coefficients(k):
    """Coefficients a_0..a_{2k+1} (low degree first) of the order-(2k+1) smoothstep.

    s(τ) = τ^{k+1} Σ_{j=0}^{k} C(k+j, j) C(2k+1, k−j) (−τ)^j, formed in exact integers.
    """
    c = [0] * (2 * k + 2)
    for j in range(k + 1):
        c[k + 1 + j] = (-1) ** j * math.comb(k + j, j) * math.comb(2 * k + 1, k - j)
    return np.array(c, dtype=float)


def poly_jet(coeffs, u, order):
    """Taylor coefficients 0..order−1 of the polynomial at the points u: shape (order, len(u)).

    Coefficient k is p⁽ᵏ⁾(u)/k! = Σ_j a_j C(j, k) u^{j−k}, each by Horner's rule.
    """
    u = np.asarray(u, dtype=float)
    deg = len(coeffs) - 1
    out = np.zeros((order, u.size))
    for k in range(min(order, deg + 1)):
        acc = np.zeros(u.size)
        for j in range(deg, k - 1, -1):
            acc = acc * u + coeffs[j] * math.comb(j, k)
        out[k] = acc
    return out


def poly_value(coeffs, u):
    acc = 0.0
    for a in coeffs[::-1]:
        acc = acc * u + a
    return acc


def smoothstep_inverse(coeffs, level):
    """τ in [0, 1] with s(τ) = level, by bisection to machine precision (s is monotone)."""
    if level <= 0.0:
        return 0.0
    if level >= 1.0:
        return 1.0
    lo, hi = 0.0, 1.0
    for _ in range(200):
        mid = 0.5 * (lo + hi)
        if mid <= lo or mid >= hi:
            break
        if poly_value(coeffs, mid) > level:
            hi = mid
        else:
            lo = mid
    # Return the end with the smaller residual.
    return lo if abs(poly_value(coeffs, lo) - level) <= abs(poly_value(coeffs, hi) - level) else hi


def rescale(jet, w):
    """Taylor coefficients of f(u) with u = (τ − a)/w, as functions of τ: f_k / w^k."""
    return jet / (w ** np.arange(jet.shape[0]))[:, None]


# ---------------------------------------------------------------------------------------
# Jet (truncated Taylor) arithmetic, vectorized over points: arrays of shape (K, n)
# ---------------------------------------------------------------------------------------


def jmul(a, b):
    """Cauchy product, truncated to the shorter length."""
    K = min(a.shape[0], b.shape[0])
    out = np.empty((K,) + a.shape[1:])
    for k in range(K):
        acc = a[0] * b[k]
        for i in range(1, k + 1):
            acc = acc + a[i] * b[k - i]
        out[k] = acc
    return out


def jdiv(f, g):
    """Quotient q = f/g: q_k = (f_k − Σ_{i≥1} g_i q_{k−i}) / g_0."""
    K = min(f.shape[0], g.shape[0])
    q = np.empty((K,) + f.shape[1:])
    inv = 1.0 / g[0]
    for k in range(K):
        acc = f[k].copy()
        for i in range(1, k + 1):
            acc -= g[i] * q[k - i]
        q[k] = acc * inv
    return q


def jder(f):
    """Derivative: (f′)_k = (k + 1) f_{k+1} (one order shorter)."""
    return f[1:] * np.arange(1, f.shape[0])[:, None]


# ---------------------------------------------------------------------------------------
# Flat profile and maps
# ---------------------------------------------------------------------------------------


class Profile:
    """Flat outputs X(τ), Y(τ) of a scenario (T-independent)."""

    def __init__(self, s):
        t = s["task"]
        self.xi = float(t["start"])
        self.dist = float(t["target"]) - self.xi
        self.li = float(t["depth"])
        self.x_coeffs = smoothstep_coefficients((X2_ORDER - 1) // 2)
        hk = (int(s["planner"].get("hoist_order", 7)) - 1) // 2
        self.y_coeffs = smoothstep_coefficients(hk)
        xb, lb = t.get("obstacle_position"), t.get("obstacle_top")
        if xb is None or lb is None:
            self.has_obstacle = False
            self.tau_s = None
            self.lb = self.li
        else:
            self.has_obstacle = True
            self.lb = float(lb)
            self.tau_s = smoothstep_inverse(self.x_coeffs, (float(xb) - self.xi) / self.dist)

    def x_jet(self, tau, order=7):
        """Taylor coefficients of X in τ at the points tau (τ in [0, 1])."""
        j = self.dist * poly_jet(self.x_coeffs, tau, order)
        j[0] += self.xi
        return j

    def y_jet(self, tau, right, order=7):
        """Taylor coefficients of Y in τ; `right` (bool array) picks the piece at τs."""
        tau = np.atleast_1d(np.asarray(tau, dtype=float))
        right = np.broadcast_to(np.asarray(right, dtype=bool), tau.shape)
        out = np.zeros((order, tau.size))
        if not self.has_obstacle:
            out[0] = self.li
            return out
        ts = self.tau_s
        first = np.where(right, tau < ts, tau <= ts)
        second = ~first
        if first.any():
            u = tau[first] / ts
            j = (self.lb - self.li) * rescale(poly_jet(self.y_coeffs, u, order), ts)
            j[0] += self.li
            out[:, first] = j
        if second.any():
            w = 1.0 - ts
            u = (tau[second] - ts) / w
            j = (self.li - self.lb) * rescale(poly_jet(self.y_coeffs, u, order), w)
            j[0] += self.lb
            out[:, second] = j
        return out


def tau_quantities(X, Y, G, c, l2, variant=None):
    """The six constrained quantities in τ units, plus Y″ − G, from X, Y jets (7 coeffs).

    Returns (q, den0) with q of shape (6, n) in reporting order:
    |x′|, |x″|, |θ1|, |θ1′|, |θ2|, |θ2′|  (ẋ = x′/T, ẍ = x″/T², θ̇ = θ′/T).
    `variant` is only used by paper_discrepancy(): "payload_velocity" replaces |x′| by
    |X′|, "constant_rope" zeroes Y″, Y‴, … in the maps.
    """
    Xdd = jder(jder(X))  # X″, coefficients 0..4
    if variant == "constant_rope":
        Ydd = np.zeros_like(Xdd)
        Y = Y.copy()
        Y[2:] = 0.0
    else:
        Ydd = jder(jder(Y))
    den = Ydd.copy()
    den[0] -= G  # Y″ − G
    th2 = jdiv(Xdd, den)  # θ2, orders 0..4
    th2dd = jder(jder(th2))  # θ2″, orders 0..2
    th1 = th2[:3] - c * jdiv(th2dd, den[:3])  # θ1, orders 0..2
    l1 = Y[:3].copy()
    l1[0] -= l2
    x = X[:3] - jmul(l1, th1) - l2 * th2[:3]  # trolley x, orders 0..2
    vel = X[1] if variant == "payload_velocity" else x[1]
    q = np.abs(np.stack([vel, 2.0 * x[2], th1[0], th1[1], th2[0], th2[1]]))
    return q, den[0]


# ---------------------------------------------------------------------------------------
# Feasibility check and search
# ---------------------------------------------------------------------------------------


class Planner:
    def __init__(self, scenario=None, variant=None, hook_ratio=None):
        s = scenario_with_defaults(scenario)
        self.s = s
        cr, lim = s["crane"], s["limits"]
        self.l2 = float(cr["sling_length"])
        self.g = float(cr["gravity"])
        m1, m2 = float(cr["hook_mass"]), float(cr["payload_mass"])
        self.c = m1 * self.l2 / (m1 + m2) if hook_ratio is None else hook_ratio
        r = math.pi / 180.0
        self.limits = np.array(
            [
                lim["trolley_velocity"],
                lim["trolley_acceleration"],
                lim["hook_swing_deg"] * r,
                lim["hook_swing_rate_deg"] * r,
                lim["payload_swing_deg"] * r,
                lim["payload_swing_rate_deg"] * r,
            ],
            dtype=float,
        )
        # T-power of each quantity: usage = q / T^p / limit.
        self.tpow = np.array([1, 2, 0, 1, 0, 1])
        self.variant = variant
        self.profile = Profile(s)
        n = int(s["search"]["grid_points"])
        n = max(n, 3)
        tau = np.arange(n) / (n - 1)
        right = np.ones(n, dtype=bool)
        if self.profile.has_obstacle and 0.0 < self.profile.tau_s < 1.0:
            ts = self.profile.tau_s
            # Both sides of the breakpoint, left piece first, inserted in τ order.
            pos = int(np.searchsorted(tau, ts, side="left"))
            tau = np.concatenate([tau[:pos], [ts, ts], tau[pos:]])
            right = np.concatenate([right[:pos], [False, True], right[pos:]])
        self.tau = tau
        self.right = right
        # The basis arrays depend on τ only: once per plan call.
        self.X = self.profile.x_jet(tau)
        self.Y = self.profile.y_jet(tau, right)

    def exact(self, tau, right, G):
        X = self.profile.x_jet(np.array([tau]))
        Y = self.profile.y_jet(np.array([tau]), np.array([right]))
        q, _ = tau_quantities(X, Y, G, self.c, self.l2, self.variant)
        return q[:, 0]

    def check(self, T):
        """Usage dict and feasibility at transport time T."""
        G = self.g * T * T
        q, den0 = tau_quantities(self.X, self.Y, G, self.c, self.l2, self.variant)
        singular = not bool(np.all(den0 < 0.0)) or not np.all(np.isfinite(q))
        peaks = np.empty(6)
        n = q.shape[1]
        idx = np.argmax(q, axis=1)
        for k in range(6):
            i = int(idx[k])
            fb = q[k, i]
            peaks[k] = fb
            if singular or i == 0 or i >= n - 1:
                continue
            fa, fc = q[k, i - 1], q[k, i + 1]
            d2 = fa - 2.0 * fb + fc
            if not d2 < 0.0:
                continue
            off = min(max(0.5 * (fa - fc) / d2, -1.0), 1.0)
            if off < 0.0:
                t = self.tau[i] + off * (self.tau[i] - self.tau[i - 1])
            else:
                t = self.tau[i] + off * (self.tau[i + 1] - self.tau[i])
            v = self.exact(t, bool(self.right[i]), G)[k]
            if v > peaks[k]:
                peaks[k] = v
        usage = peaks / T ** self.tpow / self.limits
        feasible = (not singular) and bool(np.all(usage <= 1.0))
        return feasible, usage

    def search(self):
        sr = self.s["search"]
        lower, upper, tol = float(sr["lower"]), float(sr["upper"]), float(sr["tolerance"])
        ok, usage = self.check(upper)
        checks = 1
        if not ok:
            raise RuntimeError(
                f"upper bound T2 = {upper} s is infeasible: "
                + ", ".join(f"{n}={u:.4f}" for n, u in zip(NAMES, usage))
            )
        lo, hi, best = lower, upper, usage
        while hi - lo > tol:
            t = 0.5 * (lo + hi)
            ok, usage = self.check(t)
            checks += 1
            if ok:
                hi, best = t, usage
            else:
                lo = t
        return hi, lo, best, checks


def plan(scenario_dict=None, *, variant=None, hook_ratio=None):
    """Plans the paper's polynomial motion for a scenario dict (paper defaults).

    Returns a dict with transport_time, obstacle_time (τs·T*, None without obstacle),
    active_constraint, usage (name → peak/limit), feasibility_checks, infeasible_below.
    `variant` / `hook_ratio` are for paper_discrepancy() only.
    """
    p = Planner(scenario_dict, variant=variant, hook_ratio=hook_ratio)
    t, lo, usage, checks = p.search()
    # Active: largest usage, first in reporting order on ties.
    a = 0
    for k in range(1, 6):
        if usage[k] > usage[a]:
            a = k
    return {
        "transport_time": t,
        "obstacle_time": None if p.profile.tau_s is None else p.profile.tau_s * t,
        "active_constraint": NAMES[a],
        "usage": {n: float(u) for n, u in zip(NAMES, usage)},
        "feasibility_checks": checks,
        "infeasible_below": lo,
    }


# ---------------------------------------------------------------------------------------
# The paper's T* = 9.4147 s: what might it have computed?
# ---------------------------------------------------------------------------------------

PAPER_T = 9.4147
PAPER_TS = 4.4045


def paper_discrepancy(scenario_dict=None):
    """T* under a few hypotheses of what the paper computed (same bisection, same grid).

    (exact)  the exact maps, as plan();
    (a)      |ẋ2| (payload velocity, X′/T) limited instead of the trolley's |ẋ|;
    (b)      the hook term dropped in θ1 (c = 0, i.e. θ1 = θ2);
    (c)      constant rope in the maps: Y″ = Y‴ = … = 0 (Y and Y′ kept in x = X − (Y − l2)θ1 − l2θ2).
    Returns a list of dicts: hypothesis, transport_time, obstacle_time, active_constraint,
    difference to the paper's T*.
    """
    cases = [
        ("exact maps", {}),
        ("(a) payload velocity |x2dot| instead of trolley |xdot|", {"variant": "payload_velocity"}),
        ("(b) no hook term (c = 0)", {"hook_ratio": 0.0}),
        ("(c) constant rope (Y''=Y'''=...=0)", {"variant": "constant_rope"}),
    ]
    out = []
    for name, kw in cases:
        r = plan(scenario_dict, **kw)
        out.append(
            {
                "hypothesis": name,
                "transport_time": r["transport_time"],
                "obstacle_time": r["obstacle_time"],
                "active_constraint": r["active_constraint"],
                "usage": r["usage"],
                "minus_paper": r["transport_time"] - PAPER_T,
            }
        )
    return out


def _format_plan(r):
    ts = r["obstacle_time"]
    tss = "none" if ts is None else f"{ts:.6f} s"
    lines = [
        f"T* = {r['transport_time']:.6f} s, ts = {tss}, active = {r['active_constraint']}, "
        f"checks = {r['feasibility_checks']}",
        "usage: " + ", ".join(f"{n}={u:.6f}" for n, u in r["usage"].items()),
    ]
    return "\n".join(lines)


def main(argv=None):
    import argparse
    import json

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--scenario", help="TOML or JSON scenario file (paper defaults otherwise)")
    ap.add_argument("--json", action="store_true", help="print machine-readable JSON")
    ap.add_argument("--no-discrepancy", action="store_true", help="skip paper_discrepancy()")
    a = ap.parse_args(argv)
    scen = None
    if a.scenario:
        if a.scenario.endswith(".json"):
            with open(a.scenario) as f:
                scen = json.load(f)
        else:
            import tomllib

            with open(a.scenario, "rb") as f:
                scen = tomllib.load(f)
    r = plan(scen)
    disc = None if a.no_discrepancy else paper_discrepancy(scen)
    if a.json:
        print(json.dumps({"plan": r, "paper_discrepancy": disc}, indent=2))
        return 0
    print("NumPy baseline (exact maps, bisection):")
    print(_format_plan(r))
    if disc is not None:
        print(f"\nPaper reports T* = {PAPER_T} s, ts = {PAPER_TS} s (ts/T = {PAPER_TS / PAPER_T:.6f}).")
        print(f"{'hypothesis':58s} {'T* [s]':>10s} {'ts [s]':>10s} {'T*-paper':>10s}  active")
        for d in disc:
            ts = d["obstacle_time"]
            print(
                f"{d['hypothesis']:58s} {d['transport_time']:10.6f} "
                f"{(ts if ts is not None else float('nan')):10.6f} {d['minus_paper']:+10.6f}  "
                f"{d['active_constraint']}"
            )
    return 0


if __name__ == "__main__":
    sys.exit(main())
