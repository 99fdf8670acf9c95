"""Benchmark: the generic piecewise-linear flow (``geardyn.kernels.pwl``) on the model interface.

1. The seed's GearModel through the generic kernels against its hand-unrolled fast path
   (``geardyn.strobe``), same states, same run: throughput ratio (issue target: the seed model
   at >= 95 % of the fast path's throughput through the interface) and the largest difference.
2. The 4-state, 4-surface ``TwoClearance`` model: trajectory-periods per second on all cores,
   maximum error against ``geardyn.reference_flow`` (solve_ivp, DOP853, events on every surface)
   and the speed-up over that reference per core (targets: >= 300,000 trajectory-periods/s at
   <= 1e-9 error, >= 1000x solve_ivp per core).

Printed, not asserted.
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
    diff = float(np.abs(fast.y - gen.y).max())
    print(f"seed model, {n_ic} states x 1 period: fast path {n_ic / t_fast:,.0f} traj-periods/s, "
          f"generic {n_ic / t_gen:,.0f} traj-periods/s = {t_fast / t_gen:.1%} of the fast path; "
          f"max |difference| {diff:.1e}")
    # 2. the 4-state two-clearance model
    model = TwoClearance()
    z0 = np.ascontiguousarray(rng.uniform(-1.0, 1.0, size=(n_ic, 4)))
    strobe_flow(model, z0[:10], 1)
    t4, res = _best_of(lambda: strobe_flow(model, z0, periods))
    rate = n_ic * periods / t4
    err = 0.0
    t_ref = 0.0
    for y in z0[:n_check]:
        t0 = time.perf_counter()
        x, _, _, _ = reference_flow(model, y, 1)
        t_ref += time.perf_counter() - t0
        err = max(err, float(np.abs(strobe_flow(model, y, 1).y - x).max()))
    ref_rate = n_check / t_ref
    per_core = rate / cores / ref_rate
    print(f"TwoClearance (d = 4, 4 surfaces), {n_ic} states x {periods} periods on {cores} "
          f"threads: {rate:,.0f} traj-periods/s (target 300,000); max error vs reference_flow "
          f"{err:.1e} (target 1e-9); reference {ref_rate:.2f} traj-periods/s on one core; "
          f"{per_core:,.0f}x per core (target 1000x); {int(np.sum(res.status != 0))} stopped")
    return {"seed_ratio": t_fast / t_gen, "rate_4state": rate, "error_4state": err,
            "per_core_speedup": per_core}


if __name__ == "__main__":
    main()
