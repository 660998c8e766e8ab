"""The GIL is released while the core works."""

from __future__ import annotations

import threading
import time

import numpy as np

import dpcrane


class Counter(threading.Thread):
    """Counts as fast as it can while it holds the GIL."""

    def __init__(self):
        super().__init__(daemon=True)
        self.count = 0
        self.stop = False

    def run(self):
        while not self.stop:
            self.count += 1


def progress_during(fn):
    c = Counter()
    c.start()
    time.sleep(0.05)  # the thread is counting
    before = c.count
    t0 = time.perf_counter()
    fn()
    elapsed = time.perf_counter() - t0
    after = c.count
    c.stop = True
    c.join()
    return after - before, elapsed


def test_gil_released_during_sweep(paper):
    # A sweep of about half a second on one worker thread (the other core is left to
    # the counting Python thread); grown until it lasts long enough to tell.
    n = 100
    while True:
        axes = {"crane.payload_mass": np.linspace(0.5, 3.0, n)}
        grown, elapsed = progress_during(lambda: dpcrane.sweep(paper, axes, jobs=1))
        if elapsed > 0.4 or n >= 100_000:
            break
        n = int(n * max(2.0, 0.5 / max(elapsed, 1e-3)))
    assert elapsed > 0.1, "the sweep was too short to tell"
    # With the GIL held for the whole call the counter could not move at all.
    assert grown > 10_000, (grown, elapsed, n)


def test_gil_released_during_simulate(paper_plan):
    # A long, fine simulation (grown until it lasts long enough to tell: the simulator
    # keeps getting faster, so a fixed size would not stay long enough).
    dt = 2e-4
    while True:
        grown, elapsed = progress_during(
            lambda: dpcrane.simulate(plan=paper_plan, dt=dt, settle=20.0, record_every=0))
        if elapsed > 0.2 or dt < 1e-6:
            break
        dt /= 4
    assert elapsed > 0.05
    assert grown > 1_000, (grown, elapsed)
