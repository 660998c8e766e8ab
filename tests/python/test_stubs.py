"""The type stubs match the native module (mypy's stubtest), and the package is typed."""

from __future__ import annotations

import importlib.metadata
import importlib.util
import os
import subprocess
import sys
from pathlib import Path

import pytest

import dpcrane
from conftest import INSTALLED

HERE = Path(__file__).resolve().parent
CI = os.environ.get("CI", "").lower() in ("1", "true", "yes")
#: The files the wheel must ship in the package (typing: PEP 561 marker and the stubs).
SHIPPED = ("__init__.py", "_frames.py", "plot.py", "distributed.py", "py.typed", "_dpcrane.pyi")


def test_package_is_typed():
    pkg = Path(dpcrane.__file__).parent
    for name in SHIPPED:
        assert (pkg / name).is_file(), name


def test_extension_is_built_for_the_stable_abi():
    # abi3-py39: one extension (and wheel) for every CPython >= 3.9.
    if sys.platform == "win32":
        pytest.skip("the .abi3 suffix is a POSIX naming")
    assert Path(dpcrane._dpcrane.__file__).name == "_dpcrane.abi3.so"


def test_installed_wheel_ships_the_typing_files():
    """The installed distribution's RECORD lists the stubs and py.typed next to the
    extension (what `pip install dpcrane-*.whl` put into site-packages)."""
    if not INSTALLED:
        pytest.skip("run against an installed wheel (scripts/test.sh sets DPCRANE_TEST_INSTALLED=1)")
    files = {str(f).replace(os.sep, "/") for f in importlib.metadata.files("dpcrane") or []}
    for name in SHIPPED + ("_dpcrane.abi3.so",):
        assert f"dpcrane/{name}" in files, (name, sorted(files))
    pkg = Path(dpcrane.__file__).resolve().parent
    assert pkg.parent.name == "site-packages"
    for name in SHIPPED:
        assert (pkg / name).is_file(), name
    wheel = importlib.metadata.distribution("dpcrane").read_text("WHEEL") or ""
    assert "Tag: cp39-abi3-" in wheel, wheel


def test_public_objects_have_docstrings():
    import dpcrane.plot

    names = [n for n in dpcrane.__all__ if not n.isupper() and not n.startswith("__")]
    for n in names:
        assert getattr(dpcrane, n).__doc__, n
    for cls in (dpcrane.Scenario, dpcrane.Plan, dpcrane.Simulation, dpcrane.Section,
                dpcrane.InfeasibleError, dpcrane.DivergedError):
        assert cls.__doc__, cls.__name__
        for attr, value in vars(cls).items():  # methods and getters
            if not attr.startswith("_"):
                assert getattr(value, "__doc__", None), f"{cls.__name__}.{attr}"
    for n in dpcrane.plot.__all__:
        assert getattr(dpcrane.plot, n).__doc__, n


def _need_mypy() -> None:
    if importlib.util.find_spec("mypy") is None:
        if CI:
            pytest.fail("mypy is not installed: scripts/test.sh installs it for the stub test")
        pytest.skip("mypy not installed")


def test_package_type_checks(tmp_path):
    """mypy accepts the package's inline annotations against the stubs (optional imports
    such as pyarrow need not be installed)."""
    _need_mypy()
    p = subprocess.run(
        [sys.executable, "-m", "mypy", "--ignore-missing-imports", "-p", "dpcrane"],
        capture_output=True, text=True, timeout=600, cwd=tmp_path,
    )
    assert p.returncode == 0, p.stdout + p.stderr


def test_stubtest(tmp_path):
    _need_mypy()
    p = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "dpcrane._dpcrane",
         "--allowlist", str(HERE / "stubtest_allowlist.txt")],
        capture_output=True, text=True, timeout=600, cwd=tmp_path,
    )
    assert p.returncode == 0, p.stdout + p.stderr


USER_SCRIPT = '''
import numpy as np
import dpcrane

s = dpcrane.Scenario.paper()
tab = dpcrane.sweep(s, {"crane.payload_mass": [0.5, 1.0]})
t: np.ndarray = tab["transport_time"]
n: int = dpcrane.sweep(s, {"crane.payload_mass": [0.5, 1.0]}, out="sweep.csv")
frame = dpcrane.sweep(s, {}, as_frame=True)
mc = dpcrane.sweep(s, {}, simulate=True, samples=10, seed=1,
                   distributions={"plant.sling_length": "uniform(0.3,0.5)"})
stats = dpcrane.summary(mc)
print(t.mean(), n, frame, stats["within_share"], mc["within_limits"].sum())
'''

BAD_SCRIPT = '''
import dpcrane

n = dpcrane.sweep(None, {}, out="sweep.csv")
n["transport_time"]
'''


def test_user_script_indexes_a_sweep_table(tmp_path):
    """mypy types ``dpcrane.sweep``'s result from its arguments: a user script that
    indexes the table type-checks, and indexing the row count of ``out=`` does not."""
    _need_mypy()
    for name, text, ok in (("user.py", USER_SCRIPT, True), ("bad.py", BAD_SCRIPT, False)):
        (tmp_path / name).write_text(text)
        p = subprocess.run(
            [sys.executable, "-m", "mypy", "--strict", "--ignore-missing-imports", name],
            capture_output=True, text=True, timeout=600, cwd=tmp_path,
        )
        assert (p.returncode == 0) == ok, (name, p.stdout + p.stderr)
        if not ok:
            assert '"int" is not indexable' in p.stdout, p.stdout
