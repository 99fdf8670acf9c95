"""Codimension-2 points on a curve: detection along a segment, location and refinement.

Located on a curve (Brent's method along the arclength, a corrector solve at every trial
point):

* ``GR-SN``: on an SN curve a tracked grazing distance changes sign; on a GR curve
  ``det(M - I)`` changes sign (the same point, seen from either curve);
* ``SN-PD``: on an SN curve ``det(M + I)``, on a PD curve ``det(M - I)`` changes sign;
* ``PD-GR``: on a PD curve a grazing distance, on a GR curve ``det(M + I)`` changes sign;
* ``CP`` (cusp) on an SN curve: the projection of the curve's tangent onto the parameter plane
  reverses (the curve folds back on itself in the parameter plane, where the fold's quadratic
  coefficient ``a`` vanishes); ``GPD`` (generalised flip) on a PD curve: the flip's cubic
  coefficient ``c`` changes sign.  Both are then refined on their square systems with the
  normal-form coefficient (``normal_form.refine_normal_form``).
* ``EP``: the end of the curve on the edge of the parameter domain (``bounds``).

GR-SN, PD-GR and SN-PD points, once bracketed, are refined by Newton on their square defining
system (the fixed point and both test functions, ``refine_codim2``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import brentq

from ...floquet import flip_test, fold_test, multipliers
from ..events import grazing_crossings
from .normal_form import NF_STEP, coefficient_at, refine_normal_form
from .system import CurveFailure, CurvePoint, ExtendedSystem, solve_square

CODIM2_KINDS = ("GR-SN", "SN-PD", "PD-GR", "CP", "GPD", "EP")


@dataclass
class CurveSpecialPoint:
    """A codimension-2 point (or the curve's end on the domain edge) located on a curve.

    kind : one of ``CODIM2_KINDS``; name : "GR-SN1", "CP1", ...; values : ``{p1: .., p2: ..}``;
    y0, period, multipliers : the orbit there; index : the curve point just before it; tests :
    the defining condition and the codimension-2 test at the located point (``fold``,
    ``flip``, ``grazing``, ``defining``); boundary : the grazed surface value (grazing kinds);
    located / note : as for ``SpecialPoint``.
    """

    kind: str
    values: dict
    y0: np.ndarray
    period: int
    multipliers: np.ndarray
    index: int
    tests: dict = field(default_factory=dict)
    boundary: float = math.nan
    located: bool = True
    note: str = ""
    name: str = ""

    def summary(self) -> str:
        vals = ", ".join(f"{k} = {v:.10f}" for k, v in self.values.items())
        return f"{self.name or self.kind:>8s}  {vals}  {self.note}".rstrip()



def special_point(sys_, pt: CurvePoint, kind, note="", boundary=math.nan, located=True):
    tp, d = sys_.tp, sys_.d
    tests = {"defining": float(pt.test), "fold": pt.fold, "flip": pt.flip,
             "grazing": nearest_grazing(pt.graze)}
    return CurveSpecialPoint(kind, {tp.p1: float(pt.u[d]), tp.p2: float(pt.u[d + 1])},
                             pt.y.copy(), tp.period, multipliers(pt.ev.jac), -1, tests,
                             boundary, located, note)


def nearest_grazing(g) -> float:
    g = g[np.isfinite(g)] if g.size else g
    return float(g.ravel()[np.argmin(np.abs(g.ravel()))]) if g.size else math.nan


def sign(x):
    return 1 if x > 0 else (-1 if x < 0 else 0)


def detect(sys_: ExtendedSystem, a: CurvePoint, b: CurvePoint) -> list[CurveSpecialPoint]:
    """Codimension-2 points on the segment ``a -> b``, located and ordered along it."""
    kind = sys_.kind
    ta = a.tangent
    sb = float(ta @ (b.u - a.u))
    if not sb > 0:
        return []
    cache = {0.0: a, sb: b}

    def at(s):
        if s not in cache:
            frac = s / sb
            guess = a.u + frac * (b.u - a.u)
            try:
                pt = sys_.solve(guess, tangent=ta, u_pred=a.u + s * ta)
            except CurveFailure:   # retry from the nearest point already corrected
                near = min(cache, key=lambda c: abs(c - s))
                pt = sys_.solve(cache[near].u + (s - near) * ta, tangent=ta,
                                u_pred=a.u + s * ta)
            cache[s] = pt
        return cache[s]

    found = []

    def locate(fn, kind2, note="", boundary=math.nan, j=None):
        why = ""
        try:
            s = brentq(lambda s: fn(at(s)), 0.0, sb, xtol=sys_.opt.locate_tol, rtol=1e-15,
                       maxiter=100)
            pt, ok, nt = at(s), True, note
        except (CurveFailure, RuntimeError, ValueError) as exc:
            s, pt, ok, nt = sb, b, False, f"{note}; location stopped: {exc}".strip("; ")
        coef = math.nan
        if ok and kind2 in ("CP", "GPD"):
            pt, why, coef = refine_normal_form(sys_, pt, kind2)
        elif ok and kind2 in REFINED_KINDS:
            pt, why = refine_codim2(sys_, pt, kind2, j)
        if ok and why:
            nt = f"{nt}; {why}".strip("; ")
        sp = special_point(sys_, pt, kind2, nt, boundary, ok)
        if kind2 in ("CP", "GPD"):
            sp.tests["normal_form"] = coef
        found.append((s, sp))
        return pt

    if kind in ("SN", "PD"):
        for cr in grazing_crossings(a, b, range(a.graze.shape[1])):
            j = cr["j"]
            if cr["mode"] == "track":
                ph0, ph1 = cr["phase_a"], cr["phase_b"]

                def fn(p, j=j, ph0=ph0, ph1=ph1):
                    frac = _frac(p, a, ta, sb)
                    ph = ph0 + frac * (((ph1 - ph0) + 0.5) % 1.0 - 0.5)
                    col = np.where(np.isfinite(p.graze[:, j]), p.graze[:, j], np.nan)
                    gap = np.abs((p.ev.turning[:, 0] - ph + 0.5) % 1.0 - 0.5)
                    gap[np.isnan(col)] = np.inf
                    return float(col[int(np.argmin(gap))])
            else:
                def fn(p, j=j):
                    col = p.graze[:, j]
                    return float(col[np.argmin(np.abs(col))])
            bval = float(sys_.tp.problem(a.u[-1]).boundaries_at(a.u[-2])[j])
            pt = locate(fn, "GR-SN" if kind == "SN" else "PD-GR", boundary=bval, j=j)
            if abs(fn(pt)) > 1e-8:   # a jump between turning points, not a grazing
                found.pop()
    if kind == "SN" and sign(a.flip) * sign(b.flip) < 0:
        locate(lambda p: p.flip, "SN-PD")
    if kind == "PD" and sign(a.fold) * sign(b.fold) < 0:
        locate(lambda p: p.fold, "SN-PD")
    if kind == "GR":
        if sign(a.fold) * sign(b.fold) < 0:
            locate(lambda p: p.fold, "GR-SN", boundary=_bval(sys_, a))
        if sign(a.flip) * sign(b.flip) < 0:
            locate(lambda p: p.flip, "PD-GR", boundary=_bval(sys_, a))
    if kind == "SN":
        d = sys_.d
        ea = a.tangent[d:]
        if b.tangent is not None and float(ea @ b.tangent[d:]) < 0 and \
                np.linalg.norm(ea) > 0:
            e = ea / np.linalg.norm(ea)

            def fn(p):
                t = p.tangent if p.tangent is not None else sys_.tangent(p, orient=ta)
                return float(e @ t[d:])

            locate(fn, "CP", note="the curve folds back in the parameter plane")
    if kind == "PD":
        _detect_gpd(sys_, a, b, locate, found)
    found.sort(key=lambda x: x[0])
    return [sp for _, sp in found]


def flip_coefficient(sys_: ExtendedSystem, pt: CurvePoint) -> float:
    """The flip's cubic coefficient ``c`` at a PD curve point (cached on it; NaN next to a
    grazing, within ``50 NF_STEP`` of a switching surface, where the map is not smooth over
    the difference stencil)."""
    if pt.flip_cubic is None:
        pt.flip_cubic = math.nan
        if pt.min_grazing > 50 * NF_STEP:
            pt.flip_cubic = coefficient_at(sys_, pt, "GPD")[0]
    return pt.flip_cubic


def _detect_gpd(sys_, a: CurvePoint, b: CurvePoint, locate, found) -> None:
    """A sign change of the flip's cubic coefficient on ``a -> b``, located (a pole of ``c``
    at a fold of the same orbit, SN-PD, changes its sign too and is dropped: ``|c|`` at the
    located point stays above ``1e-3`` of the larger end value)."""
    ca, cb = flip_coefficient(sys_, a), flip_coefficient(sys_, b)
    if not (math.isfinite(ca) and math.isfinite(cb)) or sign(ca) * sign(cb) >= 0:
        return
    n = len(found)
    pt = locate(lambda p: flip_coefficient(sys_, p), "GPD",
                note="the flip's cubic normal-form coefficient vanishes")
    c = flip_coefficient(sys_, pt)
    if len(found) > n and not abs(c) <= 1e-3 * max(abs(ca), abs(cb)):
        found.pop()


#: codimension-2 points refined by Newton on their square defining system (``refine_codim2``)
REFINED_KINDS = ("GR-SN", "PD-GR", "SN-PD")

#: the two test functions of each refined kind (besides the fixed-point equations)
_CODIM2_TESTS = {"GR-SN": ("grazing", "fold"), "PD-GR": ("grazing", "flip"),
                 "SN-PD": ("fold", "flip")}


def refine_codim2(sys_: ExtendedSystem, pt: CurvePoint, kind2: str, boundary: int | None = None,
                  *, max_iter: int = 10, radius: float = 1e-5) -> tuple[CurvePoint, str]:
    """Newton on the square defining system of a codimension-2 point located on a curve.

    Unknown ``u = (y, p1, p2)`` (``d + 2`` numbers) and ``d + 2`` equations:
    ``P^n(y; p1, p2) - y = 0`` and the two test functions of ``kind2`` (``_CODIM2_TESTS``):
    ``GR-SN``: ``g(u) = 0`` and ``det(M - I) = 0``; ``PD-GR``: ``g(u) = 0`` and
    ``det(M + I) = 0``; ``SN-PD``: ``det(M - I) = 0`` and ``det(M + I) = 0``, with ``g`` the
    signed distance of the tracked turning point (the one of ``pt`` nearest the surface
    ``boundary``, followed by phase) to its surface.  Bisection along one curve (``detect``)
    stops where that curve's own corrector stops (its defining condition to ``test_tol`` /
    ``grazing_tol``, its Jacobian by differences); solving both conditions at once by Newton
    converges quadratically to the point itself, so the same point seen from either curve
    through it is the same to rounding (2e-14 for the seed's period-2 PD-GR point).

    Jacobian: the exact ``M - I`` in the state columns of the fixed-point rows, forward
    differences elsewhere (as ``ExtendedSystem.jacobian``).  Returns ``(point, "")``, or the
    unrefined ``pt`` and the reason when Newton does not converge within ``max_iter``
    iterations to ``|du| <= 1e-13 (1 + |u|)`` inside ``radius`` of ``pt`` (the point then
    keeps its bisection value, and says so).
    """
    if kind2 not in _CODIM2_TESTS:
        raise ValueError(f"no square defining system for {kind2!r}; refined kinds are "
                         f"{list(REFINED_KINDS)}")
    tp, d, opts = sys_.tp, sys_.d, sys_.opt
    tests = _CODIM2_TESTS[kind2]
    phase = math.nan
    if "grazing" in tests:
        if boundary is None:
            boundary = sys_.boundary if sys_.kind == "GR" else None
        if sys_.kind == "GR" and boundary == sys_.boundary:
            phase = pt.phase
        if boundary is None or not pt.graze.size:
            return pt, "not refined: no tracked grazing"
        if not math.isfinite(phase):
            col = np.where(np.isfinite(pt.graze[:, boundary]), np.abs(pt.graze[:, boundary]),
                           np.inf)
            phase = float(pt.ev.turning[int(np.argmin(col)), 0])
    gsys = ExtendedSystem(tp, "GR", opts, boundary=boundary, phase=phase)

    def resid(u):
        if "grazing" in tests:
            r, ev, _, _ = gsys.residual(u)
            second = fold_test(ev.jac) if tests[1] == "fold" else flip_test(ev.jac)
            return np.concatenate((r, [second])), ev
        ev = tp.evaluate(u[:d], float(u[d]), float(u[d + 1]))
        if not ev.ok:
            raise CurveFailure(ev.message)
        return np.concatenate((ev.y_end - u[:d], [fold_test(ev.jac), flip_test(ev.jac)])), ev

    return solve_square(sys_, resid, pt, kind2,
                        lambda step, scale, it, last: step <= 1e-13 * scale,
                        max_iter=max_iter, radius=radius)


def _frac(p: CurvePoint, a: CurvePoint, ta, sb) -> float:
    """Fraction of the segment's arclength at which ``p`` lies."""
    return float(ta @ (p.u - a.u)) / sb if sb else 0.0


def _bval(sys_, a: CurvePoint) -> float:
    return float(sys_.tp.problem(a.u[-1]).boundaries_at(a.u[-2])[sys_.boundary])

