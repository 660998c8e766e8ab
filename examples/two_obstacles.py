"""Plans and simulates a transport over two box obstacles and draws the payload path.

Usage:  python examples/two_obstacles.py [OUT.png] [--method polynomial|optimal]

The scenario is the paper's crane with a 2 m move over two boxes of different heights,
a payload box of half height 0.1 m and a 0.05 m safety margin (the same scenario as
tests/obstacles.rs). The plan is tracked with the flatness_pd controller on the
nonlinear model; the picture overlays planned and simulated payload paths.
"""

from __future__ import annotations

import argparse
import os
from pathlib import Path

os.environ.setdefault("MPLBACKEND", "Agg")

import dpcrane  # noqa: E402
import dpcrane.plot  # noqa: E402

REPO = Path(__file__).resolve().parents[1]


def scenario() -> "dpcrane.Scenario":
    d = dpcrane.Scenario.paper().to_dict()
    d["task"].update(target=2.0, payload_half_height=0.1, clearance=0.05)
    d["task"].pop("obstacle_position", None)
    d["task"].pop("obstacle_top", None)
    d["planner"]["hoist_order"] = 15
    d["obstacles"] = [
        {"left": 0.4, "right": 0.6, "top": 1.5},
        {"left": 1.3, "right": 1.6, "top": 1.3},
    ]
    return dpcrane.Scenario.from_dict(d)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("out", nargs="?", default=str(REPO / "docs" / "figures" / "two_obstacles.png"))
    ap.add_argument("--methods", default="polynomial,optimal")
    a = ap.parse_args(argv)
    s = scenario()
    ax = None
    for method in a.methods.split(","):
        plan = dpcrane.plan(s, method=method)
        sim = dpcrane.simulate(s, plan, controller="flatness_pd")
        ax = dpcrane.plot.payload_path(sim, plan, s, ax=ax, label=f"{method} (T* = {plan.transport_time:.2f} s)")
        m = sim.metrics
        print(f"{method}: T* = {plan.transport_time:.4f} s, clearance per obstacle "
              f"{[round(c, 4) for c in m['obstacle_clearance']]} m")
    handles, labels = ax.get_legend_handles_labels()
    unique = dict(zip(labels, handles))  # one entry per label (obstacles drawn twice)
    ax.legend(unique.values(), unique.keys(), loc="lower center", fontsize="small")
    ax.set_title("Payload path over two obstacles (flatness_pd on the nonlinear model)")
    Path(a.out).parent.mkdir(parents=True, exist_ok=True)
    ax.figure.savefig(a.out, dpi=120, bbox_inches="tight")
    print(f"wrote {a.out}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
