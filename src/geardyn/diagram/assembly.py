"""The Dataset of a computed gear-pair diagram: runs classified, labelled and counted.

``assemble`` reads the pieces of a diagram from its sink, classifies every run
(``geardyn.diagram.classify``: periodic / unresolved / chaotic / divergent, labels ``n-p-q``),
deduplicates the runs of each value into attractors (``geardyn.diagram.census``) and returns the
xarray Dataset with every setting in its attrs (nothing of the call itself: that is the run
record, ``geardyn.diagram.runlog``).
"""

from __future__ import annotations

import json

import numpy as np
import xarray as xr

from .._version import __version__
from ..kernels import sweep as K
from ..models.gear import PARAMETERS
from ..storage import canonical
from . import census as C
from .classify import CHAOS_MARGIN, motion_codes, motion_names, run_labels
from .settings import DiagramSettings


def assemble(s: DiagramSettings, sink, *, chaos_margin: float = CHAOS_MARGIN,
             match_tol: float = C.MATCH_TOL, cloud_tol: float = C.CLOUD_TOL):
    """The xarray Dataset of a computed diagram (see ``bifurcation_diagram``)."""
    G = len(s.ics)
    kinds = ["grid"] * G + list(s.sweeps)
    parts_p, parts_i, parts_f = [], [], []
    if G:
        parts_p.append(sink.read("grid_pts"))
        parts_i.append(sink.read("grid_iout"))
        parts_f.append(sink.read("grid_fout"))
    for k in s.sweeps:
        parts_p.append(sink.read(f"{k}_pts")[:, None])
        parts_i.append(sink.read(f"{k}_iout")[:, None])
        parts_f.append(sink.read(f"{k}_fout")[:, None])
    pts = np.concatenate(parts_p, axis=1)
    iout = np.concatenate(parts_i, axis=1)
    fout = np.concatenate(parts_f, axis=1)
    period = iout[..., K.IO_PERIOD]
    p = iout[..., K.IO_P]
    q = iout[..., K.IO_Q]
    status = iout[..., K.IO_STATUS]
    lle = fout[..., K.FO_LLE]
    codes = motion_codes(period, lle, status, chaos_margin)
    labels = run_labels(period, p, q, codes)
    att = np.stack([C.assign_attractors(pts[i], period[i], p[i], q[i], codes[i],
                                        match_tol=match_tol, cloud_tol=cloud_tol)
                    for i in range(s.n_values)])
    y_start = np.full((len(kinds), 2), np.nan)
    if G:
        y_start[:G] = np.array(s.ics)
    dims2 = (s.param, "run")
    work = int(iout[..., K.IO_WORK].sum())
    ds = xr.Dataset(
        data_vars={
            "y1": ((s.param, "run", "point"), pts[..., 0]),
            "y2": ((s.param, "run", "point"), pts[..., 1]),
            "period": (dims2, period.astype(np.int64)),
            "label": (dims2, labels.astype(str)),
            "motion": (dims2, motion_names(codes).astype(str)),
            "lle": (dims2, lle),
            "le2": (dims2, fout[..., K.FO_LE2]),
            "p": (dims2, p.astype(np.int64)),
            "q": (dims2, q.astype(np.int64)),
            "status": (dims2, status.astype(np.int64)),
            "attractor": (dims2, att),
            "lle_periods": (dims2, iout[..., K.IO_NLLE].astype(np.int64)),
            "settled": (dims2, iout[..., K.IO_SETTLED].astype(np.int64)),
            "work": (dims2, iout[..., K.IO_WORK].astype(np.int64)),
            "y1_min": (dims2, fout[..., K.FO_YMIN]),
            "y1_max": (dims2, fout[..., K.FO_YMAX]),
            "y1_end": (dims2, fout[..., K.FO_X1]),
            "y2_end": (dims2, fout[..., K.FO_X2]),
        },
        coords={s.param: np.array(s.values), "run": np.arange(len(kinds)),
                "point": np.arange(s.record), "kind": ("run", np.array(kinds)),
                "y1_start": ("run", y_start[:, 0]), "y2_start": ("run", y_start[:, 1])},
    )
    _describe(ds, s)
    attrs = {"param": s.param, "transient": s.transient, "record": s.record,
             "lle_periods": s.lle_periods, "grid_lle_periods": s.grid_lle_periods,
             "max_period": s.max_period, "period_tol": s.period_tol,
             "settle_tol": s.settle_tol, "bound": s.bound, "chunk": s.chunk,
             "lean": int(s.lean),
             "sweeps": list(s.sweeps), "n_ics": G, "chaos_margin": float(chaos_margin),
             "match_tol": float(match_tol), "cloud_tol": float(cloud_tol),
             "periods_integrated": work, "periods_nominal": s.nominal_work(),
             "geardyn_version": __version__,
             "settings_json": json.dumps(canonical(s), sort_keys=True)}
    for f in PARAMETERS:
        attrs[f"model_{f}"] = float(getattr(s.model, f))
    ds.attrs.update(attrs)
    return ds


def _describe(ds, s: DiagramSettings):
    desc = {
        "y1": "Poincare points y1 (section tau = 0 mod T) of the recorded periods",
        "y2": "Poincare points y2 of the recorded periods",
        "period": "detected period n (0 when not periodic up to max_period)",
        "label": "n-p-q for periodic runs, else the motion type",
        "motion": "periodic / unresolved / chaotic / divergent (unresolved: no period <= "
                  "max_period and largest exponent <= the chaos margin)",
        "lle": "largest Lyapunov exponent per unit tau (QR of the exact tangent dynamics)",
        "le2": "second Lyapunov exponent per unit tau (lle + le2 = -2 zeta cos beta)",
        "p": "impacts with y1 = b over the n periods of the cycle (aperiodic: recorded window)",
        "q": "impacts with y1 = -b, same convention as p",
        "status": "0 ok, 1 divergent, 2 chattering",
        "attractor": "index of the run's attractor at this parameter value (-1: divergent)",
        "lle_periods": "periods the exponents were averaged over",
        "settled": "transient periods integrated before the run settled on a cycle",
        "work": "periods integrated for this run",
        "y1_min": "min of y1 over the window (exact turning points; NaN in the lean mode)",
        "y1_max": "max of y1 over the window",
        "y1_end": "final state y1 (where the next value of a sweep starts)",
        "y2_end": "final state y2",
    }
    for k, v in desc.items():
        ds[k].attrs["description"] = v
