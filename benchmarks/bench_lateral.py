"""Benchmark: the lateral-torsional gear pair on bearings and a 1000-period run-up transient.

1. ``LateralTorsionalGear`` (6 states) with radial bearing clearances (6 surfaces, 27 regions) and
   without (linear bearings, 2 surfaces): the stroboscopic map of a batch of states on all
   threads (trajectory-periods per second, wall clock and per CPU-second times the thread count
   as the rate of an otherwise idle machine) and its largest error against
   ``geardyn.reference_flow`` (solve_ivp, DOP853, events on every surface).  Issue 12 target:
   >= 200,000 trajectory-periods/s on the 2-core machine at <= 1e-9 error.
2. A 1000-period run-up of the seed gear pair (``geardyn.run_up``, Omega 0.5 -> 0.8) and a
   200-period run-up of the lateral-torsional pair: wall-clock seconds (target: the 1000-point
   run-up under 2 s).

Printed, not asserted (the shared machine's load moves the wall-clock figures).
"""

from __future__ import annotations

import math
import sys
import time
from pathlib import Path

import numba
import numpy as np

import geardyn
from geardyn.flow import strobe_flow
from geardyn.models import LateralTorsionalGear
from geardyn.reference import reference_flow

sys.path.insert(0, str(Path(__file__).parent))
from bench_map import _best_of  # noqa: E402
from bench_models import _best_cpu  # noqa: E402


def _map_rate(model, n_ic, periods, n_check, rng):
    cores = numba.get_num_threads()
    base = np.array(model.static_equilibrium)
    z0 = np.ascontiguousarray(base + rng.uniform(-0.8, 0.8, size=(n_ic, model.dimension)))
    strobe_flow(model, z0[:10], 1)
    t, res = _best_of(lambda: strobe_flow(model, z0, periods))
    rate = n_ic * periods / t
    cpu_rate = n_ic * periods / _best_cpu(lambda: strobe_flow(model, z0, periods))
    err = 0.0
    for y in z0[:n_check]:
        x, _, _, _ = reference_flow(model, y, 1)
        err = max(err, float(np.abs(strobe_flow(model, y, 1).y - x).max()))
    m = model.description.n_surfaces
    print(f"{type(model).__name__} (d = {model.dimension}, {m} surfaces, "
          f"{model.description.n_regions} regions), {n_ic} states x {periods} periods on {cores} "
          f"threads: {rate:,.0f} traj-periods/s wall clock; {cpu_rate:,.0f} per CPU-second = "
          f"{cores * cpu_rate:,.0f}/s on {cores} idle cores (target 200,000); max error vs "
          f"reference_flow {err:.1e} (target 1e-9); {int(np.sum(res.status != 0))} stopped")
    return rate, cores * cpu_rate, err


def main(n_ic: int = 20_000, periods: int = 5, n_check: int = 4) -> dict:
    rng = np.random.default_rng(2026)
    out = {}
    for key, model in (("clearances", LateralTorsionalGear(Omega=0.61, c1=0.05, c2=0.05)),
                       ("linear", LateralTorsionalGear(Omega=0.61))):
        rate, idle, err = _map_rate(model, n_ic, periods, n_check, rng)
        out.update({f"rate_{key}": rate, f"rate_{key}_idle": idle, f"error_{key}": err})
    # run-ups: 1000 periods of the seed pair, n = (Omega_end^2 - Omega_start^2) / (4 pi rate)
    seed = geardyn.GearModel.seed_study(Omega=0.5)
    rate = (0.8 ** 2 - 0.5 ** 2) / (4.0 * math.pi * 1000)
    geardyn.run_up(seed, geardyn.SpeedRamp(0.5, 0.51, 1e-3))  # compile / warm the caches
    t0 = time.perf_counter()
    r = geardyn.run_up(seed, geardyn.SpeedRamp(0.5, 0.8, rate))
    t_seed = time.perf_counter() - t0
    lt = LateralTorsionalGear(Omega=0.5)
    rate_lt = (0.8 ** 2 - 0.5 ** 2) / (4.0 * math.pi * 200)
    t0 = time.perf_counter()
    r_lt = geardyn.run_up(lt, geardyn.SpeedRamp(0.5, 0.8, rate_lt))
    t_lt = time.perf_counter() - t0
    print(f"run-up of the seed pair, Omega 0.5 -> 0.8 in {len(r)} periods: {t_seed:.2f} s "
          f"(target < 2 s for 1000 points); LateralTorsionalGear in {len(r_lt)} periods: "
          f"{t_lt:.2f} s")
    out.update({"runup_seed_s": t_seed, "runup_periods": len(r), "runup_lateral_s": t_lt})
    return out


if __name__ == "__main__":
    main()
