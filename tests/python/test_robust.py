"""Issue 29: robust plans (``[planner.robust]``), checked from outside the planner: the
reported worst residual is what ``dpcrane.simulate`` measures on the plant models of the
verification grid, and the robust plan keeps the bound there."""
from __future__ import annotations

import numpy as np
import pytest

import dpcrane

SLINGS = (0.3, 0.5)
MASSES = (0.5, 5.0)


def _residual(s, plan, sling, mass):
    """max(hook, payload) residual swing amplitude (deg, 10 s after T) and the metrics of
    ``plan`` prescribed to the crane with true sling ``sling`` and payload ``mass``."""
    plant = s.replace({"plant.sling_length": sling, "plant.payload_mass": mass})
    m = dpcrane.simulate(plant, plan=plan, controller="prescribed", settle=10.0, record_every=1000).metrics
    return max(m["residual_hook_swing_amplitude_deg"], m["residual_payload_swing_amplitude_deg"]), m


def _ranged(s, **extra):
    return s.replace({
        "planner.robust.sling_length": list(SLINGS),
        "planner.robust.payload_mass": list(MASSES),
        **extra,
    })


def test_the_polynomial_plan_reports_its_worst_residual_over_the_ranges(paper):
    # No freedom: the plan is the paper's, verified on the 9 x 9 grid.
    s = _ranged(paper)
    p = dpcrane.plan(s)
    assert p.transport_time == dpcrane.plan(paper).transport_time
    r = p.robust
    assert r["design_models"] == 0 and r["verification_models"] == 81
    assert r["bound_deg"] == 0.05
    worst = r["worst"]
    got, _ = _residual(paper, p, worst["sling_length"], worst["payload_mass"])
    assert got == pytest.approx(p.robust_residual_deg, rel=1e-12)
    # It is the worst: no grid point of the simulator is larger.
    grid = [(l, m) for l in np.linspace(*SLINGS, 9) for m in np.linspace(*MASSES, 9)]
    assert max(_residual(paper, p, l, m)[0] for l, m in grid) == pytest.approx(got, rel=1e-12)
    # The paper's plan misses 0.05 deg somewhere in these ranges (the table).
    assert got > 0.05


@pytest.fixture(scope="module")
def robust_fixed():
    s = _ranged(dpcrane.Scenario.paper(), **{"planner.method": "optimal", "planner.optimal.hoist": "fixed"})
    return s, dpcrane.plan(s)


def test_a_robust_plan_keeps_the_bound_and_the_limits_on_the_grid(robust_fixed):
    s, p = robust_fixed
    assert p.robust_residual_deg <= 0.05
    assert 25 <= p.robust_design_models <= 81
    # Shorter than the paper's plan, longer than the nominal optimum it gives up.
    assert dpcrane.plan(s.replace({"planner.method": "polynomial"})).transport_time > p.transport_time
    nominal = dpcrane.plan(dpcrane.Scenario.paper().replace({"planner.method": "optimal", "planner.optimal.hoist": "fixed"}))
    assert p.transport_time > nominal.transport_time
    lim = s.to_dict()["limits"]
    worst = 0.0
    for l in np.linspace(*SLINGS, 9):
        for m in np.linspace(*MASSES, 9):
            res, met = _residual(s, p, l, m)
            worst = max(worst, res)
            for q in ("hook_swing", "hook_swing_rate", "payload_swing", "payload_swing_rate"):
                assert met[f"max_{q}_deg"] <= lim[f"{q}_deg"] * 1.01, (l, m, q)
            if l == SLINGS[1]:
                # The longest sling hangs lowest: it still clears the wall.
                assert met["min_obstacle_clearance"] >= 0.0, (l, m)
    assert worst == pytest.approx(p.robust_residual_deg, rel=1e-12)


def test_the_robust_report_is_in_the_summary_and_survives_a_plan_file(robust_fixed):
    _, p = robust_fixed
    d = p.to_dict()
    assert d["robust_residual_deg"] == p.robust_residual_deg
    assert d["robust_verification_models"] == 81
    assert dpcrane.Plan.from_json(p.to_json()).robust == p.robust


def test_a_single_pendulums_residual_does_not_depend_on_the_payload_mass(paper):
    # Its one mode is sqrt(g / l1): the paper's plan leaves the same (tiny) swing for
    # every mass of the range.
    s = paper.replace({"crane.model": "single", "planner.robust.payload_mass": [0.5, 5.0]})
    p = dpcrane.plan(s)
    assert p.robust["verification_models"] == 9
    assert p.robust_residual_deg < 1e-3
