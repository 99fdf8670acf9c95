"""Benchmark: 1000 x 1000 basins by simple cell mapping and by recurrence (printed only).

The whole default call is timed (cells, attractors, sample check, saddles, manifolds, boundary
check), best of ``repeat`` calls, after a warm-up call of the whole default pipeline on a small
grid (so that every kernel is compiled or loaded from the cache before timing).  Targets
(issue 11): SCM <= 2 s and recurrence <= 6 s wall on the 2-core machine.  The machine's load
average is printed with the figures (the machine is shared; wall times scale with the load),
and so is the process CPU time of the call, which the load barely changes (CPU / threads is
about the wall time on idle cores).
The share of time in the map kernel is measured two ways: the wall time of the compiled
mapping calls themselves, and (number of one-period maps) x (calibrated cost of one
``advance_period`` per core) / (cores x wall).
"""

from __future__ import annotations

import os
import time

import numba
import numpy as np

import geardyn
import geardyn.basins as gb
from geardyn.kernels.periodmap import strobe_batch


def _calibrate(model, n=100_000):
    prop = geardyn.propagators(model)
    rng = np.random.default_rng(0)
    (a1, b1), (a2, b2) = gb.DEFAULT_WINDOW
    y = np.ascontiguousarray(np.column_stack((rng.uniform(a1, b1, n), rng.uniform(a2, b2, n))))
    strobe_batch(*prop.args, y[:64], 1, 0, False, 1e6)
    t0 = time.perf_counter()
    strobe_batch(*prop.args, y, 1, 0, False, 1e6)
    return (time.perf_counter() - t0) / n  # wall seconds per map with all threads


def _load() -> str:
    try:
        return "load average " + ", ".join(f"{v:.2f}" for v in os.getloadavg())
    except OSError:
        return "load average unknown"


def main(resolution=(1000, 1000), omega=0.61, repeat=3):
    model = geardyn.GearModel.seed_study(b=0.6, Omega=omega)
    threads = numba.get_num_threads()
    # compile / load caches: the whole default pipeline (saddles, manifolds, boundary check)
    for method in ("scm", "recurrence"):
        gb.basins(model, gb.DEFAULT_WINDOW, (40, 40), method)
    per_map = _calibrate(model)
    print(f"bench_basins: Omega = {omega}, b = 0.6, window {gb.DEFAULT_WINDOW}, "
          f"{resolution[0]} x {resolution[1]} cells, {threads} threads, best of {repeat}; "
          f"{_load()}")
    print(f"  one-period map: {1e6 * per_map:.2f} us wall per state with {threads} threads "
          f"({1e6 * per_map * threads:.2f} us per core)")
    for method, target in (("scm", 2.0), ("recurrence", 6.0)):
        wall, cpu, r = np.inf, np.inf, None
        for _ in range(repeat):
            t0, c0 = time.perf_counter(), time.process_time()
            res = gb.basins(model, gb.DEFAULT_WINDOW, resolution, method)
            w, c = time.perf_counter() - t0, time.process_time() - c0
            cpu = min(cpu, c)
            if w < wall:
                wall, r = w, res
        maps = r.stats["kernel_maps"] + r.stats["identify_maps"]
        kern = r.timings.get("map_kernel", 0.0)
        share_calls = (kern + r.timings.get("identify", 0.0)) / wall
        share_model = maps * per_map / wall
        census = ", ".join(f"{lab} {100 * f:.2f}%" for lab, f, _ in r.census())
        print(f"  {method:10s}: {wall:6.2f} s (target <= {target:g} s: "
              f"{'met' if wall <= target else 'NOT met'}); {maps / r.grid.n_cells:.2f} "
              f"period maps per cell; map-kernel share {100 * share_calls:.0f}% of wall "
              f"(compiled calls), {100 * share_model:.0f}% (maps x calibrated cost)")
        print(f"              process CPU time {cpu:.2f} s (/ {threads} threads = "
              f"{cpu / threads:.2f} s: about the wall time on {threads} idle cores)")
        print(f"              stages {', '.join(f'{k} {v:.2f}s' for k, v in r.timings.items())}")
        print(f"              census: {census}")
    print(f"  ({_load()} after the runs)")


if __name__ == "__main__":
    main()
