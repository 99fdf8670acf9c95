"""Benchmark: stick-slip (Filippov sliding) on the generic kernels, and the cost of the exact
contact bookkeeping for models that never slide.

1. A forced Coulomb oscillator ``x'' + 0.05 x' + x + 0.5 sign(x') = cos(0.4 tau)`` written with
   the surface ``v = 0`` (sticking is sliding on it): trajectory-periods per CPU-second of the
   kernels against ``geardyn.reference_flow`` (solve_ivp, DOP853, its own sliding logic) in the
   same run, and their largest difference (issue 18 targets: >= 1000x per core at <= 1e-9).
2. ``TwoClearance`` (never slides or sticks): this branch's kernels against main's, timed in a
   subprocess with ``PYTHONPATH=/work/main/src`` when that checkout exists (target: >= 98 %).

Printed as ratios measured in the same run, not asserted.
"""

from __future__ import annotations

import os
import subprocess
import sys
import time
from pathlib import Path

import numpy as np

from geardyn.flow import strobe_flow
from geardyn.reference import reference_flow

sys.path.insert(0, str(Path(__file__).parents[1] / "tests"))
from support.contact_models import Coulomb  # noqa: E402

MAIN = Path("/work/main/src")


def _best_cpu(fn, repeats=3):
    best = np.inf
    for _ in range(repeats):
        t0 = time.process_time()
        fn()
        best = min(best, time.process_time() - t0)
    return best


_TWO_CLEARANCE = """
import time, numpy as np
from geardyn.flow import strobe_flow
from geardyn.models import TwoClearance
m = TwoClearance()
z = np.ascontiguousarray(np.random.default_rng(2026).uniform(-1, 1, size=({n}, 4)))
strobe_flow(m, z[:10], 1)
best = np.inf
for _ in range(5):
    t0 = time.process_time()
    strobe_flow(m, z, {periods})
    best = min(best, time.process_time() - t0)
print({n} * {periods} / best)
"""


def _two_clearance_rate(src: Path, n: int, periods: int) -> float:
    env = dict(os.environ, PYTHONPATH=str(src), NUMBA_NUM_THREADS="1")
    out = subprocess.run([sys.executable, "-c", _TWO_CLEARANCE.format(n=n, periods=periods)],
                         env=env, capture_output=True, text=True, check=True)
    return float(out.stdout.strip().splitlines()[-1])


def main(n_ic: int = 4000, periods: int = 10, n_check: int = 4) -> dict:
    model = Coulomb(mu=0.5, P=1.0, c=0.05, Omega=0.4)
    rng = np.random.default_rng(18)
    y0 = np.ascontiguousarray(rng.uniform([-1.5, -1.0], [1.5, 1.0], size=(n_ic, 2)))
    strobe_flow(model, y0[:10], 1)
    cpu = _best_cpu(lambda: strobe_flow(model, y0, periods))
    res = strobe_flow(model, y0, periods)
    rate = n_ic * periods / cpu
    err, c_ref, slid = 0.0, 0.0, 0
    for y in y0[:n_check]:
        t0 = time.process_time()
        x, _, _, _ = reference_flow(model, y, 1)
        c_ref += time.process_time() - t0
        one = strobe_flow(model, y, 1)
        err = max(err, float(np.abs(one.y - x).max()))
        slid += int(one.stats.sliding)
    ref_rate = n_check / c_ref
    print(f"Coulomb stick-slip, {n_ic} states x {periods} periods: {rate:,.0f} traj-periods per "
          f"CPU-second ({res.stats.sliding.sum() / (n_ic * periods):.2f} sliding phases per "
          f"period), reference_flow {ref_rate:.2f} per CPU-second: {rate / ref_rate:,.0f}x per "
          f"core (target 1000x); max error {err:.1e} over {n_check} checked states with {slid} "
          f"sliding phases (target 1e-9); "
          f"{int(np.sum(res.status != 0))} stopped")
    out = {"speedup": rate / ref_rate, "error": err}
    src = Path(__file__).parents[1] / "src"
    if MAIN.is_dir() and MAIN.resolve() != src.resolve():
        # alternated, best of two each: the shared machine's load drifts
        here = _two_clearance_rate(src, 20_000, 5)
        main_rate = _two_clearance_rate(MAIN, 20_000, 5)
        here = max(here, _two_clearance_rate(src, 20_000, 5))
        main_rate = max(main_rate, _two_clearance_rate(MAIN, 20_000, 5))
        print(f"TwoClearance on one thread: this tree {here:,.0f}, main {main_rate:,.0f} "
              f"traj-periods per CPU-second = {here / main_rate:.1%} of main (target >= 98 %)")
        out["no_sliding_ratio"] = here / main_rate
    return out


if __name__ == "__main__":
    main()
