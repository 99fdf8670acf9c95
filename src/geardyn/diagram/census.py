"""Attractor census: deduplicate the runs of each parameter value into distinct attractors.

Two runs at one parameter value reach the same attractor when

* both are periodic with the same period and impact counts and every point of one cycle lies
  within ``match_tol (1 + scale)`` (max-norm) of a point of the other cycle (the cycles are then
  the same orbit, possibly in another phase);
* both are chaotic (or both unresolved) and their recorded point clouds overlap: the median
  distance from a point of either cloud to the nearest point of the other is below
  ``cloud_tol`` times the diameter of the union.  (Chaotic attractors are sampled by only
  ``record`` points, so a pointwise criterion cannot be used.)

Divergent runs get attractor index -1.  Attractor indices are assigned per value in run order
(grid runs first, then the sweeps).  Hysteresis intervals are the maximal parameter intervals
where the up and down sweeps sit on different attractors.  ``census_table`` reads the gear pair's
diagram engine (``geardyn.diagram.sweep``); ``run_attractors`` and ``model_census_table`` the
diagram of any model (``geardyn.diagram.model_diagram``), comparing every state coordinate.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from numba import njit

from .classify import CHAOTIC, DIVERGENT, MOTIONS, PERIODIC, QUASI_PERIODIC

MATCH_TOL = 1e-4
CLOUD_TOL = 0.05


def _cycle(pts: np.ndarray, n: int) -> np.ndarray:
    return np.ascontiguousarray(pts[-n:])


@njit(cache=True)
def _same_cycle(a, b, tol):
    """Every point of cycle ``a`` within ``tol (1 + scale)`` (max-norm) of a point of ``b`` and
    vice versa."""
    scale = 0.0
    for arr in (a, b):
        for i in range(arr.shape[0]):
            for c in range(arr.shape[1]):
                scale = max(scale, abs(arr[i, c]))
    t = tol * (1.0 + scale)
    for x, y in ((a, b), (b, a)):
        for i in range(x.shape[0]):
            best = np.inf
            for j in range(y.shape[0]):
                d = 0.0
                for c in range(x.shape[1]):
                    d = max(d, abs(x[i, c] - y[j, c]))
                if d < best:
                    best = d
            if best > t:
                return False
    return True


@njit(cache=True)
def _median_nn(x, y):
    """Median over the finite points of ``x`` of the (Euclidean) distance to the nearest point
    of ``y``, over every coordinate."""
    out = np.empty(x.shape[0])
    k = 0
    for i in range(x.shape[0]):
        if not np.all(np.isfinite(x[i])):
            continue
        best = np.inf
        for j in range(y.shape[0]):
            d = 0.0
            for c in range(x.shape[1]):
                d += (x[i, c] - y[j, c]) ** 2
            if d < best:
                best = d
        out[k] = np.sqrt(best)
        k += 1
    if k == 0:
        return np.inf
    return np.median(out[:k])


@njit(cache=True)
def _same_cloud(a, b, tol):
    """The point clouds overlap: median nearest-neighbour distance (both ways) below ``tol``
    times the diameter (largest coordinate extent) of the union."""
    dim = a.shape[1]
    lo = np.full(dim, np.inf)
    hi = np.full(dim, -np.inf)
    for arr in (a, b):
        for i in range(arr.shape[0]):
            if np.all(np.isfinite(arr[i])):
                for c in range(dim):
                    lo[c] = min(lo[c], arr[i, c])
                    hi[c] = max(hi[c], arr[i, c])
    if not np.isfinite(lo[0]):
        return False
    diam = 0.0
    for c in range(dim):
        diam = max(diam, hi[c] - lo[c])
    if diam == 0.0:
        return True
    return _median_nn(a, b) <= tol * diam and _median_nn(b, a) <= tol * diam


def assign_attractors(pts, period, p, q, motion, *, match_tol: float = MATCH_TOL,
                      cloud_tol: float = CLOUD_TOL) -> np.ndarray:
    """Attractor index of every run of ONE parameter value.

    ``pts`` (runs, points, d) Poincare points (any state dimension d); ``period``, ``p``,
    ``q``, ``motion`` (runs,).
    Returns (runs,) int: 0, 1, ... in order of first appearance, -1 for divergent runs.
    """
    n_runs = pts.shape[0]
    out = np.full(n_runs, -1, dtype=np.int64)
    reps: list[tuple[int, np.ndarray, int, int, int, int]] = []  # (motion, pts, n, p, q, idx)
    for i in range(n_runs):
        m = int(motion[i])
        if m == DIVERGENT:
            continue
        n = int(period[i])
        mine = _cycle(pts[i], n) if m == PERIODIC else np.ascontiguousarray(pts[i])
        found = -1
        for mm, rp, rn, rpp, rqq, idx in reps:
            if mm != m:
                continue
            if m == PERIODIC:
                if rn == n and rpp == p[i] and rqq == q[i] and _same_cycle(mine, rp, match_tol):
                    found = idx
                    break
            elif _same_cloud(mine, rp, cloud_tol):
                found = idx
                break
        if found < 0:
            found = len(reps)
            reps.append((m, mine, n, int(p[i]), int(q[i]), found))
        out[i] = found
    return out


def run_attractors(points, period, label, motion, *, match_tol: float = MATCH_TOL,
                   cloud_tol: float = CLOUD_TOL) -> np.ndarray:
    """Attractor index of every run of one parameter value (runs, points, d): runs of one
    label whose cycles coincide in every state coordinate, or aperiodic runs whose clouds
    overlap (``assign_attractors`` with the label as the impact signature); -1 for
    diverged runs."""
    codes = {lab: c for c, lab in enumerate(dict.fromkeys(str(x) for x in label))}
    sig = np.array([codes[str(x)] for x in label], dtype=np.int64)
    return assign_attractors(np.ascontiguousarray(points), np.asarray(period, dtype=np.int64),
                             sig, np.zeros_like(sig), np.asarray(motion),
                             match_tol=match_tol, cloud_tol=cloud_tol)


def census_table(ds):
    """One row per (parameter value, attractor) of a bifurcation-diagram Dataset.

    Columns: the parameter, ``attractor``, ``label``, ``motion``, ``period``, ``p``, ``q``,
    ``lle`` (from the member run with the longest exponent window), ``lle_periods``,
    ``n_runs``, ``n_grid`` and ``basin_fraction`` (share of the grid initial conditions),
    ``in_up``, ``in_down`` (reached by the sweeps), ``grid_runs`` (indices of the grid ICs),
    ``y1``, ``y2`` (the cycle point of smallest y1, or the first point), ``y1_min``, ``y1_max``.
    """
    param = ds.attrs["param"]
    vals = ds[param].values
    kind = ds["kind"].values
    is_grid = kind == "grid"
    n_grid = int(is_grid.sum())
    (att, lp_all, per_all, lab_all, mot_all, p_all, q_all, lle_all, y1_all, y2_all, ymin_all,
     ymax_all) = (ds[k].values for k in ("attractor", "lle_periods", "period", "label", "motion",
                                         "p", "q", "lle", "y1", "y2", "y1_min", "y1_max"))
    rows = []
    for iv, v in enumerate(vals):
        a_v = att[iv]
        for a in np.unique(a_v[a_v >= 0]):
            members = np.flatnonzero(a_v == a)
            lp = lp_all[iv, members]
            best = members[int(np.argmax(lp))]
            first = members[0]
            n = int(per_all[iv, first])
            if n > 0:
                cyc = np.column_stack((y1_all[iv, first, -n:], y2_all[iv, first, -n:]))
                rep = cyc[int(np.argmin(cyc[:, 0]))]
            else:
                rep = (y1_all[iv, first, 0], y2_all[iv, first, 0])
            grid_members = members[is_grid[members]]
            kinds = kind[members]
            rows.append({
                param: float(v), "attractor": int(a), "label": str(lab_all[iv, first]),
                "motion": str(mot_all[iv, first]), "period": n, "p": int(p_all[iv, first]),
                "q": int(q_all[iv, first]), "lle": float(lle_all[iv, best]),
                "lle_periods": int(lp.max()), "n_runs": int(members.size),
                "n_grid": int(grid_members.size),
                "basin_fraction": grid_members.size / n_grid if n_grid else np.nan,
                "in_up": bool(np.any(kinds == "up")), "in_down": bool(np.any(kinds == "down")),
                "grid_runs": [int(g) for g in grid_members],
                "y1": float(rep[0]), "y2": float(rep[1]),
                "y1_min": float(np.nanmin(ymin_all[iv, members])),
                "y1_max": float(np.nanmax(ymax_all[iv, members])),
            })
    cols = [param, "attractor", "label", "motion", "period", "p", "q", "lle", "lle_periods",
            "n_runs", "n_grid", "basin_fraction", "in_up", "in_down", "grid_runs", "y1", "y2",
            "y1_min", "y1_max"]
    return pd.DataFrame(rows, columns=cols)


def model_census_table(ds, *, match_tol: float = MATCH_TOL, cloud_tol: float = CLOUD_TOL):
    """One row per (parameter value, attractor) of a ``geardyn.diagram.model_diagram`` Dataset
    of any model: the runs of each value grouped into attractors (the dataset's ``attractor``,
    ``run_attractors``: ``assign_attractors`` on the full Poincare states,
    periodic runs of one label whose cycles coincide, chaotic or unresolved runs whose clouds
    overlap; recomputed when other tolerances are given), labelled by the model's label rule
    (the diagram's ``label``: ``n-c1-c2-...``).

    Columns: the parameter, ``attractor``, ``label``, ``motion``, ``period``, ``lle`` (largest
    exponent of the member sweeps, NaN when none has one), ``n_runs``, ``n_grid`` and
    ``basin_fraction`` (share of the grid initial conditions, the diverged ones included in the
    count), ``in_up``, ``in_down``, ``state`` (the first member's last recorded state) and
    ``<observable>_min`` / ``<observable>_max`` over the members' recorded points."""
    param = ds.attrs["param"]
    obs = ds.attrs.get("observable", str(ds["state"].values[0]))
    vals = ds[param].values
    kind = np.asarray(ds["kind"].values)
    is_grid = kind == "grid"
    n_grid = int(is_grid.sum())
    poin = ds["poincare"].values
    period = ds["period"].values
    label = ds["label"].values.astype(str)
    motion = np.array([MOTIONS.index(str(m)) for m in ds["motion"].values.ravel()],
                      dtype=np.int64).reshape(label.shape)
    lle = ds["lle"].values
    k_obs = [str(x) for x in ds["state"].values].index(obs)
    if "attractor" in ds and match_tol == MATCH_TOL and cloud_tol == CLOUD_TOL:
        atts = ds["attractor"].values
    else:
        atts = np.stack([run_attractors(poin[iv], period[iv], label[iv], motion[iv],
                                        match_tol=match_tol, cloud_tol=cloud_tol)
                         for iv in range(len(vals))]) if len(vals) else np.empty((0, 0), int)
    rows = []
    for iv, v in enumerate(vals):
        att = atts[iv]
        for a in np.unique(att[att >= 0]):
            members = np.flatnonzero(att == a)
            first = members[0]
            ex = lle[iv, members]
            ex = ex[np.isfinite(ex)]
            pts = poin[iv, members, :, k_obs]
            kinds = kind[members]
            g = int(np.sum(is_grid[members]))
            rows.append({
                param: float(v), "attractor": int(a), "label": str(label[iv, first]),
                "motion": MOTIONS[int(motion[iv, first])], "period": int(period[iv, first]),
                "lle": float(ex.max()) if ex.size else np.nan, "n_runs": int(members.size),
                "n_grid": g, "basin_fraction": g / n_grid if n_grid else np.nan,
                "in_up": bool(np.any(kinds == "up")), "in_down": bool(np.any(kinds == "down")),
                "state": [float(x) for x in poin[iv, first, -1]],
                f"{obs}_min": float(np.nanmin(pts)), f"{obs}_max": float(np.nanmax(pts))})
    cols = [param, "attractor", "label", "motion", "period", "lle", "n_runs", "n_grid",
            "basin_fraction", "in_up", "in_down", "state", f"{obs}_min", f"{obs}_max"]
    return pd.DataFrame(rows, columns=cols)


def _intervals(vals: np.ndarray, mask: np.ndarray):
    """Maximal runs of consecutive True in ``mask`` as (first index, last index)."""
    out = []
    i = 0
    n = len(mask)
    while i < n:
        if mask[i]:
            j = i
            while j + 1 < n and mask[j + 1]:
                j += 1
            out.append((i, j))
            i = j + 1
        else:
            i += 1
    return out


def hysteresis_intervals(ds):
    """Parameter intervals where the up and down sweeps end on different attractors.

    Returns a DataFrame with columns ``lo``, ``hi`` (first and last parameter value of the
    interval), ``n_values``, ``up_labels``, ``down_labels`` (the labels met by each sweep inside
    the interval, in order of appearance).  Values where either sweep diverged are excluded.
    """
    param = ds.attrs["param"]
    vals = ds[param].values
    kind = ds["kind"].values
    cols = ["lo", "hi", "n_values", "up_labels", "down_labels"]
    if not (np.any(kind == "up") and np.any(kind == "down")):
        return pd.DataFrame([], columns=cols)
    iu = int(np.flatnonzero(kind == "up")[0])
    idn = int(np.flatnonzero(kind == "down")[0])
    att = ds["attractor"].values
    differ = (att[:, iu] >= 0) & (att[:, idn] >= 0) & (att[:, iu] != att[:, idn])
    lab = ds["label"].values
    rows = []
    for i, j in _intervals(vals, differ):
        rows.append({"lo": float(vals[i]), "hi": float(vals[j]), "n_values": j - i + 1,
                     "up_labels": list(dict.fromkeys(lab[i:j + 1, iu].tolist())),
                     "down_labels": list(dict.fromkeys(lab[i:j + 1, idn].tolist()))})
    return pd.DataFrame(rows, columns=cols)


def coexistence_intervals(ds, min_attractors: int = 2):
    """Parameter intervals where at least ``min_attractors`` distinct attractors are found
    (over all runs).  Columns ``lo``, ``hi``, ``n_values``, ``max_attractors``, ``labels``."""
    param = ds.attrs["param"]
    vals = ds[param].values
    att = ds["attractor"].values
    count = np.array([np.unique(a[a >= 0]).size for a in att])
    lab = ds["label"].values
    rows = []
    for i, j in _intervals(vals, count >= min_attractors):
        labels = sorted({str(x) for x in lab[i:j + 1].ravel() if x != MOTIONS[DIVERGENT]})
        rows.append({"lo": float(vals[i]), "hi": float(vals[j]), "n_values": j - i + 1,
                     "max_attractors": int(count[i:j + 1].max()), "labels": labels})
    return pd.DataFrame(rows, columns=["lo", "hi", "n_values", "max_attractors", "labels"])


__all__ = ["CHAOTIC", "QUASI_PERIODIC", "assign_attractors", "census_table",
           "coexistence_intervals", "hysteresis_intervals", "model_census_table", "run_attractors"]
