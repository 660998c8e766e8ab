"""dpcrane.plot: the paper's figures and animations (headless, Agg). The example scripts
run in test_examples.py."""

from __future__ import annotations

import gc
import math
import os
import re
import sys

import numpy as np
import pytest

import dpcrane
import dpcrane.plot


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


# --- animate -------------------------------------------------------------------------

@pytest.fixture(scope="module")
def coarse_sim(paper, paper_plan):
    # Recorded every 20 ms: enough for a few frames per second, quick to render.
    return dpcrane.simulate(paper, paper_plan, record_every=20, settle=1.0)


def test_frame_indices_cover_the_record():
    from dpcrane.plot import _frame_indices

    t = np.arange(0, 10.0005, 0.001)
    idx = _frame_indices(t, fps=30, speed=1.0)
    assert idx[0] == 0 and idx[-1] == len(t) - 1
    assert len(idx) == 301
    # Frame k shows simulated time k * speed / fps (to the record's resolution).
    assert np.allclose(t[idx], np.arange(301) / 30, atol=1e-3)
    fast = _frame_indices(t, fps=30, speed=2.0)
    assert len(fast) == 151 and np.allclose(t[fast], np.arange(151) / 15, atol=1e-3)
    # A record shorter than one frame step still gives its first and last sample.
    assert list(_frame_indices(np.array([0.0, 0.01]), fps=1, speed=1)) == [0, 1]
    assert len(_frame_indices(np.zeros(0), fps=30, speed=1)) == 0


def test_crane_geometry_is_the_model_kinematics(paper_sim):
    # The hook reached from the trolley (x + l1 sin θ1, l1 cos θ1) and from the payload
    # back along the sling (x2 - l2 sin θ2, y2 - l2 cos θ2) is one point.
    from dpcrane.plot import _crane_geometry

    g = _crane_geometry(paper_sim)
    d = paper_sim.series
    l2 = paper_sim.scenario.crane.sling_length
    th2 = np.radians(d["theta2_deg"])
    assert np.allclose(g["hook_x"], d["x2"] - l2 * np.sin(th2), atol=1e-9, rtol=0)
    assert np.allclose(g["hook_y"], d["y2"] - l2 * np.cos(th2), atol=1e-9, rtol=0)
    sling = np.hypot(g["payload_x"] - g["hook_x"], g["payload_y"] - g["hook_y"])
    assert np.allclose(sling, l2, atol=1e-9, rtol=0)


def test_animate_returns_a_funcanimation_that_draws_the_crane(coarse_sim):
    pytest.importorskip("matplotlib")
    from matplotlib.animation import FuncAnimation

    from dpcrane.plot import _crane_geometry, _frame_indices

    anim = dpcrane.plot.animate(coarse_sim, fps=10, speed=2.0)
    assert isinstance(anim, FuncAnimation)
    g = _crane_geometry(coarse_sim)
    idx = _frame_indices(g["t"], 10, 2.0)
    frames = list(anim.new_frame_seq())
    assert len(frames) == len(idx)
    ax = anim._fig.axes[0]
    assert ax.yaxis_inverted()
    k = len(idx) // 2
    trolley, rope, sling, hook, payload, path, title = anim._func(k)
    i = idx[k]
    assert rope.get_xydata().tolist() == [[g["trolley_x"][i], 0.0], [g["hook_x"][i], g["hook_y"][i]]]
    assert sling.get_xydata()[1].tolist() == [g["payload_x"][i], g["payload_y"][i]]
    assert len(path.get_xdata()) == i + 1  # the trail: the payload's path so far
    assert f"t = {g['t'][i]:.2f} s" in title.get_text()
    assert len(ax.lines) > 0 and any(line.get_label() == "obstacle" for line in ax.lines)
    no_trail = dpcrane.plot.animate(coarse_sim, fps=10, speed=2.0, trail=False)
    assert len(no_trail._func(k)[5].get_xdata()) == 0
    # Neither was shown nor saved: matplotlib says so when they go.
    with pytest.warns(UserWarning, match="deleted without rendering"):
        del anim, no_trail
        gc.collect()


def test_animate_writes_a_gif_atomically(coarse_sim, tmp_path):
    pytest.importorskip("matplotlib")
    from PIL import Image

    from dpcrane.plot import _frame_indices

    out = tmp_path / "crane.GIF"  # the extension is case-insensitive
    out.write_bytes(b"old")
    os.chmod(out, 0o640)
    dpcrane.plot.animate(coarse_sim, out, fps=4, speed=4.0, dpi=30)
    assert out.read_bytes()[:6] in (b"GIF89a", b"GIF87a")
    with Image.open(out) as im:
        assert im.n_frames == len(_frame_indices(coarse_sim.series["t"], 4, 4.0))
    assert os.stat(out).st_mode & 0o777 == 0o640  # the replaced file's mode is kept
    assert sorted(os.listdir(tmp_path)) == ["crane.GIF"]  # no temporary file left
    new = tmp_path / "sub" / "new.gif"  # the directory is created, mode 0644
    dpcrane.plot.animate(coarse_sim, new, fps=2, speed=8.0, dpi=20)
    assert os.stat(new).st_mode & 0o777 == 0o644


def test_animate_failed_write_leaves_the_old_file(coarse_sim, tmp_path, monkeypatch):
    pytest.importorskip("matplotlib")
    from matplotlib import animation

    out = tmp_path / "crane.gif"
    out.write_bytes(b"precious")

    def boom(self):
        raise OSError("disk full")

    monkeypatch.setattr(animation.PillowWriter, "finish", boom)
    with pytest.raises(OSError, match="disk full"):
        dpcrane.plot.animate(coarse_sim, out, fps=2, speed=8.0, dpi=20)
    assert out.read_bytes() == b"precious"
    assert sorted(os.listdir(tmp_path)) == ["crane.gif"]


@pytest.mark.parametrize("kwargs, match", [
    (dict(fps=0), "fps = 0: must be a finite number > 0"),
    (dict(fps=-5), "fps = -5: must"),
    (dict(fps=math.nan), "fps = nan: must"),
    (dict(fps="30"), "fps = '30': must"),
    (dict(fps=True), "fps = True: must"),
    (dict(speed=0.0), "speed = 0.0: must be a finite number > 0"),
    (dict(speed=math.inf), "speed = inf: must"),
    (dict(path="crane.avi"), "crane.avi': the extension must be .gif or .mp4"),
    (dict(path="crane"), "crane': the extension must be .gif or .mp4"),
])
def test_animate_bad_arguments(coarse_sim, tmp_path, kwargs, match):
    if "path" in kwargs:
        kwargs["path"] = str(tmp_path / kwargs["path"])
    with pytest.raises(ValueError, match=re.escape(match)):
        dpcrane.plot.animate(coarse_sim, **kwargs)
    assert os.listdir(tmp_path) == []


def test_animate_needs_a_recorded_series(paper, paper_plan):
    sim = dpcrane.simulate(paper, paper_plan, record_every=0)
    with pytest.raises(ValueError, match="record_every"):
        dpcrane.plot.animate(sim)


def test_animate_mp4(coarse_sim, tmp_path, monkeypatch):
    pytest.importorskip("matplotlib")
    from matplotlib import animation

    out = tmp_path / "crane.mp4"
    if animation.writers.is_available("ffmpeg"):
        dpcrane.plot.animate(coarse_sim, out, fps=4, speed=4.0, dpi=40)
        assert out.read_bytes()[4:8] == b"ftyp"
    monkeypatch.setattr(animation.writers, "is_available", lambda name: False)
    with pytest.raises(RuntimeError, match="needs ffmpeg"):
        dpcrane.plot.animate(coarse_sim, tmp_path / "other.mp4")
    assert not (tmp_path / "other.mp4").exists()
