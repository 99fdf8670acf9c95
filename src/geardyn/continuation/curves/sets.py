"""Bifurcation sets: the curves of a plane from one-parameter branches at seed values, each
codimension-2 point listed once, and the check of curves against a brute-force plane."""

from __future__ import annotations

import math
import numbers

import numpy as np

from ..front import continuation
from ..options import CurveOptions
from ..switching import switch_at_pd
from .merge import merge_codim2
from .result import Curve
from .start import curve
from .system import CURVE_KINDS


def bifurcation_set(model, params, bounds: dict, seeds, start_state, *, periods=(1,),
                    kinds=CURVE_KINDS, options: CurveOptions | None = None,
                    tol: float = 1e-6, skip_nonsmooth: bool = True) -> list[Curve]:
    """The codimension-1 curves of the periodic orbits of the periods ``periods`` in the plane
    ``params``.

    At each value ``params[1] = seed`` the period-1 branch in ``params[0]`` (over its whole
    bound) is computed from ``start_state(model_at_seed)`` (a state guess at the lower bound);
    for each period ``2n`` in ``periods`` the period-``2n`` branches are switched at the PD
    points of the period-``n`` branches of that seed (``switch_at_pd``; a branch that rejoins
    its parent at another PD point makes the switch there redundant, as in
    ``follow_cascade``).  Every located SN / PD / GR / GR-SN point of a branch whose period is
    in ``periods`` that no curve of its kind and period computed so far passes through (within
    ``tol`` in ``params[0]`` at that seed) starts a new curve (non-smooth folds, parameter
    extrema without a multiplier at +1, are skipped with ``skip_nonsmooth``).  A PD curve of
    period n is the birth of period 2n.  Returns the curves in the order found (``curve.n``
    is the period); each knows its codimension-2 points.  ``periods`` is an int or a set of
    1, 2, 4, ... (an int p stands for ``(p,)``; periods above 1 need their halves' branches,
    which are computed whether listed or not).

    Returns a ``BifurcationSet``: the list of curves numbered by ``curve_key`` (period, kind,
    then the start point: an order no rounding can change, unlike the order found), and its
    ``codim2``, every codimension-2 point once with the curves that meet there
    (``merge_codim2``).
    """
    if isinstance(periods, numbers.Integral) and not isinstance(periods, bool):
        periods = (int(periods),)
    try:
        wanted = sorted({int(p) for p in periods})
    except (TypeError, ValueError) as exc:
        raise ValueError(f"periods must be an int or a sequence of 1, 2, 4, ..., got "
                         f"{periods!r}") from exc
    if not wanted or any(p < 1 or p & (p - 1) for p in wanted):
        raise ValueError(f"periods must be powers of two (1, 2, 4, ...: the period-doubling "
                         f"cascade of the period-1 branch), got {periods!r}")
    p1, p2 = params
    lo1, hi1 = bounds[p1]
    curves: list[Curve] = []
    for seed in seeds:
        m = model.replace(**{p2: float(seed), p1: float(lo1)})
        level = [continuation(m, p1, start_state(m), float(hi1))]
        n = 1
        while True:
            if n in wanted:
                for br in level:
                    _seed_curves(m, params, bounds, float(seed), br, n, kinds,
                                 options, tol, skip_nonsmooth, curves)
            if 2 * n > wanted[-1]:
                break
            nxt = []
            for br in level:
                pds = br.special("PD")
                covered: set[int] = set()
                for k, sp in enumerate(pds):
                    if k in covered or not sp.located:
                        continue
                    try:
                        child = switch_at_pd(br.problem, sp, bounds=(float(lo1), float(hi1)))
                    except ValueError:
                        continue
                    nxt.append(child)
                    if child.end_reason.startswith("merged into"):
                        end = float(child.param[-1])
                        for i, q in enumerate(pds):
                            if i != k and abs(q.value - end) <= 1e-6 * max(1.0, abs(end)):
                                covered.add(i)
            level, n = nxt, 2 * n
            if not level:
                break
    return BifurcationSet(curves)


def curve_key(curve: Curve) -> tuple:
    """Sort key of a curve in a set: ``(period, kind in CURVE_KINDS order, p2, p1)`` of its
    start point (distinct curves of one kind and period start at distinct points, so the key
    does not hinge on the last bits of any value)."""
    i = curve.start_index
    return (curve.n, CURVE_KINDS.index(curve.kind), float(curve.values[curve.params[1]][i]),
            float(curve.values[curve.params[0]][i]))


class BifurcationSet(list):
    """The curves of ``bifurcation_set``, numbered by ``curve_key`` (a list of ``Curve``),
    with ``codim2``: the codimension-2 points of the set, each once (``merge_codim2``)."""

    def __init__(self, curves=()):
        super().__init__(sorted(curves, key=curve_key))
        self.codim2 = merge_codim2(self)


def _seed_curves(m, params, bounds, seed, br, n, kinds, options, tol, skip_nonsmooth,
                 curves) -> None:
    """Start a curve at every located event of ``br`` (period ``n``) not yet on a curve."""
    p1, p2 = params
    for sp in br.special_points:
        if not sp.located or (skip_nonsmooth and "non-smooth" in sp.note):
            continue
        for kind in (("SN", "GR") if sp.kind == "GR-SN" else (sp.kind,)):
            if kind not in kinds:
                continue
            # a GR-SN point's value is its fold's; its grazing lies `separation` away
            near = tol + (2.0 * sp.separation if math.isfinite(sp.separation) else 0.0)
            if any(c.kind == kind and c.n == n and
                   any(abs(q["values"][p1] - sp.value) < near for q in c.solve_at(p2, seed))
                   for c in curves):
                continue
            try:
                curves.append(curve(br.problem.model if hasattr(br.problem, "model") else m,
                                    params, sp, bounds, kind=kind, options=options))
            except ValueError:
                continue


def _label_period(label) -> int | None:
    """The period n of an ``n-p-q`` attractor label (None for chaotic / unresolved / ...)."""
    head = str(label).split("-", 1)[0]
    return int(head) if "-" in str(label) and head.isdigit() else None


def _crossings(x, y, level) -> np.ndarray:
    """Values of ``x`` where the polyline ``(x, y)`` crosses ``y = level`` (linear
    interpolation between stored points)."""
    x, y = np.asarray(x, dtype=float), np.asarray(y, dtype=float)
    d = y - level
    out = list(x[d == 0.0])
    k = np.flatnonzero(d[:-1] * d[1:] < 0)
    w = d[k] / (d[k] - d[k + 1])
    out += list(x[k] + w * (x[k + 1] - x[k]))
    return np.array(out)


def plane_boundaries(curves, plane, *, periods=(1, 2), tol_cells: float = 1.0,
                     variables=("label_up", "label_down")) -> dict:
    """Check that the curves lie on the region boundaries of a brute-force parameter plane.

    ``plane`` is a ``geardyn.parameter_plane`` dataset over the curves' two parameters (x the
    curves' first parameter).  A *boundary* is a pair of neighbouring grid points (along x in
    a row, or along y in a column) where the attractor a sweep follows (``variables``: the up
    and down sweeps' labels ``n-p-q``) changes between two periodic attractors whose periods
    ``p``, ``q`` are explained by the curves: the same period ``n`` in ``periods`` (a fold or
    a grazing of that orbit) or ``n`` and ``2n`` (its period doubling, or a jump between the
    two).  Changes to or from chaotic, unresolved or longer-period motion are not boundaries of
    these curves and are skipped.  A boundary is *explained* when a curve of period ``p`` or
    ``q`` crosses the segment between the two points extended by ``tol_cells`` grid spacings
    at both ends (crossings of the stored polylines, linearly interpolated).

    Returns ``{"checked": int, "explained": int, "unexplained": [dict], "skipped": int,
    "cells": (dx, dy)}``; each unexplained entry names the variable, both points and labels.
    """
    curves = list(curves)
    if not curves:
        raise ValueError("plane_boundaries needs at least one curve")
    p1, p2 = curves[0].params
    if plane.attrs.get("x_param") != p1 or plane.attrs.get("y_param") != p2:
        raise ValueError(f"the parameter plane is in ({plane.attrs.get('x_param')!r}, "
                         f"{plane.attrs.get('y_param')!r}), the curves in ({p1!r}, {p2!r})")
    if not (isinstance(tol_cells, numbers.Real) and tol_cells >= 0):
        raise ValueError(f"tol_cells must be a number >= 0, got {tol_cells!r}")
    ok_periods = set()
    for n in periods:
        ok_periods |= {(n, n), (n, 2 * n), (2 * n, n)}
    x = np.asarray(plane[p1].values, dtype=float)
    y = np.asarray(plane[p2].values, dtype=float)
    dx = float(np.min(np.diff(x))) if x.size > 1 else 0.0
    dy = float(np.min(np.diff(y))) if y.size > 1 else 0.0
    h_cache: dict = {}
    v_cache: dict = {}

    def cross(cache, k, level, along):
        key = (k, level)
        if key not in cache:
            c = curves[k]
            a, b = (c.values[p1], c.values[p2]) if along == "x" else (c.values[p2],
                                                                      c.values[p1])
            cache[key] = _crossings(a, b, level)
        return cache[key]

    checked = explained = skipped = 0
    unexplained = []
    for var in variables:
        lab = np.asarray(plane[var].values).astype(str)
        pairs = [((j, i), (j, i + 1)) for j in range(lab.shape[0])
                 for i in range(lab.shape[1] - 1)]
        pairs += [((j, i), (j + 1, i)) for j in range(lab.shape[0] - 1)
                  for i in range(lab.shape[1])]
        for a, b in pairs:
            la, lb = lab[a], lab[b]
            if la == lb:
                continue
            pa, pb = _label_period(la), _label_period(lb)
            if pa is None or pb is None or (pa, pb) not in ok_periods:
                skipped += 1
                continue
            checked += 1
            cands = [k for k, c in enumerate(curves) if c.n in (pa, pb)]
            if a[0] == b[0]:      # along x, in the row y[a[0]]
                lo, hi = x[a[1]] - tol_cells * dx, x[b[1]] + tol_cells * dx
                hit = any(np.any((v >= lo) & (v <= hi)) for k in cands
                          for v in [cross(h_cache, k, float(y[a[0]]), "x")])
            else:                 # along y, in the column x[a[1]]
                lo, hi = y[a[0]] - tol_cells * dy, y[b[0]] + tol_cells * dy
                hit = any(np.any((v >= lo) & (v <= hi)) for k in cands
                          for v in [cross(v_cache, k, float(x[a[1]]), "y")])
            if hit:
                explained += 1
            else:
                unexplained.append({"variable": var, p1: (float(x[a[1]]), float(x[b[1]])),
                                    p2: (float(y[a[0]]), float(y[b[0]])),
                                    "labels": (str(la), str(lb))})
    return {"checked": checked, "explained": explained, "unexplained": unexplained,
            "skipped": skipped, "cells": (dx, dy)}
