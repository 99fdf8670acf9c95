"""``python -m geardyn.demo --out DIR``: the period-1 orbit at the study's nominal point.

Shoots the period-1 orbit of ``GearModel.seed_study()`` (Table 1, b = 0.6, Omega = 1.2,
phi = pi), prints its label, Floquet multipliers and stability, and writes a phase portrait.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np


def main(argv=None) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from . import GearModel, shoot, simulate

    parser = argparse.ArgumentParser(prog="python -m geardyn.demo", description=__doc__)
    parser.add_argument("--out", default="results/demo", help="output directory")
    args = parser.parse_args(argv)
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)

    model = GearModel.seed_study()
    orbit = None
    for guess in [(0.9, -0.3), (1.0, 0.0), (0.5, 0.5), (1.2, -0.5), (0.0, 0.0)]:
        orbit = shoot(model, guess, period=1)
        if orbit.converged:
            break
    print(f"model: {model}")
    print(f"period-1 orbit: {orbit.label}  y0 = {orbit.y0}  ({orbit.message})")
    print("Floquet multipliers: " + ", ".join(f"{m:.6f}" for m in orbit.multipliers))
    print(f"stable: {orbit.stable}   det M = {np.prod(orbit.multipliers).real:.12f} "
          f"(Liouville {model.liouville_det(1):.12f})")
    traj = simulate(model, orbit.y0, 1, samples_per_period=512)
    attractor = simulate(model, orbit.y0 + [1e-3, 0.0], 64, transient=400,
                         samples_per_period=256)
    fig, ax = plt.subplots(figsize=(6, 4.5), constrained_layout=True)
    ax.plot(attractor.y[:, 0], attractor.y[:, 1], lw=0.6, color="0.6",
            label="attractor reached from a perturbation")
    ax.plot(traj.y[:, 0], traj.y[:, 1], lw=1.6, color="C3", label=f"{orbit.label} orbit")
    ax.plot(*orbit.y0, "o", color="C3")
    for s in (-model.b, model.b):
        ax.axvline(s, color="k", lw=0.8, ls=":")
    ax.set_xlabel("$y_1$")
    ax.set_ylabel("$y_2$")
    ax.set_title(f"b = {model.b}, $\\Omega$ = {model.Omega}, $\\varphi$ = $\\pi$")
    ax.legend(fontsize=8)
    path = out / "phase_portrait.png"
    fig.savefig(path, dpi=150)
    print(f"phase portrait: {path.resolve()}")
    return path


if __name__ == "__main__":
    main()
