"""Basin figures: one fixed colour per attractor label, attractors, saddles, stable manifolds.

Colours come from ``label_colour(label)``: a fixed table for the labels of the seed study
(1-0-0 blue, 1-1-1 cyan, 1-1-0 yellow as in the seed's figures; the period-2 and period-4
orbits of interval B in distinct hues: 2-1-0 orange, 2-2-0 purple, 2-1-1 brown, 4-2-0 green,
4-3-0 magenta, 4-4-0 navy;
chaos red) and a stable hash into a qualitative palette for any other label, so a label has
the same colour in every panel and every figure.  Sink / diverged / unresolved cells are
white / black / grey.  Every attractor and saddle is labelled on the plot, the labels placed
so that none covers another or a marker (``plots.branch.place_labels``), and the legend keys
the markers (``MARKER_KEY``) after the basins.
"""

from __future__ import annotations

import zlib
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402
from matplotlib.colors import to_rgb  # noqa: E402
from matplotlib.patches import Patch  # noqa: E402

from . import save_figure as _save_figure  # noqa: E402
from .branch import place_labels  # noqa: E402

FIXED_COLOURS = {
    "1-0-0": "#1f5fd6",
    "1-1-1": "#36d1e0",
    "1-1-0": "#f2d21b",
    "2-1-0": "#ff7f0e",
    "2-2-0": "#9467bd",
    "2-1-1": "#8c564b",
    "2-2-1": "#e377c2",
    "4-2-0": "#2ca02c",
    "4-3-0": "#e7298a",
    "4-4-0": "#000080",
    "chaos": "#d62728",
}
PALETTE = ["#393b79", "#637939", "#8c6d31", "#7b4173", "#ad494a", "#3182bd", "#e6550d",
           "#31a354", "#756bb1", "#636363", "#d6616b", "#ce6dbd", "#9c9ede", "#e7ba52"]
OUTCOME_COLOURS = {-1: "#ffffff", -2: "#000000", -3: "#b0b0b0"}
SADDLE_COLOUR = "#e8112d"
#: the marker key of a basin figure: what is drawn -> (legend text, line style)
MARKER_KEY = {
    "periodic": ("periodic attractor (section points)",
                 {"ls": "none", "marker": "o", "ms": 5, "mfc": "w", "mec": "k", "mew": 0.8}),
    "chaotic": ("chaotic attractor (section points)",
                {"ls": "none", "marker": ".", "ms": 4, "color": "k"}),
    "saddle": ("saddle orbit", {"ls": "none", "marker": "x", "ms": 7, "mew": 2,
                                "color": SADDLE_COLOUR}),
    "manifold": ("stable manifold", {"ls": "-", "lw": 0.6, "color": "k"}),
}


def label_colour(label: str):
    """The fixed RGB colour of an attractor label (variants ``#k`` are shaded)."""
    base, _, variant = label.partition("#")
    if base in FIXED_COLOURS:
        rgb = np.array(to_rgb(FIXED_COLOURS[base]))
    else:
        rgb = np.array(to_rgb(PALETTE[zlib.crc32(base.encode()) % len(PALETTE)]))
    if variant:
        k = int(variant) if variant.isdigit() else 2
        rgb = rgb * (0.75 ** (k - 1))
    return tuple(float(c) for c in rgb)


def _rgb_image(result):
    lab = result.labels
    img = np.ones(lab.shape + (3,))
    for code, col in OUTCOME_COLOURS.items():
        img[lab == code] = to_rgb(col)
    for a in result.attractors:
        img[lab == a.index] = label_colour(a.label)
    return img


def plot_basins(result, ax=None, *, manifolds: bool = True, saddles: bool = True,
                attractors: bool = True, legend: bool = True, title: str | None = None):
    """Draw a ``BasinResult`` on ``ax`` (a new figure if None); returns the axes."""
    if ax is None:
        _, ax = plt.subplots(figsize=(6.0, 5.0), constrained_layout=True)
    (a1, b1), (a2, b2) = result.window
    ax.imshow(np.transpose(_rgb_image(result), (1, 0, 2)), origin="lower",
              extent=(a1, b1, a2, b2), aspect="auto", interpolation="nearest")
    handles, labels = [], []
    for a in result.attractors:
        if a.n_cells == 0 and a.fraction == 0:
            continue
        col = label_colour(a.label)
        handles.append(Patch(facecolor=col, edgecolor="k", lw=0.4,
                             label=f"{a.label}  {100 * a.fraction:.1f}%"))
        if attractors:
            pts = a.points if a.kind == "periodic" else a.points[::max(1, len(a.points) // 800)]
            ax.plot(pts[:, 0], pts[:, 1], "o" if a.kind == "periodic" else ".", ms=5 if
                    a.kind == "periodic" else 1.5, mfc=col, mec="k", mew=0.8, ls="none")
            at = a.point if a.kind == "periodic" else np.median(a.points, axis=0)
            labels.append(marker_label(a.label, at, "k", col))
    drawn = {a.kind for a in result.attractors if attractors and (a.n_cells or a.fraction)}
    if saddles:
        for s in result.saddles:
            if manifolds:
                for pl in s.manifold:
                    ax.plot(pl[:, 0], pl[:, 1], "-", color="k", lw=0.6, alpha=0.85)
            ax.plot(s.points[:, 0], s.points[:, 1], "x", color=SADDLE_COLOUR, ms=7, mew=2)
            labels.append(marker_label(s.label, s.points[0], SADDLE_COLOUR, "w"))
        drawn |= {"saddle"} if result.saddles else set()
        drawn |= {"manifold"} if manifolds and any(len(s.manifold) for s in result.saddles) \
            else set()
    ax.set_xlim(a1, b1)
    ax.set_ylim(a2, b2)
    names = getattr(result.model, "state_names", ("y1", "y2"))
    ax.set_xlabel(r"$y_1$" if names[0] == "y1" else names[0])
    ax.set_ylabel(r"$y_2$" if names[1] == "y2" else names[1])
    if title is None:
        b = getattr(result.model, "b", None)  # the gear pair's backlash; other models have none
        title = (rf"$\Omega$ = {result.model.Omega:g}" + ("" if b is None else f", b = {b:g}")
                 + f" ({result.method})")
    ax.set_title(title, fontsize=9)
    if legend and handles:
        ax.legend(handles=handles + marker_handles(drawn), fontsize=7, loc="upper right",
                  framealpha=0.85)
    place_labels(ax, labels)  # after the limits: no label over another or over a marker
    return ax


def marker_label(text, xy, colour, fill) -> dict:
    """A label of ``place_labels`` for a marker at ``xy`` (its name in a box of ``fill``)."""
    return {"text": text, "xy": (float(xy[0]), float(xy[1])), "color": colour,
            "kind": "point", "show": True,
            "bbox": dict(boxstyle="round,pad=0.15", fc=fill, ec="k" if fill != "w" else "none",
                         lw=0.4, alpha=0.85)}


def marker_handles(drawn) -> list:
    """Legend entries of the markers drawn (``drawn``: a set of ``MARKER_KEY`` names)."""
    from matplotlib.lines import Line2D

    return [Line2D([], [], label=text, **style) for kind, (text, style) in MARKER_KEY.items()
            if kind in drawn]


def save_figure(fig, path, formats=("png", "svg")) -> list[Path]:
    """``geardyn.plots.save_figure`` (atomic) with the basin figures' settings: 150 dpi, the
    figure's own bounding box."""
    return _save_figure(fig, path, formats, dpi=150, bbox_inches=None)


def basin_figure(result, path=None, formats=("png", "svg"), **kw):
    """One basin plot; saved when ``path`` is given.  Returns ``(fig, paths)``."""
    fig, ax = plt.subplots(figsize=(6.0, 5.0), constrained_layout=True)
    plot_basins(result, ax, **kw)
    paths = save_figure(fig, path, formats) if path is not None else []
    return fig, paths


def tracked_name(continuation, j) -> str:
    """Legend name of the tracked attractor ``j``: its labels along the parameter, in order
    ("2-2-0 -> 2-1-0" when a grazing changes the impact counts), not only the first one."""
    seen = []
    for row in continuation.labels:
        if row[j] and (not seen or seen[-1] != row[j]):
            seen.append(row[j])
    return " \u2192 ".join(seen) if seen else continuation.names[j]


def evolution_figure(results, path=None, formats=("png", "svg"), *, parameter="Omega",
                     continuation=None, manifolds=True):
    """One basin panel per result and a panel of basin fractions against the parameter.

    Colours are the labels' fixed colours, so an attractor has one colour in every panel.
    ``continuation`` (a ``BasinContinuation``) draws matched fraction curves with error bars;
    without it the fractions are grouped by label.  Returns ``(fig, paths)``.
    """
    n = len(results)
    fig, axes = plt.subplots(1, n + 1, figsize=(3.6 * (n + 1), 3.6), constrained_layout=True)
    axes = np.atleast_1d(axes)
    values = [getattr(r.model, parameter) for r in results]
    for ax, r, v in zip(axes[:-1], results, values, strict=True):
        plot_basins(r, ax, manifolds=manifolds, title=f"{parameter} = {v:g}")
    ax = axes[-1]
    if continuation is not None:
        for j in range(len(continuation.names)):
            f = continuation.fractions[:, j]
            if not np.any(f > 0):
                continue
            name = tracked_name(continuation, j)
            ax.errorbar(continuation.values, f, yerr=continuation.fraction_se[:, j], marker="",
                        color=label_colour(continuation.names[j]), label=name, capsize=3)
            for v, fk, lab in zip(continuation.values, f, (row[j] for row in
                                                           continuation.labels), strict=True):
                if lab:  # each marker in the colour of the label it has at that value
                    ax.plot([v], [fk], "o", mfc=label_colour(lab), mec="k", ms=6)
    else:
        labels = sorted({a.label for r in results for a in r.attractors})
        for lab in labels:
            f = np.array([r.fraction(lab) for r in results])
            se = np.array([(r.attractor(lab).fraction_se if r.attractor(lab) else 0.0)
                           for r in results])
            if not np.any(f > 0):
                continue
            ax.errorbar(values, f, yerr=se, marker="o", color=label_colour(lab), mec="k",
                        label=lab, capsize=3)
    ax.set_xlabel(parameter)
    ax.set_ylabel("basin fraction")
    ax.set_ylim(0, 1)
    ax.grid(alpha=0.3)
    ax.legend(fontsize=7)
    paths = save_figure(fig, path, formats) if path is not None else []
    return fig, paths
