"""Benchmark: 1000 x 1000 basins by simple cell mapping and by recurrence (printed only).

Two cases (the seed at Omega 0.61, the period-4 regime at Omega 1.22).  The whole default call
is timed (cells, attractors, certification, saddles, manifolds, boundary check), best of
``repeat`` calls, after a warm-up call of the whole default pipeline on a small grid (so that
every kernel is compiled or loaded from the cache before timing), and so are the raw cell graph
(``certify=False``, the baseline of the certified default's cost ratio) and the recurrence
method.  Targets (issue 11 / 19): SCM <= 2 s and recurrence <= 6 s wall on the 2-core machine.
The machine's load average is printed with the figures (the machine is shared; wall times
scale with the load), and so is the process CPU time of the call, which the load barely changes
(CPU / threads is about the wall time on idle cores).
``--baseline SRC`` also times each case's default SCM and recurrence calls with the
``geardyn`` under ``SRC`` (e.g. the main checkout's ``src``) in a subprocess of the same run and
prints this code's wall and CPU as ratios to it.
The share of time in the map kernel is measured two ways: the wall time of the compiled
mapping calls themselves, and (number of one-period maps) x (calibrated cost of one
``advance_period`` per core) / (cores x wall).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time

import numba
import numpy as np

import geardyn
import geardyn.basins as gb
from geardyn.kernels.periodmap import strobe_batch


def _calibrate(model, n=100_000):
    prop = geardyn.stroboscopic.propagators(model)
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


#: the benchmark's cases: (name, model, window)
CASES = (
    ("Omega 0.61", geardyn.GearModel.seed_study(b=0.6, Omega=0.61), gb.DEFAULT_WINDOW),
    ("period 4 (Omega 1.22)", geardyn.GearModel(b=0.6, Omega=1.22, phi=np.pi),
     ((-2.0, 3.0), (-3.0, 3.0))),
)
#: the calls timed per case: (name, method, mapper options)
CALLS = (("scm", "scm", {}), ("scm raw", "scm", {"certify": False}),
         ("recurrence", "recurrence", {}))


def _time(model, window, resolution, method, options, repeat):
    wall, cpu, r = np.inf, np.inf, None
    for _ in range(repeat):
        t0, c0 = time.perf_counter(), time.process_time()
        res = gb.basins(model, window, resolution, method, mapper_options=options)
        w, c = time.perf_counter() - t0, time.process_time() - c0
        cpu = min(cpu, c)
        if w < wall:
            wall, r = w, res
    return wall, cpu, r


def _worker(case_index: int, method: str, n: int) -> None:
    """One timed default call (after a warm-up) printed as JSON: the baseline's side of
    ``--baseline`` (this file run with the baseline's ``geardyn`` on the path)."""
    _, model, window = CASES[case_index]
    gb.basins(model, window, (40, 40), method)
    t0, c0 = time.perf_counter(), time.process_time()
    r = gb.basins(model, window, (n, n), method)
    print(json.dumps({"wall": time.perf_counter() - t0, "cpu": time.process_time() - c0,
                      "census": [(lab, f) for lab, f, _ in r.census()]}))


def _baseline(src: str, case_index: int, method: str, n: int) -> dict:
    """``_worker`` in a subprocess whose ``geardyn`` is the one under ``src``."""
    env = dict(os.environ, PYTHONPATH=src)
    out = subprocess.run([sys.executable, __file__, "--worker", str(case_index), method,
                          str(n)], env=env, capture_output=True, text=True, check=True)
    return json.loads(out.stdout.strip().splitlines()[-1])


def main(resolution=(1000, 1000), repeat=2, baseline=None):
    threads = numba.get_num_threads()
    print(f"bench_basins: b = 0.6, {resolution[0]} x {resolution[1]} cells, {threads} threads, "
          f"best of {repeat}; {_load()}")
    for case, model, window in CASES:
        # compile / load caches: the whole default pipeline (saddles, manifolds, boundary check)
        for _, method, options in CALLS:
            gb.basins(model, window, (40, 40), method, mapper_options=options)
        per_map = _calibrate(model)
        print(f"  {case}, window {window}: one-period map {1e6 * per_map:.2f} us wall per state "
              f"with {threads} threads ({1e6 * per_map * threads:.2f} us per core)")
        runs = {}
        for name, method, options in CALLS:
            wall, cpu, r = _time(model, window, resolution, method, options, repeat)
            runs[name] = (wall, cpu)
            maps = r.stats["kernel_maps"] + r.stats["identify_maps"]
            kern = r.timings.get("map_kernel", 0.0)
            share_calls = (kern + r.timings.get("identify", 0.0)) / wall
            share_model = maps * per_map / wall
            census = ", ".join(f"{lab} {100 * f:.2f}%" for lab, f, _ in r.census())
            print(f"  {name:10s}: {wall:6.2f} s; {maps / r.grid.n_cells:.2f} period maps per "
                  f"cell; map-kernel share {100 * share_calls:.0f}% of wall (compiled calls), "
                  f"{100 * share_model:.0f}% (maps x calibrated cost)")
            print(f"              process CPU time {cpu:.2f} s (/ {threads} threads = "
                  f"{cpu / threads:.2f} s: about the wall time on {threads} idle cores)")
            stages = ", ".join(f"{k} {v:.2f}s" for k, v in r.timings.items())
            print(f"              stages {stages}")
            print(f"              census: {census}")
            cert = r.stats.get("certification")
            if cert and "max_error" in cert:
                print(f"              certification: labels {cert['labels']}, boundary-chained "
                      f"cells {100 * cert['boundary_cells']:.1f}%, sample {cert['sample']}, "
                      f"disagreements {cert['disagreements']}, largest fraction error "
                      f"<= {cert['max_error']:.4f}")
        (w, c), (w0, c0), (wr, cr) = runs["scm"], runs["scm raw"], runs["recurrence"]
        print(f"  certified default / raw cell graph: wall {w / w0:.2f}x, CPU {c / c0:.2f}x; "
              f"certified default / recurrence: wall {w / wr:.2f}x, CPU {c / cr:.2f}x")
        if baseline:
            k = [c[0] for c in CASES].index(case)
            for name, method in (("scm", "scm"), ("recurrence", "recurrence")):
                b = _baseline(baseline, k, method, resolution[0])
                wn, cn = runs[name]
                print(f"  {name} against the baseline {baseline} (same run, one call): "
                      f"wall {wn:.2f} / {b['wall']:.2f} s = {wn / b['wall']:.2f}x, CPU "
                      f"{cn:.2f} / {b['cpu']:.2f} s = {cn / b['cpu']:.2f}x")
    print(f"  ({_load()} after the runs)")


if __name__ == "__main__":
    if sys.argv[1:2] == ["--worker"]:
        _worker(int(sys.argv[2]), sys.argv[3], int(sys.argv[4]))
    else:
        # --baseline SRC: also time the default calls with the geardyn under SRC (e.g. the
        # main checkout's src/) in a subprocess of the same run, and print the ratios
        args = sys.argv[1:]
        main(baseline=args[args.index("--baseline") + 1] if "--baseline" in args else None)
