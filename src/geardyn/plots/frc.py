"""The frequency-response view: harmonic-balance branches against exact shooting (matplotlib,
Agg).

``plot_frc`` draws an amplitude of one observable of a harmonic-balance branch
(``geardyn.hb.frc``) against the parameter, stable parts solid and unstable parts dashed, its
folds, period doublings and Neimark-Sacker points marked, and overlays in the same axes the
exact branch of ``geardyn.continuation`` (its ``y1_max`` / ``y1_min``: the extrema of the first
surface's coordinate) and the brute-force up / down sweep points of ``geardyn.hb.frc.sweep``.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from ..hb.solution import observable  # noqa: E402
from .branch import _runs  # noqa: E402

_MARK = {"SN": "o", "PD": "s", "NS": "D", "GR": "v", "GR-SN": "o"}


def frc_amplitude(branch, index: int = 0, measure: str = "max", harmonic: int = 1):
    """The amplitude ``measure`` (``geardyn.hb.observable``) of state ``index`` at every point
    of a harmonic-balance branch."""
    H, d = branch.problem.H, branch.problem.model.dimension
    return np.array([observable(z, H, d, index, measure, harmonic) for z in branch.y0])


def plot_frc(branch, ax=None, *, index: int = 0, measure: str = "max", harmonic: int = 1,
             exact=None, sweep=None, color: str = "tab:blue", title: str | None = None):
    """Draw the FRC of ``branch`` into ``ax`` (a new figure if None) and return ``ax``.

    Parameters
    ----------
    branch : a harmonic-balance ``Branch`` (``geardyn.hb.frc``).
    index, measure, harmonic : the observable (state index) and its amplitude: ``"max"``,
        ``"min"``, ``"rms"``, ``"amplitude"``, ``"mean"`` or ``"harmonic"`` (of order
        ``harmonic``).
    exact : an exact ``Branch`` of the same model (``geardyn.continuation``), drawn for
        ``measure`` ``"max"`` / ``"min"`` (its ``y1_max`` / ``y1_min``), thin black, stable
        solid and unstable dotted.
    sweep : the Dataset of ``geardyn.hb.frc.sweep`` (up: triangles up, down: triangles down),
        drawn for ``"max"`` / ``"min"``.
    """
    if ax is None:
        _, ax = plt.subplots(figsize=(9, 5.5))
    mu = np.asarray(branch.param)
    amp = frc_amplitude(branch, index, measure, harmonic)
    H = branch.problem.H
    seen = set()
    for i0, i1, st in _runs(list(np.asarray(branch.stable, bool))):
        j1 = min(i1 + 1, len(mu) - 1)
        key = "stable" if st else "unstable"
        ax.plot(mu[i0:j1 + 1], amp[i0:j1 + 1], color=color, lw=1.6, ls="-" if st else "--",
                label=None if key in seen else f"HB H = {H}, {key}")
        seen.add(key)
    for sp in branch.special_points:
        j = int(np.argmin(np.abs(mu - sp.value) + 1e9 * (np.arange(len(mu)) < sp.index)))
        ax.plot([sp.value], [amp[j]], _MARK.get(sp.kind, "o"), color=color, mfc="white",
                ms=7, zorder=5)
        ax.annotate(sp.name or sp.kind, (sp.value, amp[j]), textcoords="offset points",
                    xytext=(4, 6), fontsize=8)
    if exact is not None and measure in ("max", "min"):
        ya = exact.y1_max if measure == "max" else exact.y1_min
        for i0, i1, st in _runs(list(np.asarray(exact.stable, bool))):
            j1 = min(i1 + 1, len(exact) - 1)
            ax.plot(exact.param[i0:j1 + 1], ya[i0:j1 + 1], color="black", lw=0.8,
                    ls="-" if st else ":", zorder=4,
                    label="exact shooting" if i0 == 0 else None)
    if sweep is not None and measure in ("max", "min"):
        p = list(sweep.coords)[0]
        ax.plot(sweep[p], sweep[f"up_{measure}"], "^", color="tab:green", ms=4,
                label="sweep up")
        ax.plot(sweep[p], sweep[f"down_{measure}"], "v", color="tab:orange", ms=4,
                label="sweep down")
    name = branch.param_name
    ax.set_xlabel({"Omega": r"$\Omega$"}.get(name, name))
    state = branch.problem.model.state_names[index]
    ax.set_ylabel(f"{measure} {state}" if measure != "harmonic"
                  else f"|harmonic {harmonic}| of {state}")
    ax.legend(fontsize=8, loc="best")
    if title:
        ax.set_title(title)
    return ax
