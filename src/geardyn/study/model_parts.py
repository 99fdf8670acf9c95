"""The parts of a study on any model (``[model] kind``): generic analyses of a
``geardyn.models.PiecewiseLinearModel``.

Each runner has the signature of ``geardyn.study.parts`` (``(part, work_dir, progress)`` ->
``(results, files)``; deterministic JSON results, files relative to ``work_dir``) and builds the
model from the part's settings (``geardyn.study.spec.build_model``):

* ``model_diagram``: ``geardyn.diagram.model_diagram`` over ``param`` (grid initial conditions
  on the slice ``axes`` x ``window`` with the other coordinates at ``fixed``, up / down sweeps,
  the observable by name), the dataset stored, the figure drawn, and the census of attractors
  across the parameter values (``geardyn.diagram.census.model_census_table``: attractors by the
  model's label rule and coinciding cycles, the share of the grid initial conditions);
* ``model_continuation``: the orbit shot at the first value of ``range`` from ``start``
  (``geardyn.shoot``) and continued to the last (``geardyn.continuation``: SN, PD, NS, grazing
  of each switching surface, GR-SN), branch and bifurcation table stored, figure drawn; a start
  that does not converge is a reported status with no branch;
* ``model_lyapunov``: all d Lyapunov exponents (``geardyn.flow.lyapunov_flow``) at each value of
  ``param``, with their sum;
* ``model_basins``: ``geardyn.basins.slice_basins`` at each value of ``param`` on the 2-D slice,
  its labels stored, the basin fractions (the census on the slice) and attractors tabulated,
  figure drawn.

The diagram, Lyapunov and basin parts are resumable (``RESUMABLE``): their work directory keeps
a ``geardyn.storage.ChunkStore`` of the finished pieces (the diagram's per value and sweep; the
Lyapunov spectra and the basins per parameter value, each basin piece with the size and SHA-256
of the files it wrote), so a killed run restarts at its first unfinished piece and a changed,
truncated or missing stored piece is recomputed.  A continuation is one branch: it restarts
whole.
"""

from __future__ import annotations

import math
import warnings
from pathlib import Path

import numpy as np
from matplotlib.colors import to_rgb
from matplotlib.figure import Figure
from matplotlib.patches import Patch

from ..basins.attractors import DIVERGED, UNRESOLVED
from ..basins.slice import slice_basins
from ..continuation import continuation
from ..continuation.table import save_table, special_point_rows
from ..diagram.census import _intervals, model_census_table
from ..diagram.model_diagram import model_diagram
from ..flow import STATUS_TEXT, lyapunov_flow
from ..plots import save_figure
from ..plots.basins import OUTCOME_COLOURS, label_colour
from ..plots.branch import plot_branches
from ..plots.diagram import plot_diagram
from ..shooting import shoot
from ..storage import atomic_write_text, write_zarr
from .parts import _records, _rel
from .pieces import part_pieces, stored_piece
from .spec import build_model


def _finite(x):
    x = float(x)
    return x if math.isfinite(x) else None


def _mults(z) -> list:
    return [[float(np.real(v)), float(np.imag(v))] for v in np.asarray(z).ravel()]


def _values(model, s) -> list[float]:
    """The part's parameter values (``values``; empty: the model's own value)."""
    return [float(v) for v in s["values"]] or [float(getattr(model, s["param"]))]


def _slice_ics(model, s) -> np.ndarray:
    """The cell centres of ``grid`` over ``window`` on the ``axes``, other coordinates at
    ``fixed``."""
    names = list(model.state_names)
    i, j = (names.index(a) for a in s["axes"])
    (a0, a1), (b0, b1) = s["window"]
    n1, n2 = s["grid"]
    g1 = a0 + (np.arange(n1) + 0.5) * (a1 - a0) / n1
    g2 = b0 + (np.arange(n2) + 0.5) * (b1 - b0) / n2
    ics = np.tile(np.asarray(s["fixed"], dtype=float), (n1 * n2, 1))
    ics[:, i] = np.repeat(g1, n2)
    ics[:, j] = np.tile(g2, n1)
    return ics


def _key(v: float) -> str:
    return f"{v:g}"


def _tag(v: float) -> str:
    return _key(v).replace(".", "p").replace("-", "m")


def _surface_names(model) -> list[str]:
    return [s.name or f"surface {k}" for k, s in enumerate(model.surfaces())]


# -- bifurcation diagram and census ---------------------------------------------------------------
def run_model_diagram_part(part, work: Path, progress):
    s = part.settings
    model = build_model(s["model"])
    p, obs = s["param"], s["observable"]
    vals = np.linspace(*s["range"], s["resolution"])
    ics = _slice_ics(model, s)
    task = progress.task(f"diagram of {type(model).__name__} in {p} ({len(vals)} values, "
                         f"{len(ics)} initial conditions + {len(s['sweeps'])} sweeps)")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        ds = model_diagram(model, p, vals, ics=ics, sweeps=tuple(s["sweeps"]),
                           sweep_start=s["sweep_start"], transient=s["transient"],
                           record=s["record"], lle_periods=s["lle_periods"],
                           max_period=s["max_period"], observable=obs,
                           store=work / "store.zarr", overwrite=True)
    task.done()
    ds.attrs["model_kind"] = s["model"]["kind"]
    write_zarr(ds, work / "diagram.zarr")
    files = ["diagram.zarr"]
    tab = model_census_table(ds)
    atomic_write_text(work / "census.csv", tab.to_csv(index=False))
    files.append("census.csv")
    fig = plot_diagram(ds.assign(y1=ds[obs]), title=f"{type(model).__name__}: {obs} on the "
                                                      f"section against {p}")
    fig.axes[0].set_ylabel(f"Poincaré section {obs}")
    files += _rel(work, save_figure(fig, work / "diagram", formats=s["formats"], dpi=150))
    kind = np.asarray(ds["kind"].values)
    motion = ds["motion"].values
    label = ds["label"].values.astype(str)
    chaotic = np.any(motion == "chaotic", axis=1)
    chaos = [{"lo": float(vals[i]), "hi": float(vals[j])} for i, j in _intervals(vals, chaotic)]
    hyst = []
    if np.any(kind == "up") and np.any(kind == "down"):
        iu, idn = int(np.flatnonzero(kind == "up")[0]), int(np.flatnonzero(kind == "down")[0])
        differ = label[:, iu] != label[:, idn]
        for i, j in _intervals(vals, differ):
            hyst.append({"lo": float(vals[i]), "hi": float(vals[j]), "n_values": j - i + 1,
                         "up_labels": list(dict.fromkeys(label[i:j + 1, iu].tolist())),
                         "down_labels": list(dict.fromkeys(label[i:j + 1, idn].tolist()))})
    results = {"model": s["model"], "param": p, "observable": obs,
               "range": [float(vals[0]), float(vals[-1])], "values": int(vals.size),
               "step": float(vals[1] - vals[0]) if vals.size > 1 else 0.0,
               "grid_runs": int(len(ics)), "sweeps": list(s["sweeps"]),
               "axes": s["axes"], "window": s["window"], "fixed": s["fixed"],
               "census": _records(tab), "chaotic": chaos, "hysteresis": hyst,
               "n_attractor_rows": int(len(tab)), "figures": ["diagram.png"],
               "tables": {"census": "census.csv"}, "dataset": "diagram.zarr"}
    return results, files


# -- continuation ---------------------------------------------------------------------------------
def run_model_continuation_part(part, work: Path, progress):
    s = part.settings
    p = s["param"]
    lo, hi = (float(v) for v in s["range"])
    model = build_model(s["model"]).replace(**{p: lo})
    surfaces = _surface_names(model)
    offsets = [float(c) for c in model.description.offsets]
    task = progress.task(f"continuation of {type(model).__name__} in {p} from {lo:g} to {hi:g}")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        orb = shoot(model, s["start"], s["period"])
        br = None
        if orb.converged:
            br = continuation(model, p, orb, hi, step=s["step"], max_step=s["max_step"],
                              max_points=s["max_points"])
    task.done()
    base = {"model": s["model"], "param": p, "range": [lo, hi], "period": s["period"],
            "surfaces": surfaces,
            "start": {"state": [float(x) for x in s["start"]], "converged": bool(orb.converged),
                      "label": str(orb.label), "message": str(orb.message),
                      "residual": _finite(orb.residual), "y0": [float(x) for x in orb.y0]}}
    if br is None:
        return {**base, "status": "start not converged", "branch": None, "points": 0,
                "end_reason": "", "special_points": [], "segments": [], "figures": []}, []
    files = []
    br.save(work / "branch.zarr")
    files.append("branch.zarr")
    for ext in ("csv", "md"):
        save_table(br, work / f"bifurcations.{ext}")
        files.append(f"bifurcations.{ext}")
    for fmt in s["formats"]:
        plot_branches([br], work / f"continuation.{fmt}",
                      title=f"{type(model).__name__}: periodic orbits in {p} (stable solid, "
                            f"unstable dashed)")
        files.append(f"continuation.{fmt}")
    rows = special_point_rows(br)
    for r, sp in zip(rows, br.special_points, strict=True):
        for k in ("grazing", "separation", "value"):
            r[k] = _finite(r[k]) if r[k] is not None else None
        r["located"] = bool(r["located"])
        r["surface"] = None
        if math.isfinite(sp.boundary):  # the grazed surface, by its offset
            hit = [surfaces[k] for k, c in enumerate(offsets) if abs(c - sp.boundary) <= 1e-12]
            r["surface"] = " / ".join(hit) if hit else f"offset {sp.boundary:g}"
    segs = [{"label": lab, "stable": not lab.startswith("U"),
             "lo": float(np.min(br.param[i0:i1 + 1])), "hi": float(np.max(br.param[i0:i1 + 1])),
             "points": int(i1 - i0 + 1)} for i0, i1, lab in br.segments()]
    results = {**base, "status": "ok", "branch": "branch.zarr", "points": len(br),
               "end_reason": br.end_reason, "special_points": rows, "segments": segs,
               "figures": ["continuation.png"],
               "tables": {"csv": "bifurcations.csv", "md": "bifurcations.md"}}
    return results, files


# -- Lyapunov spectrum ----------------------------------------------------------------------------
def run_model_lyapunov_part(part, work: Path, progress):
    s = part.settings
    model = build_model(s["model"])
    p = s["param"]
    rows = []
    pieces = part_pieces(work, part)
    for v in _values(model, s):
        key = f"value/{v!r}"
        if not pieces.is_done(key):
            m = model.replace(**{p: v})
            task = progress.task(f"Lyapunov spectrum of {type(model).__name__}, {p} = {v:g}")
            ex, st = lyapunov_flow(m, s["y0"], s["periods"], s["transient"])
            task.done()
            ok = int(st) == 0
            pieces.mark_done(key, {
                "value": v, "status": "ok" if ok else STATUS_TEXT.get(int(st), "failed"),
                "exponents": [float(x) for x in ex] if ok else None,
                "sum": float(np.sum(ex)) if ok else None, "trace": m.description.common_trace()})
        rows.append(pieces.meta(key))
    return {"model": s["model"], "param": p, "y0": s["y0"], "periods": s["periods"],
            "transient": s["transient"], "state_names": list(model.state_names),
            "spectra": rows}, []


# -- basins on a slice ----------------------------------------------------------------------------
def _slice_figure(sb, title):
    lab = sb.labels
    img = np.ones(lab.shape + (3,))
    img[lab == UNRESOLVED] = to_rgb(OUTCOME_COLOURS.get(UNRESOLVED, "#b0b0b0"))
    img[lab == DIVERGED] = to_rgb(OUTCOME_COLOURS.get(DIVERGED, "#000000"))
    handles = []
    for k, a in enumerate(sb.attractors):
        img[lab == k] = label_colour(a.label)
        handles.append(Patch(color=label_colour(a.label), label=a.label))
    fig = Figure(figsize=(5.6, 4.6), constrained_layout=True)
    ax = fig.subplots()
    (a0, a1), (b0, b1) = sb.window
    ax.imshow(np.transpose(img, (1, 0, 2)), origin="lower", extent=(a0, a1, b0, b1),
              aspect="auto", interpolation="nearest")
    names = sb.model.state_names
    for a in sb.attractors:
        x, y = float(a.y0[sb.axes[0]]), float(a.y0[sb.axes[1]])
        ax.plot([x], [y], "k*", ms=8)
        ax.annotate(a.label, (x, y), fontsize=7, xytext=(4, 4), textcoords="offset points")
    ax.set_xlabel(names[sb.axes[0]])
    ax.set_ylabel(names[sb.axes[1]])
    ax.set_title(title, fontsize=9)
    if handles:
        ax.legend(handles=handles, fontsize=7, loc="upper right")
    return fig


def _basin_slice(s, model, v, work: Path, progress):
    """The basins on the slice at ``param = v``: ``({"summary": ...}, files)``."""
    p = s["param"]
    names = list(model.state_names)
    axes = tuple(names.index(a) for a in s["axes"])
    m = model.replace(**{p: v})
    task = progress.task(f"basins of {type(model).__name__}, {p} = {v:g} "
                         f"({s['resolution'][0]} x {s['resolution'][1]} cells on "
                         f"{s['axes'][0]}, {s['axes'][1]})")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        sb = slice_basins(m, s["window"], tuple(s["resolution"]), axes=axes,
                          fixed=s["fixed"], transient=s["transient"], record=s["record"],
                          max_periods=s["max_periods"], max_period=s["max_period"],
                          tol=s["tol"])
    task.done()
    tag = _tag(v)
    ds = sb.to_dataset()
    ds.attrs.update({"param": p, "value": v, "model_kind": s["model"]["kind"]})
    write_zarr(ds, work / f"basins_{tag}.zarr")
    fig = _slice_figure(sb, f"{type(model).__name__}, {p} = {v:g}: basins on the slice "
                            f"({s['axes'][0]}, {s['axes'][1]})")
    mine = [f"basins_{tag}.zarr"] + _rel(work, save_figure(
        fig, work / f"basins_{tag}", formats=s["formats"], dpi=150))
    n = sb.labels.size
    atts = []
    for k, a in enumerate(sb.attractors):
        f = float(np.sum(sb.labels == k)) / n
        atts.append({"label": a.label, "kind": sb.kinds[k], "period": int(a.period),
                     "fraction": f,
                     "se": math.sqrt(f * (1.0 - f) / n),  # binomial standard error
                     "multipliers": [] if a.multipliers is None else _mults(a.multipliers),
                     "state": [float(x) for x in a.y0]})
    return {"summary": {"value": v, "fractions": sb.fractions, "attractors": atts,
                        "cells": int(n), "periods_mapped": int(sb.periods_mapped),
                        "dataset": f"basins_{tag}.zarr", "figure": f"basins_{tag}.png"}}, mine


def run_model_basins_part(part, work: Path, progress):
    s = part.settings
    model = build_model(s["model"])
    files, out, figures = [], {}, []
    pieces = part_pieces(work, part)
    for v in _values(model, s):  # a piece per value, as a resumed run reads it back
        done = stored_piece(pieces, work, f"value/{v!r}",
                            lambda v=v: _basin_slice(s, model, v, work, progress))
        files += list(done["files"])
        figures.append(done["summary"]["figure"])
        out[_key(v)] = done["summary"]
    results = {"model": s["model"], "param": s["param"], "axes": s["axes"],
               "window": s["window"], "fixed": s["fixed"], "resolution": s["resolution"],
               "slices": out, "figures": figures}
    return results, files


RUNNERS = {"model_diagram": run_model_diagram_part,
           "model_continuation": run_model_continuation_part,
           "model_lyapunov": run_model_lyapunov_part, "model_basins": run_model_basins_part}

#: the parts whose work directory keeps resumable pieces (see the module docstring)
RESUMABLE: tuple = ("model_diagram", "model_lyapunov", "model_basins")
