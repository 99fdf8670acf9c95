"""Coverage study of ``geardyn.identify``'s 95 % intervals with exact fits (printed only).

Jump speeds of the seed gear pair at (b, chi) = (0.6, 0.1) (SN1, SN3 up; SN4 down), each
measured in ``sweeps`` sweeps with 1 % relative Gaussian noise, are fitted ``trials`` times
(profile intervals); the share of trials whose marginal intervals hold b and chi, and whose
simultaneous intervals hold both, is printed with its Clopper-Pearson 95 % interval.  This is
the study the suite's former 20-trial tests ran (about 9 s per trial on an idle core); the
suite checks the intervals' calibration with one fit and the linearised sampling distribution
(``tests/test_identify.py::test_noisy_data_intervals_cover_at_95_percent``).

Run: ``python benchmarks/identify_coverage.py [trials] [sweeps]`` (default 20 trials, 3 and 1
sweeps).
"""

from __future__ import annotations

import sys
import time

import numpy as np

import geardyn
from geardyn.basins.certify import rate_interval

TRUE = {"b": 0.6, "chi": 0.1}
GUESS = {"b": 0.57, "chi": 0.115}
RANGE = (0.45, 0.8)


def true_jumps() -> dict:
    m = geardyn.GearModel.seed_study(Omega=RANGE[0]).replace(**TRUE)
    br = geardyn.continuation(m, "Omega", [m.b + m.Wm / m.cos_beta, 0.0], RANGE[1])
    sn = {sp.name: sp.value for sp in br.special_points}
    return {"up": [sn["SN1"], sn["SN3"]], "down": [sn["SN4"]]}


def coverage(jumps, trials: int, sweeps: int, seed: int = 2026):
    rng = np.random.default_rng(seed)
    inside = np.zeros(3, dtype=int)
    guess = geardyn.GearModel.seed_study().replace(**GUESS)
    for _ in range(trials):
        data = {k: [v * (1 + 0.01 * rng.standard_normal()) for v in vals * sweeps]
                for k, vals in jumps.items()}
        res = geardyn.identify(guess, data, rel_sigma=0.01, omega_range=RANGE)
        if res.status != "ok":
            print(f"    trial status {res.status}: {res.message}")
            continue
        inside += [res.ci95["b"][0] <= TRUE["b"] <= res.ci95["b"][1],
                   res.ci95["chi"][0] <= TRUE["chi"] <= res.ci95["chi"][1],
                   all(res.ci95_joint[p][0] <= TRUE[p] <= res.ci95_joint[p][1]
                       for p in ("b", "chi"))]
    return inside


def main(trials: int = 20, sweeps_list=(3, 1)) -> None:
    jumps = true_jumps()
    for sweeps in sweeps_list:
        t0 = time.perf_counter()
        inside = coverage(jumps, trials, sweeps)
        wall = time.perf_counter() - t0
        parts = []
        for name, k in zip(("b", "chi", "both (simultaneous)"), inside, strict=True):
            lo, hi = rate_interval(int(k), trials, 0.95)
            parts.append(f"{name} {k}/{trials} [{100 * lo:.1f}, {100 * hi:.1f}] %")
        print(f"identify coverage, {sweeps} sweep(s) per jump: " + "; ".join(parts)
              + f" ({wall:.0f} s)")


if __name__ == "__main__":
    args = sys.argv[1:]
    main(int(args[0]) if args else 20,
         (int(args[1]),) if len(args) > 1 else (3, 1))
