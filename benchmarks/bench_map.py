"""Benchmark: the batched exact stroboscopic map against a fixed-step RK4 and solve_ivp.

10^5 initial conditions at b = 0.6, Omega = 1.2, phi = pi (seed preset) over several periods,
reported as trajectory-periods per second with the maximum error against the solve_ivp
reference (DOP853, rtol 1e-12, event localisation).  Printed, not asserted.  Targets on the
2-core machine: >= 1e6 trajectory-periods/s at <= 1e-9 error; >= 2000x solve_ivp (DOP853,
rtol 1e-10, events) per core; >= 10x the RK4 of equal accuracy.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numba
import numpy as np

import geardyn
from geardyn.kernels.periodmap import strobe_batch
from geardyn.stroboscopic import propagators

sys.path.insert(0, str(Path(__file__).parent))
from rk4_baseline import rk4_batch  # noqa: E402


def _best_of(fn, repeats=3):
    best = np.inf
    out = None
    for _ in range(repeats):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def main(n_ic: int = 100_000, periods: int = 10, n_check: int = 12) -> dict:
    model = geardyn.GearModel.seed_study(b=0.6, Omega=1.2)
    rng = np.random.default_rng(2026)
    y0 = np.ascontiguousarray(rng.uniform([-1.5, -1.5], [2.5, 1.5], size=(n_ic, 2)))
    threads = numba.get_num_threads()
    prop = propagators(model)
    args = prop.args

    # reference on a subset, accurate solve_ivp with event localisation
    check = y0[:n_check]
    ref = np.array([geardyn.reference.reference_map(model, y, periods)[0]
                    for y in check])

    # (1) the exact map
    strobe_batch(*args, y0[:8], 1, 0, False, 1e6)  # compile / load cache
    t_map, (y_map, _, _, _) = _best_of(lambda: strobe_batch(*args, y0, periods, 0, False, 1e6))
    err_map = np.max(np.abs(y_map[:n_check] - ref))
    rate_map = n_ic * periods / t_map
    t_stm, _ = _best_of(lambda: strobe_batch(*args, y0, periods, 0, True, 1e6), 2)

    # (2) RK4 with the smallest step count reaching the same accuracy (<= 1e-9 or the map's)
    target = max(err_map, 1e-9)
    n_rk = 64
    while True:
        err_rk = np.max(np.abs(rk4_batch(model.params, check, periods, n_rk) - ref))
        if err_rk <= target or n_rk >= 1 << 16:
            break
        n_rk *= 2
    # the same work per trajectory-period on a tenth of the batch (RK4 is slow)
    y_rk = y0[: n_ic // 10]
    t_rk, _ = _best_of(lambda: rk4_batch(model.params, y_rk, periods, n_rk), 1)
    rate_rk = len(y_rk) * periods / t_rk

    # (3) solve_ivp, DOP853 rtol 1e-10 with events (single core, a few trajectories)
    t0 = time.perf_counter()
    n_ivp = 4
    for y in check[:n_ivp]:
        geardyn.reference.reference_map(model, y, periods, rtol=1e-10, atol=1e-12)
    t_ivp = time.perf_counter() - t0
    rate_ivp = n_ivp * periods / t_ivp

    per_core = rate_map / threads
    print(f"bench_map: {n_ic} ICs x {periods} periods, b=0.6, Omega=1.2, phi=pi, "
          f"{prop.n_steps} steps/period, {threads} threads")
    print(f"  exact map      : {rate_map:12,.0f} traj-periods/s  (max error vs reference "
          f"{err_map:.2e}; target >= 1e6 at <= 1e-9)")
    print(f"  with monodromy : {n_ic * periods / t_stm:12,.0f} traj-periods/s")
    print(f"  RK4 ({n_rk} steps/period, error {err_rk:.2e}): {rate_rk:12,.0f} traj-periods/s"
          f"  -> map is {rate_map / rate_rk:.1f}x faster (target >= 10x)")
    print(f"  solve_ivp DOP853 rtol 1e-10 + events: {rate_ivp:10,.1f} traj-periods/s (1 core)"
          f"  -> map is {per_core / rate_ivp:,.0f}x faster per core (target >= 2000x)")
    return {"rate_map": rate_map, "error_map": err_map, "rate_rk4": rate_rk,
            "rk4_steps": n_rk, "rate_solve_ivp": rate_ivp,
            "speedup_rk4": rate_map / rate_rk, "speedup_ivp_per_core": per_core / rate_ivp}


if __name__ == "__main__":
    main()
