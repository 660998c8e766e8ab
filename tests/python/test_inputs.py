"""How the Python front end reads integers and reports its environment."""

from __future__ import annotations

import subprocess
import sys

import pytest

import dpcrane


def test_integer_fields_are_read_exactly_and_shown_as_written(paper):
    big = 9007199254740993  # 2**53 + 1: no f64 holds it
    d = paper.to_dict()
    d["plant"]["seed"] = big
    for s in (paper.replace({"plant.seed": big}), dpcrane.Scenario.from_dict(d)):
        assert s.plant.seed == big
        with pytest.raises(ValueError, match=r"plant\.seed = 9007199254740993: must be <= 9007199254740992"):
            s.validate()
    # A float past 2**53 is no exact integer: refused as written (1e16), not as the
    # integer it rounds to; the integer 10**16 is read and refused by the rule as written.
    with pytest.raises(ValueError, match=r"plant\.seed.*`1e16`.*2\^53"):
        paper.replace({"plant.seed": 1e16})
    s = paper.replace({"plant.seed": 10**16})
    with pytest.raises(ValueError, match=r"plant\.seed = 10000000000000000: must be <="):
        s.validate()
    d["plant"]["seed"] = 7.0
    assert dpcrane.Scenario.from_dict(d).plant.seed == 7
    with pytest.raises(ValueError, match=r"2\.5"):
        paper.replace({"plant.seed": 2.5})
    # A sweep value past 2**53 is refused as written, not rounded to a valid neighbour.
    with pytest.raises(ValueError, match="9007199254740993"):
        dpcrane.sweep(paper, {"plant.seed": [1, big]})


def test_a_misspelled_field_names_the_nearest(paper):
    with pytest.raises(ValueError, match=r"did you mean `crane\.payload_mass`\?"):
        paper.replace({"crane.payload_mas": 2.0})


@pytest.mark.parametrize("value, warned", [("bogus", True), ("generic", False)])
def test_an_unknown_simd_path_warns_once_at_import(value, warned):
    code = (
        "import warnings\n"
        "with warnings.catch_warnings(record=True) as w:\n"
        "    warnings.simplefilter('always')\n"
        "    import dpcrane\n"
        "print(repr([(x.category.__name__, str(x.message)) for x in w]))\n"
    )
    import os

    env = dict(os.environ, DPCRANE_SIMD=value)
    out = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, check=True)
    got = eval(out.stdout)  # noqa: S307 (our own repr)
    if warned:
        assert len(got) == 1, got
        assert got[0][0] == "RuntimeWarning"
        assert "DPCRANE_SIMD=bogus" in got[0][1] and "generic, avx2, avx512" in got[0][1]
    else:
        assert got == []


def test_a_path_that_is_no_regular_file_is_named_and_an_empty_file_is_the_paper(tmp_path):
    # /dev/null exists: it is not "no such scenario file" but a device (str or Path).
    for source in ("/dev/null", __import__("pathlib").Path("/dev/null")):
        with pytest.raises(ValueError, match=r"/dev/null: a device, FIFO or socket, not a regular file"):
            dpcrane.Scenario.from_toml(source)
    with pytest.raises(ValueError, match=r"a directory, not a regular file"):
        dpcrane.Scenario.from_toml(str(tmp_path))
    empty = tmp_path / "empty.toml"
    empty.write_text("")
    # An empty regular file is a scenario in which nothing differs from the paper's.
    for source in (empty, str(empty)):
        assert dpcrane.Scenario.from_toml(source) == dpcrane.Scenario.paper()
    with pytest.raises(FileNotFoundError, match="no such scenario file"):
        dpcrane.Scenario.from_toml(str(tmp_path / "missing.toml"))


def test_a_bool_is_no_number_for_rates_steps_and_times(paper):
    plan = dpcrane.plan(paper)
    for rate in (True, False):
        with pytest.raises(ValueError, match=r"rate = (True|False): must be a number, not a bool"):
            plan.sample_at_rate(rate)
    assert len(plan.sample_at_rate(10)["t"]) > 1
    with pytest.raises(ValueError, match=r"dt = True: must be a number, not a bool"):
        dpcrane.simulate(paper, plan, dt=True)
    with pytest.raises(ValueError, match=r"settle = True: must be a number"):
        dpcrane.simulate(paper, plan, settle=True)
    with pytest.raises(ValueError, match=r"duration = True: must be a number"):
        dpcrane.simulate(paper, plan, duration=True)
    with pytest.raises(ValueError, match=r"dt = True: must be a number"):
        dpcrane.sweep(paper, {"crane.payload_mass": [1.0]}, simulate=True, dt=True)
    with pytest.raises(ValueError, match=r"t = True: must be a number"):
        dpcrane.Tracker(plan)(True, [0.0] * 8)


def test_a_numpy_bool_is_a_bool_not_a_number(paper):
    # numpy.bool_ is no Python bool and no int, but has __float__: it passed as 0 or 1.
    np = pytest.importorskip("numpy")
    plan = dpcrane.plan(paper)
    with pytest.raises(ValueError, match=r"crane\.payload_mass.*true.*boolean"):
        paper.replace(**{"crane.payload_mass": np.True_})
    with pytest.raises(ValueError, match=r"crane\.payload_mass.*boolean .false."):
        dpcrane.Scenario.from_dict({"crane": {"payload_mass": np.False_}})
    with pytest.raises(ValueError, match=r"rate = True: must be a number, not a bool"):
        plan.sample_at_rate(np.True_)
    with pytest.raises(ValueError, match=r"dt = False: must be a number, not a bool"):
        dpcrane.simulate(paper, plan, dt=np.False_)
    with pytest.raises(TypeError, match="not bool"):
        dpcrane.sweep(paper, {}, samples=np.True_)


def test_an_edited_plan_file_is_refused_naming_what_differs(paper, tmp_path):
    import json

    f = tmp_path / "p.json"
    dpcrane.plan(paper).save(f)
    assert dpcrane.load_plan(f) == dpcrane.load_plan(f)
    v = json.loads(f.read_text())
    v["plan"]["usage"]["trolley_velocity"] *= 0.9
    f.write_text(json.dumps(v))
    with pytest.raises(ValueError, match=r"plan\.usage\.trolley_velocity = .*the dense check finds"):
        dpcrane.load_plan(f)


def test_a_field_given_twice_to_replace_is_refused_naming_both_values(paper):
    with pytest.raises(ValueError, match=r"crane\.payload_mass is given twice \(1\.5 and 2\.5\): give it once"):
        paper.replace({"crane.payload_mass": 1.5}, **{"crane.payload_mass": 2.5})
    d = paper.to_dict()
    d["obstacles"] = [{"left": 0.5, "right": 0.7, "top": 1.0}]
    d["task"]["obstacle_position"] = None
    d["task"]["obstacle_top"] = None
    boxes = dpcrane.Scenario.from_dict(d)
    with pytest.raises(ValueError, match=r"obstacles\.0\.top is given twice"):
        boxes.replace({"obstacles.0.top": 1.1, "obstacles.00.top": 1.2})
    assert paper.replace({"crane.payload_mass": 1.5}, **{"crane.hook_mass": 4.0}).crane.hook_mass == 4.0
