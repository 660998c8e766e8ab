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
    s = paper.replace({"plant.seed": 1e16})
    assert s.plant.seed == 10**16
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
