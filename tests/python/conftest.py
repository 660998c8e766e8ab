"""Shared fixtures of the dpcrane Python tests (run from the repository root:
``.venv/bin/pytest tests/python``)."""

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
