"""Two-parameter bifurcation sets: SN / PD / GR curves with their codimension-2 points.

``plot_curves(curves, ax=None, plane=None)`` draws ``geardyn.continuation`` curves (SN solid
blue, PD dash-dot red, GR dashed green) in their parameter plane, marks the codimension-2 points
(GR-SN star, SN-PD diamond, PD-GR triangle, cusp / generalised flip cross; curve ends on the
domain edge are not marked) and optionally lays them over the dominant-attractor map of a
``geardyn.parameter_plane`` dataset with the same two parameters.
"""

from __future__ import annotations

import numpy as np

from .diagram import _LABELS, _style

CURVE_STYLE = {"SN": {"color": "#1f4e9c", "ls": "-"}, "PD": {"color": "#c0392b", "ls": "-."},
               "GR": {"color": "#1e8449", "ls": "--"}}
CODIM2_MARKERS = {"GR-SN": ("*", "grazing-saddle-node"), "SN-PD": ("D", "SN-PD coincidence"),
                  "PD-GR": ("^", "PD-grazing"), "CP": ("X", "cusp"),
                  "GPD": ("P", "PD curve fold (generalised flip)")}


def _plane_background(ax, ds, p1, p2) -> None:
    from matplotlib.colors import BoundaryNorm, ListedColormap

    if ds.attrs.get("x_param") != p1 or ds.attrs.get("y_param") != p2:
        raise ValueError(f"the parameter plane is in ({ds.attrs.get('x_param')!r}, "
                         f"{ds.attrs.get('y_param')!r}), the curves in ({p1!r}, {p2!r})")
    x, y = ds[p1].values, ds[p2].values
    motion = ds["dominant_motion"].values
    per = ds["dominant_period"].values
    cat = np.full(motion.shape, 4.0)
    periodic = motion == "periodic"
    cat[periodic] = np.select([per[periodic] == 1, per[periodic] == 2], [0, 1], 2)
    cat[motion == "chaotic"] = 3
    colors = ["#f4f6fb", "#c9d9f0", "#8fb3e0", "#f5b7a5", "#dddddd"]
    ext = None
    if len(x) > 1 and len(y) > 1:
        dx, dy = 0.5 * (x[1] - x[0]), 0.5 * (y[1] - y[0])
        ext = (x[0] - dx, x[-1] + dx, y[0] - dy, y[-1] + dy)
    ax.imshow(cat, origin="lower", aspect="auto", interpolation="nearest", extent=ext,
              cmap=ListedColormap(colors), norm=BoundaryNorm(np.arange(-0.5, 5.5), 5),
              zorder=0)


def plot_curves(curves, ax=None, *, plane=None, annotate: bool = True,
                figsize=(6.0, 4.2)):
    """Draw two-parameter curves; returns the figure.

    curves : ``Curve`` objects in the same parameter pair; plane : optional
    ``geardyn.parameter_plane`` dataset drawn underneath (P-1 / P-2 / P-4+ / chaotic /
    other); annotate : write the codimension-2 points' names.
    """
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D

    curves = list(curves)
    if not curves:
        raise ValueError("plot_curves needs at least one curve")
    pairs = {c.params for c in curves}
    if len(pairs) != 1:
        raise ValueError(f"all curves must share one parameter pair, got {sorted(pairs)}")
    p1, p2 = curves[0].params
    with _style():
        if ax is None:
            fig = Figure(figsize=figsize)
            ax = fig.subplots()
        else:
            fig = ax.figure
        if plane is not None:
            _plane_background(ax, plane, p1, p2)
        seen_kinds, seen_marks = set(), set()
        for c in curves:
            st = CURVE_STYLE[c.kind]
            ax.plot(c.values[p1], c.values[p2], color=st["color"], ls=st["ls"], lw=1.2,
                    zorder=2)
            seen_kinds.add(c.kind)
            for sp in c.special_points:
                if sp.kind not in CODIM2_MARKERS:
                    continue
                mk = CODIM2_MARKERS[sp.kind][0]
                ax.plot(sp.values[p1], sp.values[p2], mk, ms=9 if mk == "*" else 6,
                        mfc="white" if mk != "*" else "#f1c40f", mec="black", zorder=4)
                seen_marks.add(sp.kind)
                if annotate:
                    ax.annotate(sp.kind, (sp.values[p1], sp.values[p2]), fontsize=6,
                                xytext=(4, 4), textcoords="offset points")
        handles = [Line2D([], [], color=CURVE_STYLE[k]["color"], ls=CURVE_STYLE[k]["ls"],
                          label=f"{k} curve") for k in ("SN", "PD", "GR") if k in seen_kinds]
        handles += [Line2D([], [], ls="", marker=CODIM2_MARKERS[k][0], mec="black",
                           mfc="#f1c40f" if k == "GR-SN" else "white",
                           label=CODIM2_MARKERS[k][1]) for k in CODIM2_MARKERS
                    if k in seen_marks]
        ax.legend(handles=handles, fontsize=6, loc="best")
        b1 = curves[0].bounds.get(p1)
        b2 = curves[0].bounds.get(p2)
        if b1:
            ax.set_xlim(*b1)
        if b2:
            ax.set_ylim(*b2)
        ax.set_xlabel(_LABELS.get(p1, p1))
        ax.set_ylabel(_LABELS.get(p2, p2))
        ax.set_title(f"two-parameter bifurcation set (period {curves[0].n})", fontsize=8)
    return fig
