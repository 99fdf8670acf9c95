"""Bifurcation diagrams of continued branches, like the seed's Figure 2 (matplotlib, Agg).

Stable parts solid, unstable parts dashed; every special point marked and named (GR1, SN1,
GR2-SN2, PD1, ...); every segment of constant label annotated with its n-p-q label.
"""

from __future__ import annotations

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

_MARKERS = {"SN": "o", "PD": "s", "NS": "D", "GR": "^", "GR-SN": "*"}
_COLORS = ("tab:blue", "tab:red", "tab:green", "tab:purple", "tab:orange", "tab:brown")


def _runs(flags):
    """Index runs ``[i0, i1]`` of equal values of ``flags``."""
    out, start = [], 0
    for i in range(1, len(flags) + 1):
        if i == len(flags) or flags[i] != flags[start]:
            out.append((start, i - 1, flags[start]))
            start = i
    return out


def plot_branch(branch, ax=None, *, measure: str = "y1_max", color=None, label_segments=True,
                name_points=True, min_label_span: float = 0.02, prefix: str = ""):
    """Draw ``branch`` (parameter against ``measure``) into ``ax`` (a new figure if None)."""
    if ax is None:
        _, ax = plt.subplots(figsize=(9, 5.5))
    x = branch.param
    y = branch.amplitude(measure)
    color = color or _COLORS[(branch.n.bit_length() - 1) % len(_COLORS)]
    for i0, i1, st in _runs(list(branch.stable)):
        j1 = min(i1 + 1, len(x) - 1)  # join to the next point so no gap remains
        ax.plot(x[i0:j1 + 1], y[i0:j1 + 1], "-" if st else "--", color=color,
                lw=1.6 if st else 1.1)
    if label_segments:
        span_x = max(float(np.ptp(x)), 1e-12)
        for i0, i1, lab in branch.segments():
            if i1 - i0 < 2 and abs(x[i1] - x[i0]) < min_label_span * span_x:
                continue
            k = (i0 + i1) // 2
            ax.annotate(lab, (x[k], y[k]), textcoords="offset points", xytext=(4, 4),
                        fontsize=7, color=color)
    for sp in branch.special_points:
        yv = _measure_of(sp, measure, branch)
        ax.plot([sp.value], [yv], _MARKERS.get(sp.kind, "x"), color="k", ms=6,
                mfc="none" if sp.kind != "GR-SN" else "k")
        if name_points:
            ax.annotate(prefix + sp.name, (sp.value, yv), textcoords="offset points",
                        xytext=(-6, -12), fontsize=7)
    ax.set_xlabel(branch.param_name)
    ax.set_ylabel({"y1_max": "max $y_1$", "y1_min": "min $y_1$", "amplitude":
                   "$(\\max y_1 - \\min y_1)/2$", "poincare": "Poincaré $y_1$"}[measure])
    return ax


def _measure_of(sp, measure, branch) -> float:
    orb = sp.orbit
    if measure == "y1_max":
        return float(getattr(orb, "y1_max", sp.y0[0]))
    if measure == "y1_min":
        return float(getattr(orb, "y1_min", sp.y0[0]))
    if measure == "amplitude":
        return 0.5 * float(getattr(orb, "y1_max", 0.0) - getattr(orb, "y1_min", 0.0))
    return float(sp.y0[0])


def plot_branches(branches, path=None, *, measure: str = "y1_max", title: str | None = None,
                  ax=None):
    """Several branches in one diagram (the period-1 branch and those born at its PD points);
    saved to ``path`` (png/pdf/svg) when given.  Returns the figure."""
    if ax is None:
        fig, ax = plt.subplots(figsize=(10, 6))
    else:
        fig = ax.figure
    for k, br in enumerate(branches):
        plot_branch(br, ax, measure=measure, prefix="" if k == 0 else f"P{br.n}:")
    from matplotlib.lines import Line2D

    handles = [Line2D([], [], ls="-", color="k", label="stable"),
               Line2D([], [], ls="--", color="k", label="unstable")]
    periods = sorted({br.n for br in branches})
    handles += [Line2D([], [], color=_COLORS[(n.bit_length() - 1) % len(_COLORS)],
                       label=f"period {n}") for n in periods]
    ax.legend(handles=handles, fontsize=8, loc="best")
    if title:
        ax.set_title(title)
    ax.grid(alpha=0.3)
    if path is not None:
        fig.savefig(path, dpi=150, bbox_inches="tight")
        plt.close(fig)
    return fig
