"""Basin fractions along a parameter, with attractors matched across parameter values.

At each value the basins are computed with the same mapper settings; attractor
identification is seeded with the previous value's attractors (their Poincaré points), and the
attractors of consecutive values are matched by an optimal assignment (Hungarian algorithm) on
the distance between their Poincaré point sets, allowed only between attractors of the same
kind and period and below ``match_distance``.  Each matched chain gets one persistent id; an
attractor that matches nothing gets a new id (a birth), an id that is not matched at a value has
fraction 0 there (a death or a basin outside the window).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.optimize import linear_sum_assignment

from ..models.gear import GearModel
from .core import DEFAULT_WINDOW, basins
from .maps import require_planar
from .result import BasinResult


def set_distance(pa, pb) -> float:
    """Symmetric distance between two point sets: the larger of the two mean nearest-point
    distances (0 for the same orbit)."""
    d = np.linalg.norm(pa[:, None, :] - pb[None, :, :], axis=2)
    return float(max(d.min(axis=1).mean(), d.min(axis=0).mean()))


@dataclass
class BasinContinuation:
    """Basin fractions against a parameter.

    ``ids[k][i]`` is the persistent id of attractor ``i`` of ``results[k]``; ``names[j]`` the
    label of id ``j`` where it first appeared; ``fractions[k, j]`` / ``fraction_se[k, j]`` its
    basin fraction at ``values[k]`` (0 where absent); ``labels[k][j]`` its label there ("" if
    absent).
    """

    parameter: str
    values: np.ndarray
    results: list[BasinResult]
    ids: list[list[int]]
    names: list[str]
    fractions: np.ndarray
    fraction_se: np.ndarray
    labels: list[list[str]]

    def table(self) -> list[dict]:
        rows = []
        for k, v in enumerate(self.values):
            for j, name in enumerate(self.names):
                if self.labels[k][j]:
                    rows.append({self.parameter: float(v), "id": j, "first_label": name,
                                 "label": self.labels[k][j],
                                 "fraction": float(self.fractions[k, j]),
                                 "fraction_se": float(self.fraction_se[k, j])})
        return rows


def match_attractors(previous, current, match_distance) -> list[int]:
    """For each current attractor the index in ``previous`` (list of (kind, period, points)) it
    continues, or -1."""
    out = [-1] * len(current)
    if not previous or not current:
        return out
    cost = np.full((len(current), len(previous)), 1e9)
    for i, (ka, pa, xa) in enumerate(current):
        for j, (kb, pb, xb) in enumerate(previous):
            if ka == kb and pa == pb:
                d = set_distance(xa, xb)
                if d <= match_distance:
                    cost[i, j] = d
    r, c = linear_sum_assignment(cost)
    for i, j in zip(r, c, strict=True):
        if cost[i, j] < 1e9:
            out[i] = int(j)
    return out


def basin_continuation(model: GearModel, parameter: str, values, *, window=DEFAULT_WINDOW,
                       resolution=(150, 150), method: str = "scm", match_distance=None,
                       **basin_options) -> BasinContinuation:
    """Basins at each value of ``parameter`` (a named parameter of the ``GearModel`` or of any
    2-state model) with matched attractors.

    ``basin_options`` go to ``geardyn.basins`` (``saddles`` defaults to False here).
    """
    require_planar(model)
    if parameter not in model.parameters:
        raise ValueError(f"unknown parameter {parameter!r}: choose one of "
                         f"{list(model.parameters)}")
    vals = np.atleast_1d(np.asarray(values, dtype=float))
    if vals.ndim != 1 or len(vals) < 1 or not np.all(np.isfinite(vals)):
        raise ValueError(f"values must be a non-empty 1-D list of finite numbers, got {values!r}")
    (a1, b1), (a2, b2) = window
    if match_distance is None:
        match_distance = 0.1 * float(np.hypot(b1 - a1, b2 - a2))
    basin_options.setdefault("saddles", False)
    results, ids = [], []
    known: list[tuple] = []  # per id: (kind, period, latest points)
    names: list[str] = []
    seeds = None
    for v in vals:
        m = model.replace(**{parameter: float(v)})
        res = basins(m, window, resolution, method, seeds=seeds, **basin_options)
        cur = [(a.kind, a.period, a.points) for a in res.attractors]
        match = match_attractors(known, cur, match_distance)
        row = []
        for i, j in enumerate(match):
            if j < 0:
                known.append(cur[i])
                names.append(res.attractors[i].label)
                row.append(len(known) - 1)
            else:
                known[j] = cur[i]
                row.append(j)
        ids.append(row)
        results.append(res)
        seeds = np.vstack([a.points[:8] for a in res.attractors]) if res.attractors else None
    nid = len(names)
    fr = np.zeros((len(vals), nid))
    se = np.zeros((len(vals), nid))
    labels = [[""] * nid for _ in vals]
    for k, (res, row) in enumerate(zip(results, ids, strict=True)):
        for a, j in zip(res.attractors, row, strict=True):
            fr[k, j] = a.fraction
            se[k, j] = a.fraction_se
            labels[k][j] = a.label
    return BasinContinuation(parameter=parameter, values=vals, results=results, ids=ids,
                             names=names, fractions=fr, fraction_se=se, labels=labels)
