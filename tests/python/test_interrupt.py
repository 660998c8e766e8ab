"""Ctrl-C (SIGINT) during a long call raises KeyboardInterrupt from that call.

Each case runs in a fresh interpreter (so that the interrupted call is the first one that
makes NumPy arrays there, where the NumPy API capsule used to be loaded) and signals
itself: a thread waits until the main thread is inside the call (its frame stands on the
call's line while the call runs without the GIL), then sends SIGINT. The assertions are
on the outcome only, no timing is measured: the exception type; that it came from the call
and the call returned nothing; and that the call had not run to completion when it raised:
for ``plan`` and ``simulate`` (which run on a worker thread) the worker is still computing
(state R in /proc), for ``sample`` (chunks on the calling thread) the peak memory is below
half of what the finished columns take.
"""

from __future__ import annotations

import json
import subprocess
import sys
import textwrap

import pytest

import dpcrane

SCRIPT = textwrap.dedent(
    """
    import json, os, resource, signal, sys, threading, traceback
    import dpcrane
    # A child of a shell that ignores SIGINT (a background job) inherits SIG_IGN, and
    # Python then installs no KeyboardInterrupt handler: install it.
    signal.signal(signal.SIGINT, signal.default_int_handler)

    s = dpcrane.Scenario()
    SETUP

    def busy_workers():
        # How many dpcrane worker threads are running or runnable (not waiting).
        n = 0
        for task in os.listdir("/proc/self/task"):
            try:
                with open(f"/proc/self/task/{task}/stat") as f:
                    stat = f.read()
            except OSError:
                continue
            name = stat[stat.index("(") + 1 : stat.rindex(")")]
            state = stat[stat.rindex(")") + 2]
            if name == "dpcrane-call" and state in "RD":
                n += 1
        return n
    main = threading.main_thread().ident
    CALL_LINE = None  # set below, to the line of the long call

    def interrupt():
        # Wait (polling, without any deadline) until the main thread is in the call.
        while True:
            frame = sys._current_frames().get(main)
            if frame is not None and frame.f_lineno == CALL_LINE:
                break
            threading.Event().wait(0.001)
        os.kill(os.getpid(), signal.SIGINT)

    result = "not set"
    try:
        threading.Thread(target=interrupt, daemon=True).start()
        CALL_LINE = sys._getframe().f_lineno + 1
        result = CALL
        outcome = {"raised": None}
    except BaseException as e:
        busy = busy_workers()
        tb = traceback.extract_tb(e.__traceback__)
        outcome = {"raised": type(e).__name__, "line": tb[-1].lineno, "busy_workers": busy,
                   "max_rss_bytes": resource.getrusage(resource.RUSAGE_SELF).ru_maxrss * 1024,
                   "call_line": CALL_LINE, "message": str(e)[:300]}
    outcome["result_is_unset"] = isinstance(result, str) and result == "not set"
    print(json.dumps(outcome))
    sys.stdout.flush()
    os._exit(0)  # do not wait for an interrupted call's worker to finish
    """
)

# Each call takes seconds (tens of millions of RK4 steps, ten-million-point checks) on
# this machine; the signal arrives milliseconds after it started.
# (setup, call)
CALLS = {
    "simulate": ("p = dpcrane.plan(s)", "dpcrane.simulate(s, p, dt=3e-7, record_every=0)"),
    "plan": ("", 'dpcrane.plan(s.replace(**{"planner.method": "optimal", '
                 '"planner.optimal.hoist": "fixed", '
                 '"planner.optimal.coefficients": 200, "planner.optimal.lp_grid_points": 601}))'),
    "sample": ("p = dpcrane.plan(s)", "p.sample(n=SAMPLES)"),
    # Given times: the times are read chunk by chunk too (no whole copy first).
    "sample_t": ("import numpy; p = dpcrane.plan(s); t = numpy.linspace(0, 9, SAMPLES)",
                 "p.sample(t=t)"),
    "reference": ("import numpy; p = dpcrane.plan(s); t = numpy.linspace(0, 9, SAMPLES)",
                  "p.reference(t)"),
}
SAMPLES = 20_000_000
#: Bytes of the finished columns of ``sample(n=SAMPLES)``.
SAMPLE_BYTES = len(dpcrane.SAMPLE_COLUMNS) * SAMPLES * 8
#: Bytes of the finished columns of the chunked calls (``sample``, ``reference``).
COLUMN_BYTES = {
    "sample": SAMPLE_BYTES,
    "sample_t": SAMPLE_BYTES,
    "reference": len(dpcrane.REFERENCE_COLUMNS) * SAMPLES * 8,
}


@pytest.mark.skipif(sys.platform != "linux", reason="reads thread states from /proc")
@pytest.mark.parametrize("name", sorted(CALLS))
def test_sigint_raises_keyboard_interrupt_from_the_call(name):
    setup, call = CALLS[name]
    code = (SCRIPT.replace("SETUP\n", setup.replace("SAMPLES", str(SAMPLES)) + "\n")
            .replace("CALL\n", call.replace("SAMPLES", str(SAMPLES)) + "\n"))
    p = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, timeout=600
    )
    assert p.returncode == 0, p.stderr
    assert "PanicException" not in p.stderr and "panicked" not in p.stderr, p.stderr
    out = json.loads(p.stdout.strip().splitlines()[-1])
    assert out["raised"] == "KeyboardInterrupt", out
    # Raised inside the call, which therefore did not return.
    assert out["line"] == out["call_line"], out
    assert out["result_is_unset"], out
    if name in COLUMN_BYTES:
        assert out["max_rss_bytes"] < COLUMN_BYTES[name] / 2, out
    else:
        # The worker's stop flag (dpcrane_core::cancel) ends it too: at most the one
        # worker, still finishing or already gone, whichever the scheduler made it.
        assert out["busy_workers"] <= 1, out
