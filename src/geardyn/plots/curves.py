"""Two-parameter bifurcation sets: SN / PD / GR curves with their codimension-2 points.

``plot_curves(curves, ax=None, plane=None)`` draws ``geardyn.continuation`` curves (SN solid
blue, PD dash-dot red, GR dashed green; period-1 curves thick, period-2 curves thin and lighter)
in their parameter plane, marks the codimension-2 points (GR-SN star, SN-PD diamond, PD-GR
triangle, cusp / generalised flip cross; curve ends on the domain edge are not marked) and
optionally lays them over the dominant-attractor map of a ``geardyn.parameter_plane`` dataset
with the same two parameters.  ``plot_curves_physical(curves, scaling)`` draws the same in
physical units of a gear pair: pinion speed [rpm] x backlash [um] (``geardyn.gears.Scaling``
``rpm_of_omega`` / ``backlash_of_b``; the (Omega, b) plane only).
"""

from __future__ import annotations

import numpy as np

from ..continuation.curves.merge import merge_codim2
from .diagram import _LABELS, _style

CURVE_STYLE = {"SN": {"color": "#1f4e9c", "ls": "-"}, "PD": {"color": "#c0392b", "ls": "-."},
               "GR": {"color": "#1e8449", "ls": "--"}}
#: the plane's categories (colour, legend label), in the order of their codes 0..4
PLANE_CATEGORIES = (("#f4f6fb", "plane: period 1"), ("#c9d9f0", "plane: period 2"),
                    ("#8fb3e0", "plane: period 3+"), ("#f5b7a5", "plane: chaotic"),
                    ("#dddddd", "plane: other"))
#: per period: line width and colour blend towards white (period-2n curves of the cascade)
PERIOD_STYLE = {1: (1.5, 0.0), 2: (0.9, 0.45), 4: (0.7, 0.65)}
CODIM2_MARKERS = {"GR-SN": ("*", "grazing-saddle-node"), "SN-PD": ("D", "SN-PD coincidence"),
                  "PD-GR": ("^", "PD-grazing"), "CP": ("X", "cusp"),
                  "GPD": ("P", "PD curve fold (generalised flip)")}


def _lighter(color: str, f: float) -> tuple:
    from matplotlib.colors import to_rgb

    return tuple((1 - f) * c + f for c in to_rgb(color))


def _plane_background(ax, ds, p1, p2, fx=None, fy=None) -> None:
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
    colors = [c for c, _ in PLANE_CATEGORIES]
    ext = None
    if len(x) > 1 and len(y) > 1:
        dx, dy = 0.5 * (x[1] - x[0]), 0.5 * (y[1] - y[0])
        ext = (x[0] - dx, x[-1] + dx, y[0] - dy, y[-1] + dy)
        if fx is not None:   # linear unit maps: the cell edges map to the cell edges
            ext = (float(fx(ext[0])), float(fx(ext[1])), float(fy(ext[2])), float(fy(ext[3])))
    ax.imshow(cat, origin="lower", aspect="auto", interpolation="nearest", extent=ext,
              cmap=ListedColormap(colors), norm=BoundaryNorm(np.arange(-0.5, 5.5), 5),
              zorder=0)


def plot_curves(curves, ax=None, *, plane=None, annotate: bool = True,
                figsize=(6.0, 4.2), transform=None, labels=None, title=None):
    """Draw two-parameter curves; returns the figure.

    curves : ``Curve`` objects in the same parameter pair (any periods; a codimension-2 point
    on several curves is drawn once, ``merge_codim2``, or a ``BifurcationSet``'s ``codim2``);
    plane : optional
    ``geardyn.parameter_plane`` dataset drawn underneath (period 1 / 2 / 3+ / chaotic /
    other); annotate : write the codimension-2 points' names; transform : optional pair of
    monotone increasing linear unit maps ``(fx, fy)`` applied to both parameters (and the
    plane's cells), labels : the axis labels then; title : replaces the default title.
    """
    from matplotlib.figure import Figure
    from matplotlib.lines import Line2D

    curves_in, curves = curves, list(curves)
    if not curves:
        raise ValueError("plot_curves needs at least one curve")
    pairs = {c.params for c in curves}
    if len(pairs) != 1:
        raise ValueError(f"all curves must share one parameter pair, got {sorted(pairs)}")
    p1, p2 = curves[0].params
    fx, fy = transform if transform is not None else (None, None)

    def tx(v):
        return np.asarray(fx(v), dtype=float) if fx is not None else np.asarray(v)

    def ty(v):
        return np.asarray(fy(v), dtype=float) if fy is not None else np.asarray(v)

    periods = sorted({c.n for c in curves})
    with _style():
        if ax is None:
            fig = Figure(figsize=figsize)
            ax = fig.subplots()
        else:
            fig = ax.figure
        if plane is not None:
            _plane_background(ax, plane, p1, p2, fx, fy)
        seen_kinds, seen_marks = set(), set()
        for c in curves:
            st = CURVE_STYLE[c.kind]
            lw, fade = PERIOD_STYLE.get(c.n, (0.6, 0.75))
            ax.plot(tx(c.values[p1]), ty(c.values[p2]), color=_lighter(st["color"], fade),
                    ls=st["ls"], lw=lw, zorder=2 if c.n == 1 else 1.5)
            seen_kinds.add((c.kind, c.n))
        merged = getattr(curves_in, "codim2", None)
        for sp in merge_codim2(curves) if merged is None else merged:
            if sp.kind not in CODIM2_MARKERS:
                continue
            mk = CODIM2_MARKERS[sp.kind][0]
            ms = (9 if mk == "*" else 6) * (1.0 if sp.period == 1 else 0.7)
            ax.plot(tx(sp.values[p1]), ty(sp.values[p2]), mk, ms=ms,
                    mfc="white" if mk != "*" else "#f1c40f", mec="black", zorder=4)
            seen_marks.add(sp.kind)
            if annotate:
                ax.annotate(sp.kind if sp.period == 1 else f"{sp.kind} (P{sp.period})",
                            (float(tx(sp.values[p1])), float(ty(sp.values[p2]))),
                            fontsize=6, xytext=(4, 4), textcoords="offset points")
        handles = []
        for n in periods:
            for k in ("SN", "PD", "GR"):
                if (k, n) in seen_kinds:
                    lw, fade = PERIOD_STYLE.get(n, (0.6, 0.75))
                    handles.append(Line2D([], [], color=_lighter(CURVE_STYLE[k]["color"], fade),
                                          ls=CURVE_STYLE[k]["ls"], lw=lw,
                                          label=f"{k} curve, period {n}"))
        handles += [Line2D([], [], ls="", marker=CODIM2_MARKERS[k][0], mec="black",
                           mfc="#f1c40f" if k == "GR-SN" else "white",
                           label=CODIM2_MARKERS[k][1]) for k in CODIM2_MARKERS
                    if k in seen_marks]
        if plane is not None:
            from matplotlib.patches import Patch

            handles += [Patch(facecolor=c, edgecolor="#999999", lw=0.4, label=lab)
                        for c, lab in PLANE_CATEGORIES]
        ax.legend(handles=handles, fontsize=5.5, loc="best")
        b1 = curves[0].bounds.get(p1)
        b2 = curves[0].bounds.get(p2)
        if b1:
            ax.set_xlim(*(float(v) for v in tx(np.asarray(b1))))
        if b2:
            ax.set_ylim(*(float(v) for v in ty(np.asarray(b2))))
        lx, ly = labels if labels is not None else (_LABELS.get(p1, p1), _LABELS.get(p2, p2))
        ax.set_xlabel(lx)
        ax.set_ylabel(ly)
        pt = ("periods " if len(periods) > 1 else "period ") + ", ".join(map(str, periods))
        over = ", over the brute-force plane" if plane is not None else ""
        ax.set_title(title or f"two-parameter bifurcation set ({pt}){over}", fontsize=8)
    return fig


def plot_curves_physical(curves, scaling, *, plane=None, backlash_kind: str = "normal",
                         annotate: bool = True, figsize=(6.0, 4.2)):
    """The (Omega, b) curves in physical units of a gear pair: pinion speed [rpm] x backlash
    [um] of ``backlash_kind`` (``scaling``: a ``geardyn.gears.Scaling``, e.g.
    ``OperatingPoint(...).scaling(HelicalPair.seed_table2())``; both maps are linear, so the
    curves, the codimension-2 points and the plane's cells map exactly).  Returns the figure."""
    curves = list(curves)
    if not curves:
        raise ValueError("plot_curves_physical needs at least one curve")
    if curves[0].params != ("Omega", "b"):
        raise ValueError(f"physical units need curves in (Omega, b), got {curves[0].params}")
    if not (hasattr(scaling, "rpm_of_omega") and hasattr(scaling, "backlash_of_b")):
        raise TypeError(f"scaling must be a geardyn.gears.Scaling (rpm_of_omega, "
                        f"backlash_of_b), got {type(scaling).__name__}")
    scaling.backlash_of_b(1.0, backlash_kind)      # validates the kind
    return plot_curves(
        curves, plane=plane, annotate=annotate, figsize=figsize,
        transform=(scaling.rpm_of_omega, lambda b: scaling.backlash_of_b(b, backlash_kind)),
        labels=("pinion speed [rpm]", f"backlash ({backlash_kind}) [µm]"),
        title=f"bifurcation set in physical units ({scaling.torque_Nm:.4g} N m, "
              f"bc = {scaling.bc_um:g} µm)")
