"""Figure 1 of the seed: multi-initial-condition bifurcation diagram over the largest exponent.

``plot_diagram(ds)`` draws, on a shared parameter axis,

* top: the Poincare points ``y1`` (section tau = 0 mod T) of every run -- grid initial
  conditions as grey dots, the up sweep in blue (right-pointing triangles) and the down
  sweep in red (left-pointing triangles), so that hysteresis shows as blue/red disagreement;
* bottom: the largest Lyapunov exponent lambda_1 (per unit of the dimensionless time tau) of
  the up and down sweeps, the grid runs' exponents as grey dots, the zero line;
* shaded in both panels: the parameter values where a sweep is chaotic (solid shading; these
  are the chaotic bands the study's claims measure, ``chaos_intervals(ds, "up" / "down")``),
  and, hatched, those where only grid runs are chaotic (coexisting chaos the sweeps miss); each
  has its legend entry.

``save_figure(fig, stem, formats=("png", "pdf", "svg"))`` writes each format atomically.
Scatter layers are rasterised inside vector outputs (a 1801-value diagram has millions of points;
axes, labels and lines stay vector).
"""

from __future__ import annotations

import numpy as np

from . import save_figure  # noqa: F401  (re-exported: plots.diagram.save_figure)

GRID_COLOR = "0.45"
UP_COLOR = "#1f5fbf"
DOWN_COLOR = "#d62728"
CHAOS_SHADE = "#f4d9a6"
GRID_CHAOS_HATCH = "#d9a441"
#: the legend entries of the shading: which runs count
CHAOS_LABEL = r"chaotic on a sweep ($\lambda_1 > 0$)"
GRID_CHAOS_LABEL = "chaotic on grid runs only"
LE_LABEL = r"largest LE $\lambda_1$ (per unit $\tau$)"
#: above this many Poincare points the top panel is drawn as pixel images
RASTER_ABOVE = 300_000

_LABELS = {"Omega": r"$\Omega$", "b": r"$b$", "zeta": r"$\zeta$", "Wm": r"$W_m$",
           "We": r"$W_e$", "chi": r"$\chi$", "beta_deg": r"$\beta$ (deg)", "phi": r"$\varphi$"}


def _style():
    import matplotlib as mpl

    return mpl.rc_context({
        "font.size": 9, "axes.labelsize": 10, "axes.titlesize": 10, "legend.fontsize": 8,
        "xtick.labelsize": 8, "ytick.labelsize": 8, "axes.linewidth": 0.8,
        "xtick.direction": "in", "ytick.direction": "in", "xtick.top": True,
        "ytick.right": True, "savefig.dpi": 300, "figure.dpi": 100,
        "pdf.fonttype": 42, "svg.fonttype": "none",
    })


def _chaos_spans(vals, chaotic):
    spans = []
    i = 0
    n = len(vals)
    step = np.median(np.diff(vals)) if n > 1 else 0.0
    while i < n:
        if chaotic[i]:
            j = i
            while j + 1 < n and chaotic[j + 1]:
                j += 1
            spans.append((vals[i] - 0.5 * step, vals[j] + 0.5 * step))
            i = j + 1
        else:
            i += 1
    return spans


def _raster_layers(ax, fig, layers, vals):
    """Draw point layers as one pixel image each (fast and exact at print resolution: one
    pixel column per parameter value at most), composited in zorder."""
    from matplotlib.colors import to_rgba
    from matplotlib.lines import Line2D
    from scipy.ndimage import binary_dilation

    ys = [L[1][np.isfinite(L[1])] for L in layers]
    ys = np.concatenate([y for y in ys if y.size]) if any(y.size for y in ys) else np.zeros(1)
    y0, y1 = float(ys.min()), float(ys.max())
    pad = 0.03 * (y1 - y0 + 1e-9)
    y0, y1 = y0 - pad, y1 + pad
    x0, x1 = float(vals[0]), float(vals[-1])
    if x1 == x0:
        x0, x1 = x0 - 0.5, x1 + 0.5
    width_in = fig.get_figwidth() * ax.get_position().width
    height_in = fig.get_figheight() * ax.get_position().height
    nx = int(min(max(len(vals), 200), 300 * width_in))
    ny = int(300 * height_in)
    handles = []
    for X, Y, color, _size, dilate, label, _mk, z in layers:
        ok = np.isfinite(Y)
        H, _, _ = np.histogram2d(X[ok], Y[ok], bins=(nx, ny), range=((x0, x1), (y0, y1)))
        mask = H.T > 0
        if dilate:
            mask = binary_dilation(mask, iterations=dilate)
        img = np.zeros((ny, nx, 4))
        img[mask] = to_rgba(color, 0.85 if label == "grid ICs" else 1.0)
        ax.imshow(img, extent=(x0, x1, y0, y1), origin="lower", aspect="auto",
                  interpolation="nearest", zorder=z)
        handles.append(Line2D([], [], ls="", marker="s" if label != "grid ICs" else ".",
                              ms=4, color=color, label=label))
    ax.set_ylim(y0, y1)
    return handles  # legend proxies


def plot_diagram(ds, *, title: str | None = None, figsize=(7.0, 5.2), point_size: float = 0.6,
                 show_grid_lle: bool = True, shade_chaos: bool = True, ylim=None,
                 raster: bool | None = None):
    """The Figure-1 panel pair of a bifurcation-diagram Dataset; returns the matplotlib figure.

    ``raster``: draw the Poincare points as pixel images (default: when there are more than
    ``RASTER_ABOVE`` points) instead of scatter markers.

    Built without pyplot (headless-safe); works for any swept parameter."""
    from matplotlib.figure import Figure  # no pyplot: no global state, any backend

    param = ds.attrs["param"]
    vals = ds[param].values
    kind = ds["kind"].values
    y1 = ds["y1"].values
    lle = ds["lle"].values
    motion = ds["motion"].values
    with _style():
        fig = Figure(figsize=figsize)
        ax, bx = fig.subplots(2, 1, sharex=True,
                              gridspec_kw={"height_ratios": [2.6, 1.0], "hspace": 0.06})
        grid_runs = np.flatnonzero(kind == "grid")
        sweeps = [(k, int(np.flatnonzero(kind == k)[0]), c, mk)
                  for k, c, mk in (("up", UP_COLOR, ">"), ("down", DOWN_COLOR, "<"))
                  if np.any(kind == k)]
        layers = []  # (X, Y, color, size, dilate, label, marker, zorder)
        if grid_runs.size:
            X = np.broadcast_to(vals[:, None, None], (len(vals), grid_runs.size, y1.shape[2]))
            layers.append((X, y1[:, grid_runs, :], GRID_COLOR, 3.0, 1, "grid ICs", ".", 1))
        for k, r, color, mk in sweeps:
            X = np.broadcast_to(vals[:, None], y1[:, r, :].shape)
            # up: larger marks underneath, down: smaller on top -> where the sweeps agree the
            # points are red on blue, hysteresis shows pure blue or pure red
            layers.append((X, y1[:, r, :], color, 6.0 if k == "up" else 1.8,
                           2 if k == "up" else 1, f"{k} sweep", mk, 2 if k == "up" else 3))
        n_points = sum(int(np.isfinite(L[1]).sum()) for L in layers)
        use_raster = raster is True or (raster is None and n_points > RASTER_ABOVE)
        handles = None
        if use_raster:
            handles = _raster_layers(ax, fig, layers, vals)
        else:
            for X, Y, color, size, _d, label, mk, z in layers:
                ok = np.isfinite(Y)
                ax.scatter(X[ok], Y[ok], s=point_size * size, c=color, marker=mk, lw=0,
                           alpha=0.8 if label == "grid ICs" else 1.0, rasterized=True,
                           label=label, zorder=z)
        for k, r, color, _mk in sweeps:
            bx.plot(vals, lle[:, r], color=color, lw=0.8, label=f"{k} sweep",
                    zorder=3 if k == "up" else 2)
        if show_grid_lle and grid_runs.size:
            X = np.broadcast_to(vals[:, None], (len(vals), grid_runs.size))
            L = lle[:, grid_runs]
            ok = np.isfinite(L)
            bx.scatter(X[ok], L[ok], s=2.0, c=GRID_COLOR, marker=".", lw=0, alpha=0.6,
                       rasterized=True, label="grid ICs", zorder=1)
        bx.axhline(0.0, color="k", lw=0.6, zorder=0)
        shaded = {"sweep": False, "grid": False}
        if shade_chaos:
            sweep_runs = [r for k, r, _c, _m in sweeps]
            on_sweep = (np.any(motion[:, sweep_runs] == "chaotic", axis=1) if sweep_runs
                        else np.zeros(len(vals), bool))
            grid_only = np.any(motion == "chaotic", axis=1) & ~on_sweep
            for a, b in _chaos_spans(vals, on_sweep):
                shaded["sweep"] = True
                for axx in (ax, bx):
                    axx.axvspan(a, b, color=CHAOS_SHADE, lw=0, alpha=0.5, zorder=0)
            for a, b in _chaos_spans(vals, grid_only):
                shaded["grid"] = True
                for axx in (ax, bx):
                    axx.axvspan(a, b, facecolor="none", edgecolor=GRID_CHAOS_HATCH,
                                hatch="////", lw=0, zorder=0)
        ax.set_ylabel(r"Poincar$\mathrm{\acute{e}}$ section $y_1$")
        bx.set_ylabel(LE_LABEL)
        bx.set_xlabel(_LABELS.get(param, param))
        if len(vals) > 1:
            ax.set_xlim(vals[0], vals[-1])
        if ylim is not None:
            ax.set_ylim(*ylim)
        b = ds.attrs.get("model_b")
        if title is None:
            title = f"b = {b:g}" if (b is not None and param != "b") else None
        if title:  # above the legend row
            ax.annotate(title, (0.0, 1.0), xycoords="axes fraction", xytext=(2, 17),
                        textcoords="offset points", ha="left", va="bottom", fontsize=10,
                        fontweight="bold")
        if handles is None:
            handles, _ = ax.get_legend_handles_labels()
            scale = 4
        else:
            scale = 1
        from matplotlib.patches import Patch

        if shaded["sweep"]:
            handles = [*handles, Patch(facecolor=CHAOS_SHADE, alpha=0.5, lw=0,
                                       label=CHAOS_LABEL)]
        if shaded["grid"]:
            handles = [*handles, Patch(facecolor="none", edgecolor=GRID_CHAOS_HATCH,
                                       hatch="////", lw=0, label=GRID_CHAOS_LABEL)]
        leg = ax.legend(handles=handles, loc="lower left", bbox_to_anchor=(0.0, 1.0),
                        ncol=len(handles), markerscale=scale, frameon=False,
                        handletextpad=0.3, borderaxespad=0.2, columnspacing=1.0, fontsize=7)
        for h in leg.legend_handles:
            if not isinstance(h, Patch):  # the shading keeps its transparency
                h.set_alpha(1.0)
        if len(vals) and np.isfinite(lle).any():
            lo = np.nanpercentile(lle, 0.5)
            hi = np.nanmax(lle)
            pad = 0.08 * (hi - lo + 1e-9)
            bx.set_ylim(lo - pad, hi + pad)
        fig.align_ylabels((ax, bx))
    return fig


def plot_plane(ds, *, figsize=(7.0, 3.2)):
    """A parameter plane (``geardyn.parameter_plane``): left, the dominant attractor type
    (period 1, 2, 4, 8+ , unresolved, chaotic, divergent; hatched where attractors coexist);
    right, the largest exponent over all runs (diverging colour map centred on 0)."""
    from matplotlib.colors import BoundaryNorm, ListedColormap, TwoSlopeNorm
    from matplotlib.figure import Figure

    xp, yp = ds.attrs["x_param"], ds.attrs["y_param"]
    x = ds[xp].values
    y = ds[yp].values
    motion = ds["dominant_motion"].values
    per = ds["dominant_period"].values
    cat = np.full(motion.shape, 6, dtype=float)  # divergent
    cat[motion == "periodic"] = np.select(
        [per[motion == "periodic"] == 1, per[motion == "periodic"] == 2,
         per[motion == "periodic"] == 4], [0, 1, 2], 3)
    cat[motion == "unresolved"] = 4
    cat[motion == "chaotic"] = 5
    names = ["P-1", "P-2", "P-4", "P-8+ / other", "unresolved", "chaotic", "divergent"]
    colors = ["#dfe8f5", "#8fb3e0", "#3f78c5", "#173f7a", "#9bd3a0", "#e4572e", "#222222"]
    with _style():
        fig = Figure(figsize=figsize)
        ax, bx = fig.subplots(1, 2, sharey=True)
        ext = None
        if len(x) > 1 and len(y) > 1:  # cell edges half a spacing beyond the centres
            dx = 0.5 * (x[1] - x[0])
            dy = 0.5 * (y[1] - y[0])
            ext = (x[0] - dx, x[-1] + dx, y[0] - dy, y[-1] + dy)
        kw = {"origin": "lower", "aspect": "auto", "interpolation": "nearest", "extent": ext}
        im = ax.imshow(cat, cmap=ListedColormap(colors),
                       norm=BoundaryNorm(np.arange(-0.5, 7.5), 7), **kw)
        multi = ds["n_attractors"].values > 1
        if multi.any() and ext is not None:
            ax.contourf(x, y, multi.astype(float), levels=[0.5, 1.5], colors="none",
                        hatches=["////"])
        cb = fig.colorbar(im, ax=ax, ticks=range(7), fraction=0.06, pad=0.02)
        cb.ax.set_yticklabels(names, fontsize=6)
        lle = ds["max_lle"].values
        lo = float(np.nanmin(lle)) if np.isfinite(lle).any() else -1.0
        hi = float(np.nanmax(lle)) if np.isfinite(lle).any() else 1.0
        norm = TwoSlopeNorm(0.0, min(lo, -1e-6), max(hi, 1e-6))
        im2 = bx.imshow(lle, cmap="RdBu_r", norm=norm, **kw)
        fig.colorbar(im2, ax=bx, fraction=0.06, pad=0.02, label="largest LE")
        for a in (ax, bx):
            a.set_xlabel(_LABELS.get(xp, xp))
        ax.set_ylabel(_LABELS.get(yp, yp))
        ax.set_title("dominant attractor (hatched: coexistence)", fontsize=8)
        bx.set_title("largest Lyapunov exponent", fontsize=8)
    return fig
