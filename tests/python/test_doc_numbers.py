"""Numbers in the text of the docs recomputed: every figure a page states as a result of
the code (a T*, a usage, a residual, a count, a ratio) is formatted here from a fresh
computation with the installed ``dpcrane`` exactly as the page prints it, so a default
change that moves one fails this file instead of leaving the page wrong. Wall-clock and
instruction-count figures are measurements: the pages name the bench or script that
produces them, and they are not checked here. Numbers that only a Rust test measures are
asserted there (``common::assert_doc_says``)."""
from __future__ import annotations

import functools
import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest

import dpcrane

REPO = Path(__file__).resolve().parents[2]
DOCS = REPO / "docs"


def _squash(text: str) -> str:
    return " ".join(text.split())


@functools.lru_cache(maxsize=None)
def _page(page: str) -> str:
    path = REPO / page if "/" in page else DOCS / page
    return _squash(path.read_text(encoding="utf-8"))


def _says(page: str, *texts: str) -> None:
    """Each text occurs on the page (whitespace squashed, so line breaks do not matter)."""
    for text in texts:
        assert _squash(text) in _page(page), f"{page} does not say: {text}"


@functools.lru_cache(maxsize=None)
def _paper_plan():
    return dpcrane.plan(dpcrane.Scenario.paper())


@functools.lru_cache(maxsize=None)
def _paper_sim(controller: str):
    return dpcrane.simulate(dpcrane.Scenario.paper(), _paper_plan(), controller=controller)


# --- docs/paper.md ----------------------------------------------------------------------


def test_paper_md_plan_table_and_usages():
    p = _paper_plan()
    t, ts, u = p.transport_time, p.obstacle_time, p.usage
    _says(
        "paper.md",
        f"| transport time T* | 9.4147 s | **{t:.4f} s** ({t:.6f}, bracket "
        f"[{p.infeasible_below:.6f}, {t:.6f}]) |",
        f"| obstacle time ts | 4.4045 s | **{ts:.4f} s** |",
        f"| ts / T* | {4.4045 / 9.4147:.6f} | {ts / t:.6f} (= s₁₅⁻¹(0.6/1.5), independent of T) |",
        f"| active constraint | – | trolley velocity (usage {u['trolley_velocity']:.5f}) |",
        f"| feasibility checks | – | {p.feasibility_checks} (bisection on [0, 20] to δ = 1e-4) |",
        "the usage of every limit at T*: "
        + ", ".join(f"{k.replace('_', ' ')} {v:.4f}" for k, v in u.items())
        + ".",
        f"Evidence that {t:.4f} s is right",
        f"The paper's ts/T* = {4.4045 / 9.4147:.6f} is not the exact crossing ratio {ts / t:.6f}",
    )
    assert p.active_constraint == "trolley_velocity"


def test_paper_md_baseline_hypotheses():
    spec = importlib.util.spec_from_file_location("baseline", REPO / "benches/python/baseline.py")
    baseline = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(baseline)
    p = _paper_plan()
    cases = baseline.paper_discrepancy()
    exact, payload, no_hook, constant_rope = cases
    # "the same T* to the last bit and the same usages to 4e-13"
    assert exact["transport_time"] == p.transport_time
    worst = max(abs(exact["usage"][k] - v) for k, v in p.usage.items())
    assert f"{worst:.0e}" == "4e-13", worst
    d = payload["transport_time"] - baseline.PAPER_T
    _says(
        "paper.md",
        "the same T* to the last bit and the same usages to 4e-13",
        f"gives T* = {payload['transport_time']:.4f} s ({d:.4f} s from the paper's, the closest of all)",
        f"dropping the hook term of (21) gives {no_hook['transport_time']:.4f} s",
        f"ignoring the rope motion in the maps gives {constant_rope['transport_time']:.4f} s",
    )
    assert min(cases[1:], key=lambda c: abs(c["minus_paper"])) is payload


def _floor(v: float, digits: int) -> str:
    """``v`` cut (not rounded) to ``digits`` decimals: a page that says 0.49999 for a peak
    just under 0.5 does not call it 0.50000."""
    return f"{math.floor(v * 10**digits) / 10**digits:.{digits}f}"


def _mm(v: float, digits: int) -> str:
    return f"{v * 1e3:.{digits}f} mm"


def test_paper_md_closed_loop_table():
    pd, ff, pr = (_paper_sim(c).metrics for c in ("pd", "flatness_pd", "prescribed"))

    def pair(m, a, b, d):
        return f"{m[a]:.{d}f}° / {m[b]:.{d}f}°"

    _says(
        "paper.md",
        f"| final trolley error | {_mm(pd['final_trolley_error'], 2)} | "
        f"{_mm(ff['final_trolley_error'], 4)} | {pr['final_trolley_error']:g} |",
        f"| max trolley tracking error | {_mm(pd['max_trolley_tracking_error'], 1)} | "
        f"{_mm(ff['max_trolley_tracking_error'], 3)} | {pr['max_trolley_tracking_error']:g} |",
        "| max hook / payload swing | "
        + " | ".join(pair(m, "max_hook_swing_deg", "max_payload_swing_deg", 2) for m in (pd, ff, pr))
        + " |",
        "| max hook / payload swing rate | "
        + " | ".join(
            f"{m['max_hook_swing_rate_deg']:.2f} / {m['max_payload_swing_rate_deg']:.2f} °/s"
            for m in (pd, ff, pr)
        )
        + " |",
        f"| residual hook / payload swing (5 s) | "
        f"{pair(pd, 'residual_hook_swing_deg', 'residual_payload_swing_deg', 3)} | "
        f"{pair(ff, 'residual_hook_swing_deg', 'residual_payload_swing_deg', 4)} | "
        f"{pair(pr, 'residual_hook_swing_deg', 'residual_payload_swing_deg', 4)} |",
        f"| max trolley velocity / acceleration | {pd['max_trolley_velocity']:.3f} m/s / "
        f"{pd['max_trolley_acceleration']:.3f} m/s² | {_floor(ff['max_trolley_velocity'], 5)} / "
        f"{ff['max_trolley_acceleration']:.3f} | {_floor(pr['max_trolley_velocity'], 5)} / "
        f"{pr['max_trolley_acceleration']:.3f} |",
        "| max trolley / hoist force | "
        + " | ".join(f"{m['max_trolley_force']:.2f} N / {m['max_hoist_force']:.1f} N" for m in (pd, ff, pr))
        + " |",
        f"| clearance over the obstacle top | +{_mm(pd['min_obstacle_clearance'], 2)} | "
        f"+{_mm(ff['min_obstacle_clearance'], 3)} | +{_mm(pr['min_obstacle_clearance'], 3)} |",
        # the text under the table
        f"lags the reference by up to {pd['max_trolley_tracking_error'] * 1e3:.0f} mm",
        f"overshoots the 2° limit ({pd['max_payload_swing_deg']:.2f}°)",
        f"overshoots vmax ({pd['max_trolley_velocity']:.3f} m/s), and "
        f"{pd['residual_payload_swing_deg']:.2f}° of swing is left after T*",
    )
    ratio = pd["max_trolley_tracking_error"] / ff["max_trolley_tracking_error"]
    assert round(math.log10(ratio)) == 3, ratio
    _says("paper.md", "the tracking is 1000× tighter")


def test_paper_md_prescribed_run():
    sim = _paper_sim("prescribed")
    s = sim.series
    worst = max(
        np.max(np.abs(s["theta1_deg"] - s["theta1_r_deg"])),
        np.max(np.abs(s["theta2_deg"] - s["theta2_r_deg"])),
    )
    m = sim.metrics
    _says(
        "paper.md",
        f"reproduces the planned angles within {worst:.3f}° and leaves "
        f"{m['residual_payload_swing_deg']:.3f}° residual swing",
        f"the trolley velocity it needs peaks at {_floor(m['max_trolley_velocity'], 5)} m/s",
    )
