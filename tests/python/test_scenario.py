"""Scenario: constructors, conversions, sections, replace, equality."""

from __future__ import annotations

import copy
import pickle

import pytest

import dpcrane
from dpcrane import Scenario


def test_paper_values(paper):
    assert paper == Scenario() == Scenario.paper()
    assert paper.crane.trolley_mass == 20.0
    assert paper.crane.hook_mass == 5.0
    assert paper.crane.payload_mass == 1.0
    assert paper.crane.sling_length == 0.4
    assert paper.task.start == 0.0 and paper.task.target == 1.5
    assert paper.task.depth == 2.6
    assert paper.task.obstacle_position == 0.6
    assert paper.task.obstacle_top == 0.8
    assert paper.limits.payload_swing_deg == 2.0
    assert paper.limits.hoist_velocity is None
    assert paper.search.upper == 20.0 and paper.search.tolerance == 1e-4
    assert paper.search.grid_points == 4001 and isinstance(paper.search.grid_points, int)
    assert paper.planner.method == "polynomial"
    assert paper.planner.optimal.degree == 11
    assert paper.control.kp2 == 1000.0
    assert paper.plant.sling_length is None and paper.plant.wind_force == 0.0
    assert paper.plant.gust_time_constant == 1.0
    assert paper.plant.seed == 0 and isinstance(paper.plant.seed, int)
    assert paper.obstacles == []
    paper.validate()


def test_sections_read_only_and_named(paper):
    c = paper.crane
    assert c.name == "crane" and paper.planner.optimal.name == "planner.optimal"
    assert c["payload_mass"] == 1.0 and "payload_mass" in c and len(c) == 6
    assert c.keys() == [
        "model", "trolley_mass", "hook_mass", "payload_mass", "sling_length", "gravity"
    ]
    assert c == c.to_dict() == paper.to_dict()["crane"]
    with pytest.raises(AttributeError, match="replace"):
        c.payload_mass = 2.0
    with pytest.raises(AttributeError, match="payload_mas.*payload_mass"):
        c.payload_mas
    with pytest.raises(KeyError):
        c["nope"]
    d = c.to_dict()
    d["payload_mass"] = 99.0
    assert paper.crane.payload_mass == 1.0
    assert "payload_mass=1.0" in repr(c)


def test_dict_round_trip(paper):
    d = paper.to_dict()
    assert list(d) == ["crane", "task", "limits", "search", "planner", "control", "plant"]
    assert Scenario.from_dict(d) == paper
    d["crane"]["payload_mass"] = 3.5
    s = Scenario.from_dict(d)
    assert s.crane.payload_mass == 3.5 and s != paper


def test_from_dict_defaults_and_numpy_values(paper):
    np = pytest.importorskip("numpy")
    d = paper.to_dict()
    for k in ("search", "planner", "control", "plant"):
        del d[k]
    d["crane"]["payload_mass"] = np.float64(1.0)
    d["crane"]["hook_mass"] = np.int64(5)
    assert Scenario.from_dict(d) == paper


def test_from_dict_errors(paper):
    d = paper.to_dict()
    d["crane"]["payload_mas"] = 1.0
    with pytest.raises(ValueError, match="payload_mas"):
        Scenario.from_dict(d)
    d = paper.to_dict()
    d["extra_section"] = {}
    with pytest.raises(ValueError, match="extra_section"):
        Scenario.from_dict(d)
    d = paper.to_dict()
    d["crane"]["payload_mass"] = float("nan")
    with pytest.raises(ValueError, match="crane.payload_mass"):
        Scenario.from_dict(d)
    with pytest.raises(TypeError):
        Scenario.from_dict([1, 2])


def test_toml_text_path_and_str_path(paper, tmp_path):
    text = paper.to_toml()
    assert "[crane]" in text and "payload_mass = 1.0" in text
    assert Scenario.from_toml(text) == paper
    f = tmp_path / "s.toml"
    f.write_text(text.replace("payload_mass = 1.0", "payload_mass = 2.0"))
    assert Scenario.from_toml(f).crane.payload_mass == 2.0
    assert Scenario.from_toml(str(f)).crane.payload_mass == 2.0
    with pytest.raises(FileNotFoundError):
        Scenario.from_toml(tmp_path / "missing.toml")
    with pytest.raises(FileNotFoundError):
        Scenario.from_toml(str(tmp_path / "missing.toml"))
    assert str(paper) == text


def test_partial_dicts_and_texts_give_only_what_differs(paper):
    d = paper.to_dict()
    del d["crane"]
    assert Scenario.from_dict(d) == paper
    assert Scenario.from_dict({}) == paper
    s = Scenario.from_dict({"crane": {"payload_mass": 2.0}})
    assert s == paper.replace(**{"crane.payload_mass": 2.0})
    # A task of its own has no paper wall unless it writes it; it plans.
    t = Scenario.from_toml("[task]\ntarget = 3.0\n")
    assert t.task.target == 3.0 and t.task.obstacle_position is None
    assert t.crane == paper.crane and t.limits == paper.limits
    assert dpcrane.plan(t).transport_time > 0


def test_base_files_are_resolved_relative_to_the_file(paper, tmp_path):
    (tmp_path / "lab").mkdir()
    (tmp_path / "lab" / "crane.toml").write_text("[crane]\ntrolley_mass = 30.0\n")
    sub = tmp_path / "lab" / "moves"
    sub.mkdir()
    (sub / "heavy.toml").write_text('base = "../crane.toml"\n[crane]\npayload_mass = 4.0\n')
    want = paper.replace(**{"crane.trolley_mass": 30.0, "crane.payload_mass": 4.0})
    assert Scenario.from_toml(sub / "heavy.toml") == want
    assert Scenario.from_toml(str(sub / "heavy.toml")) == want
    # A text (no file) resolves its base against the working directory.
    text = f'base = "{(tmp_path / "lab" / "crane.toml").as_posix()}"\n'
    assert Scenario.from_toml(text).crane.trolley_mass == 30.0
    d = {"base": str(sub / "heavy.toml"), "task": {"target": 2.0}}
    assert Scenario.from_dict(d).crane.payload_mass == 4.0
    (sub / "loop.toml").write_text('base = "loop.toml"\n')
    with pytest.raises(ValueError, match="cycle"):
        Scenario.from_toml(sub / "loop.toml")
    with pytest.raises(ValueError, match="not a regular file"):
        Scenario.from_dict({"base": "/dev/null"})
    (sub / "lost.toml").write_text('base = "nowhere.toml"\n')
    with pytest.raises(ValueError, match='base = "nowhere.toml"'):
        Scenario.from_toml(sub / "lost.toml")


def test_from_toml_unknown_key_is_named(paper):
    bad = paper.to_toml().replace("payload_mass", "payload_mas")
    with pytest.raises(ValueError, match="payload_mas") as e:
        Scenario.from_toml(bad)
    assert str(e.value).startswith("cannot parse scenario (toml)")


def test_replace_returns_new_scenario(paper):
    s = paper.replace(**{"crane.payload_mass": 5.0, "search.algorithm": "itp"})
    assert s.crane.payload_mass == 5.0 and s.search.algorithm == "itp"
    assert paper.crane.payload_mass == 1.0 and paper.search.algorithm == "bisection"
    s2 = paper.replace({"limits.hoist_velocity": 1.5, "search.grid_points": 2001})
    assert s2.limits.hoist_velocity == 1.5 and s2.search.grid_points == 2001
    assert s2.replace(**{"limits.hoist_velocity": None}).limits.hoist_velocity is None
    assert paper.replace() == paper
    no_obstacle = paper.replace(**{"task.obstacle_position": None, "task.obstacle_top": None})
    assert no_obstacle.task.obstacle_position is None
    with pytest.raises(ValueError, match="crane.payload_mas"):
        paper.replace(**{"crane.payload_mas": 1.0})
    with pytest.raises(ValueError, match="search.grid_points"):
        paper.replace(**{"search.grid_points": 2.5})
    # A list is a value only for a range field ([planner.robust]).
    with pytest.raises(ValueError, match="crane.payload_mass"):
        paper.replace(**{"crane.payload_mass": [1.0]})


def test_replace_non_finite_is_reported_by_validation(paper):
    s = paper.replace(**{"crane.payload_mass": float("nan")})
    with pytest.raises(ValueError, match="crane.payload_mass = NaN"):
        s.validate()


def test_obstacle_boxes(paper):
    d = paper.replace(**{"task.obstacle_position": None, "task.obstacle_top": None}).to_dict()
    d["obstacles"] = [{"left": 0.4, "right": 0.5, "top": 1.2}, {"left": 0.9, "right": 1.0, "top": 1.8}]
    s = Scenario.from_dict(d)
    assert [o.top for o in s.obstacles] == [1.2, 1.8]
    assert s.obstacles[1].name == "obstacles.1"
    assert s.replace(**{"obstacles.0.top": 1.1}).obstacles[0].top == 1.1
    assert Scenario.from_toml(s.to_toml()) == s
    p = dpcrane.plan(s)
    assert len(p.crossings) == 2


def test_equality_repr_pickle(paper):
    assert paper == Scenario.paper()
    assert paper != paper.replace(**{"crane.gravity": 9.81})
    assert (paper == 3) is False
    assert eval(repr(paper), {"Scenario": Scenario}) == paper
    assert pickle.loads(pickle.dumps(paper)) == paper
    assert copy.deepcopy(paper) == paper


def test_field_paths(paper):
    paths = paper.field_paths()
    assert "crane.payload_mass" in paths and "planner.optimal.degree" in paths
    d = paper.to_dict()
    for path in paths:
        if path.startswith("planner.robust.") and "robust" not in d["planner"]:
            # An unset optional section: its fields are paths to set, with no value yet.
            continue
        section, *rest = path.split(".")
        node = getattr(paper, section)
        value = d[section]
        for part in rest:
            node, value = getattr(node, part), value[part]
        assert node == value, path


def _stub_literals() -> dict:
    """The ``Literal[...]`` aliases of the native module's stubs, by name."""
    import ast
    from pathlib import Path

    stub = Path(dpcrane.__file__).with_name("_dpcrane.pyi")
    out = {}
    for node in ast.parse(stub.read_text()).body:
        if isinstance(node, ast.AnnAssign) and isinstance(node.value, ast.Subscript):
            if getattr(node.value.value, "id", None) == "Literal":
                elts = node.value.slice.elts if isinstance(node.value.slice, ast.Tuple) else [node.value.slice]
                out[node.target.id] = tuple(e.value for e in elts)
    return out


def test_stub_literals_are_the_core_names(paper):
    """The stubs' name types are the names the core accepts: every controller of
    CONTROLLERS (from the core) and every method; other names are refused."""
    lits = _stub_literals()
    assert lits["_ControllerName"] == dpcrane.CONTROLLERS == ("pd", "flatness_pd", "prescribed", "lqr")
    assert set(lits["_TrackerLaw"]) < set(dpcrane.CONTROLLERS)
    for m in lits["_MethodName"]:
        assert paper.replace(**{"planner.method": m}).planner.method == m
    with pytest.raises(ValueError, match="cannot set `planner.method`: value `spline` is not accepted"):
        dpcrane.plan(paper, method="spline")
    p = dpcrane.plan(paper)
    assert p.method in lits["_MethodName"]
    for c in lits["_TrackerLaw"]:
        assert dpcrane.Tracker(p, c).controller == c
    with pytest.raises(ValueError, match="controller = mpc: must be one of pd, flatness_pd, prescribed, lqr"):
        dpcrane.simulate(paper, p, controller="mpc")


def test_replace_sets_one_field_and_keeps_non_finite_ones(paper):
    """A non-finite value set earlier survives setting another field (no stand-ins)."""
    s = paper.replace(**{"limits.hoist_velocity": float("inf"), "crane.payload_mass": float("nan")})
    t = s.replace(**{"search.grid_points": 301, "search.algorithm": "itp", "limits.hoist_acceleration": None})
    assert t.search.grid_points == 301 and t.search.algorithm == "itp"
    # (Sections read through JSON, where non-finite numbers are None: validation names them.)
    with pytest.raises(ValueError) as e:
        t.validate()
    assert "crane.payload_mass = NaN: must be finite and > 0" in str(e.value)
    assert "limits.hoist_velocity = inf: must be finite and > 0" in str(e.value)


def test_plant_section_defaults_replace_and_errors(paper):
    p = paper.plant
    assert p.name == "plant" and len(p) == 16
    s = paper.replace({"plant.sling_length": 0.5, "plant.wind_force": 1.0, "plant.seed": 7})
    assert s.plant.sling_length == 0.5 and s.plant.wind_force == 1.0 and s.plant.seed == 7
    assert s.crane.sling_length == 0.4
    plan = dpcrane.plan(paper)
    calm = dpcrane.simulate(paper, plan, controller="prescribed").metrics
    windy = dpcrane.simulate(s, plan, controller="prescribed").metrics
    assert windy["residual_payload_swing_deg"] > calm["residual_payload_swing_deg"]
    assert "residual_payload_swing_amplitude_deg" in windy
    with pytest.raises(ValueError, match=r"plant\.swing_damping = -1: must be finite and >= 0"):
        paper.replace({"plant.swing_damping": -1.0}).validate()
    with pytest.raises(ValueError, match=r"plant\.gust_time_constant = 0"):
        dpcrane.simulate(paper.replace({"plant.gust_time_constant": 0.0}), plan)


def test_drive_friction_replace_compensate_and_errors(paper):
    """Issue 31 item 6: Coulomb friction of the drives and its feedforward, by the field
    table (``replace`` with a bool for ``control.friction_compensation``)."""
    assert paper.plant.trolley_friction == 0.0 and paper.plant.hoist_friction == 0.0
    assert paper.control.friction_compensation is False
    plan = dpcrane.plan(paper)
    miss = {}
    for on in (True, False):
        s = paper.replace(
            {"plant.trolley_friction": 5.0, "control.friction_compensation": on}
        )
        assert s.control.friction_compensation is on
        sim = dpcrane.simulate(s, plan, controller="flatness_pd", record_every=0)
        miss[on] = sim.metrics["final_trolley_error"]
    assert miss[True] < 1e-3 < miss[False], miss
    with pytest.raises(ValueError, match=r"plant\.trolley_friction = -5: must be finite and >= 0"):
        paper.replace({"plant.trolley_friction": -5.0}).validate()
    with pytest.raises(ValueError, match=r"plant\.hoist_friction"):
        paper.replace({"plant.hoist_friction": float("nan")}).validate()


def test_robust_section_replace_and_bad_range(paper):
    """Issue 29: ``planner.robust`` fields by ``replace`` (a range as a list, a tuple or
    ``"lo,hi"``); a bad range is a ValueError naming the field, its value and the rule."""
    s = paper.replace(
        {
            "planner.robust.sling_length": [0.3, 0.5],
            "planner.robust.payload_mass": (0.5, 5),
            "planner.robust.hook_mass": "4,6",
            "planner.robust.residual_swing_deg": 0.02,
            "planner.robust.models": 3,
        }
    )
    r = s.planner.robust
    assert r.sling_length == [0.3, 0.5] and r.payload_mass == [0.5, 5.0]
    assert r.hook_mass == [4.0, 6.0] and r.residual_swing_deg == 0.02
    assert r.models == 3 and r.verification_models == 9
    s.validate()
    assert Scenario.from_toml(s.to_toml()) == s
    assert "robust" not in paper.to_dict()["planner"]
    assert "planner.robust.sling_length" in paper.field_paths()
    with pytest.raises(ValueError, match=r"planner\.robust\.sling_length = \[0\.5, 0\.3\]: lo must be <= hi"):
        paper.replace({"planner.robust.sling_length": [0.5, 0.3]}).validate()
    with pytest.raises(ValueError, match=r"crane\.sling_length = 0\.4: is outside planner\.robust\.sling_length"):
        dpcrane.plan(paper.replace({"planner.robust.sling_length": [0.45, 0.5]}))
    with pytest.raises(ValueError, match=r"planner\.robust\.payload_mass.*is not a range"):
        paper.replace({"planner.robust.payload_mass": [1, 2, 3]})
    with pytest.raises(TypeError, match="planner.robust.payload_mass"):
        paper.replace({"planner.robust.payload_mass": ["a", "b"]})
