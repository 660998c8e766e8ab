"""Prints a fingerprint of the installed dpcrane: where the extension came from and a few
results of the paper's scenario, exactly (repr of the floats).

scripts/test.sh runs it with the test venv's Python and with the oldest CPython the abi3
wheel supports (3.9, when the machine has one) on the same wheel file: the outputs must
be identical apart from the Python version line.
"""

import sys

import dpcrane

plan = dpcrane.plan()
sim = dpcrane.simulate(plan.scenario, plan, record_every=0)
opt = dpcrane.plan(method="optimal")
print("python", sys.version.split()[0])
print("extension", dpcrane._dpcrane.__file__.rsplit("/", 1)[-1])
print("transport_time", repr(plan.transport_time))
print("obstacle_time", repr(plan.obstacle_time))
print("usage", repr(sorted(plan.usage.items())))
print("residual_payload_swing_deg", repr(sim.metrics["residual_payload_swing_deg"]))
print("optimal_transport_time", repr(opt.transport_time))
