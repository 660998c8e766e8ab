"""docs/robustness.md recomputed: the Robustness table (every row, from
``benches/python/robustness.py``'s functions) and the shapers' table (from
``benches/python/shapers.py``). A default change that moves one of their numbers fails here
instead of leaving the page wrong; rewrite the page with the commands it documents."""
from __future__ import annotations

import sys

import pytest

from conftest import REPO

sys.path.insert(0, str(REPO / "benches" / "python"))

import robustness  # noqa: E402
import shapers  # noqa: E402

DOC = REPO / "docs" / "robustness.md"


def _table(header: str):
    """The lines of the page's Markdown table whose header line is ``header``."""
    lines = DOC.read_text(encoding="utf-8").splitlines()
    i = lines.index(header)
    out = []
    for line in lines[i:]:
        if not line.startswith("|"):
            break
        out.append(line)
    return out


@pytest.fixture(scope="module")
def methods():
    return robustness.methods()


def test_robustness_table_is_the_scripts(methods):
    page = _table(robustness.HEADER)
    want = robustness.markdown([robustness.evaluate(m) for m in methods]).splitlines()
    assert len(page) == len(want) == 2 + 6
    for got, line in zip(page, want):
        assert got == line


def test_the_readme_table_is_the_pages():
    # The README's Robustness table is the page's (which the test above recomputes).
    lines = (REPO / "README.md").read_text(encoding="utf-8").splitlines()
    i = lines.index(robustness.HEADER)
    readme = []
    for line in lines[i:]:
        if not line.startswith("|"):
            break
        readme.append(line)
    assert readme == _table(robustness.HEADER)


def test_the_plot_is_written(methods, tmp_path):
    pytest.importorskip("matplotlib")
    out = tmp_path / "robustness.png"
    robustness.plot(str(out), methods)
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert (REPO / "docs" / "figures" / "robustness.png").exists()
    assert "figures/robustness.png" in DOC.read_text(encoding="utf-8")


def test_shapers_table_is_the_scripts():
    page = _table(shapers.TABLE_HEADER)
    want = shapers.table().splitlines()
    assert page == want


def test_shapers_text_quotes_the_scripts_durations():
    text = " ".join(DOC.read_text(encoding="utf-8").split())
    (_, paper), (_, flat) = shapers.cases()
    t_paper = shapers.sequential_move(paper, "zvd").duration
    t_flat = shapers.sequential_move(flat, "zvd").duration
    assert f"The sequential ZVD move takes {t_paper:.3f} s on the paper scenario" in text
    assert (f"it takes {t_flat:.3f} s, the issue's {t_flat - shapers.RAMP:.3f} s (4 s of bang-bang"
            in text)
    assert f"the {shapers.RAMP * 1e3:g} ms of its smoothstep" in text
