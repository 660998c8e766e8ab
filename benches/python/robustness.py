"""The Robustness table of issue 29: how much swing each plan leaves on a crane whose sling
length and payload mass are not the entered ones.

Every plan is made for the paper scenario's nominal crane (sling 0.4 m, payload 1 kg) and
simulated on the 5 x 5 grid of true plants sling {0.30, 0.35, 0.40, 0.45, 0.50} m x
payload {0.5, 1, 2, 3.5, 5} kg (``[plant]`` overrides, the planning crane unchanged) under
the controllers ``prescribed``, ``flatness_pd`` and ``lqr``; the residual is
``residual_payload_swing_amplitude_deg`` over the 10 s after the move, reported as worst /
median over the 25 cells. The sequential ZVD shaper (``shapers.py``) is a command, not a
plan: it runs under ``prescribed`` only (``dpcrane.simulate_command``).

The last two columns: on how many of the 25 cells every swing limit (hook and payload
angle and rate) holds under ``prescribed`` / ``flatness_pd``, and the least clearance
over the wall of the payload for the 0.5 m sling (``prescribed``, the worst of the five
masses; negative: the payload hits the wall, since the rope is commanded for the entered
sling).

Run from the repository root::

    python benches/python/robustness.py --markdown                # the table
    python benches/python/robustness.py --plot docs/figures/robustness.png
"""
from __future__ import annotations

import argparse
import statistics
import sys
from dataclasses import dataclass, field
from pathlib import Path
from typing import Callable, Dict, List, Optional, Sequence, Tuple

sys.path.insert(0, str(Path(__file__).resolve().parent))

import dpcrane  # noqa: E402
import shapers  # noqa: E402

SLINGS = (0.30, 0.35, 0.40, 0.45, 0.50)
MASSES = (0.5, 1.0, 2.0, 3.5, 5.0)
CONTROLLERS = ("prescribed", "flatness_pd", "lqr")
SETTLE = 10.0
RESIDUAL = "residual_payload_swing_amplitude_deg"
#: The ranges of the robust row.
ROBUST = {"planner.robust.sling_length": [0.3, 0.5], "planner.robust.payload_mass": [0.5, 5.0]}
#: The sling whose clearance is reported (the longest: the payload hangs lowest).
LONG_SLING = 0.50
HEADER = ("| plan | T | prescribed | flatness_pd | lqr | cells keeping the swing limits (prescribed / flatness_pd) "
          "| min clearance, sling 0.5 m |")


@dataclass
class Method:
    """One row: its label and how to run it on a true plant under a controller (None for
    a controller it cannot run under)."""

    label: str
    duration: float
    run: Callable[[dpcrane.Scenario, str], Optional[Dict]]


@dataclass
class Row:
    label: str
    duration: float
    #: controller -> residuals over the grid (cell order: sling-major), or None.
    residuals: Dict[str, Optional[List[float]]] = field(default_factory=dict)
    #: controller -> cells whose swing limits all hold.
    swing_kept: Dict[str, Optional[int]] = field(default_factory=dict)
    clearance: Optional[float] = None


def paper() -> dpcrane.Scenario:
    return dpcrane.Scenario.paper()


def plant(base: dpcrane.Scenario, sling: float, mass: float) -> dpcrane.Scenario:
    """The base scenario on a true plant of that sling and payload mass."""
    return base.replace(**{"plant.sling_length": sling, "plant.payload_mass": mass})


def _plan_method(label: str, s: dpcrane.Scenario, duration: Optional[float] = None,
                 robust: bool = False) -> Method:
    p = dpcrane.plan(s, duration=duration) if duration is not None else dpcrane.plan(s)

    def run(true: dpcrane.Scenario, controller: str) -> Dict:
        sim = dpcrane.simulate(true, p, controller=controller, settle=SETTLE, record_every=0)
        return {"metrics": sim.metrics, "broken_limits": sim.broken_limits}

    if robust and getattr(p, "robust", None) is None:
        # A build whose planner does not yet honour [planner.robust] plans nominally.
        label += " — nominal plan (no robust report)"
    return Method(label, p.transport_time, run)


def _shaper_method(label: str, s: dpcrane.Scenario) -> Method:
    move = shapers.sequential_move(s, "zvd")

    def run(true: dpcrane.Scenario, controller: str) -> Optional[Dict]:
        if controller != "prescribed":
            return None
        return shapers.run(true, move, SETTLE)

    return Method(label, move.duration, run)


def methods(base: Optional[dpcrane.Scenario] = None) -> List[Method]:
    """The table's rows, in order."""
    s = base if base is not None else paper()
    opt = s.replace(**{"planner.method": "optimal"})
    return [
        _plan_method("polynomial (paper)", s.replace(**{"planner.method": "polynomial"})),
        _plan_method("optimal, co-optimized hoist (default)", opt),
        _plan_method("optimal, fixed hoist", opt.replace(**{"planner.optimal.hoist": "fixed"})),
        _plan_method("optimal, co-optimized, `--duration 7.5`", opt, duration=7.5),
        _shaper_method("sequential ZVD shaper (lift, travel, lower)", s),
        _plan_method("robust (sling 0.3–0.5 m, payload 0.5–5 kg)", opt.replace(**ROBUST), robust=True),
    ]


def _swing_ok(broken: Dict) -> bool:
    return not any("swing" in name for name in broken)


def evaluate(m: Method, base: Optional[dpcrane.Scenario] = None) -> Row:
    """One row of the table: every controller on every cell of the grid."""
    s = base if base is not None else paper()
    row = Row(m.label, m.duration)
    for c in CONTROLLERS:
        res: List[float] = []
        kept = 0
        for sling in SLINGS:
            for mass in MASSES:
                out = m.run(plant(s, sling, mass), c)
                if out is None:
                    break
                met = out["metrics"]
                res.append(met[RESIDUAL])
                kept += _swing_ok(out["broken_limits"])
                if c == "prescribed" and sling == LONG_SLING and met["min_obstacle_clearance"] is not None:
                    cl = met["min_obstacle_clearance"]
                    row.clearance = cl if row.clearance is None else min(row.clearance, cl)
            else:
                continue
            break
        row.residuals[c] = res if len(res) == len(SLINGS) * len(MASSES) else None
        row.swing_kept[c] = kept if row.residuals[c] is not None else None
    return row


def rows(base: Optional[dpcrane.Scenario] = None) -> List[Row]:
    return [evaluate(m, base) for m in methods(base)]


def cells(r: Row) -> List[str]:
    """The Markdown cells of a row, as the page prints them."""
    out = [r.label, f"{r.duration:.3f} s"]
    for c in CONTROLLERS:
        v = r.residuals[c]
        out.append("–" if v is None else f"{max(v):.3f} / {statistics.median(v):.3f}")
    kept = [r.swing_kept[c] for c in ("prescribed", "flatness_pd")]
    out.append(" / ".join("–" if k is None else str(k) for k in kept) + f" of {len(SLINGS) * len(MASSES)}")
    out.append("–" if r.clearance is None else f"{r.clearance:.3f} m")
    return out


def markdown(table: Sequence[Row]) -> str:
    lines = [HEADER, "|" + "---|" * (len(cells(table[0])))]
    lines += ["| " + " | ".join(cells(r)) + " |" for r in table]
    return "\n".join(lines)


def curves(ms: Sequence[Method], base: Optional[dpcrane.Scenario] = None, n: int = 21,
           controller: str = "prescribed") -> Tuple[List[float], List[float], Dict[str, Tuple[List[float], List[float]]]]:
    """Residual vs true sling (payload nominal) and vs true payload mass (sling nominal)."""
    s = base if base is not None else paper()
    crane = s.crane.to_dict()
    def axis(lo: float, hi: float, nominal: float) -> List[float]:
        return sorted({round(lo + (hi - lo) * i / (n - 1), 12) for i in range(n)} | {nominal})

    slings = axis(SLINGS[0], SLINGS[-1], crane["sling_length"])
    masses = axis(MASSES[0], MASSES[-1], crane["payload_mass"])
    out = {}
    for m in ms:
        a = [m.run(plant(s, x, crane["payload_mass"]), controller)["metrics"][RESIDUAL] for x in slings]
        b = [m.run(plant(s, crane["sling_length"], x), controller)["metrics"][RESIDUAL] for x in masses]
        out[m.label] = (a, b)
    return slings, masses, out


def plot(path: str, ms: Sequence[Method], base: Optional[dpcrane.Scenario] = None,
         controller: str = "prescribed") -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    slings, masses, data = curves(ms, base, controller=controller)
    fig, (ax1, ax2) = plt.subplots(1, 2, figsize=(11, 5.2), sharey=True)
    for i, (label, (a, b)) in enumerate(data.items()):
        # Dashed from the sixth on: the robust row lies on the default's until it differs.
        style = dict(marker=".", linestyle="--" if i >= 5 else "-", label=label)
        ax1.plot(slings, a, **style)
        ax2.plot(masses, b, **style)
    crane = (base if base is not None else paper()).crane.to_dict()
    ax1.set_xlabel(f"true sling length (m), payload {crane['payload_mass']:g} kg")
    ax2.set_xlabel(f"true payload mass (kg), sling {crane['sling_length']:g} m")
    ax1.set_ylabel("residual payload swing amplitude (deg)")
    for ax in (ax1, ax2):
        ax.set_yscale("log")
        ax.grid(True, which="both", alpha=0.3)
    fig.suptitle(f"{controller}, {SETTLE:g} s after the move; every plan made for sling "
                 f"{crane['sling_length']:g} m, payload {crane['payload_mass']:g} kg", fontsize=10)
    fig.legend(*ax1.get_legend_handles_labels(), loc="lower center", ncol=2, fontsize=8, frameon=False)
    fig.tight_layout(rect=(0, 0.17, 1, 1))
    fig.savefig(path, dpi=110)
    plt.close(fig)


def main(argv=None) -> None:
    ap = argparse.ArgumentParser(description="The Robustness table of issue 29.")
    ap.add_argument("--markdown", action="store_true", help="print the table as Markdown")
    ap.add_argument("--plot", metavar="PNG", help="plot residual vs true sling and vs true mass")
    args = ap.parse_args(argv)
    ms = methods()
    if args.markdown or not args.plot:
        print(markdown([evaluate(m) for m in ms]))
    if args.plot:
        plot(args.plot, ms)


if __name__ == "__main__":
    main()
