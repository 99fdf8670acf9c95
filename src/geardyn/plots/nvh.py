"""Figures of the NVH views (``geardyn.nvh``): the run-up waterfall with its mesh-order lines,
order cuts, the spectrum at one speed, contact loss against speed.

All functions take the view's Dataset and return a matplotlib ``Figure`` (no pyplot state;
Agg-safe); save with ``geardyn.plots.save_figure(fig, stem, formats=("png", "svg"))``.  Axis
labels carry the Datasets' long names and units.
"""

from __future__ import annotations

import numpy as np

from .diagram import _style

__all__ = ["plot_contact_loss", "plot_order_cuts", "plot_spectrum", "plot_waterfall"]


def _label(da) -> str:
    a = da.attrs
    name = a.get("long_name", da.name)
    u = a.get("units", "")
    return f"{name} [{u}]" if u and u != "1" else str(name)


def _speed(ds):
    name = ds.attrs.get("speed_name", "Omega")
    return ds[name] if name in ds.coords else ds["Omega"]


def plot_waterfall(wf, *, orders=True, db: bool = True, floor_db: float = -60.0,
                   max_frequency=None, figsize=(6.4, 4.2)):
    """The waterfall as a Campbell map: frequency against speed, colour the amplitude (dB re
    the largest, down to ``floor_db``; linear with ``db=False``), the mesh-order lines ``f_k``
    dashed and labelled at the highest speed."""
    from matplotlib.figure import Figure

    with _style():
        fig = Figure(figsize=figsize)
        ax = fig.subplots()
        sp = _speed(wf).values
        f = wf["frequency"].values
        amp = wf["amplitude"].values.T
        top = f[-1] if max_frequency is None else float(max_frequency)
        keep = f <= top
        z = amp[keep]
        if db:
            z = 20.0 * np.log10(np.maximum(z, 1e-300) / max(float(np.nanmax(z)), 1e-300))
            z = np.maximum(z, float(floor_db))
        mesh = ax.pcolormesh(sp, f[keep], z, shading="nearest", cmap="viridis",
                             rasterized=True)
        cb = fig.colorbar(mesh, ax=ax)
        u = wf["amplitude"].attrs.get("units", "")
        cb.set_label(f"dB re {float(np.nanmax(amp[keep])):.3g} {u}" if db
                     else _label(wf["amplitude"]))
        if orders:
            for k, line in zip(wf["order"].values, wf["order_frequency"].values, strict=True):
                if line.min() > top:
                    continue
                ax.plot(sp, line, ls="--", lw=0.7, color="w", alpha=0.8)
                inside = np.flatnonzero(line <= top)
                j = inside[np.argmax(sp[inside])]
                ax.annotate(f"{k:g}", (sp[j], line[j]), color="w", fontsize=7, ha="right",
                            va="bottom")
        ax.set_ylim(f[0], top)
        ax.set_xlabel(_label(_speed(wf)))
        ax.set_ylabel(_label(wf["frequency"]))
        tu = "s" if wf.attrs.get("physical") else "(tau)"
        fu = wf["frequency"].attrs.get("units", "")
        ax.set_title(f"waterfall, window {wf.attrs['window']:g} {tu} "
                     f"({wf.attrs['window_type']}), df = "
                     f"{wf.attrs['frequency_resolution']:.3g} {fu}")
        fig.tight_layout()
    return fig


def plot_order_cuts(cuts, *, figsize=(6.4, 3.6)):
    """Order amplitude against speed, one line per order (``order_cuts`` or ``order_track``
    with selected orders)."""
    from matplotlib.figure import Figure

    with _style():
        fig = Figure(figsize=figsize)
        ax = fig.subplots()
        sp = _speed(cuts).values
        amp = cuts["amplitude"]
        vals = amp.transpose("order", ...).values
        for k, row in zip(cuts["order"].values, vals, strict=True):
            ax.plot(sp, row, lw=1.0, marker=".", ms=3, label=f"order {k:g}")
        ax.set_xlabel(_label(_speed(cuts)))
        ax.set_ylabel(_label(amp))
        ax.set_title(f"order cuts ({cuts.attrs.get('method', '')})")
        ax.legend(frameon=False)
        fig.tight_layout()
    return fig


def plot_spectrum(sp, *, axis: str = "order", max_order=None, figsize=(6.4, 3.4)):
    """The spectrum at one speed as a stem plot against mesh order (``axis="order"``) or
    frequency (``"frequency"``); the mean (order 0) is left out."""
    from matplotlib.figure import Figure

    if axis not in ("order", "frequency"):
        raise ValueError(f"axis = {axis!r} is not 'order' or 'frequency'")
    with _style():
        fig = Figure(figsize=figsize)
        ax = fig.subplots()
        x = sp[axis].values
        a = sp["amplitude"].values
        keep = sp["order"].values > 0
        if max_order is not None:
            keep &= sp["order"].values <= float(max_order)
        ax.vlines(x[keep], 0.0, a[keep], lw=1.0)
        ax.plot(x[keep], a[keep], ".", ms=3)
        ax.set_xlabel(_label(sp[axis]))
        ax.set_ylabel(_label(sp["amplitude"]))
        name = sp.attrs.get("speed_name", "Omega")
        ax.set_title(f"spectrum at {name} = {sp.attrs[name]:.6g} (period "
                     f"{sp.attrs['period'] or '?'})")
        fig.tight_layout()
    return fig


def plot_contact_loss(ds, *, figsize=(6.4, 4.2)):
    """Contact-loss and back-side contact fractions (top) and impacts per mesh period (bottom)
    against speed."""
    from matplotlib.figure import Figure

    with _style():
        fig = Figure(figsize=figsize)
        ax, bx = fig.subplots(2, 1, sharex=True)
        sp = _speed(ds).values
        ax.plot(sp, ds["separation_fraction"].values, marker=".", label="teeth apart")
        ax.plot(sp, ds["back_contact_fraction"].values, marker=".", label="back-side contact")
        ax.set_ylabel("fraction of time")
        ax.set_ylim(-0.02, 1.02)
        ax.legend(frameon=False)
        bx.plot(sp, ds["impacts_per_period"].values, marker=".", label="drive flank")
        bx.plot(sp, ds["back_impacts_per_period"].values, marker=".", label="back flank")
        bx.set_ylabel("impacts / mesh period")
        bx.set_xlabel(_label(_speed(ds)))
        bx.legend(frameon=False)
        fig.tight_layout()
    return fig
