"""Single-pendulum cranes (``crane.model = "single"``): the field, a plan, a simulation."""

from __future__ import annotations

import pytest

import dpcrane
from dpcrane import Scenario


@pytest.fixture(scope="module")
def single():
    return Scenario.paper().replace(**{"crane.model": "single"})


def test_model_field_round_trip(single, paper):
    assert single.crane.model == "single"
    assert paper.crane.model == "double"
    assert single != paper
    assert Scenario.from_dict(single.to_dict()) == single
    assert Scenario.from_toml(single.to_toml()) == single
    assert 'model = "single"' in single.to_toml() and 'model = "double"' in paper.to_toml()
    assert single.replace(**{"crane.model": "double"}) == paper
    assert "crane.model" in paper.field_paths()
    # The hook and sling of a single pendulum are neither required nor validated.
    d = single.to_dict()
    del d["crane"]["hook_mass"], d["crane"]["sling_length"]
    assert Scenario.from_dict(d) == single
    single.replace(**{"crane.hook_mass": -1.0}).validate()
    # A double pendulum without them has the paper's hook and sling, like any field left out.
    assert Scenario.from_dict({**d, "crane": {**d["crane"], "model": "double"}}) == paper


def test_plan_and_simulate(single, paper):
    p = dpcrane.plan(single)
    assert p.scenario == single
    assert 8.0 < p.transport_time < 10.0
    assert "hook_swing" not in p.usage and "hook_swing_rate" not in p.usage
    assert max(p.usage.values()) <= 1.0
    # A vanishing hook on the double pendulum gives nearly the same T*.
    tiny = paper.replace(**{"crane.hook_mass": 1e-4, "crane.sling_length": 1e-4})
    assert abs(dpcrane.plan(tiny).transport_time - p.transport_time) < 1e-3
    sim = dpcrane.simulate(single, p, controller="prescribed", record_every=10)
    m = sim.metrics
    assert m["residual_payload_swing_deg"] < 0.02
    assert m["max_payload_swing_deg"] <= 1.02 * single.limits.payload_swing_deg
    s = sim.series
    assert (s["theta1_deg"] == s["theta2_deg"]).all()
    for controller in ("pd", "flatness_pd", "lqr"):
        m = dpcrane.simulate(single, p, controller=controller, record_every=0).metrics
        assert m["residual_payload_swing_deg"] < 0.2, controller


def test_bad_values_name_the_field(single):
    with pytest.raises(ValueError, match="crane.model"):
        Scenario.paper().replace(**{"crane.model": "triple"})
    with pytest.raises(ValueError, match="crane.model"):
        dpcrane.plan(single, method="optimal")
