"""dpcrane.plot and examples/paper_figures.py (headless, Agg)."""

from __future__ import annotations

import os
import subprocess
import sys

import pytest

import dpcrane
from conftest import REPO

PNG = b"\x89PNG\r\n\x1a\n"


def test_paper_figures_example_writes_four_pngs(tmp_path):
    pytest.importorskip("matplotlib")
    env = dict(os.environ, MPLBACKEND="Agg")
    env.pop("DISPLAY", None)
    p = subprocess.run([sys.executable, str(REPO / "examples" / "paper_figures.py"), str(tmp_path)],
                       capture_output=True, text=True, timeout=300, env=env)
    assert p.returncode == 0, p.stderr
    names = sorted(f.name for f in tmp_path.iterdir())
    assert names == ["figure2.png", "figure3.png", "figure4.png", "figure5.png"]
    for n in names:
        data = (tmp_path / n).read_bytes()
        assert data.startswith(PNG) and len(data) > 10_000, n


def test_figures_objects(paper_sim, tmp_path):
    pytest.importorskip("matplotlib")
    import dpcrane.plot as dplot

    figs = dplot.figures(paper_sim, outdir=tmp_path / "out", prefix="fig")
    assert len(figs) == 4
    assert [len(f.axes) for f in figs] == [4, 4, 2, 1]
    assert sorted(os.listdir(tmp_path / "out")) == ["fig2.png", "fig3.png", "fig4.png", "fig5.png"]
    path_ax = figs[3].axes[0]
    assert path_ax.yaxis_inverted()
    # θ2 panel: the simulated curve and the ±limit lines.
    theta2 = figs[0].axes[3]
    ys = sorted({float(line.get_ydata()[0]) for line in theta2.lines
                 if line.get_color() == "tab:red"})
    assert ys == [-2.0, 2.0]


def test_payload_path_with_boxes(paper):
    pytest.importorskip("matplotlib")
    import dpcrane.plot as dplot

    d = paper.replace(**{"task.obstacle_position": None, "task.obstacle_top": None}).to_dict()
    d["obstacles"] = [{"left": 0.3, "right": 0.5, "top": 1.4},
                      {"left": 0.9, "right": 1.1, "top": 1.9}]
    s = dpcrane.Scenario.from_dict(d)
    p = dpcrane.plan(s)
    ax = dplot.payload_path(plan=p)
    assert ax.yaxis_inverted() and len(ax.patches) == 2
    ax2 = dplot.payload_path(dpcrane.simulate(s, p), ax=ax, label="pd")
    assert ax2 is ax
    with pytest.raises(ValueError):
        dplot.payload_path()


def test_missing_matplotlib_message(monkeypatch, paper_sim):
    import dpcrane.plot as dplot

    monkeypatch.setitem(sys.modules, "matplotlib", None)
    with pytest.raises(ImportError, match=r"dpcrane\[plot\]"):
        dplot.figures(paper_sim)
