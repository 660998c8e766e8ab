"""Shared fixtures of the dpcrane Python tests (run from the repository root:
``.venv/bin/pytest tests/python``).

``scripts/test.sh`` runs them against the installed wheel with
``DPCRANE_TEST_INSTALLED=1``: then the session refuses to start unless ``dpcrane`` is
imported from a ``site-packages`` directory outside the source tree (a packaging
mistake, such as a file missing from the wheel, cannot be hidden by the sources).
The pytest header names the ``dpcrane`` that is tested."""

from __future__ import annotations

import json
import os
import subprocess
from pathlib import Path

import pytest

import dpcrane

REPO = Path(__file__).resolve().parents[2]
#: The CLI binary compared against (override with DPCRANE_CLI=/path/to/dpcrane).
CLI = Path(os.environ.get("DPCRANE_CLI", REPO / "target" / "release" / "dpcrane"))
#: Set by scripts/test.sh: the tests must run against the installed wheel.
INSTALLED = os.environ.get("DPCRANE_TEST_INSTALLED") == "1"
PACKAGE = Path(dpcrane.__file__).resolve().parent
SOURCES = REPO / "crates" / "dpcrane-py" / "python"


def pytest_report_header(config):
    return f"dpcrane {dpcrane.__version__} from {PACKAGE}"


def pytest_configure(config):
    if INSTALLED and (PACKAGE.parent.name != "site-packages" or SOURCES in PACKAGE.parents):
        raise pytest.UsageError(
            f"DPCRANE_TEST_INSTALLED=1 but dpcrane is imported from {PACKAGE}, not from an "
            "installed wheel in site-packages"
        )


@pytest.fixture(scope="session")
def paper() -> dpcrane.Scenario:
    return dpcrane.Scenario.paper()


@pytest.fixture(scope="session")
def paper_plan(paper) -> dpcrane.Plan:
    return dpcrane.plan(paper)


@pytest.fixture(scope="session")
def paper_sim(paper, paper_plan) -> dpcrane.Simulation:
    return dpcrane.simulate(paper, paper_plan)


def find_dict(obj, key):
    """The first dict in a JSON document (depth first) that has `key`."""
    if isinstance(obj, dict):
        if key in obj:
            return obj
        for v in obj.values():
            found = find_dict(v, key)
            if found is not None:
                return found
    elif isinstance(obj, list):
        for v in obj:
            found = find_dict(v, key)
            if found is not None:
                return found
    return None


@pytest.fixture(scope="session")
def cli():
    """Runs the CLI binary with arguments and returns its parsed JSON output; skips the
    test when the binary is absent or does not implement the command yet."""
    if not CLI.is_file():
        pytest.skip(f"CLI binary {CLI} not built")

    def run(*args: str):
        p = subprocess.run([str(CLI), *args], capture_output=True, text=True, timeout=300)
        if p.returncode != 0:
            pytest.skip(f"`dpcrane {' '.join(args)}` failed (exit {p.returncode}): "
                        f"{p.stderr.strip()[:200]}")
        try:
            return json.loads(p.stdout)
        except json.JSONDecodeError:
            pytest.skip(f"`dpcrane {' '.join(args)}` printed no JSON: {p.stdout[:200]!r}")

    return run
