"""docs/guide.md's Robustness section, recomputed: both Monte Carlo tables (every cell, as
printed: three significant figures, shares to 0.1 %) and the ratios the text quotes from
them. A change of a default, a controller or the sampling that moves one of these numbers
fails here instead of leaving the guide wrong.

The tables are read from the guide itself (the rows name plan and controller), so the
test and the document cannot drift apart; ``DPCRANE_GUIDE_PRINT=1`` prints the recomputed
tables in the guide's format (to rewrite them after a change meant to move them).
"""

from __future__ import annotations

import os
import re
from typing import Dict, List, Tuple

import pytest

import dpcrane

from conftest import REPO

GUIDE = REPO / "docs" / "guide.md"
SAMPLES = 1000
SEED = 1
DISTRIBUTIONS = {
    "plant.sling_length": "uniform(0.3,0.5)",
    "plant.payload_mass": "uniform(0.5,5)",
    "plant.wind_force": "uniform(0,2)",
}
GUSTS = 0.5
RESIDUAL = "residual_payload_swing_amplitude_deg"
PEAK = "max_payload_swing_deg"

Row = Tuple[str, str]  # (plan, controller)


def _tables() -> List[Dict[Row, List[str]]]:
    """The section's tables: per (plan, controller) the printed cells."""
    text = GUIDE.read_text()
    section = text.split("### Robustness", 1)[1].split("\n## ", 1)[0]
    tables: List[Dict[Row, List[str]]] = []
    current: Dict[Row, List[str]] = {}
    for line in section.splitlines():
        cells = [c.strip() for c in line.strip().strip("|").split("|")] if line.startswith("|") else None
        if cells and cells[0] in ("polynomial", "optimal"):
            current[(cells[0], cells[1])] = cells[2:]
        elif current and not line.startswith("|"):
            tables.append(current)
            current = {}
    if current:
        tables.append(current)
    return tables


def _fmt3(v: float) -> str:
    """Three significant figures as the guide prints them (trailing zeros kept)."""
    digits = max(0, 2 - int(f"{v:e}".split("e")[1]))
    return f"{v:.{digits}f}°"


def _row(stats: dict) -> List[str]:
    res, peak = stats["columns"][RESIDUAL], stats["columns"][PEAK]
    return [
        f"{_fmt3(res['p95'])} / {_fmt3(res['max'])}",
        f"{_fmt3(peak['p95'])} / {_fmt3(peak['max'])}",
        f"{100.0 * stats['within_share']:.1f} %",
    ]


_CACHE: Dict[Tuple[str, str, bool], dict] = {}


def _stats(plan: str, controller: str, gusts: bool) -> dict:
    key = (plan, controller, gusts)
    if key not in _CACHE:
        s = dpcrane.Scenario.paper()
        if gusts:
            s = s.replace(**{"plant.gust_intensity": GUSTS})
        s = s.replace(**{"planner.method": plan})
        table = dpcrane.sweep(s, {}, simulate=True, controller=controller, samples=SAMPLES,
                              seed=SEED, distributions=DISTRIBUTIONS)
        _CACHE[key] = dpcrane.summary(table)
    return _CACHE[key]


def test_the_guide_has_both_tables():
    tables = _tables()
    assert len(tables) == 2, f"docs/guide.md Robustness: {len(tables)} tables, expected 2"
    for t in tables:
        assert len(t) == 6, sorted(t)


@pytest.mark.parametrize("which", [0, 1], ids=["gusts", "steady_wind"])
def test_robustness_table(which: int):
    table = _tables()[which]
    printed = []
    wrong = []
    for (plan, controller), cells in table.items():
        got = _row(_stats(plan, controller, gusts=(which == 0)))
        printed.append(f"| {plan} | {controller} | " + " | ".join(got) + " |")
        if got != cells:
            wrong.append(f"{plan}/{controller}: guide {cells}, computed {got}")
    if os.environ.get("DPCRANE_GUIDE_PRINT"):
        print("\n" + "\n".join(printed))
    assert not wrong, "\n".join(wrong)


def test_quoted_lqr_cuts():
    """The text's "lqr cuts the p95 residual swing amplitude N× … against flatness_pd"."""
    section = GUIDE.read_text().split("### Robustness", 1)[1]
    m = re.search(r"Under a steady wind `lqr` cuts the p95 residual swing amplitude "
                  r"([\d.]+)× \(polynomial plan\)\s+and ([\d.]+)× \(optimal plan\)", section)
    assert m, "the steady-wind sentence of docs/guide.md Robustness changed; update this test"
    m2 = re.search(r"With gusts the cut is ([\d.]+)× \(polynomial\s+plan\) and ([\d.]+)× "
                   r"\(optimal plan\)", section)
    assert m2, "the gust sentence of docs/guide.md Robustness changed; update this test"

    def cut(plan: str, gusts: bool) -> float:
        a = _stats(plan, "flatness_pd", gusts)["columns"][RESIDUAL]["p95"]
        b = _stats(plan, "lqr", gusts)["columns"][RESIDUAL]["p95"]
        return a / b

    assert f"{cut('polynomial', False):.1f}" == m.group(1)
    assert f"{cut('optimal', False):.1f}" == m.group(2)
    assert f"{cut('polynomial', True):.1f}" == m2.group(1)
    assert f"{cut('optimal', True):.1f}" == m2.group(2)


#: The swing-favouring LQR weights of the guide's last paragraph.
TUNED = {
    "control.lqr_q_trolley": 1.0,
    "control.lqr_q_trolley_rate": 10.0,
    "control.lqr_q_payload_swing": 1e6,
    "control.lqr_q_payload_swing_rate": 1e4,
    "control.lqr_r_trolley": 1e-3,
}


def test_quoted_lqr_weights_trade_off():
    """The 200-sample paragraph: default lqr against flatness_pd, and the tuned weights."""
    section = GUIDE.read_text().split("### Robustness", 1)[1]
    text = " ".join(section.split())
    m = re.search(
        r"the default `lqr` weights give a p95 residual amplitude of ([\d.]+)° against "
        r"([\d.]+)° for `flatness_pd`, with a mean final trolley error of ([\d.]+) cm\. "
        r".* reach ([\d.]+)° \(a ([\d.]+)× cut\), but the trolley then ends ([\d.]+) m "
        r"\(p95\) from its target and pushes up to ([\d.e+]+) N", text)
    assert m, "the LQR-weights paragraph of docs/guide.md changed; update this test"
    s = dpcrane.Scenario.paper().replace(**{"plant.gust_intensity": GUSTS})

    def stats(scenario, controller):
        table = dpcrane.sweep(scenario, {}, simulate=True, controller=controller,
                              samples=200, seed=SEED, distributions=DISTRIBUTIONS)
        return dpcrane.summary(table)["columns"]

    fpd, lqr, tuned = stats(s, "flatness_pd"), stats(s, "lqr"), stats(s.replace(**TUNED), "lqr")
    assert f"{lqr[RESIDUAL]['p95']:.1f}" == m.group(1)
    assert f"{fpd[RESIDUAL]['p95']:.1f}" == m.group(2)
    assert f"{100 * lqr['final_trolley_error']['mean']:.1f}" == m.group(3)
    assert f"{tuned[RESIDUAL]['p95']:.2f}" == m.group(4)
    assert f"{fpd[RESIDUAL]['p95'] / tuned[RESIDUAL]['p95']:.1f}" == m.group(5)
    assert f"{tuned['final_trolley_error']['p95']:.0f}" == m.group(6)
    assert f"{tuned['max_trolley_force']['max']:.1e}".replace("e+0", "e") == m.group(7)
