"""Bifurcation diagrams of continued branches, like the seed's Figure 2 (matplotlib, Agg).

Stable parts solid, unstable parts dashed; every special point marked (key: SN \u25cb, PD \u25a1,
GR \u25b3, GR-SN \u2605) and named (GR1, SN1, GR2-SN2, PD1, ...); every segment of constant
label annotated with its n-p-q label.  Labels are placed without overlaps (``place_labels``).
"""

from __future__ import annotations

import math
from pathlib import Path

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

_MARKERS = {"SN": "o", "PD": "s", "NS": "D", "GR": "^", "GR-SN": "*"}
#: the marker key every continuation figure carries: kind -> (marker, symbol, meaning)
MARKER_KEY = {"SN": ("o", "\u25cb", "saddle-node (fold)"),
              "PD": ("s", "\u25a1", "period doubling"),
              "GR": ("^", "\u25b3", "grazing"),
              "GR-SN": ("*", "\u2605", "grazing fold")}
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
                name_points=True, min_label_span: float = 0.02, prefix: str = "",
                place: bool = True):
    """Draw ``branch`` (parameter against ``measure``) into ``ax`` (a new figure if None).

    With ``place`` (default) the special-point names and segment labels are placed at once
    without overlaps (``place_labels``); ``plot_branches`` passes ``place=False`` and places
    the labels of all its branches together."""
    if ax is None:
        _, ax = plt.subplots(figsize=(9, 5.5))
    labels = _draw_branch(branch, ax, measure, color, label_segments, name_points,
                          min_label_span, prefix)
    ax.set_xlabel({"Omega": r"$\Omega$", "b": "$b$"}.get(branch.param_name, branch.param_name))
    ax.set_ylabel(measure_label(branch, measure))
    if place:
        place_labels(ax, labels)
        return ax
    ax._geardyn_labels = getattr(ax, "_geardyn_labels", []) + labels
    return ax


def _draw_branch(branch, ax, measure, color, label_segments, name_points, min_label_span,
                 prefix) -> list[dict]:
    """Draw the curve and markers; return the labels to place (special points first)."""
    x = branch.param
    y = branch.amplitude(measure)
    color = color or _COLORS[(branch.n.bit_length() - 1) % len(_COLORS)]
    for i0, i1, st in _runs(list(branch.stable)):
        j1 = min(i1 + 1, len(x) - 1)  # join to the next point so no gap remains
        ax.plot(x[i0:j1 + 1], y[i0:j1 + 1], "-" if st else "--", color=color,
                lw=1.6 if st else 1.1)
    points, segs = [], []
    for sp in branch.special_points:
        yv = _measure_of(sp, measure, branch)
        ax.plot([sp.value], [yv], _MARKERS.get(sp.kind, "x"), color="k", ms=6,
                mfc="none" if sp.kind != "GR-SN" else "k")
        points.append({"text": prefix + sp.name, "xy": (float(sp.value), float(yv)),
                       "color": "k", "kind": "point", "value": float(sp.value),
                       "show": bool(name_points)})
    if label_segments:
        span_x = max(float(np.ptp(x)), 1e-12)
        for i0, i1, lab in branch.segments():
            if i1 - i0 < 2 and abs(x[i1] - x[i0]) < min_label_span * span_x:
                continue
            k = (i0 + i1) // 2
            segs.append({"text": lab, "xy": (float(x[k]), float(y[k])), "color": color,
                         "kind": "segment", "show": True})
    return points + segs


#: candidate distances (points) of a label from its anchor, nearest first
_RADII = (3.0, 8.0, 14.0, 22.0, 32.0, 44.0, 58.0)


def _angles(ring: int):
    base = [270, 0, 180, 90, 315, 45, 225, 135]
    if ring < 2:
        return base
    return base + [292.5, 337.5, 22.5, 67.5, 112.5, 157.5, 202.5, 247.5]


def place_labels(ax, labels, *, fontsize: float = 7.0, avoid=()) -> list[dict]:
    """Place text labels near their anchors so that no two overlap (greedy, in order).

    ``labels``: dicts with ``text``, ``xy`` (data coordinates), ``color``, ``kind``
    (``"point"`` for a special point, ``"segment"`` for an n-p-q segment label), ``show`` and
    optionally ``bbox`` (the text's box style, as matplotlib's ``bbox=``).
    Each label is tried at growing distances (``_RADII``) and several directions from its
    anchor (below first, as the seed labels its points) and put at the first position whose
    box overlaps no placed label, no special-point marker and stays inside the axes; labels
    put beyond the second ring get a thin leader line.  The axis limits are frozen first (the
    positions are computed in display coordinates).  Returns the labels that found no place:
    special points among them are listed beside the axes (``fig.text``), segment labels are
    left out (they are in the bifurcation table).  ``avoid``: artists (e.g. an inset axes)
    whose tight boxes, tick labels included, no label may overlap."""
    from matplotlib.transforms import Bbox

    fig = ax.figure
    if fig.canvas is None or not hasattr(fig.canvas, "get_renderer"):
        from matplotlib.backends.backend_agg import FigureCanvasAgg

        FigureCanvasAgg(fig)
    ax.autoscale_view()
    ax.set_xlim(ax.get_xlim())
    ax.set_ylim(ax.get_ylim())
    renderer = fig.canvas.get_renderer()
    px = fig.dpi / 72.0
    frame = ax.get_window_extent(renderer)
    placed: list = [a.get_tightbbox(renderer) for a in avoid]
    marker_r = 4.0 * px
    for lab in labels:
        if lab["kind"] == "point":
            cx, cy = ax.transData.transform(lab["xy"])
            placed.append(Bbox.from_extents(cx - marker_r, cy - marker_r, cx + marker_r,
                                            cy + marker_r))
    unplaced = []
    for lab in labels:
        if not lab["show"]:
            continue
        t = ax.text(0, 0, lab["text"], fontsize=fontsize, color=lab["color"],
                    ha="center", va="center", bbox=lab.get("bbox"))
        ext = t.get_window_extent(renderer)
        t.remove()
        w, h = ext.width + 2.0, ext.height + 1.0
        ax_, ay = ax.transData.transform(lab["xy"])
        spot = None
        for ring, r in enumerate(_RADII):
            for a in _angles(ring):
                c, s_ = np.cos(np.radians(a)), np.sin(np.radians(a))
                dx = c * (r * px + 0.5 * w * abs(c) / max(abs(c), abs(s_)))
                dy = s_ * (r * px + 0.5 * h * abs(s_) / max(abs(c), abs(s_)))
                box = Bbox.from_extents(ax_ + dx - w / 2, ay + dy - h / 2, ax_ + dx + w / 2,
                                        ay + dy + h / 2)
                if box.x0 < frame.x0 or box.x1 > frame.x1 or box.y0 < frame.y0 or \
                        box.y1 > frame.y1:
                    continue
                if any(box.overlaps(b) for b in placed):
                    continue
                spot = (ring, dx, dy, box)
                break
            if spot is not None:
                break
        if spot is None:
            unplaced.append(lab)
            continue
        ring, dx, dy, box = spot
        placed.append(box)
        ax.annotate(lab["text"], lab["xy"], xytext=(dx / px, dy / px),
                    textcoords="offset points", ha="center", va="center",
                    fontsize=fontsize, color=lab["color"], bbox=lab.get("bbox"))
        if ring >= 2:  # a leader from the anchor to the label's nearest edge
            ex = min(max(ax_, box.x0), box.x1)
            ey = min(max(ay, box.y0), box.y1)
            (lx, ly) = ax.transData.inverted().transform((ex, ey))
            ax.plot([lab["xy"][0], lx], [lab["xy"][1], ly], color="0.55", lw=0.4,
                    zorder=1)
    missed = [lab for lab in unplaced if lab["kind"] == "point"]
    if missed:
        text = "not labelled in the plot (crowded):\n" + "\n".join(
            lab["text"] + (f"  ({lab['value']:.4f})" if "value" in lab else "")
            for lab in missed)
        fig.text(0.99, 0.01, text, ha="right", va="bottom", fontsize=6,
                 transform=fig.transFigure)
    return unplaced


def observable_name(branch) -> str:
    """The quantity a branch's ``y1_max`` / ``y1_min`` measure: ``y_1`` for the gear pair,
    otherwise ``n_0 . x`` of the model's first switching surface, named by its state coordinate
    when the normal is one (``y`` for the impact pair)."""
    model = getattr(getattr(branch, "problem", None), "model", None)
    desc = getattr(model, "description", None)
    if desc is None or type(model).__name__ == "GearModel" or desc.n_surfaces == 0:
        return "$y_1$"
    n = desc.normals[0]
    nz = np.flatnonzero(n)
    if len(nz) == 1 and n[nz[0]] == 1.0:
        return f"${model.state_names[nz[0]]}$"
    terms = " ".join(f"{'+' if c > 0 else '-'} {abs(c):g} {model.state_names[k]}"
                     for k, c in zip(nz, n[nz], strict=True))
    return f"$({terms.lstrip('+ ')})$"


def measure_label(branch, measure: str) -> str:
    """The axis label of ``measure`` for ``branch`` (``observable_name``)."""
    y = observable_name(branch)
    return {"y1_max": f"max {y}", "y1_min": f"min {y}",
            "amplitude": f"(max {y} $-$ min {y})/2", "poincare": f"Poincaré {y}"}[measure]


def _measure_of(sp, measure, branch) -> float:
    """``measure`` at the special point ``sp``, as the branch measures its points: from the
    gear orbit's extrema, or by evaluating the branch's problem at the point (a generic
    orbit carries surface-function extrema, not the branch's measure)."""
    if measure == "poincare":
        return float(sp.y0[0])
    orb = sp.orbit
    need = {"y1_max": ("y1_max",), "y1_min": ("y1_min",), "amplitude": ("y1_min", "y1_max")}
    if all(hasattr(orb, k) for k in need[measure]):
        lo, hi = (float(getattr(orb, k, math.nan)) for k in ("y1_min", "y1_max"))
    else:
        ev = branch.problem.evaluate(np.asarray(sp.y0, dtype=float), float(sp.value),
                                     jacobian=False, details=True)
        if not ev.ok:  # cannot happen at a located point; the section state as before
            return float(sp.y0[0])
        lo, hi = ev.y1_min, ev.y1_max
    return {"y1_max": hi, "y1_min": lo, "amplitude": 0.5 * (hi - lo)}[measure]


def marker_handles():
    """Legend proxies of the marker key (``MARKER_KEY``): SN \u25cb, PD \u25a1, GR \u25b3,
    GR-SN \u2605."""
    from matplotlib.lines import Line2D

    return [Line2D([], [], ls="", marker=mk, color="k", ms=6,
                   mfc="k" if kind == "GR-SN" else "none", label=f"{kind} {what}")
            for kind, (mk, _sym, what) in MARKER_KEY.items()]


#: a special point with at least this many others within ``CROWD_RADIUS`` points (1/72 in)
#: of it on the figure starts a crowded cluster, drawn again in a magnified inset
CROWD_MIN, CROWD_RADIUS = 4, 28.0
#: candidate places of the inset (axes fractions x0, y0; its size is ``INSET_SIZE``)
INSET_SPOTS = ((0.62, 0.04), (0.36, 0.04), (0.04, 0.04), (0.62, 0.62), (0.36, 0.62),
               (0.04, 0.62))
INSET_SIZE = (0.3, 0.34)


def crowded_points(ax, labels) -> list[int]:
    """Indices (into ``labels``) of the special points of the most crowded cluster: the point
    with the most others within ``CROWD_RADIUS`` points on the figure, with those others;
    empty when no point has ``CROWD_MIN`` neighbours."""
    pts = [k for k, lab in enumerate(labels) if lab["kind"] == "point" and lab["show"]]
    if len(pts) <= CROWD_MIN:
        return []
    xy = ax.transData.transform([labels[k]["xy"] for k in pts]) * 72.0 / ax.figure.dpi
    near = np.hypot(*(xy[:, None, :] - xy[None, :, :]).transpose(2, 0, 1)) <= CROWD_RADIUS
    best = int(np.argmax(near.sum(axis=1)))
    if near[best].sum() - 1 < CROWD_MIN:
        return []
    return [pts[k] for k in np.flatnonzero(near[best])]


def _zoom_cluster(ax, branches, measure, labels, cluster) -> tuple[list[dict], object]:
    """Draw the branches again in an inset magnifying the crowded ``cluster`` (its special
    points named there, ``place_labels``), link it to its box on the main axes, and return
    ``(labels, inset)``: the main axes' labels without the cluster's names and without the
    segment labels inside the box (they are in the bifurcation table), and the inset."""
    x = np.array([labels[k]["xy"][0] for k in cluster])
    y = np.array([labels[k]["xy"][1] for k in cluster])
    (xl, xh), (yl, yh) = ax.get_xlim(), ax.get_ylim()
    px, py = max(np.ptp(x), 0.02 * (xh - xl)), max(np.ptp(y), 0.02 * (yh - yl))
    box = (x.min() - 0.35 * px, x.max() + 0.35 * px, y.min() - 0.35 * py, y.max() + 0.35 * py)
    curves = np.vstack([np.column_stack((br.param, br.amplitude(measure))) for br in branches])
    frac = np.column_stack(((curves[:, 0] - xl) / (xh - xl), (curves[:, 1] - yl) / (yh - yl)))
    cx, cy = (0.5 * (box[0] + box[1]) - xl) / (xh - xl), (0.5 * (box[2] + box[3]) - yl) / (
        yh - yl)
    w, h = INSET_SIZE

    def cost(spot):  # curve points under the inset; the cluster itself must stay visible
        inside = ((frac[:, 0] > spot[0]) & (frac[:, 0] < spot[0] + w) & (frac[:, 1] > spot[1])
                  & (frac[:, 1] < spot[1] + h))
        covers = spot[0] - 0.05 < cx < spot[0] + w + 0.05 and spot[1] - 0.05 < cy < \
            spot[1] + h + 0.05
        return (covers, int(inside.sum()))

    spot = min(INSET_SPOTS, key=cost)
    inset = ax.inset_axes([spot[0], spot[1], w, h])
    zoomed = []
    for k, br in enumerate(branches):
        zoomed += _draw_branch(br, inset, measure, None, False, True, 0.0,
                               "" if k == 0 else f"P{br.n}:")
    inset.set_xlim(box[0], box[1])
    inset.set_ylim(box[2], box[3])
    inset.tick_params(labelsize=6)
    inset.set_facecolor("white")
    inset.set_zorder(5)
    ax.indicate_inset_zoom(inset, edgecolor="0.4", lw=0.6)
    names = {labels[k]["text"] for k in cluster}
    place_labels(inset, [lab for lab in zoomed if lab["text"] in names], fontsize=6.0)
    kept = []
    for k, lab in enumerate(labels):
        in_box = box[0] <= lab["xy"][0] <= box[1] and box[2] <= lab["xy"][1] <= box[3]
        if k in cluster or (lab["kind"] == "segment" and in_box):
            continue
        kept.append(lab)
    return kept, inset


def plot_branches(branches, path=None, *, measure: str = "y1_max", title: str | None = None,
                  ax=None):
    """Several branches in one diagram (the period-1 branch and those born at its PD points);
    saved to ``path`` (png/pdf/svg) when given.  Returns the figure.

    The labels of all branches (special points first, then n-p-q segment labels) are placed
    together without overlaps (``place_labels``); the legend beside the axes gives the line
    styles, the periods' colours and the marker key (``MARKER_KEY``)."""
    if ax is None:
        fig, ax = plt.subplots(figsize=(11, 6))
    else:
        fig = ax.figure
    ax._geardyn_labels = []
    for k, br in enumerate(branches):
        plot_branch(br, ax, measure=measure, prefix="" if k == 0 else f"P{br.n}:",
                    place=False)
    from matplotlib.lines import Line2D

    handles = [Line2D([], [], ls="-", color="k", label="stable"),
               Line2D([], [], ls="--", color="k", label="unstable")]
    periods = sorted({br.n for br in branches})
    handles += [Line2D([], [], color=_COLORS[(n.bit_length() - 1) % len(_COLORS)],
                       label=f"period {n}") for n in periods]
    handles += marker_handles()
    ax.legend(handles=handles, fontsize=8, loc="upper left", bbox_to_anchor=(1.01, 1.0),
              borderaxespad=0.0)
    if title:
        ax.set_title(title)
    ax.grid(alpha=0.3)
    fig.tight_layout()
    labels = ax._geardyn_labels
    del ax._geardyn_labels
    ax.autoscale_view()
    cluster = crowded_points(ax, labels)
    avoid = []
    if cluster:
        labels, inset = _zoom_cluster(ax, branches, measure, labels, cluster)
        avoid.append(inset)
    place_labels(ax, sorted(labels, key=lambda lab: lab["kind"] != "point"), avoid=avoid)
    if path is not None:  # one file, its format from the suffix, written atomically
        from . import save_figure

        path = Path(path)
        fmt = path.suffix.lstrip(".")
        if not fmt:  # as matplotlib does: no suffix, a png with the suffix added
            fmt, path = "png", path.with_name(f"{path.name}.png")
        save_figure(fig, path.with_name(path.name[: -len(fmt) - 1]), formats=(fmt,), dpi=150)
        plt.close(fig)
    return fig
