"""The GIL is released while the core works.

Deterministic, without clocks: during each test the interpreter's switch interval is set
to an hour, so the calling thread never hands the GIL over on its own. A helper thread
waits for a "ping" and then needs the GIL to count it. If a call held the GIL from start
to end, the helper could not count a ping sent just before it until after it returned:
the count read right after the call would not have moved, every time. A call that
releases the GIL lets the helper count while it runs; the call is repeated (a generous
budget of calls, not a time limit) until the helper has been scheduled during one.
"""

from __future__ import annotations

import sys
import threading

import numpy as np
import pytest

import dpcrane

# Calls tried before concluding the GIL is never released. A call that releases it
# lets the helper count as soon as the OS runs the helper during it; even a loaded
# machine does that within a few calls.
CALL_BUDGET = 200


class Helper(threading.Thread):
    """Counts pings; each count needs the GIL."""

    def __init__(self):
        super().__init__(daemon=True)
        self.count = 0
        self.ping = threading.Event()
        self.stop = False

    def run(self):
        while True:
            self.ping.wait()  # blocks without the GIL
            self.ping.clear()
            if self.stop:
                return
            self.count += 1


@pytest.fixture
def long_switch_interval():
    old = sys.getswitchinterval()
    sys.setswitchinterval(3600.0)
    yield
    sys.setswitchinterval(old)


def counted_during(fn) -> tuple[int, int]:
    """(pings counted while `fn` ran, calls made): calls `fn` until the helper counted
    a ping sent just before a call by the time that call returned, or CALL_BUDGET
    calls. With the long switch interval this thread keeps the GIL between sending the
    ping and entering `fn`, and from leaving `fn` to reading the count, so any count
    seen happened while `fn` ran."""
    h = Helper()
    h.start()
    try:
        for calls in range(1, CALL_BUDGET + 1):
            before = h.count
            h.ping.set()
            fn()
            grown = h.count - before
            if grown > 0:
                return grown, calls
        return 0, CALL_BUDGET
    finally:
        h.stop = True
        h.ping.set()
        # The helper needs the GIL to finish: let it go by blocking here.
        h.join()


def test_gil_released_during_sweep(paper, long_switch_interval):
    axes = {"crane.payload_mass": np.linspace(0.5, 3.0, 200)}
    grown, calls = counted_during(lambda: dpcrane.sweep(paper, axes, jobs=1))
    assert grown > 0, f"the helper thread never ran during {calls} sweeps: the GIL is held"


def test_gil_released_during_simulate(paper_plan, long_switch_interval):
    grown, calls = counted_during(
        lambda: dpcrane.simulate(plan=paper_plan, dt=1e-3, settle=2.0, record_every=0))
    assert grown > 0, f"the helper thread never ran during {calls} simulations: the GIL is held"


def test_a_call_that_holds_the_gil_is_detected(long_switch_interval):
    # The detector itself: a pure-Python loop holds the GIL throughout, so the helper
    # never counts during it (the same budget of calls).
    def busy():
        x = 0
        for i in range(20_000):
            x += i
        return x

    grown, calls = counted_during(busy)
    assert (grown, calls) == (0, CALL_BUDGET)
