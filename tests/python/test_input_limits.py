"""Input the Python layer refuses with one short line: oversized axes, non-finite axis values, loose types, terminal control
characters and extreme numbers in messages, and the sweep sidecar beside a link's target.
"""

from __future__ import annotations

import os

import numpy as np
import pytest

import dpcrane

ESC = "\x1b"


@pytest.fixture(scope="module")
def plan():
    return dpcrane.plan()


def short_line(e: BaseException, limit: int = 300) -> str:
    text = str(e)
    assert ESC not in text and "\n" not in text, repr(text)
    assert len(text) < limit, (len(text), text[:400])
    return text


def test_a_zero_stride_axis_of_1e10_values_is_refused_by_its_size():
    huge = np.lib.stride_tricks.as_strided(np.ones(1), shape=(10**10,), strides=(0,))
    with pytest.raises(ValueError) as e:
        dpcrane.sweep(None, {"crane.payload_mass": huge})
    text = short_line(e.value)
    assert "crane.payload_mass" in text and "10000000000" in text
    assert "at most 100000000 values" in text


def test_a_range_axis_too_long_to_list_is_refused_by_its_size():
    for n in (10**13, 10**20):  # the second is past sys.maxsize (len() overflows)
        with pytest.raises(ValueError, match="at most 100000000 values"):
            dpcrane.sweep(None, {"crane.payload_mass": range(n)})


@pytest.mark.parametrize("bad", [float("nan"), float("inf"), -float("inf")])
def test_non_finite_axis_values_are_refused_before_any_point(bad, tmp_path):
    with pytest.raises(ValueError, match="axis values must be finite") as e:
        dpcrane.sweep(None, {"crane.payload_mass": [1.0, bad]})
    assert "crane.payload_mass" in str(e.value)
    out = tmp_path / "s.csv"
    with pytest.raises(ValueError):
        dpcrane.sweep(None, {"crane.payload_mass": np.array([bad])}, out=out)
    assert not out.exists()


@pytest.mark.parametrize(
    "values", [["1"], "1", np.array([1 + 2j]), np.array([True]), [1, None]]
)
def test_axis_values_must_be_real_numbers(values):
    with pytest.raises(TypeError, match="must be real numbers"):
        dpcrane.sweep(None, {"crane.payload_mass": values})


@pytest.mark.parametrize("t", ["1", b"1", np.array([1 + 2j]), 1 + 2j, [True], [1, None]])
def test_times_must_be_real_numbers(plan, t):
    with pytest.raises(TypeError, match="t must be real numbers"):
        plan.reference(t)
    with pytest.raises(TypeError, match="t must be real numbers"):
        plan.sample(t=t)


def test_numbers_and_arrays_of_them_are_times(plan):
    r = plan.reference(np.int64(1))
    assert isinstance(r["t"], float) and r["t"] == 1.0
    assert plan.reference([0, 1.5])["t"].tolist() == [0.0, 1.5]
    assert plan.sample(t=np.array([[0.0], [1.0]], dtype=np.float32))["t"].shape == (2, 1)


def test_a_zero_stride_time_array_is_refused_by_its_size(plan):
    huge = np.lib.stride_tricks.as_strided(np.ones(1), shape=(10**9,), strides=(0,))
    for call in (plan.reference, lambda t: plan.sample(t=t)):
        with pytest.raises(ValueError, match="at most 100000000 times"):
            call(huge)


def test_non_finite_times_are_named(plan):
    with pytest.raises(ValueError, match=r"t = NaN: reference times must be finite"):
        plan.reference([0.0, float("nan")])
    with pytest.raises(ValueError, match=r"t = -inf: sample times must be finite"):
        plan.sample(t=[-float("inf")])


def test_bools_are_not_counts(plan):
    with pytest.raises(TypeError, match="not bool"):
        plan.sample(n=True)
    with pytest.raises(TypeError, match="not bool"):
        dpcrane.simulate(plan=plan, record_every=True)
    assert len(plan.sample(n=3)["t"]) == 3


def test_a_controller_name_is_escaped_and_cut():
    with pytest.raises(ValueError) as e:
        dpcrane.simulate(controller=f"{ESC}[2J" * 1000)
    assert "controller" in short_line(e.value, limit=1000)
    assert "\\u{1b}" in str(e.value)


@pytest.mark.parametrize(
    "kw, want",
    [
        ({"dt": 1e-300}, "about 1.39e301 steps"),
        ({"dt": 5e-324}, "more than 1e308 steps"),
        ({"settle": 1e300}, "about 1e303 steps"),
        ({"duration": 1e300}, "duration = 1e300: must be <= 1e5 s"),
    ],
)
def test_simulation_option_messages_are_short(plan, kw, want):
    with pytest.raises(ValueError) as e:
        dpcrane.simulate(plan=plan, **kw)
    assert want in short_line(e.value, limit=200)


def test_tracker_overflowing_forces_are_unbounded(plan):
    tr = dpcrane.Tracker(plan)
    with pytest.raises(ValueError) as e:
        tr(1.0, [1e308] * 8)
    assert "fx unbounded, fl unbounded" in short_line(e.value, limit=200)


def test_replace_with_an_integer_past_the_f64_range_names_its_digits():
    with pytest.raises(ValueError) as e:
        dpcrane.Scenario().replace({"crane.payload_mass": 10**400})
    text = short_line(e.value, limit=200)
    assert "crane.payload_mass = an integer of 401 digits" in text
    # Within the range a long integer is its f64 (printed as such, not as its digits).
    s = dpcrane.Scenario().replace({"crane.payload_mass": 10**40})
    assert s.crane["payload_mass"] == 1e40


def test_replace_with_a_deeply_nested_list_is_a_type_error():
    deep: list = []
    for _ in range(100_000):
        deep = [deep]
    with pytest.raises(TypeError, match="cannot set `crane.payload_mass` to a list"):
        dpcrane.Scenario().replace({"crane.payload_mass": deep})


def test_replace_type_errors_escape_the_path():
    with pytest.raises(TypeError) as e:
        dpcrane.Scenario().replace({f"{ESC}[2J" * 100: object()})
    short_line(e.value, limit=1000)


def test_sweep_sidecar_is_written_beside_a_links_target(tmp_path):
    real = tmp_path / "data" / "real.csv"
    real.parent.mkdir()
    link = tmp_path / "link.csv"
    os.symlink(os.path.join("data", "real.csv"), link)
    real.write_text("")
    n = dpcrane.sweep(None, {"crane.payload_mass": [1.0]}, out=link)
    assert n == 1
    assert (tmp_path / "data" / "real.csv.sweep.json").is_file()
    assert not (tmp_path / "link.csv.sweep.json").exists()


def test_python_layer_messages_escape_user_text():
    bad = f"{ESC}[2J" * 300
    cases = [
        (ValueError, lambda: dpcrane.Scenario.from_dict({"crane": {bad: float("nan")}})),
        (ValueError, lambda: dpcrane.Scenario.from_dict({"crane": {bad: {1: 2}}})),
        (ValueError, lambda: dpcrane.Tracker(dpcrane.plan())(0.0, [bad] * 8)),
        (ValueError, lambda: dpcrane.Tracker(dpcrane.plan())(0.0, bad)),
        (TypeError, lambda: dpcrane.sweep(None, [(bad, 1.0, 2.0)])),
        (TypeError, lambda: dpcrane.sweep(None, {1: [1.0]} | {bad: [1.0]})),
        (FileNotFoundError, lambda: dpcrane.Scenario.from_toml("no-such" + ESC * 300)),
    ]
    for exc, call in cases:
        with pytest.raises(exc) as e:
            call()
        short_line(e.value, limit=2500)
