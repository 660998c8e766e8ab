"""Tables of the docs recomputed: a default change that moves one of their numbers fails
here instead of leaving the page wrong."""
from __future__ import annotations

import re
from pathlib import Path

import pytest

import dpcrane

DOCS = Path(__file__).resolve().parents[2] / "docs"


def _rows(page: str, header: str):
    """The body rows of the Markdown table whose header line starts with ``header``."""
    lines = (DOCS / page).read_text(encoding="utf-8").splitlines()
    i = next(k for k, l in enumerate(lines) if l.startswith(header))
    out = []
    for line in lines[i + 2:]:
        if not line.startswith("|"):
            break
        out.append([c.strip() for c in line.strip("|").split("|")])
    return out


def _usage(s, duration):
    """(largest usage, its limit) of the plan at ``duration``; a refusal carries them."""
    try:
        p = dpcrane.plan(s, duration=duration)
        u = p.usage
    except dpcrane.InfeasibleError as e:
        u = e.usage
    name = max(u, key=lambda k: u[k])
    return u[name], name


def test_duration_md_paper_table():
    paper = dpcrane.Scenario.paper()
    fixed = paper.replace(**{"planner.method": "optimal", "planner.optimal.hoist": "fixed"})
    rows = _rows("duration.md", "| T (s) | polynomial | optimal, fixed hoist |")
    assert len(rows) == 8
    for cells in rows:
        t = float(cells[0])
        for cell, s in zip(cells[1:], (paper, fixed)):
            m = re.fullmatch(r"([0-9.]+)(?: \((\w+)\))?", cell)
            assert m, cell
            u, name = _usage(s, t)
            assert f"{u:.3f}" == m.group(1), (t, cell, u, name)
            if m.group(2):
                assert name == m.group(2), (t, cell, name)


def test_coopt_md_numbers_table():
    # The rows of crates/dpcrane-core/examples/coopt_table.rs: hoist velocity and
    # acceleration limits vh (or only a rope of at least 0.2 m), the jerk row with 5 m/s^3.
    # Wall and CPU times are measurements and are not checked.
    rows = _rows("coopt.md", "| vh | optimized T | anchor | ratio |")
    assert len(rows) == 7
    for cells in rows:
        label, t, anchor, ratio, active, lps, _wall, _cpu, fixed_t = cells
        s = dpcrane.Scenario.paper().replace(**{"planner.method": "optimal"})
        vh = label.split(",")[0]
        if vh.startswith("none"):
            s = s.replace(**{"limits.min_rope_length": 0.2})
        else:
            s = s.replace(**{"limits.hoist_velocity": float(vh), "limits.hoist_acceleration": float(vh)})
        if "jerk" in label:
            s = s.replace(**{"limits.trolley_jerk": 5.0, "limits.hoist_jerk": 5.0, "planner.hoist_order": 15})
        try:
            f = dpcrane.plan(s.replace(**{"planner.optimal.hoist": "fixed"}))
            assert fixed_t == f"{f.transport_time:.4f} s", (label, fixed_t, f.transport_time)
        except dpcrane.InfeasibleError:
            assert fixed_t == "no plan", label
        p = dpcrane.plan(s)
        assert t == f"{p.transport_time:.4f} s", (label, t, p.transport_time)
        assert ratio == f"{p.transport_time / float(anchor.split()[0]):.4f}", (label, ratio)
        assert active == p.active_constraint, (label, active)
        assert lps == str(p.feasibility_checks), (label, lps, p.feasibility_checks)
