"""Detection and location of special points between two accepted points of a branch.

Test functions (all evaluated on corrected points, never on smooth fits):

* SN  fold          ``det(M - I)`` changes sign (equivalently the parameter component of the
                    oriented tangent reverses: for ``[M - I | G_mu]`` it is ``det(M - I)``).  A
                    reversal of the parameter direction between successive secants with no sign
                    change is searched for hidden sign changes (two folds in one step, or the
                    non-smooth fold at a grazing point).
* PD  flip          ``det(M + I)`` changes sign.
* NS  Neimark-Sacker ``prod_{i<j}(l_i l_j - 1)`` changes sign while the pair is complex
                    (a real pair with ``l_1 l_2 = 1`` is a neutral saddle, not reported).
* GR  grazing       the signed distance ``y1 - c`` of a velocity turning point to a switching
                    surface ``y1 = c`` changes sign.  Turning points are matched between the two
                    points by phase (``tau / (n T)``), so every turning point (interior local
                    extrema included) is tracked separately; the distance is continuous through
                    grazing.  Surfaces with a sliding region (Filippov models) are left to the
                    sliding tests below, which tell a grazing-sliding from an ordinary grazing.
* SLC crossing-sliding, SLG grazing-sliding (``continuation.sliding``): on surfaces with a
                    sliding region, the new side's normal rate at a hit and the signed distance
                    of the free flow's (real or virtual) turning point change sign; detected
                    with ``"GR"`` (the discontinuity-induced bifurcations).  A step whose
                    sliding phases change without either is reported as ``SL``, not located.

Location: Brent's method (bisection safeguarded) on the test function along the segment,
parametrised by the pseudo-arclength ``sigma = t_A . (u - u_A)`` with a corrector solve at every
trial point, to ``locate_tol`` in ``sigma``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import brentq

from .points import ContPoint, Corrector, CorrectorFailure
from .sliding import (
    SLIDING_JUMP_TOL,
    grazing_kind,
    sliding_candidates,
    sliding_events,
    sliding_function,
    sliding_surfaces,
)
from .turning import cyclic, match_turning_points

#: a located grazing must have |distance| below this, else the sign change was a jump
GRAZING_JUMP_TOL = 1e-8


@dataclass
class Located:
    """A special point found on one segment (before it becomes a ``SpecialPoint``)."""

    kind: str
    sigma: float
    point: ContPoint
    test_value: float
    boundary: int | None = None   # index of the switching surface (GR)
    located: bool = True
    note: str = ""
    extra: dict = field(default_factory=dict)


def _sign(x: float) -> int:
    return 1 if x > 0 else (-1 if x < 0 else 0)


def grazing_crossings(a: ContPoint, b: ContPoint, boundaries, skip=()) -> list[dict]:
    """Sign changes of grazing distances between ``a`` and ``b``: one dict per crossing with the
    boundary index ``j``, the phases of the tracked turning point at both ends (or
    ``mode="nearest"`` when no matched turning point changes sign but the nearest distance
    does); the surfaces in ``skip`` are not examined."""
    out = []
    if not len(boundaries):
        return out
    pa, pb = a.ev.turning[:, 0], b.ev.turning[:, 0]
    pairs = match_turning_points(pa, pb)
    for j in range(len(boundaries)):
        if j in skip:
            continue
        found = False
        for i, k in pairs:
            if _sign(a.graze[i, j]) * _sign(b.graze[k, j]) < 0:
                out.append({"j": j, "mode": "track", "phase_a": float(pa[i]),
                            "phase_b": float(pb[k])})
                found = True
        if not found and a.graze.size and b.graze.size:
            ga = a.graze[np.argmin(np.abs(a.graze[:, j])), j]
            gb = b.graze[np.argmin(np.abs(b.graze[:, j])), j]
            if _sign(ga) * _sign(gb) < 0:
                out.append({"j": j, "mode": "nearest"})
    return out


def grazing_function(crossing: dict, sigma_b: float):
    """The test function of one grazing crossing: the distance of the tracked turning point."""
    j = crossing["j"]

    def f(pt: ContPoint, sigma: float) -> float:
        if not pt.graze.size:
            return math.nan
        if crossing["mode"] == "nearest":
            col = pt.graze[:, j]
            return float(col[np.argmin(np.abs(col))])
        frac = sigma / sigma_b if sigma_b else 0.0
        a, b = crossing["phase_a"], crossing["phase_b"]
        phase = a + frac * float(cyclic(b - a))
        i = int(np.argmin(np.abs(cyclic(pt.ev.turning[:, 0] - phase))))
        return float(pt.graze[i, j])

    return f


class Locator:
    """Locates zeros of test functions on the segment from ``a`` to ``b`` of a branch."""

    def __init__(self, corrector: Corrector, a: ContPoint, b: ContPoint, options):
        self.corr = corrector
        self.a, self.b = a, b
        self.t = a.tangent
        self.sigma_b = float(self.t @ (b.u - a.u))
        self.opt = options
        self._cache: dict[float, ContPoint] = {0.0: a, self.sigma_b: b}
        self.evaluations = 0

    def point(self, sigma: float) -> ContPoint:
        sigma = float(sigma)
        if sigma in self._cache:
            return self._cache[sigma]
        frac = sigma / self.sigma_b if self.sigma_b else 0.0
        guess = self.a.u + frac * (self.b.u - self.a.u)
        self.evaluations += 1
        pt = self.corr.solve(guess, tangent=self.t, u_pred=self.a.u + sigma * self.t,
                             gmu=self.a.gmu)
        self._cache[sigma] = pt
        return pt

    def locate(self, fn) -> tuple[ContPoint, float, bool, str]:
        """Zero of ``fn(point, sigma)`` in (0, sigma_b): ``(point, sigma, located, note)``."""
        if not self.sigma_b > 0:
            return self.b, self.sigma_b, False, "degenerate segment"
        try:
            root = brentq(lambda s: fn(self.point(s), s), 0.0, self.sigma_b,
                          xtol=self.opt.locate_tol, rtol=1e-15,
                          maxiter=self.opt.locate_max_iter)
            return self.point(root), float(root), True, ""
        except CorrectorFailure as exc:
            note = f"location stopped: corrector failed ({exc})"
        except (RuntimeError, ValueError) as exc:
            note = f"location stopped: {exc}"
        # best bracketing end available (where the test function can be evaluated)
        def size(kv):
            try:
                return abs(fn(kv[1], kv[0]))
            except (RuntimeError, ValueError):
                return math.inf

        best = min(self._cache.items(), key=size)
        return best[1], best[0], False, note


def detect_and_locate(corr: Corrector, prev: ContPoint | None, a: ContPoint, b: ContPoint,
                      boundaries, options) -> list[Located]:
    """All special points on the segment ``a -> b`` (``prev`` precedes ``a``), ordered along it."""
    detect = options.detect
    loc = Locator(corr, a, b, options)
    found: list[Located] = []

    def add(kind, fn, **extra):
        pt, s, ok, note = loc.locate(fn)
        found.append(Located(kind, s, pt, float(fn(pt, s)), located=ok, note=note, **extra))

    if "SN" in detect and _sign(a.fold) * _sign(b.fold) < 0:
        add("SN", lambda p, s: p.fold)
    if "PD" in detect and _sign(a.flip) * _sign(b.flip) < 0:
        add("PD", lambda p, s: p.flip)
    if "NS" in detect and _sign(a.ns) * _sign(b.ns) < 0 and (a.complex_pair or b.complex_pair):
        pt_before = len(found)
        add("NS", lambda p, s: p.ns)
        if not found[pt_before].point.complex_pair:
            found.pop()  # a neutral saddle (real pair with product 1): not a bifurcation
    slides = sliding_surfaces(corr.problem, b.mu) if "GR" in detect else ()
    if "GR" in detect:
        for cr in grazing_crossings(a, b, boundaries, skip=slides):
            fn = grazing_function(cr, loc.sigma_b)
            pt, s, ok, note = loc.locate(fn)
            val = float(fn(pt, s))
            if ok and not abs(val) <= GRAZING_JUMP_TOL:
                # the tracked distance jumped (turning points born or matched anew), it did not
                # pass through zero: no grazing
                continue
            found.append(Located("GR", s, pt, val, boundary=cr["j"], located=ok, note=note))
    if slides:
        found.extend(_sliding_points(corr.problem, slides, loc, a, b))
    # a reversal of the parameter direction between successive secants without any fold
    # sign change: look for the hidden fold(s) on this segment
    if ("SN" in detect and prev is not None and prev.tangent is not None
            and _sign(a.mu - prev.mu) * _sign(b.mu - a.mu) < 0
            and _sign(prev.fold) == _sign(a.fold) == _sign(b.fold)):
        found.extend(_hidden_fold(Locator(corr, prev, a, options), loc, a, b))
    found.sort(key=lambda f: f.sigma)
    return found


def _sliding_points(problem, surfaces, loc: Locator, a: ContPoint, b: ContPoint) -> list[Located]:
    """The crossing-sliding (SLC) and grazing-sliding (SLG) points on the segment ``a -> b``,
    located by Brent's method on their test functions (``continuation.sliding``); a zero of a
    grazing distance whose other side does not point back is an ordinary grazing (GR).  Hits
    reaching the sliding boundary at one parameter (a symmetric orbit's) are one point."""
    out: list[Located] = []
    ea, eb = sliding_events(problem, a, surfaces), sliding_events(problem, b, surfaces)
    for cand in sliding_candidates(ea, eb, surfaces):
        fn = sliding_function(problem, surfaces, cand, loc.sigma_b)
        pt, s, ok, note = loc.locate(fn)
        try:
            val = float(fn(pt, s))
        except ValueError as exc:
            val, ok = math.nan, False
            note = (note + "; " if note else "") + str(exc)
        if ok and not abs(val) <= SLIDING_JUMP_TOL * max(1.0, cand["scale"]):
            continue   # a jump of the tracked quantity (events matched anew), not a zero
        kind = cand["kind"] if cand["kind"] == "SLC" else grazing_kind(problem, surfaces, cand,
                                                                        pt)
        twin = next((f for f in out if f.kind == kind and f.boundary == cand["j"]
                     and abs(f.point.mu - pt.mu) <= loc.opt.coincidence_tol), None)
        if twin is not None:
            twin.extra["hits"] += 1
            twin.located = twin.located and ok
            twin.extra["notes"] += [note] if note else []
            continue
        out.append(Located(kind, s, pt, val, boundary=cand["j"], located=ok,
                           extra={"phase": cand["phase_a"], "hits": 1,
                                  "notes": [note] if note else []}))
    for f in out:
        many = [f"{f.extra['hits']} events of surface {f.boundary} at once"] if (
            f.extra["hits"] > 1) else []
        f.note = "; ".join(many + f.extra["notes"])
    n_a, n_b = dict(a.ev.named).get("sl", 0), dict(b.ev.named).get("sl", 0)
    if not out and n_a != n_b:
        # the sliding phases changed by a mechanism without a test function here
        # (switching- or adding-sliding): reported at the segment's end, not located
        out.append(Located("SL", loc.sigma_b, b, math.nan, located=False,
                           note=f"sliding phases changed from {n_a} to {n_b} on this step; "
                                "switching-/adding-sliding is not located"))
    return out


def _hidden_fold(before: Locator, loc: Locator, a: ContPoint, b: ContPoint,
                 samples: int = 8) -> list[Located]:
    """The parameter direction reverses at ``a`` (between the segments ``prev -> a`` and
    ``a -> b``) but ``det(M - I)`` has the same sign at all three points.

    Sample both segments for sign changes of the fold test and locate them (those on the
    previous segment are reported at its end, sigma = 0 of this one); if there are none, the
    turn is a non-smooth fold (no multiplier reaches +1): locate the parameter extremum by
    golden-section search and report it with a note.
    """
    out = []
    try:
        pb = [before.point(s) for s in np.linspace(0.0, before.sigma_b, samples + 1)]
    except CorrectorFailure:
        pb = []
    for i in range(len(pb) - 1):
        if _sign(pb[i].fold) * _sign(pb[i + 1].fold) < 0:
            if pb[i].tangent is None:
                pb[i].tangent = before.t
            pt, s, ok, note = Locator(before.corr, pb[i], pb[i + 1], before.opt).locate(
                lambda p, s: p.fold)
            out.append(Located("SN", 0.0, pt, pt.fold, located=ok,
                               note=(note + "; " if note else "") + "hidden fold (two sign "
                               "changes of det(M - I) in one step)"))
    sig = np.linspace(0.0, loc.sigma_b, samples + 1)
    try:
        pts = [loc.point(s) for s in sig]
    except CorrectorFailure:
        return out
    for i in range(samples):
        if _sign(pts[i].fold) * _sign(pts[i + 1].fold) < 0:
            sub = Locator(loc.corr, pts[i], pts[i + 1], loc.opt)
            if pts[i].tangent is None:
                pts[i].tangent = loc.t
            pt, s, ok, note = sub.locate(lambda p, s: p.fold)
            out.append(Located("SN", float(sig[i] + s), pt, pt.fold, located=ok,
                               note=(note + "; " if note else "") + "hidden fold (two sign "
                               "changes of det(M - I) in one step)"))
    if out:
        return out
    # the extremum may lie on either segment: search the one whose inner end is higher
    if _sign(a.mu - b.mu) * _sign(pb[-2].mu - a.mu if len(pb) > 1 else 0.0) > 0:
        loc = before
    # golden-section search of the parameter extremum along the segment
    sgn = _sign(b.mu - a.mu)   # after the turn the parameter moves with sign sgn
    lo, hi = 0.0, loc.sigma_b
    g = (math.sqrt(5.0) - 1.0) / 2.0
    try:
        for _ in range(loc.opt.locate_max_iter):
            if hi - lo <= loc.opt.locate_tol:
                break
            x1, x2 = hi - g * (hi - lo), lo + g * (hi - lo)
            # extremum of mu: minimise sgn * mu
            if sgn * loc.point(x1).mu < sgn * loc.point(x2).mu:
                hi = x2
            else:
                lo = x1
    except CorrectorFailure as exc:
        return [Located("SN", lo, loc.point(lo), loc.point(lo).fold, located=False,
                        note=f"non-smooth fold, location stopped: {exc}")]
    s = 0.5 * (lo + hi)
    pt = loc.point(s)
    return [Located("SN", s, pt, pt.fold, located=True,
                    note="non-smooth fold: parameter extremum without det(M - I) = 0")]
