"""The type stubs match the native module (mypy's stubtest), and the package is typed."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

import dpcrane

HERE = Path(__file__).resolve().parent


def test_package_is_typed():
    pkg = Path(dpcrane.__file__).parent
    for name in ("py.typed", "_dpcrane.pyi", "__init__.py", "plot.py"):
        assert (pkg / name).is_file(), name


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


def test_stubtest():
    pytest.importorskip("mypy")
    p = subprocess.run(
        [sys.executable, "-m", "mypy.stubtest", "dpcrane._dpcrane",
         "--allowlist", str(HERE / "stubtest_allowlist.txt")],
        capture_output=True, text=True, timeout=600,
    )
    assert p.returncode == 0, p.stdout + p.stderr
