"""The codimension-2 points of a set of two-parameter curves, each listed once (a GR-SN point
lies on its SN and its GR curve): ``merge_codim2`` and its ``Codim2Point``.  A leaf module (it
imports no result or figure module), so the figures can merge points without a circle."""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

from .codim2 import CODIM2_KINDS, CurveSpecialPoint


@dataclass
class Codim2Point:
    """A codimension-2 point of a bifurcation set, listed once.

    kind, period, values ``{p1: .., p2: ..}``, y0, multipliers: the point (from the curve
    through it whose location is best: located, refined by ``refine_codim2``, first in curve
    order); curves: ``[(index, kind, name on that curve), ...]`` of every curve that meets
    there, in curve order; name: ``kind`` + its number in the set (points of a kind numbered
    by ``(period, p2, p1)``); located / note: as for ``CurveSpecialPoint`` (the note of the
    chosen point); spread: the largest distance in either parameter between the locations of
    the point on its curves (0 for a point on one curve).
    """

    kind: str
    period: int
    values: dict
    y0: np.ndarray
    multipliers: np.ndarray
    curves: list = field(default_factory=list)
    name: str = ""
    located: bool = True
    note: str = ""
    spread: float = 0.0


def _quality(sp: CurveSpecialPoint) -> int:
    return 2 * bool(sp.located) + ("not refined" not in sp.note)


def merge_codim2(curves, tol: float = 1e-6) -> list[Codim2Point]:
    """The codimension-2 points of ``curves`` (ends on the parameter box, EP, left out), each
    point once: points of one kind and period on several curves within ``tol * (1 + |v|)``
    in both parameters are one point (a GR-SN point lies on its SN and its GR curve, a
    PD-GR point on its PD and its GR curve).  Sorted by kind (``CODIM2_KINDS`` order),
    period, p2, p1 and named per kind."""
    curves = list(curves)
    out: list[list] = []   # [point, the special point it was taken from]
    for k, c in enumerate(curves):
        p1, p2 = c.params
        for sp in c.special_points:
            if sp.kind == "EP":
                continue
            v = (float(sp.values[p1]), float(sp.values[p2]))
            same = None
            for entry in out:
                pt, best = entry
                if pt.kind == sp.kind and pt.period == c.n and all(
                        abs(x - float(best.values[q])) <= tol * (1.0 + abs(x))
                        for x, q in zip(v, (p1, p2), strict=True)):
                    same = entry
                    break
            if same is None:
                pt = Codim2Point(sp.kind, c.n, dict(sp.values), sp.y0.copy(),
                                 np.asarray(sp.multipliers).copy(), [(k, c.kind, sp.name)],
                                 located=sp.located, note=sp.note)
                out.append([pt, sp])
                continue
            pt, best = same
            pt.curves.append((k, c.kind, sp.name))
            pt.spread = max(pt.spread, *(abs(x - float(best.values[q]))
                                         for x, q in zip(v, (p1, p2), strict=True)))
            if _quality(sp) > _quality(best):
                pt.values, pt.y0 = dict(sp.values), sp.y0.copy()
                pt.multipliers = np.asarray(sp.multipliers).copy()
                pt.located, pt.note = sp.located, sp.note
                same[1] = sp
    pts = [pt for pt, _ in out]
    if pts:
        p1, p2 = curves[0].params
        pts.sort(key=lambda q: (CODIM2_KINDS.index(q.kind), q.period, q.values[p2],
                                q.values[p1]))
    count: dict[str, int] = {}
    for q in pts:
        count[q.kind] = count.get(q.kind, 0) + 1
        q.name = f"{q.kind}{count[q.kind]}"
    return pts
