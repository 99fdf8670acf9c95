"""Benchmark: the generic piecewise-linear flow (``geardyn.kernels.pwl``) on the model interface.

1. The seed's GearModel through the generic kernels against its hand-unrolled fast path
   (``geardyn.strobe``), same states, same run: throughput ratio (issue target: the seed model
   at >= 95 % of the fast path's throughput through the interface) and the largest difference.
2. The 4-state, 4-surface ``TwoClearance`` model: trajectory-periods per second on all cores,
   maximum error against ``geardyn.reference_flow`` (solve_ivp, DOP853, events on every surface)
   and the speed-up over that reference per core (targets: >= 300,000 trajectory-periods/s at
   <= 1e-9 error, >= 1000x solve_ivp per core).

On the shared machine the wall-clock figures move with the other processes' load, so each is
printed next to its CPU-time figure (best of 3 of ``time.process_time``, all threads): the
throughput per CPU-second, and that times the thread count as the rate of an otherwise idle
machine.  Printed, not asserted.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numba
import numpy as np

import geardyn
from geardyn.flow import strobe_flow
from geardyn.models import TwoClearance
from geardyn.reference import reference_flow

sys.path.insert(0, str(Path(__file__).parent))
from bench_map import _best_of  # noqa: E402


def _best_cpu(fn, repeats=3):
    """Least CPU time (all threads of this process) of ``repeats`` calls of ``fn``."""
    best = np.inf
    for _ in range(repeats):
        t0 = time.process_time()
        fn()
        best = min(best, time.process_time() - t0)
    return best


def main(n_ic: int = 40_000, periods: int = 10, n_check: int = 6) -> dict:
    cores = numba.get_num_threads()
    rng = np.random.default_rng(2026)
    # 1. seed model: generic vs fast path
    seed = geardyn.GearModel.seed_study(b=0.6, Omega=1.2)
    y0 = np.ascontiguousarray(rng.uniform([-1.5, -1.5], [2.5, 1.5], size=(n_ic, 2)))
    geardyn.strobe(seed, y0[:10], periods=1)
    strobe_flow(seed, y0[:10], 1)
    t_fast, fast = _best_of(lambda: geardyn.strobe(seed, y0, periods=1))
    t_gen, gen = _best_of(lambda: strobe_flow(seed, y0, 1))
    c_fast = _best_cpu(lambda: geardyn.strobe(seed, y0, periods=1))
    c_gen = _best_cpu(lambda: strobe_flow(seed, y0, 1))
    diff = float(np.abs(fast.y - gen.y).max())
    print(f"seed model, {n_ic} states x 1 period: fast path {n_ic / t_fast:,.0f} traj-periods/s, "
          f"generic {n_ic / t_gen:,.0f} traj-periods/s = {t_fast / t_gen:.1%} of the fast path "
          f"(CPU time: {n_ic / c_fast:,.0f} and {n_ic / c_gen:,.0f} per CPU-second = "
          f"{c_fast / c_gen:.1%}); max |difference| {diff:.1e}")
    # 2. the 4-state two-clearance model
    model = TwoClearance()
    z0 = np.ascontiguousarray(rng.uniform(-1.0, 1.0, size=(n_ic, 4)))
    strobe_flow(model, z0[:10], 1)
    t4, res = _best_of(lambda: strobe_flow(model, z0, periods))
    rate = n_ic * periods / t4
    cpu_rate = n_ic * periods / _best_cpu(lambda: strobe_flow(model, z0, periods))
    err = 0.0
    c_ref = 0.0
    for y in z0[:n_check]:
        t0 = time.process_time()
        x, _, _, _ = reference_flow(model, y, 1)
        c_ref += time.process_time() - t0
        err = max(err, float(np.abs(strobe_flow(model, y, 1).y - x).max()))
    ref_rate = n_check / c_ref
    per_core = cpu_rate / ref_rate
    print(f"TwoClearance (d = 4, 4 surfaces), {n_ic} states x {periods} periods on {cores} "
          f"threads: {rate:,.0f} traj-periods/s wall clock; {cpu_rate:,.0f} per CPU-second, "
          f"{cores * cpu_rate:,.0f}/s on {cores} idle cores (target 300,000); max error vs "
          f"reference_flow {err:.1e} (target 1e-9); reference {ref_rate:.2f} traj-periods per "
          f"CPU-second; {per_core:,.0f}x per core (target 1000x); "
          f"{int(np.sum(res.status != 0))} stopped")
    return {"seed_ratio": t_fast / t_gen, "seed_ratio_cpu": c_fast / c_gen, "rate_4state": rate,
            "rate_4state_cpu": cpu_rate, "error_4state": err, "per_core_speedup": per_core}


if __name__ == "__main__":
    main()
