"""Errors: ValueError naming the field, InfeasibleError with usage, never a panic."""

from __future__ import annotations

import math
import subprocess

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
    assert all(v > 1.0 for v in err.usage.values())  # inf: singular at T = 1 s
    assert err.reason == "singular" and err.upper == 1.0 and 0.0 < err.at_fraction < 1.0
    assert str(err).startswith("infeasible: ")


def test_infeasible_upper_bound_usage(paper):
    with pytest.raises(dpcrane.InfeasibleError) as e:
        dpcrane.plan(paper.replace(**{"search.upper": 5.0}))
    err = e.value
    assert err.reason == "upper_bound_infeasible" and err.at_fraction is None
    worst = max(err.usage, key=err.usage.get)
    assert math.isfinite(err.usage[worst]) and err.usage[worst] > 1.0
    assert f"of the {worst} limit" in str(err)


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
