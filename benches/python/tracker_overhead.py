"""Times one ``dpcrane.Tracker`` call, ``tracker(t, state) -> (fx, fl)``, from Python.

Usage:  python benches/python/tracker_overhead.py [--calls N] [--repeat R] [--json]

The paper's plan; for each controller (``flatness_pd``, ``pd``), state type (tuple of
floats, list, 1-D float64 array) and time (during the plan, t in [0, T*), where the
reference is evaluated; after T*, the held rest state), ``R`` batches of ``N`` calls
are timed and the median per call is reported (the target is <= 2 us per call). The
times cycle through 1000 values so that nothing is cached. Both clocks are reported:
wall time (``time.perf_counter``) and the process's CPU time (``time.process_time``),
which leaves out the time the process waits for a core on a busy machine. For scale, an
empty Python function of the same signature is timed the same way (``python_noop``):
the cost of the call itself.
"""

from __future__ import annotations

import argparse
import json
import statistics
import time
from typing import Any, Callable, Dict, List, Sequence

import numpy as np

import dpcrane

STATE_KEYS = ("x_r", "xdot_r", "l1_r", "l1dot_r", "theta1_r", "theta1dot_r", "theta2_r",
              "theta2dot_r")


def per_call(fn: Callable, times: Sequence[float], states: Sequence, calls: int,
             repeat: int) -> Dict[str, float]:
    """Median and minimum seconds per call over `repeat` batches of `calls` calls."""
    m = len(times)
    wall: List[float] = []
    cpu: List[float] = []
    for _ in range(repeat):
        w0, c0 = time.perf_counter(), time.process_time()
        for i in range(calls):
            fn(times[i % m], states[i % m])
        w1, c1 = time.perf_counter(), time.process_time()
        wall.append((w1 - w0) / calls)
        cpu.append((c1 - c0) / calls)
    return {
        "median_wall_us": statistics.median(wall) * 1e6,
        "median_cpu_us": statistics.median(cpu) * 1e6,
        "min_wall_us": min(wall) * 1e6,
    }


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--calls", type=int, default=100_000, help="calls per batch")
    ap.add_argument("--repeat", type=int, default=7, help="batches per case")
    ap.add_argument("--json", action="store_true", help="print one JSON object")
    args = ap.parse_args(argv)

    plan = dpcrane.plan(dpcrane.Scenario.paper())
    tt = plan.transport_time
    rng = np.random.default_rng(7)
    during = np.sort(rng.uniform(0.0, tt, 1000))
    after = tt + np.sort(rng.uniform(0.0, 5.0, 1000))
    results: Dict[str, Dict[str, float]] = {}

    def noop(t, state):
        return None

    for when, ts in (("during_plan", during), ("after_plan", after)):
        ref = plan.reference(ts)
        # States near the reference (small offsets), as a simulator would pass them.
        base = np.stack([ref[k] for k in STATE_KEYS], axis=1)
        base = base + rng.normal(0.0, 1e-3, base.shape)
        t_list = [float(t) for t in ts]
        kinds: Dict[str, List[Any]] = {
            "tuple": [tuple(float(v) for v in row) for row in base],
            "list": [[float(v) for v in row] for row in base],
            "ndarray": [np.ascontiguousarray(row) for row in base],
        }
        results[f"python_noop/{when}"] = per_call(noop, t_list, kinds["tuple"], args.calls,
                                                  args.repeat)
        for controller in ("flatness_pd", "pd"):
            tracker = dpcrane.Tracker(plan, controller)
            for kind, states in kinds.items():
                per_call(tracker, t_list, states, 1000, 1)  # warm-up
                results[f"{controller}/{kind}/{when}"] = per_call(
                    tracker, t_list, states, args.calls, args.repeat)

    worst = max(v["median_cpu_us"] for k, v in results.items() if "noop" not in k)
    if args.json:
        print(json.dumps({"results": results, "worst_median_cpu_us": worst}))
        return 0
    print(f"dpcrane.Tracker call cost, paper plan (T* = {tt:.4f} s), {args.repeat} x "
          f"{args.calls} calls per case; median per call, us")
    print(f"{'case':<36} {'wall':>8} {'cpu':>8} {'min wall':>9}")
    for k, v in results.items():
        print(f"{k:<36} {v['median_wall_us']:8.3f} {v['median_cpu_us']:8.3f} "
              f"{v['min_wall_us']:9.3f}")
    print(f"worst median CPU time per call: {worst:.3f} us (target <= 2 us)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
