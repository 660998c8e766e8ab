"""Errors: ValueError naming the field, InfeasibleError with usage, never a panic."""

from __future__ import annotations

import math
import re
import subprocess

import numpy as np
import pytest

import dpcrane
from conftest import CLI


def test_invalid_field_is_named(paper):
    s = paper.replace(**{"crane.payload_mass": -1.0})
    with pytest.raises(ValueError, match="crane.payload_mass") as e:
        dpcrane.plan(s)
    assert str(e.value) == "invalid scenario: crane.payload_mass = -1: must be finite and > 0"
    assert type(e.value) is ValueError


def test_every_violation_is_listed(paper):
    s = paper.replace(**{"crane.payload_mass": -1.0, "crane.trolley_mass": 0.0,
                         "search.tolerance": 0.0})
    with pytest.raises(ValueError) as e:
        s.validate()
    msg = str(e.value)
    for field in ("crane.payload_mass", "crane.trolley_mass", "search.tolerance"):
        assert field in msg
    assert msg.count("; ") == 2


def test_unknown_keys(paper):
    d = paper.to_dict()
    d["limits"]["payload_swing"] = 2.0
    with pytest.raises(ValueError, match="payload_swing"):
        dpcrane.Scenario.from_dict(d)
    with pytest.raises(ValueError, match="unknown field `bogus`"):
        dpcrane.Scenario.from_toml(paper.to_toml().replace("[crane]", "[crane]\nbogus = 1"))
    with pytest.raises(ValueError, match="cannot set `limits.nope`"):
        paper.replace(**{"limits.nope": 1.0})


def test_infeasible_error_carries_usage(paper):
    assert issubclass(dpcrane.InfeasibleError, ValueError)
    with pytest.raises(dpcrane.InfeasibleError) as e:
        dpcrane.plan(paper.replace(**{"search.upper": 1.0}))
    err = e.value
    assert isinstance(err.usage, dict)
    assert set(err.usage) == set(dpcrane.plan(paper).usage)
    # Singular at T = 1 s: every peak is unbounded, given as None (never inf).
    assert all(v is None for v in err.usage.values())
    assert err.reason == "singular" and err.upper == 1.0 and 0.0 < err.at_fraction < 1.0
    assert str(err).startswith("infeasible: ")


def test_infeasible_upper_bound_usage(paper):
    with pytest.raises(dpcrane.InfeasibleError) as e:
        dpcrane.plan(paper.replace(**{"search.upper": 5.0}))
    err = e.value
    assert err.reason == "upper_bound_infeasible" and err.at_fraction is None
    worst = max(err.usage, key=err.usage.get)
    assert math.isfinite(err.usage[worst]) and err.usage[worst] > 1.0
    assert f"largest usage is {worst} = " in str(err)


@pytest.mark.parametrize(
    "changes, error",
    [({"crane.payload_mass": -1.0}, ValueError), ({"search.upper": 5.0}, dpcrane.InfeasibleError)],
)
def test_messages_equal_cli(paper, tmp_path, changes, error):
    """The exception text is what the CLI prints for the same scenario."""
    if not CLI.is_file():
        pytest.skip(f"CLI binary {CLI} not built")
    s = paper.replace(**changes)
    with pytest.raises(error) as e:
        dpcrane.plan(s)
    f = tmp_path / "bad.toml"
    f.write_text(s.to_toml())
    p = subprocess.run([str(CLI), "plan", "--scenario", str(f), "--format", "json"],
                       capture_output=True, text=True, timeout=60)
    assert p.returncode != 0
    assert str(e.value) in p.stderr


# Values that break rules, overflow or are degenerate, for every numeric field.
NASTY = [-1.0, 0.0, float("nan"), float("inf"), -float("inf"), 1e300, 1e-300]


def numeric_paths(s):
    d = s.to_dict()
    out = []
    for section, fields in d.items():
        if isinstance(fields, dict):
            for k, v in fields.items():
                if isinstance(v, dict):
                    out += [f"{section}.{k}.{kk}" for kk, vv in v.items()
                            if isinstance(vv, (int, float)) and not isinstance(vv, bool)]
                elif (isinstance(v, (int, float)) and not isinstance(v, bool)) or v is None:
                    out.append(f"{section}.{k}")
    return out


@pytest.mark.parametrize("value", NASTY, ids=repr)
def test_never_panics(paper, value):
    """Every field set to every nasty value: plan either works or raises ValueError
    (never PanicException, which is a BaseException)."""
    fast = paper.replace(**{"search.grid_points": 401, "search.tolerance": 1e-2})
    for path in numeric_paths(paper):
        try:
            s = fast.replace(**{path: value})
        except ValueError:
            continue
        try:
            p = dpcrane.plan(s)
        except ValueError:
            continue
        assert p.transport_time > 0.0, path
        if path.split(".")[0] in ("crane", "control"):
            try:
                dpcrane.simulate(s, p, dt=1e-2, settle=1.0, record_every=0)
            except (ValueError, dpcrane.DivergedError):
                pass


# --- crashes, argument ranges, pickling, messages ------------------------------------


def test_self_referencing_list_raises_value_error():
    x: list = []
    x.append(x)
    with pytest.raises(ValueError, match="nest deeper than 32 levels"):
        dpcrane.Scenario.from_dict({"crane": x})
    d: dict = {}
    d["d"] = d
    with pytest.raises(ValueError, match="nest deeper than 32 levels"):
        dpcrane.Scenario.from_dict({"crane": d})


@pytest.mark.parametrize("kind", ["list", "dict", "tuple"])
def test_deeply_nested_input_raises_value_error(paper, kind):
    deep: object = 1.0
    for _ in range(20_000):
        deep = {"a": deep} if kind == "dict" else [deep] if kind == "list" else (deep,)
    d = paper.to_dict()
    d["crane"]["payload_mass"] = deep
    with pytest.raises(ValueError) as e:
        dpcrane.Scenario.from_dict(d)
    assert "crane.payload_mass" in str(e.value) and len(str(e.value)) < 300
    # Nesting up to the limit is converted (and then refused by the scenario's types).
    shallow: object = 1.0
    for _ in range(30):
        shallow = [shallow]
    d["crane"]["payload_mass"] = shallow
    with pytest.raises(ValueError, match="invalid type"):
        dpcrane.Scenario.from_dict(d)


def test_deeply_nested_toml_raises_value_error():
    text = "[crane]\npayload_mass = " + "[" * 20_000 + "]" * 20_000 + "\n"
    with pytest.raises(ValueError):
        dpcrane.Scenario.from_toml(text)


@pytest.mark.parametrize("n", [10**12, 2**63, 2**64, 10**40, 100_000_001])
def test_sample_count_above_the_cap_is_a_value_error(paper_plan, n):
    with pytest.raises(ValueError, match=r"^invalid options: n = (\d+|\(beyond 2\^127\)): must be <= 100000000 \(dpcrane's sample cap"):
        paper_plan.sample(n=n)


def test_sample_array_above_the_cap_is_a_value_error(paper_plan):
    huge = np.lib.stride_tricks.as_strided(np.zeros(1), shape=(10**10,), strides=(0,))
    with pytest.raises(ValueError, match="t = an array of 10000000000 times: must hold at most"):
        paper_plan.sample(huge)
    wide = np.lib.stride_tricks.as_strided(np.zeros(1), shape=(10**5, 10**4), strides=(0, 0))
    with pytest.raises(ValueError, match="t = an array of 1000000000 times"):
        paper_plan.sample(wide)


@pytest.mark.parametrize("n", [-1, -(2**63), -(10**40)])
def test_negative_n_is_a_value_error_naming_n(paper_plan, n):
    with pytest.raises(ValueError, match=r"^invalid options: n = .*: must be >= 0$") as e:
        paper_plan.sample(n=n)
    assert type(e.value) is ValueError


def test_sample_counts_at_the_edges(paper_plan):
    assert paper_plan.sample(n=0)["t"].shape == (0,)
    assert list(paper_plan.sample(n=1)["t"]) == [0.0]
    t = paper_plan.sample(n=np.int64(3))["t"]
    assert list(t) == list(np.linspace(0.0, paper_plan.transport_time, 3))
    with pytest.raises(TypeError):
        paper_plan.sample(n=2.5)


@pytest.mark.parametrize("r", [-1, -(10**30)])
def test_negative_record_every_is_a_value_error(paper, paper_plan, r):
    with pytest.raises(ValueError, match=r"^invalid options: record_every = .*: must be >= 0$"):
        dpcrane.simulate(paper, paper_plan, record_every=r)


def test_scenario_with_nan_and_inf_round_trips_through_pickle(paper):
    import pickle

    s = paper.replace(**{"crane.payload_mass": float("nan"), "search.upper": float("inf"),
                         "task.start": -float("inf")})
    back = pickle.loads(pickle.dumps(s))
    assert back.to_toml() == s.to_toml()
    with pytest.raises(ValueError) as e:
        back.validate()
    msg = str(e.value)
    assert "crane.payload_mass = NaN" in msg and "search.upper = inf" in msg
    assert "task.start = -inf" in msg
    # A valid scenario still round-trips to an equal one.
    assert pickle.loads(pickle.dumps(paper)) == paper


def test_plan_uses_the_scenarios_own_method(paper):
    # Any optimal plan serves: the fixed hoist's is planned in milliseconds.
    opt = paper.replace(**{"planner.method": "optimal", "planner.optimal.hoist": "fixed"})
    assert dpcrane.plan(opt).method == "optimal"
    assert dpcrane.plan(opt, method=None).method == "optimal"
    assert dpcrane.plan(opt, method="polynomial").method == "polynomial"
    assert dpcrane.plan(paper).method == "polynomial"
    # simulate plans with the same method when it plans itself.
    assert dpcrane.simulate(opt, record_every=0).plan.method == "optimal"


@pytest.mark.parametrize("value", NASTY + [5e-324, 1.7976931348623157e308, -1e300], ids=repr)
def test_messages_for_extreme_values_are_short(paper, value):
    """Every error message for every numeric field at an extreme value: under 300
    characters, no 40-digit decimals, `unbounded` rather than `inf` for a usage."""
    for path in numeric_paths(paper):
        try:
            s = paper.replace(**{path: value})
            dpcrane.plan(s)
        except ValueError as e:
            msg = str(e)
            assert len(msg) < 300, (path, msg)
            assert "usage is inf" not in msg and "=inf" not in msg, (path, msg)
            assert max(len(w) for w in re.split(r"[^0-9.]", msg)) <= 20, (path, msg)
            if isinstance(e, dpcrane.InfeasibleError):
                assert all(v is None or math.isfinite(v) for v in e.usage.values()), path
