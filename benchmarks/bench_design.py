"""Benchmark: a design map (Omega x b, 9 initial conditions + run-up/run-down per point) on a
local dask cluster of 2 workers against the same work in one process (one core).

Printed, not asserted.  Full size (400 x 100) takes several minutes on 2 cores::

    python benchmarks/bench_design.py                 # 400 x 100, 3 x 3 ICs, 2 workers
    python benchmarks/bench_design.py --quick         # 80 x 10 (about 20 s)
    python benchmarks/bench_design.py --speeds 200 --backlash 20 --workers 2

Parallel efficiency = (points/s on the cluster) / (workers x points/s in one process), the
one-process run using one numba thread (the cluster: ``workers`` processes x 1 thread).
Cluster start-up and worker warm-up (numba cache loading) are excluded from the rates and
printed separately.
"""

from __future__ import annotations

import argparse
import os
import time

import numpy as np

from geardyn.gears import HelicalPair, OperatingPoint
from geardyn.gears import design as D
from geardyn.scaleout import cluster_client


def _args(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--speeds", type=int, default=400, help="Omega values (default 400)")
    ap.add_argument("--backlash", type=int, default=100, help="b values (default 100)")
    ap.add_argument("--ics", type=int, default=3, help="n x n ICs per point (default 3)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--transient", type=int, default=200)
    ap.add_argument("--record", type=int, default=32)
    ap.add_argument("--lle-periods", type=int, default=100)
    ap.add_argument("--quick", action="store_true", help="80 x 10 instead of the full size")
    ap.add_argument("--skip-serial", action="store_true",
                    help="cluster only (no efficiency)")
    return ap.parse_args(argv)


def main(argv=None) -> dict:
    a = _args(argv)
    if a.quick:
        a.speeds, a.backlash = 80, 10
    pair = HelicalPair.seed_table2()
    op = OperatingPoint(torque_Nm=17.0, speed_rpm=6000.0, backlash_um=8.0,
                        te_amplitude_um=1.5, zeta=0.04, bc_um=10.0)
    sc = op.scaling(pair)
    omega = np.linspace(0.2, 2.0, a.speeds)
    b = np.linspace(0.2, 0.6, a.backlash)
    kw = {"omega": omega, "b": b, "ics": a.ics, "transient": a.transient,
          "record": a.record, "lle_periods": a.lle_periods, "max_period": min(16, a.record // 2)}
    n_pts = a.speeds * a.backlash
    print(f"bench_design: {a.speeds} x {a.backlash} (Omega x b) = {n_pts} points, "
          f"{a.ics * a.ics} ICs + 2 sweeps per point, transient {a.transient}, record "
          f"{a.record}, lle {a.lle_periods}; Table 2 pair at {op.torque_Nm:g} N m "
          f"({sc.rpm_of_omega(0.2):.0f}-{sc.rpm_of_omega(2.0):.0f} rpm, "
          f"{sc.backlash_of_b(0.2):.2f}-{sc.backlash_of_b(0.6):.2f} um); {os.cpu_count()} "
          f"cores")
    warm = {**kw, "omega": omega[:8], "b": b[:2]}
    out = {"points": n_pts}
    if not a.skip_serial:
        D.design_map(pair, op, scheduler="serial", **warm)  # compile / load the caches
        t0 = time.perf_counter()
        t_cpu = time.process_time()
        import numba

        n_before = numba.get_num_threads()
        numba.set_num_threads(1)
        try:
            ref = D.design_map(pair, op, scheduler="serial", **kw)
        finally:
            numba.set_num_threads(n_before)
        t1 = time.perf_counter() - t0
        busy = (time.process_time() - t_cpu) / t1
        out["serial_s"] = t1
        out["serial_pts_s"] = n_pts / t1
        print(f"  one process, 1 thread : {t1:8.1f} s  {n_pts / t1:8.1f} points/s  "
              f"(cores busy {busy:.2f})")
    t0 = time.perf_counter()
    with cluster_client("local", a.workers, 1) as client:
        t_start = time.perf_counter() - t0
        t0 = time.perf_counter()
        D.design_map(pair, op, scheduler=client, **{**warm, "b": b[:max(2, a.workers)]})
        t_warm = time.perf_counter() - t0
        cpu0 = client.run(time.process_time)
        t0 = time.perf_counter()
        dm = D.design_map(pair, op, scheduler=client, **kw)
        t2 = time.perf_counter() - t0
        cpu1 = client.run(time.process_time)
    # CPU the workers obtained (the machine may be shared: rates per obtained core are fair)
    worker_cpu = sum(cpu1[w] - cpu0[w] for w in cpu1 if w in cpu0)
    busy2 = worker_cpu / t2
    out.update(cluster_s=t2, cluster_pts_s=n_pts / t2, startup_s=t_start, warmup_s=t_warm,
               worker_cpu_s=worker_cpu, cluster_cores_busy=busy2)
    print(f"  dask, {a.workers} workers x 1   : {t2:8.1f} s  {n_pts / t2:8.1f} points/s  "
          f"(workers busy {busy2:.2f} cores; cluster start {t_start:.1f} s, warm-up "
          f"{t_warm:.1f} s, excluded)")
    if not a.skip_serial:
        eff = (n_pts / t2) / (a.workers * n_pts / t1)
        out["efficiency"] = eff
        # per obtained core: serial CPU time over the workers' CPU time (1 = no overhead)
        out["efficiency_per_cpu"] = t1 * busy / worker_cpu if worker_cpu > 0 else float("nan")
        print(f"  per CPU second the workers got: {out['efficiency_per_cpu'] * 100:.0f} % of "
              f"the one-process rate (distribution overhead; wall-clock efficiency below "
              f"also counts cores taken by other jobs)")
        same = bool(np.array_equal(dm["label"].values, ref["label"].values)
                    and np.array_equal(dm["lle"].values, ref["lle"].values, equal_nan=True))
        out["identical"] = same
        print(f"  speed-up {t1 / t2:.2f} on {a.workers} workers, parallel efficiency "
              f"{eff * 100:.0f} %; results identical to the one-process run: {same}")
    counts = {name: int(np.sum(dm["response"].values == k))
              for k, name in enumerate(D.RESPONSES)}
    print("  map content: " + ", ".join(f"{k} {v}" for k, v in counts.items() if v)
          + f"; coexistence at {int(dm['coexistence'].sum())} points")
    return out


if __name__ == "__main__":
    main()
