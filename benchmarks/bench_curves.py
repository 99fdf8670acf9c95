"""Benchmark: the two-parameter bifurcation set of the seed's period-1 orbits (issue 13).

Omega in [0.2, 2], b in [0.05, 1.0]: one-parameter branches at b = 0.2, 0.6 and 0.95 seed every
SN, PD and GR curve (``geardyn.continuation.curves.bifurcation_set``); each curve is followed to
the edges of the domain, its codimension-2 points located.  Target: <= 30 s on the 2-core box.

    python benchmarks/bench_curves.py [--figure out/bifurcation_set]
"""

from __future__ import annotations

import sys
import time

import geardyn
from geardyn.continuation.curves import bifurcation_set

BOUNDS = {"Omega": (0.2, 2.0), "b": (0.05, 1.0)}
SEEDS = (0.2, 0.6, 0.95)


def start_state(m):
    return [m.b + m.Wm / m.cos_beta, 0.0]


def main(figure: str | None = None) -> dict:
    model = geardyn.GearModel.seed_study(Omega=0.2, b=0.6)
    # warm-up: compile the kernels outside the timing
    geardyn.continuation(model, "Omega", start_state(model), 0.25)
    t0 = time.perf_counter()
    curves = bifurcation_set(model, ("Omega", "b"), BOUNDS, SEEDS, start_state)
    seconds = time.perf_counter() - t0
    n_pts = sum(len(c) for c in curves)
    print(f"bifurcation set of the period-1 orbits, Omega {BOUNDS['Omega']}, b {BOUNDS['b']}: "
          f"{len(curves)} curves, {n_pts} points in {seconds:.2f} s (target <= 30 s)")
    for c in curves:
        print(f"  {c.kind} curve: {len(c)} points, Omega [{c.values['Omega'].min():.6f}, "
              f"{c.values['Omega'].max():.6f}], b [{c.values['b'].min():.4f}, "
              f"{c.values['b'].max():.4f}], {c.stats['seconds']:.2f} s")
        for sp in c.special_points:
            if sp.kind != "EP":
                print("     " + sp.summary())
    if figure:
        from geardyn.plots import save_figure
        from geardyn.plots.curves import plot_curves

        print("figure:", [str(p) for p in save_figure(plot_curves(curves), figure,
                                                       formats=("png",), dpi=150)])
    return {"seconds": seconds, "curves": len(curves), "points": n_pts}


if __name__ == "__main__":
    args = sys.argv[1:]
    main(args[args.index("--figure") + 1] if "--figure" in args else None)
