"""Bifurcation curves of a design map in the (speed, backlash) plane.

Two-parameter tracing by repeated one-parameter continuation: for each backlash value the
period-1 branch (and optionally the period-2 branches born at its period doublings) is continued
in Omega with ``geardyn.continuation``; the located SN, PD, GR and GR-SN points of all rows are
the curves' samples.  Rows are the pieces of the scale-out (``geardyn.scaleout``).
"""

from __future__ import annotations

import math

import numpy as np
import xarray as xr

from .. import _checks, scaleout
from ..continuation import continuation, follow_cascade
from ..continuation.study import period_one_start
from ..diagram.engine import MemorySink
from .design_axes import design_axes
from .geometry import HelicalPair
from .operating import Conventions, OperatingPoint


def _curves_piece(model, omega_lo: float, omega_hi: float, max_period: int) -> list[dict]:

    m = model.replace(Omega=float(omega_lo))
    rows = []
    try:
        main = continuation(m, "Omega", period_one_start(m), float(omega_hi))
    except Exception as exc:  # a failed row is reported, not fatal for the map
        return [{"kind": "error", "name": type(exc).__name__, "Omega": math.nan,
                 "period": 1, "label_before": "", "label_after": str(exc)[:200]}]
    branches = [main]
    if max_period > 1:
        try:
            branches += list(follow_cascade(main, max_period=max_period))
        except Exception:  # pragma: no cover - the period-1 curves still stand
            pass
    for br in branches:
        for sp in br.special_points:
            if not (omega_lo <= sp.value <= omega_hi):
                continue
            rows.append({"kind": sp.kind, "name": sp.name, "Omega": float(sp.value),
                         "period": int(sp.period), "label_before": sp.label_before,
                         "label_after": sp.label_after})
    return rows


def bifurcation_curves(pair: HelicalPair, op: OperatingPoint, *, rpm=None, omega=None,
                       backlash_um=None, b=None, conventions: Conventions | None = None,
                       chi: float | None = None, max_period: int = 1, scheduler="serial",
                       workers: int = 2):
    """SN, PD, NS, GR and GR-SN points of the period-1 branch (and, with ``max_period`` >= 2,
    of the branches born at its period doublings) over the speed range, one continuation per
    backlash value (two-parameter tracing by repeated one-parameter continuation).

    Returns an ``xarray.Dataset`` with dimension ``point``: ``kind``, ``name``, ``Omega``,
    ``rpm``, ``b``, ``backlash_um``, ``period``, ``label_before``, ``label_after``.
    Only the ends of the speed axis matter (``rpm`` / ``omega`` may be the map's axis).
    """
    ax = design_axes(pair, op, rpm=rpm, omega=omega, backlash_um=backlash_um, b=b,
                     conventions=conventions, chi=chi)
    max_period = _checks.as_count(max_period, "max_period", 1)
    lo, hi = float(ax.Omega[0]), float(ax.Omega[-1])
    if hi <= lo:
        raise ValueError("bifurcation_curves needs a speed range (at least two speeds)")
    pieces = [scaleout.Piece(f"b/{j}", (ax.base.replace(b=float(bv)), lo, hi, max_period))
              for j, bv in enumerate(ax.b)]
    out: dict[int, list] = {}
    sink = MemorySink()
    scaleout.run_pieces(_curves_piece, pieces, sink,
                        lambda key, res: out.__setitem__(int(key.split("/")[1]), res),
                        scheduler=scheduler, workers=workers)
    rows = []
    for j in range(len(ax.b)):
        for r in out[j]:
            rows.append({**r, "b": float(ax.b[j]), "backlash_um": float(ax.backlash_um[j])})
    rows.sort(key=lambda r: (r["b"], r["Omega"]))
    sc = ax.scaling
    n = len(rows)

    def col(k, dtype=object):
        return np.array([r[k] for r in rows], dtype=dtype) if n else np.array([], dtype=dtype)

    om = col("Omega", float)
    ds = xr.Dataset(
        {"kind": ("point", col("kind").astype(str)), "name": ("point", col("name").astype(str)),
         "Omega": ("point", om), "rpm": ("point", np.asarray(sc.rpm_of_omega(om), float)),
         "b": ("point", col("b", float)), "backlash_um": ("point", col("backlash_um", float)),
         "period": ("point", col("period", np.int64)),
         "label_before": ("point", col("label_before").astype(str)),
         "label_after": ("point", col("label_after").astype(str))},
        coords={"point": np.arange(n)})
    ds.attrs.update({"method": "repeated one-parameter continuation in Omega per backlash",
                     "max_period": max_period, "omega_range": [lo, hi],
                     "backlash_values_um": [float(v) for v in ax.backlash_um],
                     "b_values": [float(v) for v in ax.b]})
    return ds
