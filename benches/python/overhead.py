"""Times ``dpcrane.plan`` called from Python against the Rust planner called from Rust.

Usage:  python benches/python/overhead.py [--repeat N] [--rounds R] [--rust-bin PATH] [--build] [--json]

Python side: the paper's scenario, ``dpcrane.plan(scenario)`` timed call by call with
``time.perf_counter`` (after warm-up calls); median, mean and min seconds per plan.

Rust side: the example ``crates/dpcrane-py/examples/plan_timing.rs`` (default binary
``target/release/examples/plan_timing``; ``--build`` builds it first with
``cargo build --release -p dpcrane-py --example plan_timing``), which times
``dpcrane_core::plan`` on the same scenario the same way (same warm-up, same number of
calls, per-call ``Instant`` timings).

The two are run interleaved for ``--rounds`` rounds (the machine may be busy) and the
best round of each (smallest median) is compared: overhead = Python median / Rust
median − 1 (the target is within 10 %); means and minima are reported too. Without the
Rust binary only the Python numbers are reported. Build the extension and the example
from the same source tree, or the comparison measures two different planners.
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import time
from pathlib import Path
from typing import Any, Dict, Optional

import dpcrane

REPO = Path(__file__).resolve().parents[2]
DEFAULT_BIN = REPO / "target" / "release" / "examples" / "plan_timing"


def time_python(scenario, repeat: int) -> dict:
    for _ in range(5):
        dpcrane.plan(scenario)
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        dpcrane.plan(scenario)
        times.append(time.perf_counter() - t0)
    return {
        "median_s": statistics.median(times),
        "mean_s": statistics.fmean(times),
        "min_s": min(times),
        "runs": repeat,
    }


def time_rust(binary: Path, repeat: int) -> Optional[dict]:
    out = subprocess.run([str(binary), str(repeat)], capture_output=True, text=True,
                         timeout=600)
    for line in reversed(out.stdout.splitlines()):
        if line.startswith("{"):
            return json.loads(line)
    return None


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description="dpcrane.plan from Python vs the Rust planner")
    ap.add_argument("--repeat", type=int, default=400, help="Python calls per round")
    ap.add_argument("--rounds", type=int, default=3)
    ap.add_argument("--rust-bin", type=Path, default=DEFAULT_BIN)
    ap.add_argument("--build", action="store_true", help="build the Rust example first")
    ap.add_argument("--json", action="store_true")
    a = ap.parse_args(argv)

    if a.build:
        subprocess.run(["cargo", "build", "--release", "-q", "-p", "dpcrane-py",
                        "--example", "plan_timing"], cwd=REPO, check=True)
    scenario = dpcrane.Scenario.paper()
    have_rust = a.rust_bin.is_file()
    py_rounds, rust_rounds = [], []
    for _ in range(max(1, a.rounds)):
        if have_rust:
            r = time_rust(a.rust_bin, a.repeat)
            if r is not None:
                rust_rounds.append(r)
        py_rounds.append(time_python(scenario, a.repeat))

    best = min(py_rounds, key=lambda r: r["median_s"])
    out: Dict[str, Any] = {
        "python": dict(best, transport_time=dpcrane.plan(scenario).transport_time),
        "python_rounds_median_s": [r["median_s"] for r in py_rounds],
        "rust": min(rust_rounds, key=lambda r: r["median_s"]) if rust_rounds else None,
        "rust_rounds_median_s": [r["median_s"] for r in rust_rounds],
    }
    if rust_rounds:
        rust = out["rust"]
        for k in ("median", "mean", "min"):
            out[f"overhead_{k}"] = best[f"{k}_s"] / rust[f"{k}_s"] - 1.0
    if a.json:
        print(json.dumps(out, indent=2))
        return 0

    def fmt(r: Dict[str, Any]) -> str:
        return (f"median {r['median_s'] * 1e3:.3f} ms, mean {r['mean_s'] * 1e3:.3f} ms, "
                f"min {r['min_s'] * 1e3:.3f} ms ({r['runs']} calls, best of {a.rounds} rounds)")

    print(f"dpcrane.plan from Python:     {fmt(out['python'])}")
    if rust_rounds:
        print(f"dpcrane_core::plan from Rust: {fmt(out['rust'])}")
        print(f"overhead: {out['overhead_median'] * 100:+.1f} % (medians), "
              f"{out['overhead_min'] * 100:+.1f} % (minima), "
              f"{out['overhead_mean'] * 100:+.1f} % (means); target: within 10 %")
    else:
        print(f"Rust timing binary {a.rust_bin} not found: run with --build to compare")
    return 0


if __name__ == "__main__":
    sys.exit(main())
