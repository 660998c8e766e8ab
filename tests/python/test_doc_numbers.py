"""Numbers in the text of the docs recomputed: every figure a page states as a result of
the code (a T*, a usage, a residual, a count, a ratio) is formatted here from a fresh
computation with the installed ``dpcrane`` exactly as the page prints it, so a default
change that moves one fails this file instead of leaving the page wrong. Wall-clock and
instruction-count figures are measurements: the pages name the bench or script that
produces them, and they are not checked here. Numbers that only a Rust test measures are
asserted there (``common::assert_doc_says``)."""
from __future__ import annotations

import functools
import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest

import dpcrane

REPO = Path(__file__).resolve().parents[2]
DOCS = REPO / "docs"


def _squash(text: str) -> str:
    return " ".join(text.split())


@functools.lru_cache(maxsize=None)
def _page(page: str) -> str:
    path = REPO / page if "/" in page else DOCS / page
    return _squash(path.read_text(encoding="utf-8"))


def _says(page: str, *texts: str) -> None:
    """Each text occurs on the page (whitespace squashed, so line breaks do not matter)."""
    for text in texts:
        assert _squash(text) in _page(page), f"{page} does not say: {text}"


def _rows_of(page: str, header: str):
    """The body rows of the Markdown table whose header line (stripped) starts with
    ``header``, as lists of stripped cells (tables in lists are indented)."""
    lines = (DOCS / page).read_text(encoding="utf-8").splitlines()
    i = next(k for k, l in enumerate(lines) if l.strip().startswith(header))
    out = []
    for line in lines[i + 2:]:
        line = line.strip()
        if not line.startswith("|"):
            break
        out.append([c.strip() for c in line.strip("|").split("|")])
    return out


@functools.lru_cache(maxsize=None)
def _paper_plan():
    return dpcrane.plan(dpcrane.Scenario.paper())


@functools.lru_cache(maxsize=None)
def _paper_sim(controller: str):
    return dpcrane.simulate(dpcrane.Scenario.paper(), _paper_plan(), controller=controller)


# --- docs/paper.md ----------------------------------------------------------------------


def test_paper_md_plan_table_and_usages():
    p = _paper_plan()
    t, ts, u = p.transport_time, p.obstacle_time, p.usage
    _says(
        "paper.md",
        f"| transport time T* | 9.4147 s | **{t:.4f} s** ({t:.6f}, bracket "
        f"[{p.infeasible_below:.6f}, {t:.6f}]) |",
        f"| obstacle time ts | 4.4045 s | **{ts:.4f} s** |",
        f"| ts / T* | {4.4045 / 9.4147:.6f} | {ts / t:.6f} (= s₁₅⁻¹(0.6/1.5), independent of T) |",
        f"| active constraint | – | trolley velocity (usage {u['trolley_velocity']:.5f}) |",
        f"| feasibility checks | – | {p.feasibility_checks} (bisection on [0, 20] to δ = 1e-4) |",
        "the usage of every limit at T*: "
        + ", ".join(f"{k.replace('_', ' ')} {v:.4f}" for k, v in u.items())
        + ".",
        f"Evidence that {t:.4f} s is right",
        f"The paper's ts/T* = {4.4045 / 9.4147:.6f} is not the exact crossing ratio {ts / t:.6f}",
    )
    assert p.active_constraint == "trolley_velocity"


def test_paper_md_baseline_hypotheses():
    spec = importlib.util.spec_from_file_location("baseline", REPO / "benches/python/baseline.py")
    baseline = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(baseline)
    p = _paper_plan()
    cases = baseline.paper_discrepancy()
    exact, payload, no_hook, constant_rope = cases
    # "the same T* to the last bit and the same usages to 4e-13"
    assert exact["transport_time"] == p.transport_time
    worst = max(abs(exact["usage"][k] - v) for k, v in p.usage.items())
    assert f"{worst:.0e}" == "4e-13", worst
    d = payload["transport_time"] - baseline.PAPER_T
    _says(
        "paper.md",
        "the same T* to the last bit and the same usages to 4e-13",
        f"gives T* = {payload['transport_time']:.4f} s ({d:.4f} s from the paper's, the closest of all)",
        f"dropping the hook term of (21) gives {no_hook['transport_time']:.4f} s",
        f"ignoring the rope motion in the maps gives {constant_rope['transport_time']:.4f} s",
    )
    assert min(cases[1:], key=lambda c: abs(c["minus_paper"])) is payload


def _floor(v: float, digits: int) -> str:
    """``v`` cut (not rounded) to ``digits`` decimals: a page that says 0.49999 for a peak
    just under 0.5 does not call it 0.50000."""
    return f"{math.floor(v * 10**digits) / 10**digits:.{digits}f}"


def _e(v: float, digits: int = 1) -> str:
    """``v`` in the pages' short exponent form: 7.1e-4, 1.2e-5."""
    mantissa, exp = f"{v:.{digits}e}".split("e")
    return f"{mantissa}e{int(exp)}"


def _mm(v: float, digits: int) -> str:
    return f"{v * 1e3:.{digits}f} mm"


def test_paper_md_closed_loop_table():
    pd, ff, pr = (_paper_sim(c).metrics for c in ("pd", "flatness_pd", "prescribed"))

    def pair(m, a, b, d):
        return f"{m[a]:.{d}f}° / {m[b]:.{d}f}°"

    _says(
        "paper.md",
        f"| final trolley error | {_mm(pd['final_trolley_error'], 2)} | "
        f"{_mm(ff['final_trolley_error'], 4)} | {pr['final_trolley_error']:g} |",
        f"| max trolley tracking error | {_mm(pd['max_trolley_tracking_error'], 1)} | "
        f"{_mm(ff['max_trolley_tracking_error'], 3)} | {pr['max_trolley_tracking_error']:g} |",
        "| max hook / payload swing | "
        + " | ".join(pair(m, "max_hook_swing_deg", "max_payload_swing_deg", 2) for m in (pd, ff, pr))
        + " |",
        "| max hook / payload swing rate | "
        + " | ".join(
            f"{m['max_hook_swing_rate_deg']:.2f} / {m['max_payload_swing_rate_deg']:.2f} °/s"
            for m in (pd, ff, pr)
        )
        + " |",
        f"| residual hook / payload swing (5 s) | "
        f"{pair(pd, 'residual_hook_swing_deg', 'residual_payload_swing_deg', 3)} | "
        f"{pair(ff, 'residual_hook_swing_deg', 'residual_payload_swing_deg', 4)} | "
        f"{pair(pr, 'residual_hook_swing_deg', 'residual_payload_swing_deg', 4)} |",
        f"| max trolley velocity / acceleration | {pd['max_trolley_velocity']:.3f} m/s / "
        f"{pd['max_trolley_acceleration']:.3f} m/s² | {_floor(ff['max_trolley_velocity'], 5)} / "
        f"{ff['max_trolley_acceleration']:.3f} | {_floor(pr['max_trolley_velocity'], 5)} / "
        f"{pr['max_trolley_acceleration']:.3f} |",
        "| max trolley / hoist force | "
        + " | ".join(f"{m['max_trolley_force']:.2f} N / {m['max_hoist_force']:.1f} N" for m in (pd, ff, pr))
        + " |",
        f"| clearance over the obstacle top | +{_mm(pd['min_obstacle_clearance'], 2)} | "
        f"+{_mm(ff['min_obstacle_clearance'], 3)} | +{_mm(pr['min_obstacle_clearance'], 3)} |",
        # the text under the table
        f"lags the reference by up to {pd['max_trolley_tracking_error'] * 1e3:.0f} mm",
        f"overshoots the 2° limit ({pd['max_payload_swing_deg']:.2f}°)",
        f"overshoots vmax ({pd['max_trolley_velocity']:.3f} m/s), and "
        f"{pd['residual_payload_swing_deg']:.2f}° of swing is left after T*",
    )
    ratio = pd["max_trolley_tracking_error"] / ff["max_trolley_tracking_error"]
    assert round(math.log10(ratio)) == 3, ratio
    _says("paper.md", "the tracking is 1000× tighter")


def test_paper_md_prescribed_run():
    sim = _paper_sim("prescribed")
    s = sim.series
    worst = max(
        np.max(np.abs(s["theta1_deg"] - s["theta1_r_deg"])),
        np.max(np.abs(s["theta2_deg"] - s["theta2_r_deg"])),
    )
    m = sim.metrics
    _says(
        "paper.md",
        f"reproduces the planned angles within {worst:.3f}° and leaves "
        f"{m['residual_payload_swing_deg']:.3f}° residual swing",
        f"the trolley velocity it needs peaks at {_floor(m['max_trolley_velocity'], 5)} m/s",
    )


# --- docs/lqr.md ------------------------------------------------------------------------


def test_lqr_md_measured_table():
    paper = dpcrane.Scenario.paper()
    fixed = paper.replace(**{"planner.method": "optimal", "planner.optimal.hoist": "fixed"})
    for label, s in (("polynomial", paper), ("optimal, fixed hoist", fixed)):
        p = _paper_plan() if s is paper else dpcrane.plan(s)
        for c in ("flatness_pd", "lqr"):
            m = (_paper_sim(c) if s is paper else dpcrane.simulate(s, p, controller=c)).metrics
            _says(
                "lqr.md",
                f"| {label} | {c} | {m['max_trolley_velocity']:.6f} | "
                f"{m['max_payload_swing_deg']:.4f} | {m['max_payload_swing_rate_deg']:.3f} | "
                f"{_e(m['residual_hook_swing_deg'])} | {_e(m['residual_payload_swing_deg'])} | "
                f"{_e(m['max_trolley_tracking_error'])} |",
            )


def test_lqr_md_weights():
    s = dpcrane.Scenario.paper()
    k = s.to_dict()["control"]
    # Bryson: 1 cm of trolley error costs q_x (0.01 m)^2, like r_x F^2 of force; a swing
    # angle costs the same as 1 cm when q_theta theta^2 = q_x (0.01 m)^2.
    force = math.sqrt(k["lqr_q_trolley"] * 0.01**2 / k["lqr_r_trolley"])
    angle = math.degrees(math.sqrt(k["lqr_q_trolley"] / k["lqr_q_payload_swing"]) * 0.01)
    assert k["lqr_q_hook_swing"] == k["lqr_q_payload_swing"]
    _says(
        "lqr.md",
        f"penalize 1 cm of trolley error like {force:.1f} N of trolley force and "
        f"{angle:.2f}° of swing like the same force",
    )
    # A 10x smaller trolley force weight overshoots the trolley velocity limit.
    loose = s.replace(**{"control.lqr_r_trolley": k["lqr_r_trolley"] / 10})
    m = dpcrane.simulate(loose, _paper_plan(), controller="lqr").metrics
    over = m["max_trolley_velocity"] - s.to_dict()["limits"]["trolley_velocity"]
    _says("lqr.md", f"overshoots the 0.5 m/s trolley limit by {_e(over, 0)} m/s")


# --- docs/single.md ---------------------------------------------------------------------


@functools.lru_cache(maxsize=None)
def _single():
    s = dpcrane.Scenario.paper().replace(**{"crane.model": "single"})
    return s, dpcrane.plan(s)


def test_single_md_measured_table_and_runs():
    s, p = _single()
    d = _paper_plan()
    u, ud = p.usage, d.usage
    _says(
        "single.md",
        f"| T* (s) | {p.transport_time:.6f} | {d.transport_time:.6f} |",
        f"| active constraint | {p.active_constraint} ({u[p.active_constraint]:.6f}) | "
        f"{d.active_constraint} |",
        f"| usage payload_swing / payload_swing_rate | {u['payload_swing']:.4f} / "
        f"{u['payload_swing_rate']:.4f} | {ud['payload_swing']:.4f} / {ud['payload_swing_rate']:.4f} |",
    )
    m = dpcrane.simulate(s, p, controller="prescribed", settle=10.0).metrics
    lim = s.to_dict()["limits"]
    assert m["max_trolley_velocity"] <= lim["trolley_velocity"]
    assert m["max_trolley_acceleration"] <= lim["trolley_acceleration"]
    _says(
        "single.md",
        f"max |θ| = {m['max_payload_swing_deg']:.4f}° (limit 2°), max |θ̇| = "
        f"{m['max_payload_swing_rate_deg']:.4f}°/s (limit 5°/s)",
        f"The residual swing is {_e(m['residual_payload_swing_deg'])}°, against the required < 0.02°",
    )
    pd, ff = (dpcrane.simulate(s, p, controller=c).metrics for c in ("pd", "flatness_pd"))
    _says(
        "single.md",
        f"residual swing is {pd['residual_payload_swing_deg']:.4f}° with `pd` and "
        f"{_e(ff['residual_payload_swing_deg'])}° with `flatness_pd`",
    )
    # 1 N of wind: the mean swing after T* over a 40 s settle, and the static lean.
    wind = s.replace(**{"plant.wind_force": 1.0})
    sim = dpcrane.simulate(wind, p, controller="flatness_pd", settle=40.0)
    th = sim.series["theta2_deg"][sim.series["t"] >= p.transport_time]
    crane = s.to_dict()["crane"]
    lean = math.degrees(math.atan(1.0 / (crane["payload_mass"] * crane["gravity"])))
    _says(
        "single.md",
        f"the mean swing after T* is {np.mean(th):.3f}° against the static lean "
        f"atan(F/(m2 g)) = {lean:.3f}°",
    )
    gusts = wind.replace(**{"plant.gust_intensity": 0.5, "plant.seed": 3})
    ff, lqr = (
        dpcrane.simulate(gusts, p, controller=c).metrics["residual_payload_swing_amplitude_deg"]
        for c in ("flatness_pd", "lqr")
    )
    _says(
        "single.md",
        f"the residual swing amplitude is {ff:.2f}° with `flatness_pd` and {lqr:.2f}° with `lqr`",
    )


def test_single_md_double_pendulum_converges_to_the_single():
    base = dpcrane.Scenario.paper().replace(**{"search.tolerance": 1e-9})
    t_single = dpcrane.plan(base.replace(**{"crane.model": "single"})).transport_time
    rows = _rows_of("single.md", "| ε | difference (s) |")
    assert [r[0] for r in rows] == ["1e-1", "1e-2", "1e-3", "1e-4"]
    for eps, diff in rows:
        e = float(eps)
        t = dpcrane.plan(base.replace(**{"crane.hook_mass": e, "crane.sling_length": e})).transport_time
        assert diff == _e(abs(t - t_single)), (eps, diff, t - t_single)


def test_single_md_step_refusals_are_the_diverging_runs():
    # "On 72 runs (payload 0.02-0.5 kg as crane or plant mass, pd, flatness_pd, lqr) and on
    # large trolley, hoist and swing damping, the refusals are exactly the runs that
    # diverged": force caps of 1e300 N skip the step check on the same, still linear, loop.
    s, p = _single()
    caps = {"control.max_trolley_force": 1e300, "control.max_hoist_force": 1e300}

    def outcome(sc, plan, c):
        try:
            dpcrane.simulate(sc, plan, controller=c)
            return "ok"
        except dpcrane.DivergedError:
            return "diverged"
        except ValueError as e:
            assert "dt = 0.001: must be below" in str(e), e
            return "refused"

    cases = []
    for m in np.linspace(0.02, 0.5, 12):
        for where in ("crane", "plant"):
            sc = s.replace(**{f"{where}.payload_mass": float(m)})
            cases.append((sc, dpcrane.plan(sc) if where == "crane" else p))
    n = 0
    for sc, plan in cases:
        for c in ("pd", "flatness_pd", "lqr"):
            a, b = outcome(sc, plan, c), outcome(sc.replace(**caps), plan, c)
            assert (a == "refused") == (b == "diverged"), (sc.to_dict()["crane"], c, a, b)
            n += 1
    assert n == 72
    _says("single.md", f"On {n} runs (payload 0.02–0.5 kg as crane or plant mass")
    refused = 0
    for field in ("trolley_damping", "hoist_damping", "swing_damping"):
        for v in (1e4, 1e5):
            sc = s.replace(**{f"plant.{field}": v})
            for c in ("pd", "flatness_pd", "lqr"):
                a, b = outcome(sc, p, c), outcome(sc.replace(**caps), p, c)
                assert (a == "refused") == (b == "diverged"), (field, v, c, a, b)
                refused += a == "refused"
    assert refused > 0


# --- docs/montecarlo.md -----------------------------------------------------------------


def test_montecarlo_md_summary_block():
    # The page's `--summary` block: 1000 samples, seed 1, flatness_pd (the numbers are for
    # those samples, so all 1000 run).
    table = dpcrane.sweep(
        dpcrane.Scenario.paper(), {}, simulate=True, controller="flatness_pd", samples=1000,
        seed=1, distributions={"crane.sling_length": "uniform(0.3,0.5)",
                               "crane.payload_mass": "uniform(0.5,5)"},
    )
    st = dpcrane.summary(table)
    _says(
        "montecarlo.md",
        f"summary of {st['points']} points: {st['within_limits']} within every limit "
        f"({100 * st['within_share']:.1f} %)",
    )
    for name in ("max_payload_swing_deg", "residual_payload_swing_deg", "max_trolley_velocity"):
        c = st["columns"][name]
        cells = [str(c["count"])] + [f"{c[k]:.6g}" for k in ("mean", "p50", "p95", "p99", "max")]
        _says("montecarlo.md", f"{name} " + " ".join(cells))


# --- docs/duration.md (its paper table is tests/python/test_doc_tables.py) ---------------


def test_duration_md_fixed_hoist_figures():
    paper = dpcrane.Scenario.paper()
    fixed = paper.replace(**{"planner.method": "optimal", "planner.optimal.hoist": "fixed"})
    star = dpcrane.plan(fixed)
    t = star.transport_time

    def usage(d):
        return max(dpcrane.plan(fixed, duration=d).usage.values())

    _says(
        "duration.md",
        f"the polynomial searched T* is {_paper_plan().transport_time:.4f} s, the optimal one "
        f"with `planner.optimal.hoist = \"fixed\"` {t:.4f} s.",
        f"(paper scenario, fixed hoist: 5.62 s planned 0.99964 at its first candidate, now "
        f"{usage(5.62):.5f}, and 5.61 s {usage(5.61):.5f})",
        f"At the searched optimal T* = {t:.4f} s the fixed-duration plan has a largest usage of "
        f"{usage(t):.5f} (σ chosen at T* itself; the searched plan's is "
        f"{max(star.usage.values()):.6f}), and 5.53 s plans too ({usage(5.53):.5f})",
    )
    with pytest.raises(dpcrane.InfeasibleError) as e:
        dpcrane.plan(fixed, duration=5.0)
    assert e.value.reason == "duration" and e.value.upper == 5.0
    _says(
        "duration.md",
        "$ dpcrane plan --method optimal --set planner.optimal.hoist=fixed --duration 5\n"
        f"dpcrane: {e.value}",
    )


# --- docs/plant.md (its test figures are asserted by crates/dpcrane-core/tests/plant.rs) --


def test_plant_md_damping_pole():
    s = dpcrane.Scenario.paper().replace(**{"plant.trolley_damping": 1e5})
    with pytest.raises(ValueError) as e:
        dpcrane.simulate(s, _paper_plan(), controller="pd")
    pole = float(str(e.value).split("closed-loop pole ")[1].split(" ")[0])
    # The fast trolley pole: the damping over the trolley mass (the Schur complement on x).
    assert pole == -1e5 / s.to_dict()["crane"]["trolley_mass"], e.value
    _says(
        "plant.md",
        f"(the trolley's −cx / m, −{-pole:g} 1/s at `trolley_damping = 1e5` on the paper's "
        "crane, against the real-axis bound |λ dt| = 2.785)",
    )


# --- docs/cli.md (its console blocks run in tests/python/test_examples.py) ---------------


def _run_cli(*args: str, cwd=None) -> str:
    from conftest import CLI

    if not CLI.is_file():
        pytest.skip(f"CLI binary {CLI} not built")
    import subprocess

    p = subprocess.run([str(CLI), *args], capture_output=True, text=True, timeout=300, cwd=cwd)
    assert p.returncode == 0, p.stderr
    return p.stdout


def test_cli_md_trajectory_rows_and_the_marked_limit(tmp_path):
    _run_cli("plan", "--trajectory", "traj.csv", cwd=tmp_path)
    rows = (tmp_path / "traj.csv").read_text().splitlines()[1:]
    _says("cli.md", f"one row per sample time from 0 to T*; {len(rows)} rows for the paper's scenario")
    table = _run_cli("simulate")
    m = _paper_sim("pd").metrics["max_payload_swing_deg"]
    mark = f"{m:.6f} deg  > limit 2 deg (limits.payload_swing_deg)"
    assert _squash(f"max_payload_swing_deg {mark}") in _squash(table), table
    _says("cli.md", f"e.g. `{mark}`")
