"""Writes the paper's Figures 2-5 for its Section IV scenario as PNG files.

Usage:  python examples/paper_figures.py [OUTDIR] [--controller pd|flatness_pd|prescribed]

Plans the paper's scenario (Algorithm 1), simulates the nonlinear crane under the
paper's PD controller and saves figure2.png ... figure5.png into OUTDIR (default:
docs/figures/ of the repository). Runs headless (matplotlib's Agg backend).
"""

from __future__ import annotations

import argparse
import os
import sys
from pathlib import Path

os.environ.setdefault("MPLBACKEND", "Agg")

import dpcrane  # noqa: E402
import dpcrane.plot  # noqa: E402

REPO = Path(__file__).resolve().parents[1]


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("outdir", nargs="?", default=str(REPO / "docs" / "figures"),
                    help="directory for the PNGs (default: docs/figures/)")
    ap.add_argument("--controller", default="pd", choices=list(dpcrane.CONTROLLERS))
    ap.add_argument("--dpi", type=int, default=120)
    a = ap.parse_args(argv)

    scenario = dpcrane.Scenario.paper()
    plan = dpcrane.plan(scenario)
    sim = dpcrane.simulate(scenario, plan, controller=a.controller)
    dpcrane.plot.figures(sim, plan, scenario, outdir=a.outdir, dpi=a.dpi)
    m = sim.metrics
    print(f"T* = {plan.transport_time:.4f} s, ts = {plan.obstacle_time:.4f} s, "
          f"active constraint: {plan.active_constraint}")
    print(f"{a.controller}: max |θ2| = {m['max_payload_swing_deg']:.3f} deg, "
          f"residual |θ2| = {m['residual_payload_swing_deg']:.3f} deg, "
          f"min obstacle clearance = {m['min_obstacle_clearance']:.4f} m")
    for n in (2, 3, 4, 5):
        print(os.path.join(a.outdir, f"figure{n}.png"))
    return 0


if __name__ == "__main__":
    sys.exit(main())
