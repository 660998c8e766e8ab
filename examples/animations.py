"""Writes GIF animations of two crane moves: the paper's and the two-box scenario.

Usage:  python examples/animations.py [OUTDIR] [--fps 12] [--speed 1.5] [--dpi 72]

paper_move.gif: the paper's Section IV scenario, planned by Algorithm 1 and tracked by
the paper's PD controller on the nonlinear model. two_obstacles.gif: the scenario of
examples/two_obstacles.py (two boxes, payload half height 0.1 m, clearance 0.05 m),
optimal planner, flatness_pd. Both show the trolley, the hoist rope, the hook, the
sling, the payload, the obstacles, the planned path (red dashed) and the path taken
(black), and include the settling time after T*. OUTDIR defaults to docs/figures/ of the
repository. Runs headless (matplotlib's Agg backend).
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

os.environ.setdefault("MPLBACKEND", "Agg")

import dpcrane  # noqa: E402
import dpcrane.plot  # noqa: E402

HERE = Path(__file__).resolve().parent
REPO = HERE.parent
sys.path.insert(0, str(HERE))
from two_obstacles import scenario as two_box_scenario  # noqa: E402


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("outdir", nargs="?", default=str(REPO / "docs" / "figures"),
                    help="directory for the GIFs (default: docs/figures/)")
    ap.add_argument("--fps", type=float, default=12.0, help="frames per second of video")
    ap.add_argument("--speed", type=float, default=1.5,
                    help="seconds of simulated time per second of video")
    ap.add_argument("--dpi", type=int, default=72)
    ap.add_argument("--settle", type=float, default=3.0,
                    help="simulated time after T*, s (the swing that is left)")
    a = ap.parse_args(argv)

    paper = dpcrane.Scenario.paper()
    moves = [
        ("paper_move.gif", paper, "polynomial", "pd"),
        ("two_obstacles.gif", two_box_scenario(), "optimal", "flatness_pd"),
    ]
    for name, s, method, controller in moves:
        plan = dpcrane.plan(s, method=method)
        sim = dpcrane.simulate(s, plan, controller=controller, settle=a.settle)
        out = os.path.join(a.outdir, name)
        dpcrane.plot.animate(sim, out, fps=a.fps, speed=a.speed, dpi=a.dpi)
        print(f"{out}: {method} plan, T* = {plan.transport_time:.3f} s, {controller}, "
              f"{os.path.getsize(out) / 1e6:.2f} MB")
    return 0


if __name__ == "__main__":
    sys.exit(main())
