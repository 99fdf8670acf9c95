"""Benchmark: the seed's Figure 1 at full resolution (printed, not asserted).

Both b values (0.2, 0.6), 1801 Omega values in [0.2, 2.0], 25 grid initial conditions plus the
up and down sweeps, 500 transient and 128 recorded periods, the largest exponent over 1000
periods along the sweeps (grid runs: over their 128 recorded periods).  Target: <= 90 s wall on
the 2-core reference machine.

Printed: wall time per b (compute into a zarr store, assembly and census), the trajectory-periods
actually integrated and the nominal (brute-force) count, the pipeline's throughput in both
counts, and the bare map's throughput (``strobe_batch`` over the same initial conditions and
periods on a sample of the Omega values, no exponents, no classification).

    python benchmarks/bench_diagram.py               # full size
    python benchmarks/bench_diagram.py --resolution 181 --quick
"""

from __future__ import annotations

import argparse
import tempfile
import time

import numpy as np

from geardyn import GearModel
from geardyn.diagram import bifurcation_diagram, census_table, hysteresis_intervals
from geardyn.diagram.runlog import run_record
from geardyn.diagram.settings import initial_conditions
from geardyn.kernels.periodmap import strobe_batch
from geardyn.stroboscopic import propagators

B_VALUES = (0.2, 0.6)


def _bare_map(b: float, values: np.ndarray, transient: int, record: int, sample: int) -> tuple:
    """strobe_batch throughput (periods/s) on every ``sample``-th value, same ICs."""
    m0 = GearModel.seed_study(b=b)
    ics = initial_conditions(m0)
    starts = np.array([[b + m0.Wm / m0.cos_beta, 0.0]] * 2)
    y0 = np.vstack((ics, starts))
    periods = 0
    t = 0.0
    for om in values[::sample]:
        pr = propagators.__wrapped__(m0.replace(Omega=float(om)))
        t0 = time.perf_counter()
        strobe_batch(*pr.args, y0, transient + record, record, False, 1e6)
        t += time.perf_counter() - t0
        periods += len(y0) * (transient + record)
    return periods / t, periods, t


def main(argv=None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--resolution", type=int, default=1801, help="Omega values per b")
    ap.add_argument("--quick", action="store_true", help="skip the bare-map comparison")
    ap.add_argument("--bare-sample", type=int, default=0,
                    help="bare map on every k-th value (default: about 90 values)")
    args = ap.parse_args(argv)
    n = args.resolution
    values = np.linspace(0.2, 2.0, n)
    settings = {"grid": (5, 5), "transient": 500, "record": 128, "lle_periods": 1000}
    # compile / load the kernels outside the timing
    bifurcation_diagram(GearModel.seed_study(), "Omega", [1.0, 1.1], grid=(1, 1), transient=5,
                        record=8, max_period=4, lle_periods=8)
    import os

    import numba

    print(f"Figure 1 benchmark: {len(B_VALUES)} x {n} Omega values, 25 grid ICs + up/down "
          f"sweeps, transient 500, record 128, sweep exponents over 1000 periods; "
          f"{numba.get_num_threads()} numba threads, {os.cpu_count()} CPUs, load average "
          f"{os.getloadavg()[0]:.2f} before the start")
    total_wall = 0.0
    total_work = 0
    total_nominal = 0
    out = {}
    with tempfile.TemporaryDirectory() as tmp:
        for b in B_VALUES:
            t0 = time.perf_counter()
            c0 = time.process_time()
            ds = bifurcation_diagram(GearModel.seed_study(b=b), "Omega", values,
                                     store=f"{tmp}/b{b}.zarr", progress=False, **settings)
            wall = time.perf_counter() - t0
            cpu = time.process_time() - c0
            t1 = time.perf_counter()
            tab = census_table(ds)
            hy = hysteresis_intervals(ds)
            t_census = time.perf_counter() - t1
            work = ds.attrs["periods_integrated"]
            nominal = ds.attrs["periods_nominal"]
            total_wall += wall
            total_work += work
            total_nominal += nominal
            mot = ds.motion.values
            print(f"  b = {b}: {wall:6.1f} s (compute {run_record(ds)['compute_seconds']:.1f} s; "
                  f"cpu {cpu:.1f} s = {cpu / wall:.2f} cores busy), "
                  f"{work / 1e6:.1f} M periods integrated of {nominal / 1e6:.1f} M nominal; "
                  f"{work / wall / 1e3:,.0f} k integrated periods/s, "
                  f"{nominal / wall / 1e3:,.0f} k nominal periods/s; "
                  f"{(mot == 'chaotic').mean():.0%} chaotic runs, {len(tab)} census rows, "
                  f"{len(hy)} hysteresis intervals; census table {t_census:.1f} s")
            out[b] = {"wall": wall, "cpu": cpu, "work": work, "nominal": nominal}
    print(f"  total: {total_wall:.1f} s wall (target <= 90 s); pipeline "
          f"{total_work / total_wall / 1e3:,.0f} k integrated periods/s, "
          f"{total_nominal / total_wall / 1e3:,.0f} k nominal periods/s")
    out["total_wall"] = total_wall
    if not args.quick:
        sample = args.bare_sample or max(1, n // 90)
        rates = []
        for b in B_VALUES:
            rate, periods, t = _bare_map(b, values, 500, 128, sample)
            rates.append((periods, t))
            print(f"  bare map (strobe_batch, b = {b}, every {sample}th value, 27 ICs x 628 "
                  f"periods): {rate / 1e3:,.0f} k periods/s")
        bare = sum(p for p, _ in rates) / sum(t for _, t in rates)
        print(f"  bare map overall {bare / 1e3:,.0f} k periods/s -> the brute-force work "
              f"({total_nominal / 1e6:.1f} M periods) would take {total_nominal / bare:.0f} s "
              f"with the bare map; the pipeline integrates "
              f"{total_work / total_wall / bare:.0%} of the bare rate per integrated period")
        out["bare_rate"] = bare
    return out


if __name__ == "__main__":
    main()
