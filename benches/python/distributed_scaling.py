"""Points per second of ``dpcrane.distributed.sweep`` on 1 and 2 Dask workers, against
the single-machine ``dpcrane.sweep`` with 1 and 2 threads.

Usage:  python benches/python/distributed_scaling.py [--workers 1,2] [--rounds R]
            [--workload plan,simulate] [--chunk N] [--json]
        python benches/python/distributed_scaling.py --overhead [--rounds R]

Clusters: ``LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
host="127.0.0.1", dashboard_address=None)`` (worker processes on this machine, loopback
only), all started before timing and warmed up with a small sweep. Workloads (the
paper's scenario):

* ``plan``: 50 payload masses x 80 swing limits = 4000 points, planning only (~0.5 ms
  per point and thread), 256 points per task (the default chunk);
* ``simulate``: 20 x 20 = 400 points, planned and simulated (PD controller, 5 s settle;
  ~12 ms per point and thread), 16 points per task.

Every configuration is timed once per round, the configurations interleaved round by
round (the machine may be shared: interleaving spreads other load over all of them);
the table reports the best round and the median (points/s), the speed-up over the
1-worker cluster, and the 1-minute load average before and after the run
(``os.getloadavg``), with the core count. Results of every run are checked equal to the
local sweep.

``--overhead`` measures instead, on a 1-worker cluster, Dask's own cost per task (300
one-point tasks against the same 300 points swept locally, per point) and the CPU and
wall time of one ``dpcrane.sweep`` of 200 simulated points (PD, 5 s settle, jobs=1) in
the client process and inside the worker, each best of R rounds.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import sys
import time
from typing import Any, Callable, Dict, List

import numpy as np

import dpcrane

try:
    import dpcrane.distributed as dd
    from distributed import Client, LocalCluster
except ImportError as e:  # pragma: no cover
    sys.exit(f"{e}")

WORKLOADS: Dict[str, Dict[str, Any]] = {
    "plan": dict(
        axes={"crane.payload_mass": np.linspace(0.5, 5.0, 50),
              "limits.payload_swing_deg": np.linspace(1.0, 3.0, 80)},
        simulate=False,
        chunk=dd.DEFAULT_CHUNK,
    ),
    "simulate": dict(
        axes={"crane.payload_mass": np.linspace(0.5, 5.0, 20),
              "limits.payload_swing_deg": np.linspace(1.0, 3.0, 20)},
        simulate=True,
        chunk=16,
    ),
}


def same(a: Dict[str, np.ndarray], b: Dict[str, np.ndarray]) -> bool:
    return list(a) == list(b) and all(
        np.array_equal(a[k], b[k], equal_nan=k not in dpcrane.TEXT_COLUMNS) for k in a)


def _timed_sweep(axes: Dict[str, Any]) -> List[float]:
    """(process CPU s, wall s) of one simulated local sweep of ``axes``: run in the client
    and, submitted as a task, in a worker."""
    c0, w0 = time.process_time(), time.perf_counter()
    dpcrane.sweep(dpcrane.Scenario.paper(), axes, simulate=True, jobs=1)
    return [time.process_time() - c0, time.perf_counter() - w0]


def overhead(rounds: int) -> None:
    """Dask's cost per task and a sweep's CPU/wall time in the client and in a worker."""
    scenario = dpcrane.Scenario.paper()
    points = {"crane.payload_mass": np.linspace(0.5, 5.0, 300)}
    simulated = {"crane.payload_mass": np.linspace(0.5, 5.0, 20),
                 "limits.payload_swing_deg": np.linspace(1.0, 3.0, 10)}
    load_before = os.getloadavg()
    with LocalCluster(n_workers=1, threads_per_worker=1, processes=True, host="127.0.0.1",
                      dashboard_address=None) as cluster, \
            Client(cluster, set_as_default=False) as client:
        client.wait_for_workers(1, timeout=120)
        dd.sweep(scenario, {"crane.payload_mass": [1.0, 2.0]}, client=client, chunk=1)
        per_task, here, there = [], [], []
        for _ in range(rounds):
            t0 = time.perf_counter()
            dd.sweep(scenario, points, client=client, chunk=1)
            tasks = time.perf_counter() - t0
            t0 = time.perf_counter()
            dpcrane.sweep(scenario, points, jobs=1)
            local = time.perf_counter() - t0
            per_task.append((tasks - local) / 300)
            here.append(_timed_sweep(simulated))
            there.append(client.submit(_timed_sweep, simulated, pure=False).result())
    load_after = os.getloadavg()
    print(f"cores: {os.cpu_count()}; rounds: {rounds}; 1-minute load average "
          f"{load_before[0]:.2f} before, {load_after[0]:.2f} after")
    print(f"Dask's cost per task (300 one-point tasks, 1 worker): best "
          f"{min(per_task) * 1e3:.1f} ms, median {statistics.median(per_task) * 1e3:.1f} ms")
    for where, runs in (("client", here), ("worker", there)):
        cpu, wall = min(r[0] for r in runs), min(r[1] for r in runs)
        print(f"200 simulated points in the {where}: CPU {cpu:.2f} s, wall {wall:.2f} s (best)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--workers", default="1,2", help="worker counts (default 1,2)")
    ap.add_argument("--rounds", type=int, default=5)
    ap.add_argument("--workload", default="plan,simulate")
    ap.add_argument("--chunk", type=int, default=None, help="points per task")
    ap.add_argument("--json", action="store_true", help="print JSON instead of a table")
    ap.add_argument("--overhead", action="store_true",
                    help="measure Dask's cost per task and a sweep's time in a worker")
    args = ap.parse_args()
    if args.overhead:
        overhead(args.rounds)
        return
    counts = [int(x) for x in args.workers.split(",")]
    workloads = args.workload.split(",")

    scenario = dpcrane.Scenario.paper()
    load_before = os.getloadavg()
    clusters = {}
    clients = {}
    for n in counts:
        clusters[n] = LocalCluster(n_workers=n, threads_per_worker=1, processes=True,
                                   host="127.0.0.1", dashboard_address=None)
        clients[n] = Client(clusters[n], set_as_default=False)
        clients[n].wait_for_workers(n, timeout=120)
        dd.sweep(scenario, {"crane.payload_mass": [1.0, 2.0]}, client=clients[n], chunk=1)

    results: List[Dict[str, Any]] = []
    try:
        for name in workloads:
            w = WORKLOADS[name]
            chunk = args.chunk or w["chunk"]
            npts = int(np.prod([len(v) for v in w["axes"].values()]))
            ref = dpcrane.sweep(scenario, w["axes"], simulate=w["simulate"], jobs=1)
            configs: Dict[str, Callable[[], Dict[str, np.ndarray]]] = {}
            for j in (1, 2):
                configs[f"dpcrane.sweep, jobs={j}"] = (
                    lambda j=j: dpcrane.sweep(scenario, w["axes"], simulate=w["simulate"],
                                              jobs=j))
            for n in counts:
                configs[f"distributed, {n} worker{'s' if n > 1 else ''}"] = (
                    lambda n=n: dd.sweep(scenario, w["axes"], client=clients[n],
                                         chunk=chunk, simulate=w["simulate"]))
            times: Dict[str, List[float]] = {k: [] for k in configs}
            for _ in range(args.rounds):
                for label, run in configs.items():
                    t0 = time.perf_counter()
                    out = run()
                    times[label].append(time.perf_counter() - t0)
                    if not same(out, ref):
                        sys.exit(f"{label}: result differs from the local sweep")
            for label, ts in times.items():
                results.append(dict(workload=name, points=npts, chunk=chunk, config=label,
                                    best_s=min(ts), median_s=statistics.median(ts),
                                    best_pps=npts / min(ts),
                                    median_pps=npts / statistics.median(ts)))
    finally:
        for n in counts:
            clients[n].close()
            clusters[n].close()
    load_after = os.getloadavg()
    meta = dict(cores=os.cpu_count(), rounds=args.rounds,
                load_before=load_before, load_after=load_after,
                dask=__import__("distributed").__version__, dpcrane=dpcrane.__version__)
    if args.json:
        print(json.dumps(dict(meta=meta, results=results), indent=2))
        return
    print(f"cores: {meta['cores']}; rounds: {args.rounds}; load average (1/5/15 min) "
          f"before {' '.join(f'{x:.2f}' for x in load_before)}, "
          f"after {' '.join(f'{x:.2f}' for x in load_after)}")
    print()
    print("| workload | points | configuration | best s | points/s (best) | "
          "points/s (median) | vs 1 worker |")
    print("|---|---:|---|---:|---:|---:|---:|")
    for name in workloads:
        rows = [r for r in results if r["workload"] == name]
        one = next((r for r in rows if r["config"].startswith("distributed, 1 ")), None)
        for r in rows:
            rel = (f"{r['best_pps'] / one['best_pps']:.2f}x"
                   if one and r["config"].startswith("distributed") else "")
            print(f"| {name} (chunk {r['chunk']}) | {r['points']} | {r['config']} | "
                  f"{r['best_s']:.3f} | {r['best_pps']:.0f} | {r['median_pps']:.0f} | {rel} |")


if __name__ == "__main__":
    main()
