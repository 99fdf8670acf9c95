"""One row of a design map: a backlash value's diagram over Omega reduced to the map's arrays.

A row is a multi-initial-condition diagram over the speed axis.  The seed's ``GearModel`` runs
on the gear pair's diagram engine (``compute_row``: ``geardyn.diagram.engine.compute`` and
``assembly.assemble``); any other gear-pair model (a ``MultiHarmonicGear``, the geometric
model) on the generic flow (``generic_row_diagram``: ``geardyn.diagram.model_diagram`` with the
seed's initial conditions, sweep starts and run lengths, completed by ``gear_row_dataset`` with
what the engine's diagram holds).  Both are reduced by ``row_arrays``: per run the period,
impacts, exponent, motion, attractor and response class (``response_class``, in
``RESPONSES``), per point the dominant attractor's class and the danger flags.
"""

from __future__ import annotations

import numpy as np

from ..diagram import census as C
from ..diagram.assembly import assemble
from ..diagram.classify import (
    CHAOS_MARGIN,
    CHAOTIC,
    DIVERGENT,
    PERIODIC,
    UNRESOLVED,
    motion_codes,
    motion_names,
)
from ..diagram.engine import MemorySink, compute
from ..diagram.model_diagram import model_diagram
from ..diagram.plane import dominant_runs, summarize_row
from ..flow import lyapunov_flow

#: response classes in order of severity (codes 0..5)
RESPONSES = ("no impact", "single-sided", "double-sided", "unresolved", "chaotic",
             "divergent")
NO_IMPACT, SINGLE_SIDED, DOUBLE_SIDED, UNRESOLVED_RESPONSE, CHAOS, DIVERGED = range(6)

#: per-run arrays a row returns (name, dtype)
RUN_VARS = (("period", "i4"), ("p", "i4"), ("q", "i4"), ("lle", "f8"), ("motion", "i1"),
            ("attractor", "i4"), ("response_run", "i1"), ("y1_min", "f8"), ("y1_max", "f8"))
#: per-point arrays a row returns
POINT_VARS = (("response", "i1"), ("worst_response", "i1"), ("dominant_run", "i4"),
              ("dominant_fraction", "f8"), ("n_attractors", "i4"), ("hysteresis", "i1"),
              ("max_lle", "f8"), ("chaotic_fraction", "f8"), ("max_period", "i4"),
              ("chaos", "i1"), ("coexistence", "i1"), ("double_sided", "i1"),
              ("divergent", "i1"))




def response_class(period, p, q, motion) -> np.ndarray:
    """Response code (``RESPONSES``) of runs from their period, impacts and motion codes."""
    period = np.asarray(period)
    p = np.asarray(p)
    q = np.asarray(q)
    motion = np.asarray(motion)
    periodic = np.where(q > 0, DOUBLE_SIDED, np.where(p > 0, SINGLE_SIDED, NO_IMPACT))
    out = np.select([motion == PERIODIC, motion == UNRESOLVED, motion == CHAOTIC],
                    [periodic, UNRESOLVED_RESPONSE, CHAOS], DIVERGED)
    return out.astype(np.int8)


def compute_row(rs, chaos_margin: float = CHAOS_MARGIN, match_tol: float = C.MATCH_TOL,
                cloud_tol: float = C.CLOUD_TOL) -> dict:
    """Compute one row (``DiagramSettings`` over Omega) and reduce it to the map's arrays
    (plain numpy, leading axis Omega)."""
    sink = MemorySink()
    compute(rs, sink, None)
    ds = assemble(rs, sink, chaos_margin=chaos_margin, match_tol=match_tol, cloud_tol=cloud_tol)
    return row_arrays(ds, chaos_margin)


def _counts(label: str) -> tuple[int, int]:
    """``(p, q)`` of a gear label ``"n-p-q"`` (``U`` prefix when unstable); (0, 0) otherwise."""
    parts = label.lstrip("U").split("-")
    if len(parts) == 3 and all(v.isdigit() for v in parts):
        return int(parts[1]), int(parts[2])
    return 0, 0


def gear_row_dataset(ds, model, *, grid_lle_periods: int, chaos_margin: float = CHAOS_MARGIN,
                     match_tol: float = C.MATCH_TOL, cloud_tol: float = C.CLOUD_TOL):
    """A gear-pair model's generic diagram (``geardyn.diagram.model_diagram`` over Omega, state
    ``(y1, y2)``) completed with what a design-map row reads from the gear engine's diagrams:
    ``p`` / ``q`` (drive- and back-flank impacts per cycle, from the ``n-p-q`` labels), the
    largest exponent of every aperiodic, bounded grid run over ``grid_lle_periods`` periods from
    its last recorded state (``geardyn.flow.lyapunov_flow``; the generic diagram computes it for
    the sweeps only; periodic grid runs keep NaN, their class does not need it), the motion codes
    and ``attractor`` (``geardyn.diagram.census.assign_attractors``, the gear engine's census);
    ``y1_min`` / ``y1_max`` are NaN (not recorded by the generic flow).  ``model`` is the
    diagram's base model (``Omega`` is set per value)."""
    ds = ds.copy()
    period = ds["period"].values
    status = ds["status"].values
    lab = ds["label"].values
    lle = ds["lle"].values.copy()
    kind = np.asarray(ds["kind"].values)
    pts = np.ascontiguousarray(ds["poincare"].values[..., :2])
    vals = ds["Omega"].values
    grid = np.flatnonzero(kind == "grid")
    for i, om in enumerate(vals):
        todo = [r for r in grid if period[i, r] == 0 and status[i, r] == 0]
        if not todo:
            continue
        m = model.replace(Omega=float(om))
        for r in todo:
            ex, st = lyapunov_flow(m, pts[i, r, -1], grid_lle_periods, 0)
            lle[i, r] = ex[0] if st == 0 else np.nan
    pq = np.array([[_counts(str(v)) for v in row] for row in lab], dtype=np.int64)
    p, q = pq[..., 0], pq[..., 1]
    motion = motion_codes(period, lle, status, chaos_margin)
    att = np.stack([C.assign_attractors(pts[i], period[i], p[i], q[i], motion[i],
                                        match_tol=match_tol, cloud_tol=cloud_tol)
                    for i in range(vals.size)])
    dims = ds["period"].dims

    ds["lle"] = (dims, lle)
    ds["p"] = (dims, p)
    ds["q"] = (dims, q)
    ds["attractor"] = (dims, att)
    names = np.asarray(motion_names(motion), dtype=str)
    ds["motion"] = (dims, names)
    # the grid runs' exponents may turn an unresolved run chaotic: its label follows its motion
    ds["label"] = (dims, np.where((period == 0) & (status == 0), names, lab.astype(str)))
    ds["y1_min"] = (dims, np.full(period.shape, np.nan))
    ds["y1_max"] = (dims, np.full(period.shape, np.nan))
    if "y2" not in ds:
        ds["y2"] = ds["poincare"].sel(state="y2", drop=True)
    return ds


def compute_generic_row(model, rs, chaos_margin: float = CHAOS_MARGIN,
                        match_tol: float = C.MATCH_TOL, cloud_tol: float = C.CLOUD_TOL) -> dict:
    """One row computed with a gear-pair ``model`` other than the seed's ``GearModel`` (e.g. a
    ``MultiHarmonicGear``) on the generic flow (``generic_row_diagram``), reduced to the map's
    arrays as ``compute_row`` does."""
    return row_arrays(generic_row_diagram(model, rs, chaos_margin, match_tol, cloud_tol),
                      chaos_margin)


def generic_row_diagram(model, rs, chaos_margin: float = CHAOS_MARGIN,
                        match_tol: float = C.MATCH_TOL, cloud_tol: float = C.CLOUD_TOL):
    """The diagram over Omega of a gear-pair ``model`` on the generic flow
    (``geardyn.diagram.model_diagram``) with the initial conditions, sweep start, run lengths and
    period rule of the seed's diagram settings ``rs`` (``make_settings``), completed by
    ``gear_row_dataset``."""
    starts = set(rs.sweep_start)
    if len(starts) > 1:  # pragma: no cover - the static state does not depend on Omega
        raise ValueError("the generic row needs one sweep start for both sweeps")
    ds = model_diagram(model, "Omega", np.array(rs.values),
                       ics=np.array(rs.ics) if len(rs.ics) else None, sweeps=rs.sweeps,
                       sweep_start=np.array(next(iter(starts))) if starts else None,
                       transient=rs.transient, record=rs.record, lle_periods=rs.lle_periods,
                       max_period=rs.max_period, period_tol=rs.period_tol,
                       chaos_margin=chaos_margin, bound=rs.bound)
    return gear_row_dataset(ds, model, grid_lle_periods=rs.grid_lle_periods,
                            chaos_margin=chaos_margin, match_tol=match_tol, cloud_tol=cloud_tol)


def row_arrays(ds, chaos_margin: float = CHAOS_MARGIN) -> dict:
    """The map's arrays of one row from its 1-D diagram over Omega (the gear engine's, or a
    generic one completed by ``gear_row_dataset``)."""
    sm = summarize_row(ds)
    kind = ds["kind"].values
    period = ds["period"].values
    p = ds["p"].values
    q = ds["q"].values
    att = ds["attractor"].values

    motion = motion_codes(period, ds["lle"].values, ds["status"].values, chaos_margin)
    resp = response_class(period, p, q, motion)
    n = period.shape[0]
    dom, dom_frac = dominant_runs(att, kind)  # the attractor summarize_row reports
    dom = dom.astype(np.int32)
    dresp = np.where(dom >= 0, resp[np.arange(n), np.maximum(dom, 0)], DIVERGED)
    ok = motion != DIVERGENT
    out = {
        "period": period.astype(np.int32), "p": p.astype(np.int32), "q": q.astype(np.int32),
        "lle": ds["lle"].values.astype(float), "motion": motion.astype(np.int8),
        "attractor": att.astype(np.int32), "response_run": resp,
        "y1_min": ds["y1_min"].values.astype(float), "y1_max": ds["y1_max"].values.astype(float),
        "response": dresp.astype(np.int8), "worst_response": resp.max(axis=1).astype(np.int8),
        "dominant_run": dom, "dominant_fraction": dom_frac,
        "n_attractors": sm["n_attractors"].astype(np.int32),
        "hysteresis": sm["hysteresis"].astype(np.int8), "max_lle": sm["max_lle"].astype(float),
        "chaotic_fraction": sm["chaotic_fraction"].astype(float),
        "max_period": sm["max_period"].astype(np.int32),
        "chaos": np.any(motion == CHAOTIC, axis=1).astype(np.int8),
        "coexistence": (sm["n_attractors"] > 1).astype(np.int8),
        "double_sided": np.any(ok & (q > 0), axis=1).astype(np.int8),
        "divergent": np.any(~ok, axis=1).astype(np.int8),
    }
    return out
