"""Benchmark: the generic piecewise-linear flow (``geardyn.kernels.pwl``) on the model interface,
every figure as a ratio to the seed's hand-unrolled fast path measured in the same run.

1. The seed's GearModel through the generic kernels against its fast path (``geardyn.strobe``),
   same states, same run: throughput ratio (issue 19's target: >= 0.95) and the largest
   difference.
2. ``TwoClearance`` (d = 4, 4 surfaces), ``LateralTorsionalGear`` (d = 6, 2 surfaces) and the
   same with radial bearing clearances (6 surfaces, 27 regions): trajectory-periods per
   CPU-second, their ratio to the seed fast path's (issue 19's targets: >= 0.15, >= 0.15,
   >= 0.06), the largest error against ``geardyn.reference_flow`` (solve_ivp, DOP853, events on
   every surface; target <= 1e-12 per issue 19) and the speed-up over that reference per core.

On the shared machine the wall-clock figures move with the other processes' load, so the ratios
are taken of CPU time (best of ``repeats`` of ``time.process_time``, all threads of this
process); the wall-clock rate is printed beside it.  Printed, not asserted.
"""

from __future__ import annotations

import sys
import time
from pathlib import Path

import numba
import numpy as np

import geardyn
from geardyn.flow import strobe_flow
from geardyn.models import LateralTorsionalGear, TwoClearance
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


def _model_rate(model, z0, periods, n_check, repeats):
    """``(traj-periods per CPU-second, per wall second, max error vs reference_flow over one
    period of the first n_check states, reference traj-periods per CPU-second, stopped)``."""
    n = len(z0)
    strobe_flow(model, z0[:10], 1)  # compile / load the cache
    t_wall, res = _best_of(lambda: strobe_flow(model, z0, periods), repeats)
    cpu = _best_cpu(lambda: strobe_flow(model, z0, periods), repeats)
    err = 0.0
    c_ref = 0.0
    for y in z0[:n_check]:
        t0 = time.process_time()
        x, _, _, _ = reference_flow(model, y, 1)
        c_ref += time.process_time() - t0
        err = max(err, float(np.abs(strobe_flow(model, y, 1).y - x).max()))
    return (n * periods / cpu, n * periods / t_wall, err, n_check / c_ref,
            int(np.sum(res.status != 0)))


def main(n_ic: int = 20_000, periods: int = 10, n_check: int = 4, repeats: int = 3) -> dict:
    cores = numba.get_num_threads()
    rng = np.random.default_rng(2026)
    # 1. seed model: generic vs fast path, and the fast path's rate over `periods` periods
    seed = geardyn.GearModel.seed_study(b=0.6, Omega=1.2)
    y0 = np.ascontiguousarray(rng.uniform([-1.5, -1.5], [2.5, 1.5], size=(n_ic, 2)))
    geardyn.strobe(seed, y0[:10], periods=1)
    strobe_flow(seed, y0[:10], 1)
    c_fast = _best_cpu(lambda: geardyn.strobe(seed, y0, periods=periods), repeats)
    c_gen = _best_cpu(lambda: strobe_flow(seed, y0, periods), repeats)
    fast = geardyn.strobe(seed, y0, periods=periods)
    gen = strobe_flow(seed, y0, periods)
    diff = float(np.abs(fast.y - gen.y).max())
    fast_rate = n_ic * periods / c_fast
    out = {"seed_fast_rate_cpu": fast_rate, "seed_ratio_cpu": c_fast / c_gen, "seed_diff": diff}
    print(f"seed model, {n_ic} states x {periods} periods on {cores} threads: fast path "
          f"{fast_rate:,.0f} traj-periods per CPU-second, generic {n_ic * periods / c_gen:,.0f}"
          f" = {c_fast / c_gen:.3f}x the fast path (target 0.95); max |difference| {diff:.1e}")
    # 2. the other models, against the seed fast path's rate of this run
    models = (("TwoClearance", TwoClearance(), 0.15),
              ("LateralTorsionalGear", LateralTorsionalGear(Omega=0.61), 0.15),
              ("LateralTorsionalGear, radial clearances",
               LateralTorsionalGear(Omega=0.61, c1=0.05, c2=0.05), 0.06))
    for name, model, target in models:
        z0 = np.ascontiguousarray(rng.uniform(-1.0, 1.0, size=(n_ic, model.dimension)))
        cpu_rate, wall_rate, err, ref_rate, stopped = _model_rate(model, z0, periods, n_check,
                                                                  repeats)
        ratio = cpu_rate / fast_rate
        desc = model.description
        print(f"{name} (d = {model.dimension}, {desc.n_surfaces} surfaces, {desc.n_regions} "
              f"regions): {cpu_rate:,.0f} traj-periods per CPU-second ({wall_rate:,.0f}/s wall) "
              f"= {ratio:.3f}x the seed fast path (target {target}); max error vs reference_flow "
              f"{err:.1e} (target 1e-12); {cpu_rate / ref_rate:,.0f}x the reference per core; "
              f"{stopped} stopped")
        key = name.split(",")[0] + ("_radial" if "radial" in name else "")
        out.update({f"{key}_rate_cpu": cpu_rate, f"{key}_ratio": ratio, f"{key}_error": err})
    return out


if __name__ == "__main__":
    main()
