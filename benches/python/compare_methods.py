"""Polynomial vs the fixed-hoist optimal planner (`planner.optimal.hoist = "fixed"`) on
several scenarios: T*, active constraint, solve time. (The default optimized hoist takes
seconds per plan: `cargo run --release -p dpcrane-core --example optimal_plan 3`.)

Run from the repository root: python benches/python/compare_methods.py
"""
import time, statistics, sys
sys.path.insert(0, "examples")
import dpcrane
from two_obstacles import scenario as two_boxes

def paper(**kv):
    return dpcrane.Scenario.paper().replace(**kv) if kv else dpcrane.Scenario.paper()

def no_obstacle():
    d = dpcrane.Scenario.paper().to_dict()
    d["task"].pop("obstacle_position"); d["task"].pop("obstacle_top")
    return dpcrane.Scenario.from_dict(d)

cases = [
    ("paper (Section IV)", paper()),
    ("paper, no obstacle", no_obstacle()),
    ("paper, payload 5 kg", paper(**{"crane.payload_mass": 5.0})),
    ("paper, hoist ≤ 1 m/s, 1 m/s²", paper(**{"limits.hoist_velocity": 1.0, "limits.hoist_acceleration": 1.0})),
    ("two boxes with clearance", two_boxes()),
]
print('| scenario | polynomial T* (active) | optimal, `hoist = "fixed"`, T* (active) | polynomial solve | fixed-hoist optimal solve |')
print("|---|---|---|---|---|")
for name, s in cases:
    s = s.replace(**{"planner.optimal.hoist": "fixed"})
    row = [name]
    times = []
    for m in ["polynomial", "optimal"]:
        ts = []
        for _ in range(3 if m == "optimal" else 20):
            t0 = time.perf_counter(); p = dpcrane.plan(s, method=m); ts.append(time.perf_counter() - t0)
        row.append(f"{p.transport_time:.4f} s ({p.active_constraint})")
        times.append(statistics.median(ts))
    row.append(f"{times[0]*1e3:.2f} ms"); row.append(f"{times[1]*1e3:.0f} ms")
    print("| " + " | ".join(row) + " |")
