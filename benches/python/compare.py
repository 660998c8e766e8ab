"""Times the NumPy baseline planner against the Rust planner (Python package `dpcrane`).

Usage:  python compare.py [--repeat N] [--rust-repeat M] [--json]

Both plan the paper's scenario with the paper's settings (bisection, δ = 1e-4, 4001 grid
points). Each planner is timed call by call with time.perf_counter (one untimed warm-up
call first) and the median seconds per plan are reported, with T* of each and the ratio
baseline / dpcrane. If `dpcrane` is not importable only the baseline is timed.
"""

from __future__ import annotations

import argparse
import json
import os
import platform
import statistics
import sys
import time

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

import numpy as np  # noqa: E402

import baseline  # noqa: E402


def time_calls(fn, repeat):
    """Median, min and all per-call times (s) of `repeat` calls after one warm-up call."""
    result = fn()
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        result = fn()
        times.append(time.perf_counter() - t0)
    return {
        "median_s": statistics.median(times),
        "min_s": min(times),
        "runs": repeat,
    }, result


def load_dpcrane():
    """(module, None) or (None, reason)."""
    try:
        import dpcrane  # noqa: F401
    except Exception as e:  # ImportError, or a broken build
        return None, f"{type(e).__name__}: {e}"
    if not (hasattr(dpcrane, "plan") and hasattr(dpcrane, "Scenario")):
        return None, "dpcrane has no plan()/Scenario (API not there yet)"
    return dpcrane, None


def main(argv=None):
    ap = argparse.ArgumentParser(description="NumPy baseline vs Rust dpcrane planner timing")
    ap.add_argument("--repeat", type=int, default=7, help="timed baseline runs (>= 7, default 7)")
    ap.add_argument(
        "--rust-repeat", type=int, default=200, help="timed dpcrane runs (>= 200, default 200)"
    )
    ap.add_argument("--json", action="store_true", help="print machine-readable JSON")
    a = ap.parse_args(argv)
    nb = max(7, a.repeat)
    nr = max(200, a.rust_repeat)

    out = {
        "python": platform.python_version(),
        "numpy": np.__version__,
        "machine": platform.machine(),
        "scenario": "paper",
    }
    tb, rb = time_calls(lambda: baseline.plan(), nb)
    out["baseline"] = dict(
        tb,
        transport_time=rb["transport_time"],
        obstacle_time=rb["obstacle_time"],
        active_constraint=rb["active_constraint"],
        feasibility_checks=rb["feasibility_checks"],
        usage=rb["usage"],
    )

    dp, why = load_dpcrane()
    if dp is not None:
        try:
            scen = dp.Scenario.paper()
            tr, rr = time_calls(lambda: dp.plan(scen), nr)
            out["dpcrane"] = dict(tr, transport_time=float(rr.transport_time))
            for attr in ("obstacle_time", "active_constraint", "feasibility_checks"):
                if hasattr(rr, attr):
                    v = getattr(rr, attr)
                    out["dpcrane"][attr] = v if isinstance(v, (int, float, str, type(None))) else str(v)
            out["ratio_baseline_over_dpcrane"] = tb["median_s"] / tr["median_s"]
            out["transport_time_difference"] = rb["transport_time"] - float(rr.transport_time)
        except Exception as e:
            dp, why = None, f"dpcrane.plan failed: {type(e).__name__}: {e}"
    if dp is None:
        out["dpcrane"] = None
        out["dpcrane_unavailable"] = why

    if a.json:
        print(json.dumps(out, indent=2))
        return 0

    print(f"Paper scenario, bisection, 4001 grid points (Python {out['python']}, NumPy {out['numpy']})")
    print(f"{'planner':22s} {'median s/plan':>14s} {'min s/plan':>12s} {'runs':>6s} {'T* [s]':>12s}")
    b = out["baseline"]
    print(f"{'numpy baseline':22s} {b['median_s']:14.6f} {b['min_s']:12.6f} {b['runs']:6d} {b['transport_time']:12.6f}")
    if out["dpcrane"] is not None:
        r = out["dpcrane"]
        print(f"{'dpcrane (Rust)':22s} {r['median_s']:14.6f} {r['min_s']:12.6f} {r['runs']:6d} {r['transport_time']:12.6f}")
        print(f"ratio baseline/dpcrane (medians): {out['ratio_baseline_over_dpcrane']:.1f}x")
        print(f"T* difference baseline - dpcrane: {out['transport_time_difference']:+.3e} s")
    else:
        print(f"dpcrane not available ({why}): only the baseline was timed.")
    return 0


if __name__ == "__main__":
    sys.exit(main())
