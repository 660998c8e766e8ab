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


def _guide_cases():
    """The scenarios of docs/guide.md's planner tables, by the names its rows use."""
    paper = dpcrane.Scenario.paper()
    d = paper.to_dict()
    d["task"].pop("obstacle_position")
    d["task"].pop("obstacle_top")
    free = dpcrane.Scenario.from_dict(d)
    boxes = paper.to_dict()
    boxes["task"].update(target=2.0, payload_half_height=0.1, clearance=0.05)
    boxes["task"].pop("obstacle_position")
    boxes["task"].pop("obstacle_top")
    boxes["obstacles"] = [{"left": 0.4, "right": 0.6, "top": 1.5},
                          {"left": 1.3, "right": 1.6, "top": 1.3}]
    boxes = dpcrane.Scenario.from_dict(boxes)
    hoist = {"limits.hoist_velocity": 1.0, "limits.hoist_acceleration": 1.0}
    return {
        "paper": paper,
        "no obstacle": free,
        "payload 5 kg": paper.replace(**{"crane.payload_mass": 5.0}),
        "hoist ≤ 1 m/s and ≤ 1 m/s²": paper.replace(**hoist),
        "two boxes": boxes,
    }


def test_guide_md_fixed_hoist_table_and_the_optimized_sentence():
    # The first table of docs/guide.md (benches/python/compare_methods.py prints it): T* and
    # the active limit of both planners, and the fixed-hoist LP count of the paper row
    # (solve times are measurements and are not checked). Then the sentence that gives the
    # default (co-optimized) T of the same scenarios and the paper plan's LP count.
    cases = _guide_cases()
    rows = _rows("guide.md", "| scenario | polynomial T* (active) |")
    assert len(rows) == 5
    for cells, name in zip(rows, cases):
        s = cases[name]
        if name == "two boxes":
            assert "`planner.hoist_order = 15`" in cells[0], cells[0]
            s = s.replace(**{"planner.hoist_order": 15})
        else:
            assert cells[0] == ("paper (Section IV)" if name == "paper" else f"paper, {name}"), cells[0]
        poly = dpcrane.plan(s, method="polynomial")
        fixed = dpcrane.plan(s.replace(**{"planner.optimal.hoist": "fixed"}), method="optimal")
        assert cells[1] == f"{poly.transport_time:.4f} s ({poly.active_constraint})", (name, cells[1])
        want = f"{fixed.transport_time:.4f} s ({fixed.active_constraint}"
        assert cells[2].replace("**", "").startswith(want), (name, cells[2], want)
        if name == "paper":
            assert f"{fixed.feasibility_checks} LP solves" in cells[4], cells[4]
            lo = min(fixed.usage[k] for k in fixed.usage if fixed.usage[k] is not None)
            assert f"all six limits at {100 * lo:.0f}–100 %" in cells[2], (cells[2], fixed.usage)
    text = " ".join((DOCS / "guide.md").read_text(encoding="utf-8").split())
    t = {name: dpcrane.plan(s, method="optimal") for name, s in cases.items()}
    sentence = (
        f"paper {t['paper'].transport_time:.4f} s, no obstacle {t['no obstacle'].transport_time:.4f} s, "
        f"payload 5 kg {t['payload 5 kg'].transport_time:.4f} s, hoist ≤ 1 m/s and ≤ 1 m/s² "
        f"{t['hoist ≤ 1 m/s and ≤ 1 m/s²'].transport_time:.4f} s, two boxes "
        f"{t['two boxes'].transport_time:.4f} s"
    )
    assert sentence in text, sentence
    assert f"{t['paper'].feasibility_checks} LP solves" in text, t["paper"].feasibility_checks


def test_guide_md_anchor_table_is_coopt_md_numbers_table():
    # docs/guide.md's IPOPT-anchor table repeats docs/coopt.md's numbers table (recomputed by
    # test_coopt_md_numbers_table): the same anchor, optimized T, solve time, active limit,
    # ratio and fixed-hoist T per row; its polynomial column is recomputed here.
    guide = _rows("guide.md", "| vh (m/s, m/s²) | IPOPT anchor T (solve) |")
    coopt = _rows("coopt.md", "| vh | optimized T | anchor | ratio |")
    assert len(guide) == len(coopt) == 7
    for g, c in zip(guide, coopt):
        label, anchor, poly, fixed, optimized, ratio = g
        c_label, c_t, c_anchor, c_ratio, c_active, _lps, c_wall, _cpu, c_fixed = c
        assert label.split(",")[0] == c_label.split(",")[0].split()[0] or (
            label.startswith("none") and c_label.startswith("none")), (label, c_label)
        assert anchor.startswith(c_anchor + " ("), (label, anchor, c_anchor)
        assert optimized == f"{c_t} ({c_wall}, {c_active})", (label, optimized)
        assert ratio == c_ratio, (label, ratio, c_ratio)
        assert fixed == c_fixed or (fixed.startswith("no plan") and c_fixed == "no plan"), (label, fixed)
        s = dpcrane.Scenario.paper()
        vh = label.split(",")[0]
        if vh.startswith("none"):
            s = s.replace(**{"limits.min_rope_length": 0.2})
        else:
            s = s.replace(**{"limits.hoist_velocity": float(vh), "limits.hoist_acceleration": float(vh)})
        if "jerk" in label:
            s = s.replace(**{"limits.trolley_jerk": 5.0, "limits.hoist_jerk": 5.0, "planner.hoist_order": 15})
        p = dpcrane.plan(s, method="polynomial")
        assert poly.split(" (")[0] == f"{p.transport_time:.4f} s", (label, poly, p.transport_time)


def _e(x: float) -> str:
    """``x`` as Rust's ``{:.1e}`` prints it (``1.2e-4``; Python writes ``1.2e-04``)."""
    mantissa, exponent = f"{x:.1e}".split("e")
    return f"{mantissa}e{int(exponent)}"


def _text(page: str) -> str:
    """A page of the docs (or ``README.md``) with every whitespace run as one space."""
    path = DOCS.parent / page if page == "README.md" else DOCS / page
    return " ".join(path.read_text(encoding="utf-8").split())


def test_readme_planner_figures():
    # The opening sentence, the planners table and the note on the unlimited hoist.
    paper = dpcrane.Scenario.paper()
    poly = dpcrane.plan(paper)
    optimal = dpcrane.plan(paper, method="optimal")
    fixed = dpcrane.plan(paper.replace(**{"planner.optimal.hoist": "fixed"}), method="optimal")
    text = _text("README.md")
    assert (f"takes {optimal.transport_time:.2f} s instead of {poly.transport_time:.2f} s."
            in text)
    robust = dpcrane.plan(paper.replace(**{
        "planner.method": "optimal", "planner.optimal.hoist": "fixed",
        "planner.robust.sling_length": [0.3, 0.5], "planner.robust.payload_mass": [0.5, 5.0]}))
    rows = _rows("../README.md", "| method | what it does | paper scenario T* |")
    assert [r[2] for r in rows] == [
        f"{p.transport_time:.4f} s" for p in (poly, optimal, fixed, robust)], rows
    peak = optimal.to_dict()["hoist"]["peak_hoist_velocity"]
    assert f"optimal plan reaches {peak:.1f} m/s" in text, peak


def test_guide_md_derived_figures():
    text = _text("guide.md")
    paper = dpcrane.Scenario.paper()
    # C7 (order-15) against order-7 hoist pieces: the peak slope of the smoothstep of degree
    # 2n + 1 is (2n + 1)! / (n!² 4ⁿ) (at τ = 1/2).
    import math
    slope = lambda n: math.factorial(2 * n + 1) / (math.factorial(n) ** 2 * 4 ** n)
    assert f"peak speed is {slope(7) / slope(3):.2f}× that of the paper's order-7 pieces" in text
    # LQR against flatness_pd on the paper plan.
    p = dpcrane.plan(paper)
    r = {c: dpcrane.simulate(paper, p, controller=c).metrics["residual_payload_swing_deg"]
         for c in ("lqr", "flatness_pd")}
    assert (f"leaves {_e(r['lqr'])}° of residual payload swing (`flatness_pd` "
            f"{_e(r['flatness_pd'])}°)") in text, r
    # The single pendulum and the double pendulum's limit m1 = l2 = ε → 0.
    single_s = paper.replace(**{"crane.model": "single"})
    single = dpcrane.plan(single_s)
    m = dpcrane.simulate(single_s, single, controller="prescribed").metrics
    assert (f"On the paper task T* = {single.transport_time:.4f} s (double pendulum "
            f"{p.transport_time:.4f} s); prescribed to the nonlinear single pendulum the plan "
            f"peaks at {m['max_payload_swing_deg']:.3f}° (limit 2°) and leaves "
            f"{_e(m['residual_payload_swing_deg'])}° of residual swing.") in text, m
    tight = {"search.tolerance": 1e-9}
    t_single = dpcrane.plan(single_s.replace(**tight)).transport_time
    gaps = [abs(dpcrane.plan(paper.replace(**tight, **{"crane.hook_mass": e, "crane.sling_length": e}))
                .transport_time - t_single) for e in (1e-1, 1e-2, 1e-3, 1e-4)]
    assert ("|ΔT*| = " + ", ".join(_e(g) for g in gaps) + " s for ε = 1e-1 … 1e-4.") in text, gaps
    # The fixed-duration sentence: the ends of docs/duration.md's paper table (recomputed
    # at the guide's two decimals) and docs/coopt.md's fixed-duration table (recomputed by
    # its own test).
    fixed_s = paper.replace(**{"planner.method": "optimal", "planner.optimal.hoist": "fixed"})
    u = {(s_name, t): _usage(s, t)[0] for s_name, s in (("poly", paper), ("fixed", fixed_s))
         for t in (5.0, 12.0)}
    assert (f"falls from {u['poly', 5.0]:.2f} at 5 s to {u['poly', 12.0]:.2f} at 12 s (polynomial) "
            f"and from {u['fixed', 5.0]:.2f} to {u['fixed', 12.0]:.2f}") in text, u
    fixed_t = _rows("coopt.md", "| duration | fixed hoist at T | T* plan stretched | fixed-T SLP | active |")
    slp = {r[0]: r[3] for r in fixed_t}
    stretched = [r[2] for r in fixed_t if r[2][0].isdigit()]
    assert (f"the usage is {slp['6 s']} at 6 s, {slp['7 s']} at 7 s, {slp['8 s']} at 8 s, "
            f"{slp['10 s']} at 10 s and {slp['12 s']} at 12 s (the stretched plan: "
            f"{stretched[0]} … {stretched[-1]})") in text, fixed_t


def test_performance_md_lp_counts():
    # The LP counts of the optimal plans in docs/performance.md's table (the times beside
    # them are measurements).
    rows = {r[0]: r[1] for r in _rows("performance.md", "| figure | measured | command |")}
    paper = dpcrane.Scenario.paper()
    fixed = dpcrane.plan(paper.replace(**{"planner.optimal.hoist": "fixed"}), method="optimal")
    optimized = dpcrane.plan(paper, method="optimal")
    for key, p in (('optimal plan, paper scenario, fixed hoist (`planner.optimal.hoist = "fixed"`)', fixed),
                   ("optimal plan, paper scenario, co-optimized hoist (the default)", optimized)):
        # The solver count is the plan's `solves`, which the optimal planners also report
        # as their feasibility decisions.
        assert p.solves == p.feasibility_checks, (key, p.solves, p.feasibility_checks)
        assert rows[key].startswith(f"{p.solves} LP solves;"), (key, rows[key])


def test_robust_md_results_table():
    # docs/robust.md: robust plans over sling 0.3-0.5 m x payload 0.5-5 kg, recomputed.
    rows = _rows("robust.md", "| case | hoist | T | worst residual |")
    assert len(rows) == 5
    for case, hoist, t, residual, design, bound, solves in rows:
        over = {
            "planner.method": "optimal",
            "planner.optimal.hoist": hoist,
            "planner.robust.sling_length": [0.3, 0.5],
            "planner.robust.payload_mass": [0.5, 5.0],
        }
        d = dpcrane.Scenario.paper().to_dict()
        if "no obstacle" in case:
            d["task"]["obstacle_position"] = None
            d["task"]["obstacle_top"] = None
        if "0.02" in case:
            over["planner.robust.residual_swing_deg"] = 0.02
        if "trolley_jerk = 5" in case:
            over["limits.trolley_jerk"] = 5.0
        p = dpcrane.plan(dpcrane.Scenario.from_dict(d).replace(over))
        r = p.robust
        got = [
            f"{p.transport_time:.4f} s",
            f"{r['residual_deg']:.4f}°",
            str(r["design_models"]),
            f"{r['bound_deg']:.4f}°",
            str(p.solves),
        ]
        assert got == [t, residual, design, bound, solves], case
        assert r["verification_models"] == 81
        assert r["residual_deg"] <= (0.02 if "0.02" in case else 0.05), case
