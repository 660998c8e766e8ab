"""plan(scenario, duration=...): a fixed transport time (planner.duration)."""

from __future__ import annotations

import math

import pytest

import dpcrane


def _planned_by(paper, method):
    """The paper scenario for ``method``; the optimal one with the fixed hoist (these test
    the duration's plumbing; the default co-optimizer at a duration is tested in the
    core, crates/dpcrane-core/tests/coopt.rs)."""
    return paper.replace(**{"planner.optimal.hoist": "fixed"}) if method == "optimal" else paper


@pytest.mark.parametrize("method", ["polynomial", "optimal"])
def test_plan_with_a_duration_has_that_transport_time(paper, method):
    paper = _planned_by(paper, method)
    p = dpcrane.plan(paper, method=method, duration=10.0)
    assert p.transport_time == 10.0 and p.method == method
    assert max(p.usage.values()) <= 1.0
    assert p.usage[p.active_constraint] == max(p.usage.values())
    assert p.to_dict()["bracket_contains_optimum"] is False
    # The keyword is planner.duration: the same plan as setting the field.
    q = dpcrane.plan(paper.replace(**{"planner.duration": 10.0}), method=method)
    assert q.to_dict() == p.to_dict()
    assert p.scenario.planner.duration == 10.0
    # The plan ends at T: the reference is at the target from T on.
    s = p.sample(t=[10.0])
    assert s["x_r"][0] == pytest.approx(paper.task.target, abs=1e-9)


def test_duration_none_keeps_the_scenarios_own(paper, paper_plan):
    assert dpcrane.plan(paper, duration=None).to_dict() == paper_plan.to_dict()
    fixed = paper.replace(**{"planner.duration": 9.5})
    assert dpcrane.plan(fixed, duration=None).transport_time == 9.5
    assert dpcrane.plan(fixed, duration=11.0).transport_time == 11.0


def test_usage_falls_with_the_duration(paper):
    last = math.inf
    for t in (9.0, 10.0, 11.0, 12.0):
        u = max(dpcrane.plan(paper, duration=t).usage.values())
        assert u < last
        last = u


@pytest.mark.parametrize("method", ["polynomial", "optimal"])
def test_a_duration_below_the_optimum_raises_infeasible_with_the_usage(paper, method):
    paper = _planned_by(paper, method)
    t_star = dpcrane.plan(paper, method=method).transport_time
    t = round(0.95 * t_star, 3)
    with pytest.raises(dpcrane.InfeasibleError) as e:
        dpcrane.plan(paper, method=method, duration=t)
    err = e.value
    assert err.reason == "duration" and err.upper == t and err.at_fraction is None
    worst = max(err.usage, key=lambda k: err.usage[k] or 0.0)
    assert err.usage[worst] > 1.0
    assert str(err).startswith(f"infeasible: planner.duration = {t} s breaks a limit")
    assert worst in str(err)


@pytest.mark.parametrize("value", [0.0, -1.0, math.nan, math.inf])
def test_bad_durations_raise_value_error_naming_the_field(paper, value):
    with pytest.raises(ValueError, match=r"planner\.duration = .*must be finite and > 0") as e:
        dpcrane.plan(paper, duration=value)
    assert not isinstance(e.value, dpcrane.InfeasibleError)


@pytest.mark.parametrize("value", [True, "fast", [5.0]])
def test_durations_that_are_not_numbers_raise_value_error_naming_the_field(paper, value):
    with pytest.raises((ValueError, TypeError), match=r"planner\.duration") as e:
        dpcrane.plan(paper, duration=value)
    assert not isinstance(e.value, dpcrane.InfeasibleError)


def test_optimal_hoist_optimized_is_the_default_and_shorter_than_fixed(paper):
    assert paper.planner.optimal.hoist == "optimized"
    limited = paper.replace(**{"limits.hoist_velocity": 1.0, "limits.hoist_acceleration": 1.0})
    optimized = dpcrane.plan(limited, method="optimal")
    fixed = dpcrane.plan(limited.replace(**{"planner.optimal.hoist": "fixed"}),
                         method="optimal")
    assert optimized.transport_time < fixed.transport_time
